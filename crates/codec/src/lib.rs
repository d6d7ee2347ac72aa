//! The byte encoding of quicksand's snapshots: a little-endian [`Encoder`] and a [`Decoder`]
//! that refuses to read or allocate past the bytes it was given, and the [`Snapshot`] trait a
//! state implements beside its type to encode and decode itself with them.
//!
//! Integers are little-endian, floats their IEEE 754 bit patterns (so a state survives the
//! round trip bit for bit), `bool` one byte 0 or 1, and a length a u64 count of elements. The
//! decoder knows how many bytes its input holds and checks every length against the bytes
//! still left *before* allocating, so a damaged or hostile input makes it allocate at most
//! about its own size; input that ends early is [`DecodeError::Truncated`], impossible values
//! are [`DecodeError::Corrupt`], both with the byte offset. Both are generic over
//! [`Read`]/[`Write`], so a large state streams through a buffered file instead of being held
//! in memory twice.
//!
//! The container around a snapshot (magic, versions, checksum, files) is the caller's: the
//! checkpoint file wraps its reader and writer in a checksumming adaptor and writes its header
//! with the same encoder.

use std::io::{self, Read, Write};

use thiserror::Error;

/// Elements per batch in the bulk readers and writers of `f64` and `u32` slices.
const BATCH: usize = 4096;

/// Why input could not be decoded.
#[derive(Debug, Error)]
pub enum DecodeError {
    /// The input ends before its fields do.
    #[error("{needed} more bytes needed at byte {offset}, {available} left")]
    Truncated {
        /// Offset of the field being read (bytes from the start of the input).
        offset: u64,
        /// Bytes the field needs.
        needed: u64,
        /// Bytes left in the input.
        available: u64,
    },
    /// The content is impossible: an unknown tag, a flag byte other than 0 or 1, a length
    /// longer than the input, text that is not UTF-8, a value out of range.
    #[error("corrupt input at byte {offset}: {reason}")]
    Corrupt {
        /// Offset reached when the fault was found (just past the offending field).
        offset: u64,
        /// What is wrong.
        reason: String,
    },
    /// The underlying reader failed.
    #[error("cannot read at byte {offset}: {source}")]
    Io {
        /// Offset of the read that failed.
        offset: u64,
        /// The reader's error.
        source: io::Error,
    },
}

/// A state that encodes and decodes itself, field by field, with an [`Encoder`] and a
/// [`Decoder`]. `decode` reads exactly what `encode` wrote, and `decode(encode(x)) == x` bit
/// for bit. Implementations live beside the type, so a new field is encoded where it is
/// declared.
pub trait Snapshot: Sized {
    /// The fewest bytes an encoded value takes. A sequence of `n` values is refused before
    /// anything is allocated when `n * MIN_BYTES` exceeds the bytes left, so this must never
    /// exceed the size of the smallest encoding (overstating it would refuse valid input).
    const MIN_BYTES: u64 = 1;

    /// Writes the value.
    fn encode<W: Write>(&self, e: &mut Encoder<W>) -> io::Result<()>;

    /// Reads a value written by [`Snapshot::encode`].
    fn decode<R: Read>(d: &mut Decoder<R>) -> Result<Self, DecodeError>;
}

/// The encoding of `value` as bytes.
pub fn to_bytes<T: Snapshot>(value: &T) -> Vec<u8> {
    let mut e = Encoder::new(Vec::new());
    value
        .encode(&mut e)
        .expect("writing to memory does not fail");
    e.into_inner()
}

/// Decodes one value that fills `bytes` exactly; bytes after it are [`DecodeError::Corrupt`].
pub fn from_bytes<T: Snapshot>(bytes: &[u8]) -> Result<T, DecodeError> {
    let mut d = Decoder::new(bytes, bytes.len() as u64);
    let v = T::decode(&mut d)?;
    if d.remaining() != 0 {
        return Err(d.corrupt(format!("{} bytes after the value", d.remaining())));
    }
    Ok(v)
}

/// The number of bytes `value` encodes to, measured by encoding it into a sink.
pub fn encoded_len<T: Snapshot>(value: &T) -> io::Result<u64> {
    let mut e = Encoder::new(io::sink());
    value.encode(&mut e)?;
    Ok(e.written())
}

/// Little-endian writer that counts the bytes it writes.
#[derive(Debug)]
pub struct Encoder<W: Write> {
    out: W,
    written: u64,
}

impl<W: Write> Encoder<W> {
    /// An encoder writing to `out`.
    pub fn new(out: W) -> Self {
        Self { out, written: 0 }
    }

    /// Bytes written so far.
    pub fn written(&self) -> u64 {
        self.written
    }

    /// The writer, for what follows the encoded part (a checksum, say).
    pub fn into_inner(self) -> W {
        self.out
    }

    /// Writes raw bytes, without a length.
    pub fn bytes(&mut self, b: &[u8]) -> io::Result<()> {
        self.written += b.len() as u64;
        self.out.write_all(b)
    }

    /// Writes a byte.
    pub fn u8(&mut self, v: u8) -> io::Result<()> {
        self.bytes(&[v])
    }

    /// Writes a u16.
    pub fn u16(&mut self, v: u16) -> io::Result<()> {
        self.bytes(&v.to_le_bytes())
    }

    /// Writes a u32.
    pub fn u32(&mut self, v: u32) -> io::Result<()> {
        self.bytes(&v.to_le_bytes())
    }

    /// Writes a u64.
    pub fn u64(&mut self, v: u64) -> io::Result<()> {
        self.bytes(&v.to_le_bytes())
    }

    /// Writes a usize as a u64.
    pub fn usize(&mut self, v: usize) -> io::Result<()> {
        self.u64(v as u64)
    }

    /// Writes an f64 as its bit pattern.
    pub fn f64(&mut self, v: f64) -> io::Result<()> {
        self.u64(v.to_bits())
    }

    /// Writes a flag as one byte, 0 or 1.
    pub fn bool(&mut self, v: bool) -> io::Result<()> {
        self.u8(u8::from(v))
    }

    /// Writes a length (element count) as a u64.
    pub fn len(&mut self, n: usize) -> io::Result<()> {
        self.u64(n as u64)
    }

    /// Writes `N` f64 without a length.
    pub fn f64_array<const N: usize>(&mut self, v: &[f64; N]) -> io::Result<()> {
        v.iter().try_for_each(|&x| self.f64(x))
    }

    /// Writes a length and the bytes.
    pub fn byte_vec(&mut self, v: &[u8]) -> io::Result<()> {
        self.len(v.len())?;
        self.bytes(v)
    }

    /// Writes a length and the u16 values.
    pub fn u16s(&mut self, v: &[u16]) -> io::Result<()> {
        self.len(v.len())?;
        v.iter().try_for_each(|&x| self.u16(x))
    }

    /// Writes a length and the u32 values, in batches.
    pub fn u32s(&mut self, v: &[u32]) -> io::Result<()> {
        self.len(v.len())?;
        let mut buf = Vec::with_capacity(4 * BATCH.min(v.len()));
        for chunk in v.chunks(BATCH) {
            buf.clear();
            for x in chunk {
                buf.extend_from_slice(&x.to_le_bytes());
            }
            self.bytes(&buf)?;
        }
        Ok(())
    }

    /// Writes a length and the f64 values, in batches.
    pub fn f64s(&mut self, v: &[f64]) -> io::Result<()> {
        self.len(v.len())?;
        let mut buf = Vec::with_capacity(8 * BATCH.min(v.len()));
        for chunk in v.chunks(BATCH) {
            buf.clear();
            for x in chunk {
                buf.extend_from_slice(&x.to_bits().to_le_bytes());
            }
            self.bytes(&buf)?;
        }
        Ok(())
    }

    /// Writes a length and each value's encoding.
    pub fn items<T: Snapshot>(&mut self, v: &[T]) -> io::Result<()> {
        self.len(v.len())?;
        v.iter().try_for_each(|x| x.encode(self))
    }
}

/// Little-endian reader of a known number of bytes that refuses to read or allocate past
/// them.
#[derive(Debug)]
pub struct Decoder<R: Read> {
    src: R,
    offset: u64,
    remaining: u64,
}

impl<R: Read> Decoder<R> {
    /// A decoder of the next `len` bytes of `src`; offsets count from where `src` stands.
    pub fn new(src: R, len: u64) -> Self {
        Self {
            src,
            offset: 0,
            remaining: len,
        }
    }

    /// Bytes read so far.
    pub fn offset(&self) -> u64 {
        self.offset
    }

    /// Bytes left of the `len` given to [`Decoder::new`].
    pub fn remaining(&self) -> u64 {
        self.remaining
    }

    /// The reader, standing just past the bytes read.
    pub fn into_inner(self) -> R {
        self.src
    }

    /// A [`DecodeError::Corrupt`] at the current offset.
    pub fn corrupt(&self, reason: impl Into<String>) -> DecodeError {
        DecodeError::Corrupt {
            offset: self.offset,
            reason: reason.into(),
        }
    }

    fn need(&self, n: u64) -> Result<(), DecodeError> {
        if n > self.remaining {
            return Err(DecodeError::Truncated {
                offset: self.offset,
                needed: n,
                available: self.remaining,
            });
        }
        Ok(())
    }

    /// Fills `buf` from the input.
    pub fn fill(&mut self, buf: &mut [u8]) -> Result<(), DecodeError> {
        self.need(buf.len() as u64)?;
        self.src.read_exact(buf).map_err(|source| DecodeError::Io {
            offset: self.offset,
            source,
        })?;
        self.offset += buf.len() as u64;
        self.remaining -= buf.len() as u64;
        Ok(())
    }

    /// Reads `N` raw bytes.
    pub fn array<const N: usize>(&mut self) -> Result<[u8; N], DecodeError> {
        let mut b = [0u8; N];
        self.fill(&mut b)?;
        Ok(b)
    }

    /// Reads a byte.
    pub fn u8(&mut self) -> Result<u8, DecodeError> {
        Ok(self.array::<1>()?[0])
    }

    /// Reads a u16.
    pub fn u16(&mut self) -> Result<u16, DecodeError> {
        Ok(u16::from_le_bytes(self.array()?))
    }

    /// Reads a u32.
    pub fn u32(&mut self) -> Result<u32, DecodeError> {
        Ok(u32::from_le_bytes(self.array()?))
    }

    /// Reads a u64.
    pub fn u64(&mut self) -> Result<u64, DecodeError> {
        Ok(u64::from_le_bytes(self.array()?))
    }

    /// Reads an f64 from its bit pattern.
    pub fn f64(&mut self) -> Result<f64, DecodeError> {
        Ok(f64::from_bits(self.u64()?))
    }

    /// Reads a flag byte; anything but 0 or 1 is corrupt.
    pub fn bool(&mut self) -> Result<bool, DecodeError> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            v => Err(self.corrupt(format!(
                "flag byte {v} at byte {} (0 or 1)",
                self.offset - 1
            ))),
        }
    }

    /// Reads a u64 that must fit a usize; `what` names it in the error.
    pub fn usize(&mut self, what: &str) -> Result<usize, DecodeError> {
        let v = self.u64()?;
        usize::try_from(v).map_err(|_| self.corrupt(format!("{what} = {v} is too large")))
    }

    /// Reads a length of elements taking at least `elem_bytes` each and checks that the input
    /// has that many bytes left, so that no allocation exceeds the input's size; `what` names
    /// the sequence in the error.
    pub fn len(&mut self, elem_bytes: u64, what: &str) -> Result<usize, DecodeError> {
        let n = self.u64()?;
        let bytes = n.saturating_mul(elem_bytes);
        if bytes > self.remaining {
            return Err(self.corrupt(format!(
                "{what}: {n} entries of {elem_bytes} bytes at byte {} exceed the {} bytes left",
                self.offset - 8,
                self.remaining
            )));
        }
        Ok(n as usize)
    }

    /// Reads a length (checked as by [`Decoder::len`]) and that many elements with `f`.
    pub fn vec<T>(
        &mut self,
        elem_bytes: u64,
        what: &str,
        mut f: impl FnMut(&mut Self) -> Result<T, DecodeError>,
    ) -> Result<Vec<T>, DecodeError> {
        let n = self.len(elem_bytes, what)?;
        let mut v = Vec::with_capacity(n);
        for _ in 0..n {
            v.push(f(self)?);
        }
        Ok(v)
    }

    /// Reads a sequence written by [`Encoder::items`].
    pub fn items<T: Snapshot>(&mut self, what: &str) -> Result<Vec<T>, DecodeError> {
        self.vec(T::MIN_BYTES, what, T::decode)
    }

    /// Reads `N` f64 written by [`Encoder::f64_array`].
    pub fn f64_array<const N: usize>(&mut self) -> Result<[f64; N], DecodeError> {
        let mut v = [0.0; N];
        for x in &mut v {
            *x = self.f64()?;
        }
        Ok(v)
    }

    /// Reads bytes written by [`Encoder::byte_vec`].
    pub fn byte_vec(&mut self, what: &str) -> Result<Vec<u8>, DecodeError> {
        let n = self.len(1, what)?;
        let mut v = vec![0u8; n];
        self.fill(&mut v)?;
        Ok(v)
    }

    /// Reads values written by [`Encoder::u16s`].
    pub fn u16s(&mut self, what: &str) -> Result<Vec<u16>, DecodeError> {
        self.vec(2, what, |d| d.u16())
    }

    /// Reads values written by [`Encoder::u32s`], in batches.
    pub fn u32s(&mut self, what: &str) -> Result<Vec<u32>, DecodeError> {
        let n = self.len(4, what)?;
        let mut v = Vec::with_capacity(n);
        let mut buf = vec![0u8; 4 * BATCH.min(n)];
        let mut left = n;
        while left > 0 {
            let k = left.min(BATCH);
            self.fill(&mut buf[..4 * k])?;
            v.extend(
                buf[..4 * k]
                    .chunks_exact(4)
                    .map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes"))),
            );
            left -= k;
        }
        Ok(v)
    }

    /// Reads values written by [`Encoder::f64s`], in batches.
    pub fn f64s(&mut self, what: &str) -> Result<Vec<f64>, DecodeError> {
        let n = self.len(8, what)?;
        let mut v = Vec::with_capacity(n);
        let mut buf = vec![0u8; 8 * BATCH.min(n)];
        let mut left = n;
        while left > 0 {
            let k = left.min(BATCH);
            self.fill(&mut buf[..8 * k])?;
            v.extend(
                buf[..8 * k]
                    .chunks_exact(8)
                    .map(|b| f64::from_bits(u64::from_le_bytes(b.try_into().expect("8 bytes")))),
            );
            left -= k;
        }
        Ok(v)
    }

    /// Reads `n` bytes of UTF-8 text; `what` names it in the error.
    pub fn utf8(&mut self, n: usize, what: &str) -> Result<String, DecodeError> {
        let mut b = vec![0u8; n];
        self.fill(&mut b)?;
        String::from_utf8(b).map_err(|_| self.corrupt(format!("{what} is not UTF-8")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A value of every primitive, to round-trip through the trait.
    #[derive(Debug, Clone, PartialEq)]
    struct All {
        a: u8,
        b: u16,
        c: u32,
        d: u64,
        e: f64,
        f: bool,
        g: [f64; 3],
        h: Vec<u8>,
        i: Vec<u16>,
        j: Vec<u32>,
        k: Vec<f64>,
        l: Vec<Pair>,
        m: usize,
    }

    #[derive(Debug, Clone, Copy, PartialEq)]
    struct Pair(u32, f64);

    impl Snapshot for Pair {
        const MIN_BYTES: u64 = 12;

        fn encode<W: Write>(&self, e: &mut Encoder<W>) -> io::Result<()> {
            e.u32(self.0)?;
            e.f64(self.1)
        }

        fn decode<R: Read>(d: &mut Decoder<R>) -> Result<Self, DecodeError> {
            Ok(Pair(d.u32()?, d.f64()?))
        }
    }

    impl Snapshot for All {
        fn encode<W: Write>(&self, e: &mut Encoder<W>) -> io::Result<()> {
            e.u8(self.a)?;
            e.u16(self.b)?;
            e.u32(self.c)?;
            e.u64(self.d)?;
            e.f64(self.e)?;
            e.bool(self.f)?;
            e.f64_array(&self.g)?;
            e.byte_vec(&self.h)?;
            e.u16s(&self.i)?;
            e.u32s(&self.j)?;
            e.f64s(&self.k)?;
            e.items(&self.l)?;
            e.usize(self.m)
        }

        fn decode<R: Read>(d: &mut Decoder<R>) -> Result<Self, DecodeError> {
            Ok(All {
                a: d.u8()?,
                b: d.u16()?,
                c: d.u32()?,
                d: d.u64()?,
                e: d.f64()?,
                f: d.bool()?,
                g: d.f64_array()?,
                h: d.byte_vec("h")?,
                i: d.u16s("i")?,
                j: d.u32s("j")?,
                k: d.f64s("k")?,
                l: d.items("l")?,
                m: d.usize("m")?,
            })
        }
    }

    fn sample() -> All {
        All {
            a: 0xab,
            b: 0x1234,
            c: 0xdead_beef,
            d: u64::MAX - 7,
            e: -0.0,
            f: true,
            g: [f64::MIN_POSITIVE, 1e300, -3.5],
            h: vec![0, 1, 255],
            i: vec![7, 65535],
            // More than one batch.
            j: (0..BATCH as u32 + 3).collect(),
            k: (0..BATCH + 5).map(|i| i as f64 * 0.1 - 2.0).collect(),
            l: vec![Pair(1, 0.5), Pair(2, f64::EPSILON)],
            m: 42,
        }
    }

    #[test]
    fn round_trip_is_exact_and_little_endian() {
        let v = sample();
        let bytes = to_bytes(&v);
        assert_eq!(bytes.len() as u64, encoded_len(&v).unwrap());
        assert_eq!(&bytes[..7], &[0xab, 0x34, 0x12, 0xef, 0xbe, 0xad, 0xde]);
        // -0.0 keeps its sign bit: bit patterns, not values.
        assert_eq!(&bytes[15..23], &(-0.0f64).to_bits().to_le_bytes());
        let back: All = from_bytes(&bytes).unwrap();
        assert_eq!(back, v);
        assert_eq!(back.e.to_bits(), v.e.to_bits());
    }

    #[test]
    fn nan_payloads_survive() {
        let v = Pair(3, f64::from_bits(0x7ff8_0000_dead_beef));
        let back: Pair = from_bytes(&to_bytes(&v)).unwrap();
        assert_eq!(back.1.to_bits(), v.1.to_bits());
    }

    #[test]
    fn every_cut_is_truncated_with_its_offset() {
        let bytes = to_bytes(&sample());
        for cut in 0..bytes.len() {
            match from_bytes::<All>(&bytes[..cut]) {
                Err(DecodeError::Truncated {
                    offset,
                    needed,
                    available,
                }) => {
                    assert!(offset <= cut as u64 && available < needed, "cut {cut}");
                    assert_eq!(offset + available, cut as u64, "cut {cut}");
                }
                // A cut inside a sequence can leave a length longer than what is left.
                Err(DecodeError::Corrupt { reason, .. }) => {
                    assert!(reason.contains("exceed"), "cut {cut}: {reason}")
                }
                other => panic!("cut {cut}: {other:?}"),
            }
        }
    }

    #[test]
    fn a_huge_length_is_refused_before_allocating() {
        let bytes = u64::MAX.to_le_bytes();
        let e = Decoder::new(&bytes[..], 8).f64s("values").unwrap_err();
        match e {
            DecodeError::Corrupt { offset, reason } => {
                assert_eq!(offset, 8);
                assert_eq!(
                    reason,
                    format!(
                        "values: {} entries of 8 bytes at byte 0 exceed the 0 bytes left",
                        u64::MAX
                    )
                );
            }
            e => panic!("{e:?}"),
        }
        let e = Decoder::new(&bytes[..], 8)
            .items::<Pair>("pairs")
            .unwrap_err();
        assert!(e.to_string().contains("entries of 12 bytes"), "{e}");
    }

    #[test]
    fn bad_flags_text_and_trailing_bytes_are_corrupt() {
        let e = Decoder::new(&[2u8][..], 1).bool().unwrap_err();
        assert_eq!(
            e.to_string(),
            "corrupt input at byte 1: flag byte 2 at byte 0 (0 or 1)"
        );
        let e = Decoder::new(&[0xffu8, 0xfe][..], 2)
            .utf8(2, "the name")
            .unwrap_err();
        assert!(
            matches!(e, DecodeError::Corrupt { ref reason, .. } if reason == "the name is not UTF-8")
        );
        let mut bytes = to_bytes(&Pair(1, 2.0));
        bytes.push(0);
        let e = from_bytes::<Pair>(&bytes).unwrap_err();
        assert!(e.to_string().contains("1 bytes after the value"), "{e}");
    }

    #[test]
    fn the_decoder_reads_no_further_than_its_length() {
        let bytes = [1u8, 2, 3, 4, 5, 6];
        let mut d = Decoder::new(&bytes[..], 4);
        assert_eq!(d.u16().unwrap(), 0x0201);
        assert!(matches!(
            d.u32(),
            Err(DecodeError::Truncated {
                offset: 2,
                needed: 4,
                available: 2
            })
        ));
        assert_eq!(d.u16().unwrap(), 0x0403);
        assert_eq!(d.remaining(), 0);
        assert_eq!(d.offset(), 4);
        assert_eq!(d.into_inner(), &[5, 6]);
    }

    #[test]
    fn a_failing_reader_is_an_io_error() {
        struct Broken;
        impl Read for Broken {
            fn read(&mut self, _: &mut [u8]) -> io::Result<usize> {
                Err(io::Error::other("disk gone"))
            }
        }
        let e = Decoder::new(Broken, 8).u64().unwrap_err();
        assert!(matches!(e, DecodeError::Io { offset: 0, .. }));
        assert!(e.to_string().contains("disk gone"), "{e}");
    }
}
