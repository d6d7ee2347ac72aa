//! The error of a verification case that could not produce its measurement. Lower-level errors
//! are kept as sources; each variant's message is the text the case's failure record prints.

use quicksand_dem::DemError;
use quicksand_lbm::LbmError;
use quicksand_sim::CoupledError;
use quicksand_soil::SoilError;
use thiserror::Error;

/// Why a verification case's run failed before it could be compared with its reference.
#[derive(Debug, Error)]
pub enum ValidationError {
    /// The fluid lattice refused its set-up.
    #[error(transparent)]
    Fluid(#[from] LbmError),
    /// The grain solver refused its set-up.
    #[error(transparent)]
    Grains(#[from] DemError),
    /// The coupled model refused its set-up or failed during a step.
    #[error(transparent)]
    Coupled(#[from] CoupledError),
    /// The soil crate (deposit preparation, contact stiffness) failed.
    #[error(transparent)]
    Soil(#[from] SoilError),
    /// The thread pool a determinism run asked for could not be built.
    #[error("cannot build the thread pool: {0}")]
    ThreadPool(#[from] rayon::ThreadPoolBuildError),
    /// The case's own check failed (no steady state, a non-finite result, ...).
    #[error("{0}")]
    Case(String),
}
