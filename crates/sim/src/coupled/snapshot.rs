//! Exact snapshot of a coupled model between coupled steps, and its checkpoint encoding
//! (`docs/checkpoints.md`), which composes those of its parts.

use std::io::{self, Read, Write};

use quicksand_codec::{DecodeError, Decoder, Encoder, Snapshot};
use quicksand_coupling::{ExchangeSnapshot, HydroLoad};
use quicksand_dem::{DemError, SystemSnapshot};
use quicksand_lbm::LatticeSnapshot;

use super::{CoupledError, CoupledModel};

/// Everything a [`CoupledModel`] carries from one coupled step to the next. Its settings and
/// the lattice placement come from the scenario; restore into a model built from it.
#[derive(Debug, Clone, PartialEq)]
pub struct CoupledSnapshot {
    /// The fluid (lattice units).
    pub lattice: LatticeSnapshot<f64>,
    /// The grains (SI), with the held fluid loads as their external loads.
    pub grains: SystemSnapshot,
    /// The coupling state (lattice units).
    pub coupling: ExchangeSnapshot,
    /// DEM sub-steps per coupled step.
    pub sub_steps: u64,
    /// Hydrodynamic load of the last coupled step on each grain, by id (SI: N, N m).
    pub loads: Vec<HydroLoad>,
    /// Total fluid mass at construction (lattice units), the reference of the mass change.
    pub initial_mass: f64,
}

impl CoupledModel {
    /// Copies out the complete state.
    pub fn snapshot(&self) -> CoupledSnapshot {
        CoupledSnapshot {
            lattice: self.lattice.snapshot(),
            grains: self.grains.snapshot(),
            coupling: self.mex.snapshot(),
            sub_steps: self.sub_steps as u64,
            loads: self.loads.clone(),
            initial_mass: self.initial_mass,
        }
    }

    /// Replaces the state by `snap`, taken from a model built from the same scenario. On error
    /// the model is unchanged.
    pub fn restore(&mut self, snap: &CoupledSnapshot) -> Result<(), CoupledError> {
        let n = self.grains.particles().len();
        let refuse = |what: &str| {
            CoupledError::Grains(DemError::InvalidRequest(format!(
                "coupled snapshot does not fit this model: {what}"
            )))
        };
        let c = &snap.coupling;
        match self.mex.method() {
            crate::CouplingMethod::MomentumExchange => {
                if c.cover.is_empty() && c.motion.is_empty() {
                    return Err(refuse("a snapshot of partially saturated cells"));
                }
                if c.motion.len() != n || c.impulse.len() > n {
                    return Err(refuse("numbers of grains differ"));
                }
                if c.cover.len() != self.lattice.dims().cells() {
                    return Err(refuse("cover map of another lattice"));
                }
            }
            crate::CouplingMethod::PartiallySaturatedCells => {
                if !(c.cover.is_empty() && c.motion.is_empty() && c.impulse.is_empty()) {
                    return Err(refuse("a snapshot of the momentum exchange"));
                }
            }
        }
        if !(snap.loads.is_empty() || snap.loads.len() == n) {
            return Err(refuse("numbers of grains differ"));
        }
        if snap.sub_steps == 0 || snap.sub_steps > u32::MAX as u64 {
            return Err(refuse("sub-steps per coupled step out of range"));
        }
        if snap.lattice.body_motion.len() > n {
            return Err(refuse("more moving bodies than grains"));
        }
        let backup = self.grains.snapshot();
        self.grains.restore(&snap.grains)?;
        if let Err(e) = self.lattice.restore(&snap.lattice) {
            self.grains
                .restore(&backup)
                .expect("the system's own snapshot fits it");
            return Err(CoupledError::Fluid(e.into()));
        }
        self.mex
            .restore(&snap.coupling)
            .expect("the coupling state was checked to fit the method and the lattice");
        self.sub_steps = snap.sub_steps as usize;
        self.loads.clone_from(&snap.loads);
        self.initial_mass = snap.initial_mass;
        Ok(())
    }
}

/// Lattice, system, exchange, sub-steps (u64), loads, initial mass (f64).
impl Snapshot for CoupledSnapshot {
    fn encode<W: Write>(&self, e: &mut Encoder<W>) -> io::Result<()> {
        self.lattice.encode(e)?;
        self.grains.encode(e)?;
        self.coupling.encode(e)?;
        e.u64(self.sub_steps)?;
        e.items(&self.loads)?;
        e.f64(self.initial_mass)
    }

    fn decode<R: Read>(d: &mut Decoder<R>) -> Result<Self, DecodeError> {
        Ok(CoupledSnapshot {
            lattice: LatticeSnapshot::decode(d)?,
            grains: SystemSnapshot::decode(d)?,
            coupling: ExchangeSnapshot::decode(d)?,
            sub_steps: d.u64()?,
            loads: d.items("hydrodynamic loads")?,
            initial_mass: d.f64()?,
        })
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec3;
    use quicksand_codec::{from_bytes, to_bytes};
    use quicksand_dem::{ContactLaw, DemConfig, Material, ParticleSpec, System};
    use quicksand_lbm::{Collision, Dims, FaceBoundary, LatticeConfig, LatticeD3Q15};
    use quicksand_units::LatticeUnits;

    use super::*;
    use crate::{CoupledSettings, FluidModel, FluidSnapshot};

    const DX: f64 = 1e-4;

    fn units() -> LatticeUnits {
        LatticeUnits {
            dx_m: DX,
            dt_s: 0.1 * DX * DX / 1e-6,
            density_kg_m3: 1000.0,
        }
    }

    fn lattice() -> LatticeD3Q15 {
        let mut lat = LatticeD3Q15::new(&LatticeConfig {
            dims: Dims {
                nx: 16,
                ny: 16,
                nz: 16,
            },
            faces: [FaceBoundary::Periodic; 6],
            collision: Collision::default(),
            tau: 0.8,
        })
        .unwrap();
        lat.fill_equilibrium(|_| (1.0, [0.004, 0.0, 0.001]));
        lat
    }

    /// One grain of radius 2.5 cells in a periodic 16^3 box, after two coupled steps.
    fn coupled() -> CoupledSnapshot {
        let mut cfg = DemConfig::new(16.0 * DX, 16.0 * DX, 4e-6, 0.1 * DX);
        cfg.length_z_m = Some(16.0 * DX);
        cfg.gravity_m_s2 = DVec3::new(0.0, 0.0, -0.05);
        let grain = ParticleSpec::at_rest(2.5 * DX, 0, DVec3::splat(8.3 * DX));
        let sys = System::single_material(
            cfg,
            Material {
                density_kg_m3: 2650.0,
                youngs_modulus_pa: 1e7,
                poisson_ratio: 0.3,
            },
            ContactLaw::hertz_mindlin(0.5, 0.5),
            &[grain],
            Vec::new(),
        )
        .unwrap();
        let mut m = CoupledModel::new(
            lattice(),
            units(),
            DVec3::ZERO,
            sys,
            CoupledSettings::default(),
        )
        .unwrap();
        m.step().unwrap();
        m.step().unwrap();
        m.snapshot()
    }

    #[test]
    fn coupled_and_fluid_snapshots_round_trip_bit_for_bit() {
        let s = coupled();
        assert!(s.coupling.cover.contains(&0), "the grain covers nodes");
        let bytes = to_bytes(&s);
        assert_eq!(from_bytes::<CoupledSnapshot>(&bytes).unwrap(), s);
        // The parts, in order, and nothing else.
        let parts = to_bytes(&s.lattice).len()
            + to_bytes(&s.grains).len()
            + to_bytes(&s.coupling).len()
            + 8
            + 8
            + 48 * s.loads.len()
            + 8;
        assert_eq!(bytes.len(), parts);
        let mut f = FluidModel::new(lattice(), units(), 1, 0.3);
        f.step().unwrap();
        let fs = f.snapshot();
        let bytes = to_bytes(&fs);
        assert_eq!(bytes.len(), to_bytes(&fs.lattice).len() + 8);
        assert_eq!(from_bytes::<FluidSnapshot>(&bytes).unwrap(), fs);
    }

    #[test]
    fn a_cut_snapshot_is_a_typed_error() {
        let bytes = to_bytes(&coupled());
        for cut in (0..bytes.len()).step_by(1013).chain([bytes.len() - 1]) {
            let e = from_bytes::<CoupledSnapshot>(&bytes[..cut]).unwrap_err();
            assert!(
                matches!(
                    e,
                    DecodeError::Truncated { .. } | DecodeError::Corrupt { .. }
                ),
                "cut {cut}: {e}"
            );
        }
    }
}
