//! Exact snapshot of a coupled model between coupled steps.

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
