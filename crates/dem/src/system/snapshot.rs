//! Exact snapshots of a grain system's state, for checkpoints and exact restarts.
//!
//! A [`SystemSnapshot`] holds everything that the next steps read: the grains in their current
//! storage order (ids included, so the order given by the last re-sort is kept), the Verlet list
//! with the contact history aligned to its entries, the grain-wall history, the walls and their
//! motion, the time, the step counter and whether the stored forces are those of the current
//! state. Materials and contact laws are not part of it: they come from the scenario, and a
//! snapshot is restored into a system built from the same scenario. The cell grid of the last
//! list build and the rebuild buffers are not needed (the grid is rebuilt at every list build,
//! the buffers are overwritten before they are read).
//!
//! The [`Snapshot`] impls below are the checkpoint encoding of the system state and its parts
//! (`docs/checkpoints.md`, "System"); a new field is encoded here, in the order of the struct.

use std::io::{self, Read, Write};

use glam::DVec3;
use quicksand_codec::{DecodeError, Decoder, Encoder, Snapshot};

use super::{DemConfig, System, WALL_BLOCK};
use crate::boundary::{Wall, WallMotion};
use crate::neighbour::NeighbourList;
use crate::particles::{Motion, Particles};
use crate::DemError;

/// The complete dynamic state of a [`System`] (SI units).
#[derive(Debug, Clone, PartialEq)]
pub struct SystemSnapshot {
    /// Settings; the time step and the local damping may differ from construction (they have
    /// setters), the box and the skin may not.
    pub config: DemConfig,
    /// Grains in storage order.
    pub particles: Particles,
    /// Walls with their prescribed motion.
    pub walls: Vec<Wall>,
    /// Position (m) and velocity (m/s) of each wall at the last force evaluation.
    pub wall_state: Vec<(DVec3, DVec3)>,
    /// Tangential spring of every grain-wall pair (m), index `grain * walls + wall`.
    pub wall_tangential_m: Vec<DVec3>,
    /// Rolling spring moment of every grain-wall pair (N m), same index; empty without rolling
    /// resistance.
    pub wall_rolling_n_m: Vec<DVec3>,
    /// Force each wall carries at the last force evaluation (N).
    pub wall_force_n: Vec<DVec3>,
    /// The Verlet list, its contact history, chunks and reference positions.
    pub list: NeighbourList,
    /// Simulated time (s).
    pub time_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// `true` when the stored forces belong to the current positions and velocities.
    pub forces_valid: bool,
}

fn refuse(what: &str) -> DemError {
    DemError::InvalidRequest(format!("snapshot does not fit this grain system: {what}"))
}

impl System {
    /// Copies out the complete dynamic state.
    pub fn snapshot(&self) -> SystemSnapshot {
        SystemSnapshot {
            config: self.config.clone(),
            particles: self.particles.clone(),
            walls: self.walls.clone(),
            wall_state: self.wall_state.clone(),
            wall_tangential_m: self.wall_tangential.clone(),
            wall_rolling_n_m: self.wall_rolling.clone(),
            wall_force_n: self.wall_force_n.clone(),
            list: self.list.clone(),
            time_s: self.time_s,
            steps: self.steps,
            forces_valid: self.forces_valid,
        }
    }

    /// Replaces the dynamic state by `snap`, taken from a system built from the same scenario
    /// (same materials, laws, box, skin and numbers of grains and walls). Everything is checked
    /// before anything changes: on error the system is untouched.
    pub fn restore(&mut self, snap: &SystemSnapshot) -> Result<(), DemError> {
        self.check_snapshot(snap)?;
        self.config = snap.config.clone();
        self.particles = snap.particles.clone();
        self.walls = snap.walls.clone();
        self.wall_state.clone_from(&snap.wall_state);
        self.wall_tangential.clone_from(&snap.wall_tangential_m);
        self.wall_rolling.clone_from(&snap.wall_rolling_n_m);
        self.wall_force_n.clone_from(&snap.wall_force_n);
        self.list = snap.list.clone();
        self.time_s = snap.time_s;
        self.steps = snap.steps;
        self.forces_valid = snap.forces_valid;
        let nw = self.walls.len();
        self.wall_partial =
            vec![DVec3::ZERO; self.particles.len().div_ceil(WALL_BLOCK).max(1) * nw];
        self.update_critical_step();
        Ok(())
    }

    fn check_snapshot(&self, s: &SystemSnapshot) -> Result<(), DemError> {
        let c = &self.config;
        let sc = &s.config;
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
        if !(same(c.length_x_m, sc.length_x_m)
            && same(c.length_y_m, sc.length_y_m)
            && c.length_z_m.map(f64::to_bits) == sc.length_z_m.map(f64::to_bits)
            && same(c.skin_m, sc.skin_m))
        {
            return Err(refuse("box or skin differ"));
        }
        if !(sc.time_step_s > 0.0 && sc.time_step_s.is_finite()) {
            return Err(DemError::InvalidParameter {
                name: "time_step_s",
                value: sc.time_step_s,
                reason: "must be finite and > 0",
            });
        }
        if !(0.0..1.0).contains(&sc.local_damping) || !sc.gravity_m_s2.is_finite() {
            return Err(refuse("local damping or gravity out of range"));
        }
        let p = &s.particles;
        let n = self.particles.len();
        if p.len() != n {
            return Err(DemError::LengthMismatch {
                name: "particles",
                len: p.len(),
                expected: n,
            });
        }
        let lens = [
            ("radius_m", p.radius_m.len()),
            ("mass_kg", p.mass_kg.len()),
            ("inv_mass_per_kg", p.inv_mass_per_kg.len()),
            ("inv_inertia", p.inv_inertia.len()),
            ("material", p.material.len()),
            ("position_m", p.position_m.len()),
            ("velocity_m_s", p.velocity_m_s.len()),
            ("angular_velocity_rad_s", p.angular_velocity_rad_s.len()),
            ("force_n", p.force_n.len()),
            ("torque_n_m", p.torque_n_m.len()),
            ("motion", p.motion.len()),
            ("external_force_n", p.external_force_n.len()),
            ("external_torque_n_m", p.external_torque_n_m.len()),
        ];
        for (name, len) in lens {
            if len != n {
                return Err(DemError::LengthMismatch {
                    name,
                    len,
                    expected: n,
                });
            }
        }
        let mut seen = vec![false; n];
        for &id in &p.id {
            match seen.get_mut(id as usize) {
                Some(s) if !*s => *s = true,
                _ => return Err(refuse("grain ids are not a permutation of 0..n")),
            }
        }
        if let Some(&m) = p.material.iter().find(|&&m| m as usize >= self.n_mat) {
            return Err(DemError::UnknownMaterial {
                material: m as usize,
                count: self.n_mat,
            });
        }
        if p.radius_m.iter().any(|r| !(*r > 0.0 && r.is_finite())) {
            return Err(refuse("a radius is not finite and positive"));
        }
        let r_max = p.radius_m.iter().fold(0.0f64, |a, &b| a.max(b));
        let range = 2.0 * r_max + c.skin_m;
        if c.length_x_m < 2.0 * range
            || c.length_y_m < 2.0 * range
            || c.length_z_m.is_some_and(|lz| lz < 3.0 * range)
        {
            return Err(refuse("grains too large for the box"));
        }
        let nw = self.walls.len();
        if s.walls.len() != nw
            || s.wall_state.len() != nw
            || s.wall_force_n.len() != nw
            || s.wall_tangential_m.len() != n * nw
            || s.wall_rolling_n_m.len() != if self.has_rolling { n * nw } else { 0 }
        {
            return Err(refuse("numbers of walls or wall histories differ"));
        }
        if let Some(w) = s.walls.iter().find(|w| w.material as usize >= self.n_mat) {
            return Err(DemError::UnknownMaterial {
                material: w.material as usize,
                count: self.n_mat,
            });
        }
        let l = &s.list;
        let m = l.partner.len();
        let rows_ok = l.row_start.len() == n + 1
            && l.row_start.first() == Some(&0)
            && l.row_start.windows(2).all(|w| w[0] <= w[1])
            && l.row_start.last().is_some_and(|&e| e as usize == m);
        if !rows_ok || l.partner.iter().any(|&j| j as usize >= n) {
            return Err(refuse("neighbour list rows or partners out of range"));
        }
        if l.tangential_m.len() != m || l.rolling_n_m.len() != if self.has_rolling { m } else { 0 }
        {
            return Err(refuse(
                "contact history not aligned with the neighbour list",
            ));
        }
        let chunks_ok = l.chunk_start.len() >= 2
            && l.chunk_start.first() == Some(&0)
            && l.chunk_start.last() == Some(&n)
            && l.chunk_start.windows(2).all(|w| w[0] < w[1] || n == 0);
        if !chunks_ok || l.reference_position_m.len() != n {
            return Err(refuse("neighbour list chunks or reference positions"));
        }
        Ok(())
    }
}

fn put_vec3<W: Write>(e: &mut Encoder<W>, v: DVec3) -> io::Result<()> {
    e.f64_array(&v.to_array())
}

/// A length and 3 f64 per vector.
fn put_vec3s<W: Write>(e: &mut Encoder<W>, v: &[DVec3]) -> io::Result<()> {
    e.len(v.len())?;
    v.iter().try_for_each(|&x| put_vec3(e, x))
}

fn get_vec3<R: Read>(d: &mut Decoder<R>) -> Result<DVec3, DecodeError> {
    Ok(DVec3::from_array(d.f64_array()?))
}

fn get_vec3s<R: Read>(d: &mut Decoder<R>, what: &str) -> Result<Vec<DVec3>, DecodeError> {
    d.vec(24, what, get_vec3)
}

/// Box x and y, box z as a tag byte (0 open, 1 periodic) and its length, gravity, time step,
/// safety fraction, skin and local damping.
impl Snapshot for DemConfig {
    fn encode<W: Write>(&self, e: &mut Encoder<W>) -> io::Result<()> {
        e.f64(self.length_x_m)?;
        e.f64(self.length_y_m)?;
        match self.length_z_m {
            None => e.u8(0)?,
            Some(z) => {
                e.u8(1)?;
                e.f64(z)?;
            }
        }
        put_vec3(e, self.gravity_m_s2)?;
        e.f64(self.time_step_s)?;
        e.f64(self.time_step_safety)?;
        e.f64(self.skin_m)?;
        e.f64(self.local_damping)
    }

    fn decode<R: Read>(d: &mut Decoder<R>) -> Result<Self, DecodeError> {
        let length_x_m = d.f64()?;
        let length_y_m = d.f64()?;
        let length_z_m = match d.u8()? {
            0 => None,
            1 => Some(d.f64()?),
            t => return Err(d.corrupt(format!("unknown z-length tag {t}"))),
        };
        Ok(DemConfig {
            length_x_m,
            length_y_m,
            length_z_m,
            gravity_m_s2: get_vec3(d)?,
            time_step_s: d.f64()?,
            time_step_safety: d.f64()?,
            skin_m: d.f64()?,
            local_damping: d.f64()?,
        })
    }
}

/// A tag byte (0 free, 1 fixed, 2 prescribed) and, when prescribed, the two velocities.
impl Snapshot for Motion {
    fn encode<W: Write>(&self, e: &mut Encoder<W>) -> io::Result<()> {
        match self {
            Motion::Free => e.u8(0),
            Motion::Fixed => e.u8(1),
            Motion::Prescribed {
                velocity_m_s,
                angular_velocity_rad_s,
            } => {
                e.u8(2)?;
                put_vec3(e, *velocity_m_s)?;
                put_vec3(e, *angular_velocity_rad_s)
            }
        }
    }

    fn decode<R: Read>(d: &mut Decoder<R>) -> Result<Self, DecodeError> {
        match d.u8()? {
            0 => Ok(Motion::Free),
            1 => Ok(Motion::Fixed),
            2 => Ok(Motion::Prescribed {
                velocity_m_s: get_vec3(d)?,
                angular_velocity_rad_s: get_vec3(d)?,
            }),
            t => Err(d.corrupt(format!("unknown grain motion {t}"))),
        }
    }
}

/// Every array, each with its length, in the order of the struct.
impl Snapshot for Particles {
    fn encode<W: Write>(&self, e: &mut Encoder<W>) -> io::Result<()> {
        e.u32s(&self.id)?;
        for v in [
            &self.radius_m,
            &self.mass_kg,
            &self.inv_mass_per_kg,
            &self.inv_inertia,
        ] {
            e.f64s(v)?;
        }
        e.u16s(&self.material)?;
        for v in [
            &self.position_m,
            &self.velocity_m_s,
            &self.angular_velocity_rad_s,
            &self.force_n,
            &self.torque_n_m,
        ] {
            put_vec3s(e, v)?;
        }
        e.items(&self.motion)?;
        put_vec3s(e, &self.external_force_n)?;
        put_vec3s(e, &self.external_torque_n_m)
    }

    fn decode<R: Read>(d: &mut Decoder<R>) -> Result<Self, DecodeError> {
        Ok(Particles {
            id: d.u32s("grain ids")?,
            radius_m: d.f64s("radii")?,
            mass_kg: d.f64s("masses")?,
            inv_mass_per_kg: d.f64s("inverse masses")?,
            inv_inertia: d.f64s("inverse inertias")?,
            material: d.u16s("materials")?,
            position_m: get_vec3s(d, "positions")?,
            velocity_m_s: get_vec3s(d, "velocities")?,
            angular_velocity_rad_s: get_vec3s(d, "angular velocities")?,
            force_n: get_vec3s(d, "forces")?,
            torque_n_m: get_vec3s(d, "torques")?,
            motion: d.items("motion kinds")?,
            external_force_n: get_vec3s(d, "external forces")?,
            external_torque_n_m: get_vec3s(d, "external torques")?,
        })
    }
}

/// A tag byte (0 fixed, 1 constant velocity, 2 harmonic, 3 table) and the motion's parameters.
impl Snapshot for WallMotion {
    fn encode<W: Write>(&self, e: &mut Encoder<W>) -> io::Result<()> {
        match self {
            WallMotion::Fixed => e.u8(0),
            WallMotion::ConstantVelocity { velocity_m_s } => {
                e.u8(1)?;
                put_vec3(e, *velocity_m_s)
            }
            WallMotion::Harmonic {
                amplitude_m,
                frequency_hz,
                phase_rad,
            } => {
                e.u8(2)?;
                put_vec3(e, *amplitude_m)?;
                e.f64(*frequency_hz)?;
                e.f64(*phase_rad)
            }
            WallMotion::Table {
                times_s,
                displacements_m,
            } => {
                e.u8(3)?;
                e.f64s(times_s)?;
                put_vec3s(e, displacements_m)
            }
        }
    }

    fn decode<R: Read>(d: &mut Decoder<R>) -> Result<Self, DecodeError> {
        Ok(match d.u8()? {
            0 => WallMotion::Fixed,
            1 => WallMotion::ConstantVelocity {
                velocity_m_s: get_vec3(d)?,
            },
            2 => WallMotion::Harmonic {
                amplitude_m: get_vec3(d)?,
                frequency_hz: d.f64()?,
                phase_rad: d.f64()?,
            },
            3 => WallMotion::Table {
                times_s: d.f64s("wall motion times")?,
                displacements_m: get_vec3s(d, "wall motion displacements")?,
            },
            t => return Err(d.corrupt(format!("unknown wall motion {t}"))),
        })
    }
}

/// Point, normal, material (u16) and motion.
impl Snapshot for Wall {
    const MIN_BYTES: u64 = 51;

    fn encode<W: Write>(&self, e: &mut Encoder<W>) -> io::Result<()> {
        put_vec3(e, self.point_m)?;
        put_vec3(e, self.normal)?;
        e.u16(self.material)?;
        self.motion.encode(e)
    }

    fn decode<R: Read>(d: &mut Decoder<R>) -> Result<Self, DecodeError> {
        Ok(Wall {
            point_m: get_vec3(d)?,
            normal: get_vec3(d)?,
            material: d.u16()?,
            motion: WallMotion::decode(d)?,
        })
    }
}

/// Rows, partners, the two springs, chunk starts (u64 each), reference positions, builds.
impl Snapshot for NeighbourList {
    fn encode<W: Write>(&self, e: &mut Encoder<W>) -> io::Result<()> {
        e.u32s(&self.row_start)?;
        e.u32s(&self.partner)?;
        put_vec3s(e, &self.tangential_m)?;
        put_vec3s(e, &self.rolling_n_m)?;
        e.len(self.chunk_start.len())?;
        self.chunk_start.iter().try_for_each(|&c| e.usize(c))?;
        put_vec3s(e, &self.reference_position_m)?;
        e.u64(self.builds)
    }

    fn decode<R: Read>(d: &mut Decoder<R>) -> Result<Self, DecodeError> {
        Ok(NeighbourList {
            row_start: d.u32s("neighbour rows")?,
            partner: d.u32s("neighbour partners")?,
            tangential_m: get_vec3s(d, "tangential springs")?,
            rolling_n_m: get_vec3s(d, "rolling springs")?,
            chunk_start: d.vec(8, "chunks", |d| d.usize("chunk start"))?,
            reference_position_m: get_vec3s(d, "reference positions")?,
            builds: d.u64()?,
        })
    }
}

/// Every field in the order of the struct. The decoder checks only what it needs to read
/// safely; [`System::restore`] checks that the state fits.
impl Snapshot for SystemSnapshot {
    fn encode<W: Write>(&self, e: &mut Encoder<W>) -> io::Result<()> {
        self.config.encode(e)?;
        self.particles.encode(e)?;
        e.items(&self.walls)?;
        e.len(self.wall_state.len())?;
        for &(u, v) in &self.wall_state {
            put_vec3(e, u)?;
            put_vec3(e, v)?;
        }
        put_vec3s(e, &self.wall_tangential_m)?;
        put_vec3s(e, &self.wall_rolling_n_m)?;
        put_vec3s(e, &self.wall_force_n)?;
        self.list.encode(e)?;
        e.f64(self.time_s)?;
        e.u64(self.steps)?;
        e.bool(self.forces_valid)
    }

    fn decode<R: Read>(d: &mut Decoder<R>) -> Result<Self, DecodeError> {
        Ok(SystemSnapshot {
            config: DemConfig::decode(d)?,
            particles: Particles::decode(d)?,
            walls: d.items("walls")?,
            wall_state: d.vec(48, "wall states", |d| Ok((get_vec3(d)?, get_vec3(d)?)))?,
            wall_tangential_m: get_vec3s(d, "wall tangential springs")?,
            wall_rolling_n_m: get_vec3s(d, "wall rolling springs")?,
            wall_force_n: get_vec3s(d, "wall forces")?,
            list: NeighbourList::decode(d)?,
            time_s: d.f64()?,
            steps: d.u64()?,
            forces_valid: d.bool()?,
        })
    }
}

#[cfg(test)]
mod tests {
    use quicksand_codec::{from_bytes, to_bytes};

    use super::*;
    use crate::{ContactLaw, Material, ParticleSpec};

    /// A settling bed with contacts, a prescribed and a fixed grain and walls of every motion.
    fn snapshot() -> SystemSnapshot {
        let mut specs: Vec<ParticleSpec> = (0..12)
            .map(|i| {
                ParticleSpec::at_rest(
                    4e-4,
                    0,
                    DVec3::new(
                        (i % 4) as f64 * 8.5e-4 + 5e-4,
                        (i / 4) as f64 * 8.5e-4 + 5e-4,
                        5e-4 + (i % 3) as f64 * 2e-4,
                    ),
                )
            })
            .collect();
        specs[0].motion = Motion::Fixed;
        specs[1].motion = Motion::Prescribed {
            velocity_m_s: DVec3::new(0.01, 0.0, 0.0),
            angular_velocity_rad_s: DVec3::new(0.0, 0.0, 1.0),
        };
        let walls = vec![
            Wall::fixed(DVec3::ZERO, DVec3::Z, 0),
            Wall {
                point_m: DVec3::new(0.0, 0.0, 4e-3),
                normal: -DVec3::Z,
                material: 0,
                motion: WallMotion::ConstantVelocity {
                    velocity_m_s: DVec3::new(0.0, 0.0, -1e-3),
                },
            },
            Wall {
                point_m: DVec3::new(0.0, 0.0, -1e-3),
                normal: DVec3::Z,
                material: 0,
                motion: WallMotion::Harmonic {
                    amplitude_m: DVec3::new(1e-5, 0.0, 0.0),
                    frequency_hz: 50.0,
                    phase_rad: 0.1,
                },
            },
            Wall {
                point_m: DVec3::new(0.0, 0.0, -2e-3),
                normal: DVec3::Z,
                material: 0,
                motion: WallMotion::Table {
                    times_s: vec![0.0, 1.0],
                    displacements_m: vec![DVec3::ZERO, DVec3::X * 1e-5],
                },
            },
        ];
        let mut config = DemConfig::new(3.4e-3, 3.4e-3, 1e-6, 1e-4);
        config.gravity_m_s2 = DVec3::new(0.0, 0.0, -9.81);
        let mut sys = System::single_material(
            config,
            Material {
                density_kg_m3: 2650.0,
                youngs_modulus_pa: 1e7,
                poisson_ratio: 0.3,
            },
            ContactLaw::hertz_mindlin(0.5, 0.5),
            &specs,
            walls,
        )
        .unwrap();
        sys.run(50);
        sys.snapshot()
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
        assert!(!s.list.partner.is_empty(), "the bed has listed pairs");
        round_trip(&s);
        round_trip(&s.config);
        round_trip(&s.particles);
        round_trip(&s.list);
        for w in &s.walls {
            round_trip(w);
        }
        assert_eq!(round_trip(&Wall::fixed(DVec3::X, DVec3::Y, 3)).len(), 51);
        for m in &s.particles.motion[..3] {
            round_trip(m);
        }
        let mut periodic = s.config.clone();
        periodic.length_z_m = Some(1e-2);
        round_trip(&periodic);
    }

    #[test]
    fn cut_or_damaged_input_is_a_typed_error() {
        let bytes = to_bytes(&snapshot());
        for cut in (0..bytes.len()).step_by(97).chain([bytes.len() - 1]) {
            let e = from_bytes::<SystemSnapshot>(&bytes[..cut]).unwrap_err();
            assert!(
                matches!(
                    e,
                    DecodeError::Truncated { .. } | DecodeError::Corrupt { .. }
                ),
                "cut {cut}: {e}"
            );
        }
        let e = from_bytes::<SystemSnapshot>(&bytes[..16]).unwrap_err();
        assert!(
            matches!(
                e,
                DecodeError::Truncated {
                    offset: 16,
                    needed: 1,
                    available: 0
                }
            ),
            "{e}"
        );
        // The z-length tag follows box x and y.
        let mut bad = bytes.clone();
        bad[16] = 5;
        let e = from_bytes::<SystemSnapshot>(&bad).unwrap_err();
        assert!(e.to_string().contains("unknown z-length tag 5"), "{e}");
    }
}
