//! Checkpoint files: everything needed to continue a run bit for bit, in one versioned,
//! checksummed binary file, written atomically while the previous one is kept.
//!
//! # Layout (all integers and floats little-endian; see `docs/checkpoints.md`)
//!
//! | bytes | field |
//! | --- | --- |
//! | 8 | magic `QSANDCKP` |
//! | 4 | format version, u32 ([`FORMAT_VERSION`]) |
//! | 2 + n | quicksand version: u16 length, UTF-8 |
//! | 1 | kind of state: 1 fluid, 2 grains, 3 coupled, 4 shaking (coupled + the soil job's bytes) |
//! | 8 + n | resolved scenario: u64 length, UTF-8 TOML |
//! | 8 | payload length, u64 |
//! | n | payload: the state, field by field |
//! | 4 | CRC-32 (IEEE) of every byte before it, u32 |
//!
//! Reading checks the magic and the format version first (so that a file of another version
//! says so), then every length against the bytes the file still has before allocating
//! anything, so that a corrupted or hostile file can make the reader allocate at most the
//! file's size. The checksum is verified at the end, before anything is returned. Floats are
//! stored as their IEEE 754 bit patterns, so a state survives the round trip bit for bit.
//!
//! This module is the container only. The payload is encoded by the states themselves, with
//! the encoder and decoder of `quicksand-codec`: the [`Snapshot`] impls of [`FluidSnapshot`]
//! and [`CoupledSnapshot`] (in `quicksand-sim`), which compose those of the lattice
//! (`quicksand-lbm`), the grain system (`quicksand-dem`) and the momentum exchange
//! (`quicksand-coupling`), each in its own crate.
//!
//! [`write_checkpoint`] writes `checkpoint.qsc.tmp`, syncs it, renames an existing
//! `checkpoint.qsc` to `checkpoint.prev.qsc` and the new file to `checkpoint.qsc`, then syncs
//! the folder: at any moment of a crash the folder holds at least one complete checkpoint.

use std::fs::{self, File};
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use quicksand_codec::{DecodeError, Decoder, Encoder, Snapshot};
use quicksand_dem::SystemSnapshot;
use quicksand_sim::{CoupledSnapshot, FluidSnapshot};
use thiserror::Error;

/// First eight bytes of every checkpoint.
pub const MAGIC: [u8; 8] = *b"QSANDCKP";
/// Version of the layout written by this build; files of other versions are refused.
pub const FORMAT_VERSION: u32 = 3;
/// Name of the newest checkpoint in a run folder.
pub const CHECKPOINT_FILE: &str = "checkpoint.qsc";
/// Name of the checkpoint before it.
pub const PREVIOUS_FILE: &str = "checkpoint.prev.qsc";
/// Name of the file being written (removed on failure).
pub const TEMPORARY_FILE: &str = "checkpoint.qsc.tmp";
/// The version of quicksand that writes (and alone may read) checkpoints.
pub const QUICKSAND_VERSION: &str = env!("CARGO_PKG_VERSION");

/// Longest accepted quicksand version string (bytes).
const MAX_VERSION_BYTES: u16 = 256;

/// Why a checkpoint could not be written or read. Every variant names the file.
#[derive(Debug, Error)]
pub enum CheckpointError {
    /// The operating system refused a read, write, sync or rename.
    #[error("{action} {path}: {source}")]
    File {
        /// What was attempted.
        action: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file does not start with the checkpoint magic.
    #[error("{path} is not a quicksand checkpoint (it does not start with QSANDCKP)")]
    NotACheckpoint {
        /// The file.
        path: PathBuf,
    },
    /// The file was written in another format version.
    #[error(
        "{path} has checkpoint format version {found}; this quicksand reads version {supported} only"
    )]
    UnsupportedFormat {
        /// The file.
        path: PathBuf,
        /// Version in the file.
        found: u32,
        /// Version this build reads.
        supported: u32,
    },
    /// The file was written by another version of quicksand: exact continuation is promised
    /// only by the same code, so it is refused rather than continued with different numbers.
    #[error(
        "{path} was written by quicksand {found}; this is quicksand {current}: rerun from the \
         start or resume with quicksand {found}"
    )]
    OtherQuicksand {
        /// The file.
        path: PathBuf,
        /// Version in the file.
        found: String,
        /// This build's version.
        current: &'static str,
    },
    /// The file ends before its fields do.
    #[error("{path} is truncated: {needed} more bytes needed at byte {offset}, {available} left")]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Offset of the field being read.
        offset: u64,
        /// Bytes the field needs.
        needed: u64,
        /// Bytes left in the file.
        available: u64,
    },
    /// The content is damaged: wrong checksum, impossible value or trailing bytes.
    #[error("{path} is corrupted: {reason}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The scenario saved in the checkpoint is not the one given.
    #[error(
        "{path} belongs to another scenario: its resolved scenario differs from the given one at \
         line {line} (checkpoint: `{saved}`, given: `{given}`)"
    )]
    ScenarioMismatch {
        /// The file.
        path: PathBuf,
        /// First differing line (1-based).
        line: usize,
        /// That line in the checkpoint.
        saved: String,
        /// That line in the given scenario.
        given: String,
    },
    /// The checkpoint holds another kind of state than the run needs.
    #[error("{path} holds a {found} state, a {expected} state is needed")]
    WrongKind {
        /// The file.
        path: PathBuf,
        /// Kind in the file.
        found: &'static str,
        /// Kind needed.
        expected: &'static str,
    },
    /// The state does not fit the model built from the scenario.
    #[error("{path}: the saved state does not fit the model: {context}{source}")]
    Mismatch {
        /// The file.
        path: PathBuf,
        /// Which part of the state, as a prefix of the message ("" for the whole model).
        context: &'static str,
        /// The model's reason.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

/// The state a checkpoint holds.
#[derive(Debug, Clone, PartialEq)]
pub enum State {
    /// A fluid-only run.
    Fluid(Box<FluidSnapshot>),
    /// A grains-only run.
    Grains(Box<SystemSnapshot>),
    /// A coupled run.
    Coupled(Box<CoupledSnapshot>),
    /// A shaking run: the coupled model and the soil job's measurement state (opaque bytes
    /// encoded by `quicksand_run::shaking`).
    Shaking(Box<CoupledSnapshot>, Vec<u8>),
}

impl State {
    /// Tag byte in the file.
    fn tag(&self) -> u8 {
        match self {
            State::Fluid(_) => 1,
            State::Grains(_) => 2,
            State::Coupled(_) => 3,
            State::Shaking(..) => 4,
        }
    }

    /// Name for messages.
    pub fn kind(&self) -> &'static str {
        kind_name(self.tag())
    }
}

fn kind_name(tag: u8) -> &'static str {
    match tag {
        1 => "fluid",
        2 => "grains",
        3 => "coupled",
        _ => "shaking",
    }
}

/// A checkpoint: the state and what it belongs to.
#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint {
    /// Version of quicksand that wrote it.
    pub quicksand_version: String,
    /// The resolved scenario (TOML) of the run.
    pub scenario: String,
    /// The state.
    pub state: State,
}

impl Checkpoint {
    /// A checkpoint of this build for `scenario`.
    pub fn new(scenario: impl Into<String>, state: State) -> Self {
        Self {
            quicksand_version: QUICKSAND_VERSION.to_string(),
            scenario: scenario.into(),
            state,
        }
    }

    /// The fluid state, or [`CheckpointError::WrongKind`].
    pub fn into_fluid(self, path: &Path) -> Result<FluidSnapshot, CheckpointError> {
        match self.state {
            State::Fluid(s) => Ok(*s),
            other => Err(wrong_kind(path, &other, "fluid")),
        }
    }

    /// The grain state, or [`CheckpointError::WrongKind`].
    pub fn into_grains(self, path: &Path) -> Result<SystemSnapshot, CheckpointError> {
        match self.state {
            State::Grains(s) => Ok(*s),
            other => Err(wrong_kind(path, &other, "grains")),
        }
    }

    /// The coupled state, or [`CheckpointError::WrongKind`].
    pub fn into_coupled(self, path: &Path) -> Result<CoupledSnapshot, CheckpointError> {
        match self.state {
            State::Coupled(s) => Ok(*s),
            other => Err(wrong_kind(path, &other, "coupled")),
        }
    }

    /// The shaking-run state, or [`CheckpointError::WrongKind`].
    pub fn into_shaking(self, path: &Path) -> Result<(CoupledSnapshot, Vec<u8>), CheckpointError> {
        match self.state {
            State::Shaking(s, job) => Ok((*s, job)),
            other => Err(wrong_kind(path, &other, "shaking")),
        }
    }
}

fn wrong_kind(path: &Path, s: &State, expected: &'static str) -> CheckpointError {
    CheckpointError::WrongKind {
        path: path.to_path_buf(),
        found: s.kind(),
        expected,
    }
}

// ---------------------------------------------------------------------------------------------
// Writing

/// A reader or writer that keeps the CRC-32 (IEEE) of the bytes passing through it.
struct Crc<T> {
    inner: T,
    hasher: crc32fast::Hasher,
}

impl<T> Crc<T> {
    fn new(inner: T) -> Self {
        Self {
            inner,
            hasher: crc32fast::Hasher::new(),
        }
    }

    /// The checksum of the bytes so far.
    fn sum(&self) -> u32 {
        self.hasher.clone().finalize()
    }
}

impl<W: Write> Write for Crc<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.hasher.update(&buf[..n]);
        Ok(n)
    }

    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        self.inner.write_all(buf)?;
        self.hasher.update(buf);
        Ok(())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

impl<R: Read> Read for Crc<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.hasher.update(&buf[..n]);
        Ok(n)
    }

    fn read_exact(&mut self, buf: &mut [u8]) -> std::io::Result<()> {
        self.inner.read_exact(buf)?;
        self.hasher.update(buf);
        Ok(())
    }
}

/// Encodes a whole checkpoint into `out`; returns the writer.
fn encode<W: Write>(ck: &Checkpoint, out: W) -> std::io::Result<W> {
    let mut e = Encoder::new(Crc::new(out));
    e.bytes(&MAGIC)?;
    e.u32(FORMAT_VERSION)?;
    let v = ck.quicksand_version.as_bytes();
    let v = &v[..v.len().min(MAX_VERSION_BYTES as usize)];
    e.u16(v.len() as u16)?;
    e.bytes(v)?;
    e.u8(ck.state.tag())?;
    e.len(ck.scenario.len())?;
    e.bytes(ck.scenario.as_bytes())?;
    // The payload is measured by encoding it into a counting sink first: a second pass over
    // the state costs no memory, where a buffer would cost a copy of the state.
    let payload_len = {
        let mut count = Encoder::new(std::io::sink());
        encode_state(&mut count, &ck.state)?;
        count.written()
    };
    e.u64(payload_len)?;
    encode_state(&mut e, &ck.state)?;
    let crc = e.into_inner();
    let sum = crc.sum();
    let mut out = crc.inner;
    out.write_all(&sum.to_le_bytes())?;
    Ok(out)
}

/// The checkpoint as bytes (for tests and tools; [`write_checkpoint`] streams to the file).
pub fn encode_checkpoint(ck: &Checkpoint) -> Vec<u8> {
    encode(ck, Vec::new()).expect("writing to memory does not fail")
}

fn encode_state<W: Write>(e: &mut Encoder<W>, s: &State) -> std::io::Result<()> {
    match s {
        State::Fluid(f) => f.encode(e),
        State::Grains(g) => g.encode(e),
        State::Coupled(c) => c.encode(e),
        State::Shaking(c, job) => {
            c.encode(e)?;
            e.byte_vec(job)
        }
    }
}

/// Writes `ck` into folder `dir` as [`CHECKPOINT_FILE`], keeping the one it replaces as
/// [`PREVIOUS_FILE`]. Returns the path written. On error the existing checkpoints are
/// untouched and the temporary file is removed.
pub fn write_checkpoint(dir: &Path, ck: &Checkpoint) -> Result<PathBuf, CheckpointError> {
    let tmp = dir.join(TEMPORARY_FILE);
    let target = dir.join(CHECKPOINT_FILE);
    let prev = dir.join(PREVIOUS_FILE);
    let file_err = |action: &'static str, path: &Path| {
        let path = path.to_path_buf();
        move |source| CheckpointError::File {
            action,
            path,
            source,
        }
    };
    let written = (|| {
        let f = File::create(&tmp).map_err(file_err("cannot create", &tmp))?;
        let w = encode(ck, BufWriter::with_capacity(1 << 20, f))
            .map_err(file_err("cannot write", &tmp))?;
        let f = w.into_inner().map_err(|e| CheckpointError::File {
            action: "cannot write",
            path: tmp.clone(),
            source: e.into_error(),
        })?;
        f.sync_all().map_err(file_err("cannot sync", &tmp))
    })();
    if let Err(e) = written {
        // Best effort: the error that matters is the one returned.
        let _ = fs::remove_file(&tmp);
        return Err(e);
    }
    let renamed = (|| {
        if target.exists() {
            fs::rename(&target, &prev)
                .map_err(file_err("cannot keep the previous checkpoint as", &prev))?;
        }
        fs::rename(&tmp, &target).map_err(file_err("cannot rename the new checkpoint to", &target))
    })();
    if let Err(e) = renamed {
        let _ = fs::remove_file(&tmp);
        return Err(e);
    }
    File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(file_err("cannot sync folder", dir))?;
    Ok(target)
}

// ---------------------------------------------------------------------------------------------
// Reading

type Res<T> = Result<T, CheckpointError>;

/// The checkpoint error for a decoding error in the file at `path`: a truncation keeps its
/// offsets, a corruption its reason, a failed read its operating-system error.
fn decode_error(path: &Path, e: DecodeError) -> CheckpointError {
    let path = path.to_path_buf();
    match e {
        DecodeError::Truncated {
            offset,
            needed,
            available,
        } => CheckpointError::Truncated {
            path,
            offset,
            needed,
            available,
        },
        DecodeError::Corrupt { reason, .. } => CheckpointError::Corrupt { path, reason },
        DecodeError::Io { source, .. } => CheckpointError::File {
            action: "cannot read",
            path,
            source,
        },
    }
}

/// Decodes a checkpoint from `src`, which holds `total` bytes; `path` names it in errors.
fn decode<R: Read>(src: R, total: u64, path: &Path) -> Res<Checkpoint> {
    if total < MAGIC.len() as u64 + 4 {
        return Err(CheckpointError::NotACheckpoint {
            path: path.to_path_buf(),
        });
    }
    // Everything but the trailing checksum.
    let mut d = Decoder::new(Crc::new(src), total - 4);
    let fail = |e| decode_error(path, e);
    let corrupt = |reason: String| CheckpointError::Corrupt {
        path: path.to_path_buf(),
        reason,
    };
    if d.array::<8>().map_err(fail)? != MAGIC {
        return Err(CheckpointError::NotACheckpoint {
            path: path.to_path_buf(),
        });
    }
    let version = d.u32().map_err(fail)?;
    if version != FORMAT_VERSION {
        return Err(CheckpointError::UnsupportedFormat {
            path: path.to_path_buf(),
            found: version,
            supported: FORMAT_VERSION,
        });
    }
    let vlen = d.u16().map_err(fail)?;
    if vlen > MAX_VERSION_BYTES {
        return Err(corrupt(format!("quicksand version of {vlen} bytes")));
    }
    let qs_version = d
        .utf8(vlen as usize, "the quicksand version")
        .map_err(fail)?;
    let tag = d.u8().map_err(fail)?;
    if !(1..=4).contains(&tag) {
        return Err(corrupt(format!("unknown kind of state {tag}")));
    }
    let slen = d.len(1, "scenario").map_err(fail)?;
    let scenario = d.utf8(slen, "the scenario").map_err(fail)?;
    let payload_len = d.u64().map_err(fail)?;
    if payload_len != d.remaining() {
        return Err(if payload_len > d.remaining() {
            CheckpointError::Truncated {
                path: path.to_path_buf(),
                offset: d.offset(),
                needed: payload_len,
                available: d.remaining(),
            }
        } else {
            corrupt(format!(
                "payload of {payload_len} bytes but {} bytes follow",
                d.remaining()
            ))
        });
    }
    let state = decode_state(&mut d, tag).map_err(fail)?;
    if d.remaining() != 0 {
        return Err(corrupt(format!("{} bytes after the state", d.remaining())));
    }
    let mut crc = d.into_inner();
    let computed = crc.sum();
    let mut stored = [0u8; 4];
    crc.inner
        .read_exact(&mut stored)
        .map_err(|source| CheckpointError::File {
            action: "cannot read",
            path: path.to_path_buf(),
            source,
        })?;
    let stored = u32::from_le_bytes(stored);
    if stored != computed {
        return Err(corrupt(format!(
            "checksum {stored:08x} stored, {computed:08x} computed"
        )));
    }
    if qs_version != QUICKSAND_VERSION {
        return Err(CheckpointError::OtherQuicksand {
            path: path.to_path_buf(),
            found: qs_version,
            current: QUICKSAND_VERSION,
        });
    }
    Ok(Checkpoint {
        quicksand_version: qs_version,
        scenario,
        state,
    })
}

/// The payload of a state of kind `tag` (1 to 4).
fn decode_state<R: Read>(d: &mut Decoder<R>, tag: u8) -> Result<State, DecodeError> {
    Ok(match tag {
        1 => State::Fluid(Box::new(FluidSnapshot::decode(d)?)),
        2 => State::Grains(Box::new(SystemSnapshot::decode(d)?)),
        3 => State::Coupled(Box::new(CoupledSnapshot::decode(d)?)),
        _ => {
            let c = CoupledSnapshot::decode(d)?;
            let job = d.byte_vec("shaking job state")?;
            State::Shaking(Box::new(c), job)
        }
    })
}

/// Decodes checkpoint bytes; `path` names them in errors. Never panics, and allocates at most
/// about `bytes.len()`.
pub fn decode_checkpoint(bytes: &[u8], path: &Path) -> Result<Checkpoint, CheckpointError> {
    decode(bytes, bytes.len() as u64, path)
}

/// Reads the checkpoint at `path`. With `scenario` given, refuses a checkpoint whose saved
/// resolved scenario differs from it.
pub fn read_checkpoint(path: &Path, scenario: Option<&str>) -> Result<Checkpoint, CheckpointError> {
    let f = File::open(path).map_err(|source| CheckpointError::File {
        action: "cannot open",
        path: path.to_path_buf(),
        source,
    })?;
    let total = f
        .metadata()
        .map_err(|source| CheckpointError::File {
            action: "cannot read",
            path: path.to_path_buf(),
            source,
        })?
        .len();
    let ck = decode(BufReader::with_capacity(1 << 20, f), total, path)?;
    if let Some(given) = scenario {
        check_scenario(path, &ck.scenario, given)?;
    }
    Ok(ck)
}

/// Refuses a saved scenario that differs from the given one, naming the first differing line.
pub fn check_scenario(path: &Path, saved: &str, given: &str) -> Result<(), CheckpointError> {
    if saved == given {
        return Ok(());
    }
    let (mut a, mut b) = (saved.lines(), given.lines());
    let mut line = 1;
    loop {
        match (a.next(), b.next()) {
            (Some(x), Some(y)) if x == y => line += 1,
            (x, y) => {
                return Err(CheckpointError::ScenarioMismatch {
                    path: path.to_path_buf(),
                    line,
                    saved: x.unwrap_or("<end>").to_string(),
                    given: y.unwrap_or("<end>").to_string(),
                })
            }
        }
    }
}

/// The checkpoint a run in `dir` resumes from.
#[derive(Debug)]
pub struct Latest {
    /// The checkpoint.
    pub checkpoint: Checkpoint,
    /// The file it came from.
    pub path: PathBuf,
    /// Why the newest file was not used, when the previous one was.
    pub skipped: Option<CheckpointError>,
}

/// Reads the newest readable checkpoint of `dir`: [`CHECKPOINT_FILE`], or [`PREVIOUS_FILE`]
/// when the newest is missing, truncated or corrupted (a crash while replacing it). A wrong
/// version or scenario is not skipped: it is an error. With neither readable, the newest
/// file's error is returned.
pub fn read_latest(dir: &Path, scenario: Option<&str>) -> Result<Latest, CheckpointError> {
    let path = dir.join(CHECKPOINT_FILE);
    match read_checkpoint(&path, scenario) {
        Ok(checkpoint) => Ok(Latest {
            checkpoint,
            path,
            skipped: None,
        }),
        Err(
            e @ (CheckpointError::File { .. }
            | CheckpointError::Truncated { .. }
            | CheckpointError::Corrupt { .. }
            | CheckpointError::NotACheckpoint { .. }),
        ) => {
            let prev = dir.join(PREVIOUS_FILE);
            if !prev.exists() {
                return Err(e);
            }
            let checkpoint = read_checkpoint(&prev, scenario)?;
            Ok(Latest {
                checkpoint,
                path: prev,
                skipped: Some(e),
            })
        }
        Err(e) => Err(e),
    }
}
