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
//! | 1 | kind of state: 1 fluid, 2 grains, 3 coupled |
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
//! [`write_checkpoint`] writes `checkpoint.qsc.tmp`, syncs it, renames an existing
//! `checkpoint.qsc` to `checkpoint.prev.qsc` and the new file to `checkpoint.qsc`, then syncs
//! the folder: at any moment of a crash the folder holds at least one complete checkpoint.

use std::fs::{self, File};
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use quicksand_coupling::{ExchangeSnapshot, HydroLoad};
use quicksand_dem::{
    DVec3, DemConfig, Motion, NeighbourList, Particles, SystemSnapshot, Wall, WallMotion,
};
use quicksand_lbm::{
    BodyLoad, BodyMotion, Collision, Dims, FaceBoundary, LatticeSnapshot, Relaxation,
};
use quicksand_sim::{CoupledSnapshot, FluidSnapshot};
use thiserror::Error;

/// First eight bytes of every checkpoint.
pub const MAGIC: [u8; 8] = *b"QSANDCKP";
/// Version of the layout written by this build; files of other versions are refused.
pub const FORMAT_VERSION: u32 = 1;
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
    #[error("{path}: the saved state does not fit the model: {reason}")]
    Mismatch {
        /// The file.
        path: PathBuf,
        /// The model's reason.
        reason: String,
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
    /// encoded by `crate::run_shaking`).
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

/// Little-endian writer that tracks the checksum and the byte count.
struct Enc<W: Write> {
    out: W,
    crc: crc32fast::Hasher,
    len: u64,
}

impl<W: Write> Enc<W> {
    fn new(out: W) -> Self {
        Self {
            out,
            crc: crc32fast::Hasher::new(),
            len: 0,
        }
    }

    fn bytes(&mut self, b: &[u8]) -> std::io::Result<()> {
        self.crc.update(b);
        self.len += b.len() as u64;
        self.out.write_all(b)
    }

    fn u8(&mut self, v: u8) -> std::io::Result<()> {
        self.bytes(&[v])
    }

    fn u16(&mut self, v: u16) -> std::io::Result<()> {
        self.bytes(&v.to_le_bytes())
    }

    fn u32(&mut self, v: u32) -> std::io::Result<()> {
        self.bytes(&v.to_le_bytes())
    }

    fn u64(&mut self, v: u64) -> std::io::Result<()> {
        self.bytes(&v.to_le_bytes())
    }

    fn f64(&mut self, v: f64) -> std::io::Result<()> {
        self.u64(v.to_bits())
    }

    fn bool(&mut self, v: bool) -> std::io::Result<()> {
        self.u8(u8::from(v))
    }

    fn len_of(&mut self, n: usize) -> std::io::Result<()> {
        self.u64(n as u64)
    }

    fn f64s(&mut self, v: &[f64]) -> std::io::Result<()> {
        self.len_of(v.len())?;
        let mut buf = Vec::with_capacity(8 * 4096.min(v.len()));
        for chunk in v.chunks(4096) {
            buf.clear();
            for x in chunk {
                buf.extend_from_slice(&x.to_bits().to_le_bytes());
            }
            self.bytes(&buf)?;
        }
        Ok(())
    }

    fn u32s(&mut self, v: &[u32]) -> std::io::Result<()> {
        self.len_of(v.len())?;
        let mut buf = Vec::with_capacity(4 * 4096.min(v.len()));
        for chunk in v.chunks(4096) {
            buf.clear();
            for x in chunk {
                buf.extend_from_slice(&x.to_le_bytes());
            }
            self.bytes(&buf)?;
        }
        Ok(())
    }

    fn vec3(&mut self, v: DVec3) -> std::io::Result<()> {
        self.f64(v.x)?;
        self.f64(v.y)?;
        self.f64(v.z)
    }

    fn vec3s(&mut self, v: &[DVec3]) -> std::io::Result<()> {
        self.len_of(v.len())?;
        v.iter().try_for_each(|&x| self.vec3(x))
    }

    fn arr3(&mut self, v: [f64; 3]) -> std::io::Result<()> {
        v.iter().try_for_each(|&x| self.f64(x))
    }

    fn str_u64(&mut self, s: &str) -> std::io::Result<()> {
        self.len_of(s.len())?;
        self.bytes(s.as_bytes())
    }
}

/// Encodes a whole checkpoint into `out`; returns the bytes written.
fn encode<W: Write>(ck: &Checkpoint, out: W) -> std::io::Result<W> {
    let mut e = Enc::new(out);
    e.bytes(&MAGIC)?;
    e.u32(FORMAT_VERSION)?;
    let v = ck.quicksand_version.as_bytes();
    let v = &v[..v.len().min(MAX_VERSION_BYTES as usize)];
    e.u16(v.len() as u16)?;
    e.bytes(v)?;
    e.u8(ck.state.tag())?;
    e.str_u64(&ck.scenario)?;
    // The payload is measured by encoding it into a counting sink first: a second pass over
    // the state costs no memory, where a buffer would cost a copy of the state.
    let payload_len = {
        let mut count = Enc::new(std::io::sink());
        encode_state(&mut count, &ck.state)?;
        count.len
    };
    e.u64(payload_len)?;
    encode_state(&mut e, &ck.state)?;
    let crc = e.crc.clone().finalize();
    e.out.write_all(&crc.to_le_bytes())?;
    Ok(e.out)
}

/// The checkpoint as bytes (for tests and tools; [`write_checkpoint`] streams to the file).
pub fn encode_checkpoint(ck: &Checkpoint) -> Vec<u8> {
    encode(ck, Vec::new()).expect("writing to memory does not fail")
}

fn encode_state<W: Write>(e: &mut Enc<W>, s: &State) -> std::io::Result<()> {
    match s {
        State::Fluid(f) => {
            enc_lattice(e, &f.lattice)?;
            e.f64(f.initial_mass)
        }
        State::Grains(g) => enc_system(e, g),
        State::Coupled(c) => enc_coupled(e, c),
        State::Shaking(c, job) => {
            enc_coupled(e, c)?;
            e.len_of(job.len())?;
            e.bytes(job)
        }
    }
}

fn enc_coupled<W: Write>(e: &mut Enc<W>, c: &CoupledSnapshot) -> std::io::Result<()> {
    enc_lattice(e, &c.lattice)?;
    enc_system(e, &c.grains)?;
    enc_exchange(e, &c.coupling)?;
    e.u64(c.sub_steps)?;
    e.len_of(c.loads.len())?;
    for l in &c.loads {
        e.vec3(l.force_n)?;
        e.vec3(l.torque_n_m)?;
    }
    e.f64(c.initial_mass)
}

fn enc_lattice<W: Write>(e: &mut Enc<W>, l: &LatticeSnapshot<f64>) -> std::io::Result<()> {
    for n in [l.dims.nx, l.dims.ny, l.dims.nz, l.q] {
        e.u64(n as u64)?;
    }
    for f in &l.faces {
        match f {
            FaceBoundary::Periodic => e.u8(0)?,
            FaceBoundary::NoSlip => e.u8(1)?,
            FaceBoundary::MovingWall { velocity_lu } => {
                e.u8(2)?;
                e.arr3(*velocity_lu)?;
            }
            FaceBoundary::Pressure { density_lu } => {
                e.u8(3)?;
                e.f64(*density_lu)?;
            }
        }
    }
    match l.collision {
        Collision::Bgk => e.u8(0)?,
        Collision::Trt { magic } => {
            e.u8(1)?;
            e.f64(magic)?;
        }
    }
    e.f64(l.relaxation.omega_plus)?;
    e.f64(l.relaxation.omega_minus)?;
    e.arr3(l.body_force_lu)?;
    e.u64(l.steps)?;
    e.bool(l.swapped)?;
    e.f64s(&l.populations)?;
    e.len_of(l.flags.len())?;
    e.bytes(&l.flags)?;
    e.u32s(&l.owners)?;
    e.len_of(l.body_motion.len())?;
    for m in &l.body_motion {
        enc_motion_lu(e, m)?;
    }
    e.len_of(l.exchange_bodies.len())?;
    for b in &l.exchange_bodies {
        e.u32s(b)?;
    }
    e.len_of(l.exchange.len())?;
    for row in &l.exchange {
        e.len_of(row.len())?;
        for s in row {
            s.iter().try_for_each(|&x| e.f64(x))?;
        }
    }
    Ok(())
}

fn enc_motion_lu<W: Write>(e: &mut Enc<W>, m: &BodyMotion) -> std::io::Result<()> {
    e.arr3(m.centre_lu)?;
    e.arr3(m.velocity_lu)?;
    e.arr3(m.omega_lu)
}

fn enc_system<W: Write>(e: &mut Enc<W>, s: &SystemSnapshot) -> std::io::Result<()> {
    let c = &s.config;
    e.f64(c.length_x_m)?;
    e.f64(c.length_y_m)?;
    match c.length_z_m {
        None => e.u8(0)?,
        Some(z) => {
            e.u8(1)?;
            e.f64(z)?;
        }
    }
    e.vec3(c.gravity_m_s2)?;
    e.f64(c.time_step_s)?;
    e.f64(c.time_step_safety)?;
    e.f64(c.skin_m)?;
    e.f64(c.local_damping)?;
    let p = &s.particles;
    e.u32s(&p.id)?;
    for v in [&p.radius_m, &p.mass_kg, &p.inv_mass_per_kg, &p.inv_inertia] {
        e.f64s(v)?;
    }
    e.len_of(p.material.len())?;
    p.material.iter().try_for_each(|&m| e.u16(m))?;
    for v in [
        &p.position_m,
        &p.velocity_m_s,
        &p.angular_velocity_rad_s,
        &p.force_n,
        &p.torque_n_m,
    ] {
        e.vec3s(v)?;
    }
    e.len_of(p.motion.len())?;
    for m in &p.motion {
        match m {
            Motion::Free => e.u8(0)?,
            Motion::Fixed => e.u8(1)?,
            Motion::Prescribed {
                velocity_m_s,
                angular_velocity_rad_s,
            } => {
                e.u8(2)?;
                e.vec3(*velocity_m_s)?;
                e.vec3(*angular_velocity_rad_s)?;
            }
        }
    }
    e.vec3s(&p.external_force_n)?;
    e.vec3s(&p.external_torque_n_m)?;
    e.len_of(s.walls.len())?;
    for w in &s.walls {
        e.vec3(w.point_m)?;
        e.vec3(w.normal)?;
        e.u16(w.material)?;
        match &w.motion {
            WallMotion::Fixed => e.u8(0)?,
            WallMotion::ConstantVelocity { velocity_m_s } => {
                e.u8(1)?;
                e.vec3(*velocity_m_s)?;
            }
            WallMotion::Harmonic {
                amplitude_m,
                frequency_hz,
                phase_rad,
            } => {
                e.u8(2)?;
                e.vec3(*amplitude_m)?;
                e.f64(*frequency_hz)?;
                e.f64(*phase_rad)?;
            }
            WallMotion::Table {
                times_s,
                displacements_m,
            } => {
                e.u8(3)?;
                e.f64s(times_s)?;
                e.vec3s(displacements_m)?;
            }
        }
    }
    e.len_of(s.wall_state.len())?;
    for (u, v) in &s.wall_state {
        e.vec3(*u)?;
        e.vec3(*v)?;
    }
    e.vec3s(&s.wall_tangential_m)?;
    e.vec3s(&s.wall_rolling_n_m)?;
    e.vec3s(&s.wall_force_n)?;
    let l = &s.list;
    e.u32s(&l.row_start)?;
    e.u32s(&l.partner)?;
    e.vec3s(&l.tangential_m)?;
    e.vec3s(&l.rolling_n_m)?;
    e.len_of(l.chunk_start.len())?;
    l.chunk_start.iter().try_for_each(|&c| e.u64(c as u64))?;
    e.vec3s(&l.reference_position_m)?;
    e.u64(l.builds)?;
    e.f64(s.time_s)?;
    e.u64(s.steps)?;
    e.bool(s.forces_valid)
}

fn enc_exchange<W: Write>(e: &mut Enc<W>, x: &ExchangeSnapshot) -> std::io::Result<()> {
    e.u32s(&x.cover)?;
    e.len_of(x.motion.len())?;
    for m in &x.motion {
        enc_motion_lu(e, m)?;
    }
    e.len_of(x.impulse.len())?;
    for l in &x.impulse {
        e.arr3(l.force_lu)?;
        e.arr3(l.torque_lu)?;
    }
    e.f64(x.max_surface_speed_lu)?;
    e.f64(x.min_radius_cells)?;
    e.bool(x.cover_impulse)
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

/// Little-endian reader that tracks the checksum and refuses to read or allocate past the end.
struct Dec<'p, R: Read> {
    src: R,
    crc: crc32fast::Hasher,
    offset: u64,
    /// Bytes left before the trailing checksum.
    left: u64,
    path: &'p Path,
}

type Res<T> = Result<T, CheckpointError>;

impl<'p, R: Read> Dec<'p, R> {
    fn corrupt(&self, reason: impl Into<String>) -> CheckpointError {
        CheckpointError::Corrupt {
            path: self.path.to_path_buf(),
            reason: reason.into(),
        }
    }

    fn need(&self, n: u64) -> Res<()> {
        if n > self.left {
            return Err(CheckpointError::Truncated {
                path: self.path.to_path_buf(),
                offset: self.offset,
                needed: n,
                available: self.left,
            });
        }
        Ok(())
    }

    fn fill(&mut self, buf: &mut [u8]) -> Res<()> {
        self.need(buf.len() as u64)?;
        self.src
            .read_exact(buf)
            .map_err(|source| CheckpointError::File {
                action: "cannot read",
                path: self.path.to_path_buf(),
                source,
            })?;
        self.crc.update(buf);
        self.offset += buf.len() as u64;
        self.left -= buf.len() as u64;
        Ok(())
    }

    fn arr<const N: usize>(&mut self) -> Res<[u8; N]> {
        let mut b = [0u8; N];
        self.fill(&mut b)?;
        Ok(b)
    }

    fn u8(&mut self) -> Res<u8> {
        Ok(self.arr::<1>()?[0])
    }

    fn u16(&mut self) -> Res<u16> {
        Ok(u16::from_le_bytes(self.arr()?))
    }

    fn u32(&mut self) -> Res<u32> {
        Ok(u32::from_le_bytes(self.arr()?))
    }

    fn u64(&mut self) -> Res<u64> {
        Ok(u64::from_le_bytes(self.arr()?))
    }

    fn f64(&mut self) -> Res<f64> {
        Ok(f64::from_bits(self.u64()?))
    }

    fn bool(&mut self) -> Res<bool> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            v => Err(self.corrupt(format!(
                "flag byte {v} at byte {} (0 or 1)",
                self.offset - 1
            ))),
        }
    }

    fn usize(&mut self, what: &str) -> Res<usize> {
        let v = self.u64()?;
        usize::try_from(v).map_err(|_| self.corrupt(format!("{what} = {v} is too large")))
    }

    /// Reads a length of elements taking at least `elem_bytes` each and checks that the file
    /// has that many bytes left, so that no allocation exceeds the file's size.
    fn len(&mut self, elem_bytes: u64, what: &str) -> Res<usize> {
        let n = self.u64()?;
        let bytes = n.saturating_mul(elem_bytes);
        if bytes > self.left {
            return Err(self.corrupt(format!(
                "{what}: {n} entries of {elem_bytes} bytes at byte {} exceed the {} bytes left",
                self.offset - 8,
                self.left
            )));
        }
        Ok(n as usize)
    }

    fn vec<T>(
        &mut self,
        elem_bytes: u64,
        what: &str,
        mut f: impl FnMut(&mut Self) -> Res<T>,
    ) -> Res<Vec<T>> {
        let n = self.len(elem_bytes, what)?;
        let mut v = Vec::with_capacity(n);
        for _ in 0..n {
            v.push(f(self)?);
        }
        Ok(v)
    }

    fn f64s(&mut self, what: &str) -> Res<Vec<f64>> {
        let n = self.len(8, what)?;
        let mut v = Vec::with_capacity(n);
        let mut buf = vec![0u8; 8 * 4096.min(n)];
        let mut left = n;
        while left > 0 {
            let k = left.min(4096);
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

    fn u32s(&mut self, what: &str) -> Res<Vec<u32>> {
        let n = self.len(4, what)?;
        let mut v = Vec::with_capacity(n);
        let mut buf = vec![0u8; 4 * 4096.min(n)];
        let mut left = n;
        while left > 0 {
            let k = left.min(4096);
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

    fn vec3(&mut self) -> Res<DVec3> {
        Ok(DVec3::new(self.f64()?, self.f64()?, self.f64()?))
    }

    fn vec3s(&mut self, what: &str) -> Res<Vec<DVec3>> {
        self.vec(24, what, |d| d.vec3())
    }

    fn arr3(&mut self) -> Res<[f64; 3]> {
        Ok([self.f64()?, self.f64()?, self.f64()?])
    }

    fn utf8(&mut self, n: usize, what: &str) -> Res<String> {
        let mut b = vec![0u8; n];
        self.fill(&mut b)?;
        String::from_utf8(b).map_err(|_| self.corrupt(format!("{what} is not UTF-8")))
    }
}

/// Decodes a checkpoint from `src`, which holds `total` bytes; `path` names it in errors.
fn decode<R: Read>(src: R, total: u64, path: &Path) -> Res<Checkpoint> {
    let mut d = Dec {
        src,
        crc: crc32fast::Hasher::new(),
        offset: 0,
        left: total.saturating_sub(4),
        path,
    };
    if total < MAGIC.len() as u64 + 4 {
        return Err(CheckpointError::NotACheckpoint {
            path: path.to_path_buf(),
        });
    }
    if d.arr::<8>()? != MAGIC {
        return Err(CheckpointError::NotACheckpoint {
            path: path.to_path_buf(),
        });
    }
    let version = d.u32()?;
    if version != FORMAT_VERSION {
        return Err(CheckpointError::UnsupportedFormat {
            path: path.to_path_buf(),
            found: version,
            supported: FORMAT_VERSION,
        });
    }
    let vlen = d.u16()?;
    if vlen > MAX_VERSION_BYTES {
        return Err(d.corrupt(format!("quicksand version of {vlen} bytes")));
    }
    let qs_version = d.utf8(vlen as usize, "the quicksand version")?;
    let tag = d.u8()?;
    if !(1..=4).contains(&tag) {
        return Err(d.corrupt(format!("unknown kind of state {tag}")));
    }
    let slen = d.len(1, "scenario")?;
    let scenario = d.utf8(slen, "the scenario")?;
    let payload_len = d.u64()?;
    if payload_len != d.left {
        return Err(if payload_len > d.left {
            CheckpointError::Truncated {
                path: path.to_path_buf(),
                offset: d.offset,
                needed: payload_len,
                available: d.left,
            }
        } else {
            d.corrupt(format!(
                "payload of {payload_len} bytes but {} bytes follow",
                d.left
            ))
        });
    }
    let state = match tag {
        1 => State::Fluid(Box::new(FluidSnapshot {
            lattice: dec_lattice(&mut d)?,
            initial_mass: d.f64()?,
        })),
        2 => State::Grains(Box::new(dec_system(&mut d)?)),
        3 => State::Coupled(Box::new(dec_coupled(&mut d)?)),
        _ => {
            let c = dec_coupled(&mut d)?;
            let n = d.len(1, "shaking job state")?;
            let mut job = vec![0u8; n];
            d.fill(&mut job)?;
            State::Shaking(Box::new(c), job)
        }
    };
    if d.left != 0 {
        return Err(d.corrupt(format!("{} bytes after the state", d.left)));
    }
    let computed = d.crc.clone().finalize();
    let mut stored = [0u8; 4];
    d.src
        .read_exact(&mut stored)
        .map_err(|source| CheckpointError::File {
            action: "cannot read",
            path: path.to_path_buf(),
            source,
        })?;
    let stored = u32::from_le_bytes(stored);
    if stored != computed {
        return Err(d.corrupt(format!(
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

fn dec_lattice<R: Read>(d: &mut Dec<'_, R>) -> Res<LatticeSnapshot<f64>> {
    let dims = Dims {
        nx: d.usize("nx")?,
        ny: d.usize("ny")?,
        nz: d.usize("nz")?,
    };
    let q = d.usize("q")?;
    let mut faces = [FaceBoundary::Periodic; 6];
    for f in &mut faces {
        *f = match d.u8()? {
            0 => FaceBoundary::Periodic,
            1 => FaceBoundary::NoSlip,
            2 => FaceBoundary::MovingWall {
                velocity_lu: d.arr3()?,
            },
            3 => FaceBoundary::Pressure {
                density_lu: d.f64()?,
            },
            t => return Err(d.corrupt(format!("unknown face boundary {t}"))),
        };
    }
    let collision = match d.u8()? {
        0 => Collision::Bgk,
        1 => Collision::Trt { magic: d.f64()? },
        t => return Err(d.corrupt(format!("unknown collision operator {t}"))),
    };
    let relaxation = Relaxation {
        omega_plus: d.f64()?,
        omega_minus: d.f64()?,
    };
    let body_force_lu = d.arr3()?;
    let steps = d.u64()?;
    let swapped = d.bool()?;
    let populations = d.f64s("populations")?;
    let n = d.len(1, "flags")?;
    let mut flags = vec![0u8; n];
    d.fill(&mut flags)?;
    let owners = d.u32s("owners")?;
    let body_motion = d.vec(72, "body motion", dec_motion_lu)?;
    let exchange_bodies = d.vec(8, "row bodies", |d| d.u32s("row bodies"))?;
    let exchange = d.vec(8, "row momentum sums", |d| {
        d.vec(56, "row momentum sums", |d| {
            let mut s = [0.0; 7];
            for v in &mut s {
                *v = d.f64()?;
            }
            Ok(s)
        })
    })?;
    Ok(LatticeSnapshot {
        dims,
        q,
        faces,
        collision,
        relaxation,
        body_force_lu,
        steps,
        swapped,
        populations,
        flags,
        owners,
        body_motion,
        exchange_bodies,
        exchange,
    })
}

fn dec_motion_lu<R: Read>(d: &mut Dec<'_, R>) -> Res<BodyMotion> {
    Ok(BodyMotion {
        centre_lu: d.arr3()?,
        velocity_lu: d.arr3()?,
        omega_lu: d.arr3()?,
    })
}

fn dec_system<R: Read>(d: &mut Dec<'_, R>) -> Res<SystemSnapshot> {
    let length_x_m = d.f64()?;
    let length_y_m = d.f64()?;
    let length_z_m = match d.u8()? {
        0 => None,
        1 => Some(d.f64()?),
        t => return Err(d.corrupt(format!("unknown z-length tag {t}"))),
    };
    let config = DemConfig {
        length_x_m,
        length_y_m,
        length_z_m,
        gravity_m_s2: d.vec3()?,
        time_step_s: d.f64()?,
        time_step_safety: d.f64()?,
        skin_m: d.f64()?,
        local_damping: d.f64()?,
    };
    let id = d.u32s("grain ids")?;
    let radius_m = d.f64s("radii")?;
    let mass_kg = d.f64s("masses")?;
    let inv_mass_per_kg = d.f64s("inverse masses")?;
    let inv_inertia = d.f64s("inverse inertias")?;
    let material = d.vec(2, "materials", |d| d.u16())?;
    let position_m = d.vec3s("positions")?;
    let velocity_m_s = d.vec3s("velocities")?;
    let angular_velocity_rad_s = d.vec3s("angular velocities")?;
    let force_n = d.vec3s("forces")?;
    let torque_n_m = d.vec3s("torques")?;
    let motion = d.vec(1, "motion kinds", |d| match d.u8()? {
        0 => Ok(Motion::Free),
        1 => Ok(Motion::Fixed),
        2 => Ok(Motion::Prescribed {
            velocity_m_s: d.vec3()?,
            angular_velocity_rad_s: d.vec3()?,
        }),
        t => Err(d.corrupt(format!("unknown grain motion {t}"))),
    })?;
    let external_force_n = d.vec3s("external forces")?;
    let external_torque_n_m = d.vec3s("external torques")?;
    let particles = Particles {
        id,
        radius_m,
        mass_kg,
        inv_mass_per_kg,
        inv_inertia,
        material,
        position_m,
        velocity_m_s,
        angular_velocity_rad_s,
        force_n,
        torque_n_m,
        motion,
        external_force_n,
        external_torque_n_m,
    };
    let walls = d.vec(51, "walls", |d| {
        let point_m = d.vec3()?;
        let normal = d.vec3()?;
        let material = d.u16()?;
        let motion = match d.u8()? {
            0 => WallMotion::Fixed,
            1 => WallMotion::ConstantVelocity {
                velocity_m_s: d.vec3()?,
            },
            2 => WallMotion::Harmonic {
                amplitude_m: d.vec3()?,
                frequency_hz: d.f64()?,
                phase_rad: d.f64()?,
            },
            3 => WallMotion::Table {
                times_s: d.f64s("wall motion times")?,
                displacements_m: d.vec3s("wall motion displacements")?,
            },
            t => return Err(d.corrupt(format!("unknown wall motion {t}"))),
        };
        Ok(Wall {
            point_m,
            normal,
            material,
            motion,
        })
    })?;
    let wall_state = d.vec(48, "wall states", |d| Ok((d.vec3()?, d.vec3()?)))?;
    let wall_tangential_m = d.vec3s("wall tangential springs")?;
    let wall_rolling_n_m = d.vec3s("wall rolling springs")?;
    let wall_force_n = d.vec3s("wall forces")?;
    let row_start = d.u32s("neighbour rows")?;
    let partner = d.u32s("neighbour partners")?;
    let tangential_m = d.vec3s("tangential springs")?;
    let rolling_n_m = d.vec3s("rolling springs")?;
    let chunk_start = d.vec(8, "chunks", |d| d.usize("chunk start"))?;
    let reference_position_m = d.vec3s("reference positions")?;
    let builds = d.u64()?;
    Ok(SystemSnapshot {
        config,
        particles,
        walls,
        wall_state,
        wall_tangential_m,
        wall_rolling_n_m,
        wall_force_n,
        list: NeighbourList {
            row_start,
            partner,
            tangential_m,
            rolling_n_m,
            chunk_start,
            reference_position_m,
            builds,
        },
        time_s: d.f64()?,
        steps: d.u64()?,
        forces_valid: d.bool()?,
    })
}

fn dec_coupled<R: Read>(d: &mut Dec<'_, R>) -> Res<CoupledSnapshot> {
    let lattice = dec_lattice(d)?;
    let grains = dec_system(d)?;
    let coupling = dec_exchange(d)?;
    let sub_steps = d.u64()?;
    let loads = d.vec(48, "hydrodynamic loads", |d| {
        Ok(HydroLoad {
            force_n: d.vec3()?,
            torque_n_m: d.vec3()?,
        })
    })?;
    Ok(CoupledSnapshot {
        lattice,
        grains,
        coupling,
        sub_steps,
        loads,
        initial_mass: d.f64()?,
    })
}

fn dec_exchange<R: Read>(d: &mut Dec<'_, R>) -> Res<ExchangeSnapshot> {
    Ok(ExchangeSnapshot {
        cover: d.u32s("cover map")?,
        motion: d.vec(72, "grain motion", dec_motion_lu)?,
        impulse: d.vec(48, "cover impulses", |d| {
            Ok(BodyLoad {
                force_lu: d.arr3()?,
                torque_lu: d.arr3()?,
            })
        })?,
        max_surface_speed_lu: d.f64()?,
        min_radius_cells: d.f64()?,
        cover_impulse: d.bool()?,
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
