//! Exact snapshots of a lattice's state, for checkpoints and exact restarts.
//!
//! A [`LatticeSnapshot`] holds the populations in their raw storage form (weight-shifted,
//! `f_i - w_i`, in the slots of the current AA parity, see `kernel::aa`) together with the
//! parity itself, so that restoring it and stepping on gives bit for bit the same populations
//! as never having stopped. Nothing of the hot path changes: taking a snapshot copies the state
//! out, restoring copies it back, refills the ghost cells of the periodic x seam from it (after
//! an even step they hold copies the odd step reads) and rebuilds the kernel plan (a pure
//! function of flags, owners and faces).
//!
//! The [`Snapshot`] impls below are the checkpoint encoding of the lattice state and its parts
//! (`docs/checkpoints.md`, "Lattice"); a new field is encoded here, in the order of the
//! struct.

use std::io::{self, Read, Write};

use quicksand_codec::{DecodeError, Decoder, Encoder, Snapshot};

use crate::body::{BodyLoad, BodyMotion, NO_BODY};
use crate::boundary::{Dims, FaceBoundary};
use crate::kernel::plan::Plan;
use crate::{Collision, Lattice, LbmError, Real, Relaxation, Stencil};

/// The complete dynamic state of a [`Lattice`] (lattice units throughout).
#[derive(Debug, Clone, PartialEq)]
pub struct LatticeSnapshot<T: Real> {
    /// Extent in cells; a snapshot restores only into a lattice of the same extent.
    pub dims: Dims,
    /// Number of populations per cell (15 for D3Q15, 19 for D3Q19).
    pub q: usize,
    /// Face boundaries, order x-, x+, y-, y+, z-, z+.
    pub faces: [FaceBoundary; 6],
    /// Collision operator.
    pub collision: Collision,
    /// Relaxation rates (1/tau^+, 1/tau^-), kept as rates so that no tau -> rate conversion
    /// can change a bit.
    pub relaxation: Relaxation,
    /// Uniform body-force density (lattice units, force per volume).
    pub body_force_lu: [f64; 3],
    /// Time steps taken.
    pub steps: u64,
    /// AA parity: `true` after an odd number of steps, when every cell's populations sit in
    /// the opposite slots.
    pub swapped: bool,
    /// Raw stored values, slot-major: value of slot `i` of cell `c` (linear index, x fastest)
    /// at `i * cells + c`; `q * cells` values. Stored as `f_i - w_i` (module docs of
    /// `storage`); in the swapped parity slot `i` holds the population of direction `OPP[i]`.
    pub populations: Vec<T>,
    /// Solid flag of every cell (non-zero = solid).
    pub flags: Vec<u8>,
    /// Body owning every cell, or [`NO_BODY`].
    pub owners: Vec<u32>,
    /// Kinematics of the moving bodies.
    pub body_motion: Vec<BodyMotion>,
    /// Bodies each x-row exchanged momentum with in its last odd step, in the row's slot order.
    pub exchange_bodies: Vec<Vec<u32>>,
    /// The momentum (force, torque) each row summed per body slot in its last odd step;
    /// what [`Lattice::body_loads`] reports.
    pub exchange: Vec<Vec<[f64; 7]>>,
}

impl<T: Real, S: Stencil<Q>, const Q: usize> Lattice<T, S, Q> {
    /// Copies out the complete state of the lattice.
    pub fn snapshot(&self) -> LatticeSnapshot<T> {
        let cells = self.dims.cells();
        let p = self.pops.as_slice();
        let mut populations = Vec::with_capacity(Q * cells);
        for i in 0..Q {
            let base = i * self.stride;
            populations.extend((0..cells).map(|c| p[base + self.layout.of(c)]));
        }
        let (exchange_bodies, exchange) = self.exchange_state(0..self.dims.rows());
        LatticeSnapshot {
            dims: self.dims,
            q: Q,
            faces: self.faces,
            collision: self.collision,
            relaxation: self.relax,
            body_force_lu: self.force,
            steps: self.steps,
            swapped: self.swapped,
            populations,
            flags: self.flags.clone(),
            owners: self.owner.clone(),
            body_motion: self.bodies.clone(),
            exchange_bodies,
            exchange,
        }
    }

    /// The bodies each of rows `rows` exchanged momentum with in its last odd step, and its
    /// sums per body slot (the snapshot's `exchange_bodies` and `exchange` of those rows).
    #[allow(clippy::type_complexity)]
    pub fn exchange_state(
        &self,
        rows: std::ops::Range<usize>,
    ) -> (Vec<Vec<u32>>, Vec<Vec<[f64; 7]>>) {
        let bodies = if self.plan.rows.len() == self.dims.rows() {
            self.plan.rows[rows.clone()]
                .iter()
                .map(|r| r.bodies.clone())
                .collect()
        } else {
            vec![Vec::new(); rows.len()]
        };
        (bodies, self.exchange[rows].to_vec())
    }

    /// Replaces the state of this lattice by `snap`, taken from a lattice of the same extent
    /// and stencil. Everything is checked before anything changes: on error the lattice is
    /// untouched.
    pub fn restore(&mut self, snap: &LatticeSnapshot<T>) -> Result<(), LbmError> {
        let d = self.dims;
        let cells = d.cells();
        let rows = d.rows();
        if snap.dims != d {
            return Err(LbmError::InvalidDimensions {
                nx: snap.dims.nx,
                ny: snap.dims.ny,
                nz: snap.dims.nz,
                allowed: "a snapshot of a lattice with the same extent",
            });
        }
        let bad = |name: &'static str, value: f64, allowed: &'static str| {
            Err(LbmError::InvalidParameter {
                name,
                value,
                allowed,
            })
        };
        if snap.q != Q {
            return bad("snapshot q", snap.q as f64, "the stencil of this lattice");
        }
        if snap.populations.len() != Q * cells {
            return bad(
                "snapshot populations",
                snap.populations.len() as f64,
                "q values per cell",
            );
        }
        if snap.flags.len() != cells || snap.owners.len() != cells {
            return bad(
                "snapshot flags or owners",
                snap.flags.len().min(snap.owners.len()) as f64,
                "one entry per cell",
            );
        }
        let nb = snap.body_motion.len();
        if let Some(&b) = snap
            .owners
            .iter()
            .find(|&&b| b != NO_BODY && b as usize >= nb)
        {
            return bad(
                "snapshot owner",
                b as f64,
                "a body index below the number of bodies",
            );
        }
        if snap
            .owners
            .iter()
            .zip(&snap.flags)
            .any(|(&o, &f)| o != NO_BODY && f == 0)
        {
            return bad("snapshot owner", 0.0, "owners only on solid cells");
        }
        if snap.exchange.len() != rows || snap.exchange_bodies.len() != rows {
            return bad(
                "snapshot exchange",
                snap.exchange.len() as f64,
                "one entry per x-row",
            );
        }
        if snap
            .exchange
            .iter()
            .zip(&snap.exchange_bodies)
            .any(|(e, b)| e.len() != b.len())
        {
            return bad(
                "snapshot exchange",
                0.0,
                "one momentum sum per body of each row",
            );
        }
        for (a, axis) in ['x', 'y', 'z'].into_iter().enumerate() {
            let lo = matches!(snap.faces[2 * a], FaceBoundary::Periodic);
            let hi = matches!(snap.faces[2 * a + 1], FaceBoundary::Periodic);
            if lo != hi {
                return Err(LbmError::UnpairedPeriodic { axis });
            }
            if !lo && d.extent(a) < 2 {
                return bad(
                    "snapshot faces",
                    d.extent(a) as f64,
                    "walls or pressure faces only on axes of at least 2 cells",
                );
            }
        }
        for f in &snap.faces {
            if let FaceBoundary::Pressure { density_lu } = f {
                if !(density_lu.is_finite() && *density_lu > 0.0) {
                    return bad(
                        "snapshot density_lu",
                        *density_lu,
                        "a positive finite density (reference 1)",
                    );
                }
            }
        }
        let r = snap.relaxation;
        let rate_ok = |w: f64| w.is_finite() && w > 0.0 && w < 2.0;
        if !(rate_ok(r.omega_plus) && rate_ok(r.omega_minus)) {
            return bad(
                "snapshot relaxation rate",
                if rate_ok(r.omega_plus) {
                    r.omega_minus
                } else {
                    r.omega_plus
                },
                "rates in (0, 2)",
            );
        }
        let mut plan = Plan::default();
        plan.rebuild::<S, Q>(
            &d,
            &snap.faces,
            &snap.flags,
            &snap.owners,
            &self.partial,
            &vec![true; rows],
        );
        // A row whose bodies differ from the rebuilt plan's was re-planned by cells changing
        // after its last step (bodies covering new cells): its old slots are kept, so that
        // `body_loads` reports what it would have, and it is re-planned at the next step.
        let mut dirty = vec![false; rows];
        for (r, row) in plan.rows.iter_mut().enumerate() {
            if row.bodies != snap.exchange_bodies[r] {
                row.bodies.clone_from(&snap.exchange_bodies[r]);
                dirty[r] = true;
            }
        }
        let stride = self.stride;
        let layout = self.layout;
        let p = self.pops.as_mut_slice();
        for i in 0..Q {
            let src = &snap.populations[i * cells..(i + 1) * cells];
            for (c, &v) in src.iter().enumerate() {
                p[i * stride + layout.of(c)] = v;
            }
        }
        if snap.swapped && matches!(snap.faces[0], FaceBoundary::Periodic) {
            // After an even step the ghost cells hold copies of the values the odd step reads
            // across the periodic x seam; they are refilled exactly as `kernel::aa::even_row`
            // fills them.
            let nx = d.nx;
            for r in 0..rows {
                let base = layout.row(r);
                for k in 0..Q {
                    let a = k * stride + base;
                    match S::E[k][0] {
                        -1 => p[a - 1] = p[a + nx - 1],
                        1 => p[a + nx] = p[a],
                        _ => {}
                    }
                }
            }
        }
        self.faces = snap.faces;
        self.collision = snap.collision;
        self.relax = snap.relaxation;
        self.force = snap.body_force_lu;
        self.steps = snap.steps;
        self.swapped = snap.swapped;
        self.flags.clone_from(&snap.flags);
        self.fluid = Self::count_fluid(&self.flags);
        self.owner.clone_from(&snap.owners);
        self.bodies.clone_from(&snap.body_motion);
        self.exchange.clone_from(&snap.exchange);
        self.plan_dirty = dirty.iter().any(|&x| x);
        self.dirty_rows = dirty;
        self.plan = plan;
        Ok(())
    }
}

impl Snapshot for Dims {
    const MIN_BYTES: u64 = 24;

    fn encode<W: Write>(&self, e: &mut Encoder<W>) -> io::Result<()> {
        e.usize(self.nx)?;
        e.usize(self.ny)?;
        e.usize(self.nz)
    }

    fn decode<R: Read>(d: &mut Decoder<R>) -> Result<Self, DecodeError> {
        Ok(Dims {
            nx: d.usize("nx")?,
            ny: d.usize("ny")?,
            nz: d.usize("nz")?,
        })
    }
}

/// A tag byte (0 periodic, 1 no-slip, 2 moving wall, 3 pressure) and the face's parameters.
impl Snapshot for FaceBoundary {
    fn encode<W: Write>(&self, e: &mut Encoder<W>) -> io::Result<()> {
        match self {
            FaceBoundary::Periodic => e.u8(0),
            FaceBoundary::NoSlip => e.u8(1),
            FaceBoundary::MovingWall { velocity_lu } => {
                e.u8(2)?;
                e.f64_array(velocity_lu)
            }
            FaceBoundary::Pressure { density_lu } => {
                e.u8(3)?;
                e.f64(*density_lu)
            }
        }
    }

    fn decode<R: Read>(d: &mut Decoder<R>) -> Result<Self, DecodeError> {
        Ok(match d.u8()? {
            0 => FaceBoundary::Periodic,
            1 => FaceBoundary::NoSlip,
            2 => FaceBoundary::MovingWall {
                velocity_lu: d.f64_array()?,
            },
            3 => FaceBoundary::Pressure {
                density_lu: d.f64()?,
            },
            t => return Err(d.corrupt(format!("unknown face boundary {t}"))),
        })
    }
}

/// A tag byte (0 BGK, 1 TRT) and, for TRT, the magic parameter.
impl Snapshot for Collision {
    fn encode<W: Write>(&self, e: &mut Encoder<W>) -> io::Result<()> {
        match self {
            Collision::Bgk => e.u8(0),
            Collision::Trt { magic } => {
                e.u8(1)?;
                e.f64(*magic)
            }
        }
    }

    fn decode<R: Read>(d: &mut Decoder<R>) -> Result<Self, DecodeError> {
        match d.u8()? {
            0 => Ok(Collision::Bgk),
            1 => Ok(Collision::Trt { magic: d.f64()? }),
            t => Err(d.corrupt(format!("unknown collision operator {t}"))),
        }
    }
}

impl Snapshot for Relaxation {
    const MIN_BYTES: u64 = 16;

    fn encode<W: Write>(&self, e: &mut Encoder<W>) -> io::Result<()> {
        e.f64(self.omega_plus)?;
        e.f64(self.omega_minus)
    }

    fn decode<R: Read>(d: &mut Decoder<R>) -> Result<Self, DecodeError> {
        Ok(Relaxation {
            omega_plus: d.f64()?,
            omega_minus: d.f64()?,
        })
    }
}

/// Centre, velocity and angular velocity: 9 f64.
impl Snapshot for BodyMotion {
    const MIN_BYTES: u64 = 72;

    fn encode<W: Write>(&self, e: &mut Encoder<W>) -> io::Result<()> {
        e.f64_array(&self.centre_lu)?;
        e.f64_array(&self.velocity_lu)?;
        e.f64_array(&self.omega_lu)
    }

    fn decode<R: Read>(d: &mut Decoder<R>) -> Result<Self, DecodeError> {
        Ok(BodyMotion {
            centre_lu: d.f64_array()?,
            velocity_lu: d.f64_array()?,
            omega_lu: d.f64_array()?,
        })
    }
}

/// Force and torque: 6 f64.
impl Snapshot for BodyLoad {
    const MIN_BYTES: u64 = 48;

    fn encode<W: Write>(&self, e: &mut Encoder<W>) -> io::Result<()> {
        e.f64_array(&self.force_lu)?;
        e.f64_array(&self.torque_lu)
    }

    fn decode<R: Read>(d: &mut Decoder<R>) -> Result<Self, DecodeError> {
        Ok(BodyLoad {
            force_lu: d.f64_array()?,
            torque_lu: d.f64_array()?,
        })
    }
}

/// The double-precision lattice state (the only precision checkpoints hold). The decoder
/// checks only what it needs to read safely; [`Lattice::restore`] checks that the state fits.
impl Snapshot for LatticeSnapshot<f64> {
    fn encode<W: Write>(&self, e: &mut Encoder<W>) -> io::Result<()> {
        self.dims.encode(e)?;
        e.usize(self.q)?;
        for f in &self.faces {
            f.encode(e)?;
        }
        self.collision.encode(e)?;
        self.relaxation.encode(e)?;
        e.f64_array(&self.body_force_lu)?;
        e.u64(self.steps)?;
        e.bool(self.swapped)?;
        e.f64s(&self.populations)?;
        e.byte_vec(&self.flags)?;
        e.u32s(&self.owners)?;
        e.items(&self.body_motion)?;
        e.len(self.exchange_bodies.len())?;
        for b in &self.exchange_bodies {
            e.u32s(b)?;
        }
        e.len(self.exchange.len())?;
        for row in &self.exchange {
            e.len(row.len())?;
            for s in row {
                e.f64_array(s)?;
            }
        }
        Ok(())
    }

    fn decode<R: Read>(d: &mut Decoder<R>) -> Result<Self, DecodeError> {
        let dims = Dims::decode(d)?;
        let q = d.usize("q")?;
        let mut faces = [FaceBoundary::Periodic; 6];
        for f in &mut faces {
            *f = FaceBoundary::decode(d)?;
        }
        Ok(LatticeSnapshot {
            dims,
            q,
            faces,
            collision: Collision::decode(d)?,
            relaxation: Relaxation::decode(d)?,
            body_force_lu: d.f64_array()?,
            steps: d.u64()?,
            swapped: d.bool()?,
            populations: d.f64s("populations")?,
            flags: d.byte_vec("flags")?,
            owners: d.u32s("owners")?,
            body_motion: d.items("body motion")?,
            exchange_bodies: d.vec(8, "row bodies", |d| d.u32s("row bodies"))?,
            exchange: d.vec(8, "row momentum sums", |d| {
                d.vec(56, "row momentum sums", |d| d.f64_array::<7>())
            })?,
        })
    }
}

#[cfg(test)]
mod tests {
    use quicksand_codec::{from_bytes, to_bytes, DecodeError};

    use super::*;
    use crate::{LatticeConfig, LatticeD3Q15};

    /// A stepped lattice with walls, an obstacle, a moving body and a body force.
    fn snapshot() -> LatticeSnapshot<f64> {
        let mut lat = LatticeD3Q15::new(&LatticeConfig {
            dims: Dims {
                nx: 5,
                ny: 4,
                nz: 3,
            },
            faces: [
                FaceBoundary::Periodic,
                FaceBoundary::Periodic,
                FaceBoundary::NoSlip,
                FaceBoundary::MovingWall {
                    velocity_lu: [0.01, 0.0, -0.002],
                },
                FaceBoundary::Pressure { density_lu: 1.001 },
                FaceBoundary::Pressure { density_lu: 0.999 },
            ],
            collision: Collision::default(),
            tau: 0.8,
        })
        .unwrap();
        lat.set_solid(2, 1, 1, true).unwrap();
        lat.set_body_force([1e-5, 0.0, 0.0]);
        for _ in 0..3 {
            lat.step();
        }
        let mut s = lat.snapshot();
        s.body_motion = vec![BodyMotion {
            centre_lu: [1.5, 2.0, 1.0],
            velocity_lu: [0.01, 0.0, 0.0],
            omega_lu: [0.0, 0.0, 1e-3],
        }];
        s.owners[lat.dims().cells() / 2] = 0;
        s.exchange_bodies[1] = vec![0, 0];
        s.exchange[1] = vec![[0.25; 7], [-1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]];
        s
    }

    fn round_trip<T: Snapshot + PartialEq + std::fmt::Debug>(v: &T) -> Vec<u8> {
        let bytes = to_bytes(v);
        assert!(bytes.len() as u64 >= T::MIN_BYTES);
        assert_eq!(&from_bytes::<T>(&bytes).unwrap(), v);
        bytes
    }

    #[test]
    fn every_part_round_trips_bit_for_bit() {
        let s = snapshot();
        let bytes = round_trip(&s);
        assert_eq!(round_trip(&s.dims).len(), 24);
        for f in [
            FaceBoundary::Periodic,
            FaceBoundary::NoSlip,
            FaceBoundary::MovingWall {
                velocity_lu: [1.0, -0.0, f64::MIN_POSITIVE],
            },
            FaceBoundary::Pressure { density_lu: 0.5 },
        ] {
            round_trip(&f);
        }
        for c in [Collision::Bgk, Collision::Trt { magic: 0.25 }] {
            round_trip(&c);
        }
        assert_eq!(round_trip(&s.relaxation).len(), 16);
        assert_eq!(round_trip(&s.body_motion[0]).len(), 72);
        let load = BodyLoad {
            force_lu: [1.0, 2.0, 3.0],
            torque_lu: [-4.0, 5.0, -6.0],
        };
        assert_eq!(round_trip(&load).len(), 48);
        // The populations are the bulk of it.
        assert!(bytes.len() > 8 * s.populations.len());
        let mut swapped = s.clone();
        swapped.swapped = !s.swapped;
        swapped.collision = Collision::Bgk;
        round_trip(&swapped);
    }

    #[test]
    fn cut_or_damaged_input_is_a_typed_error() {
        let bytes = to_bytes(&snapshot());
        for cut in [0, 1, 23, 31, 40, bytes.len() / 2, bytes.len() - 1] {
            let e = from_bytes::<LatticeSnapshot<f64>>(&bytes[..cut]).unwrap_err();
            assert!(
                matches!(
                    e,
                    DecodeError::Truncated { .. } | DecodeError::Corrupt { .. }
                ),
                "cut {cut}: {e}"
            );
        }
        let e = from_bytes::<LatticeSnapshot<f64>>(&bytes[..31]).unwrap_err();
        assert!(
            matches!(e, DecodeError::Truncated { offset: 24, .. }),
            "{e}"
        );
        // The first face's tag follows the four u64 of the extent and q.
        let mut bad = bytes.clone();
        bad[32] = 9;
        let e = from_bytes::<LatticeSnapshot<f64>>(&bad).unwrap_err();
        assert!(e.to_string().contains("unknown face boundary 9"), "{e}");
    }
}
