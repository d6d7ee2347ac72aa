//! The simulation driver: the only crate that knows the order of operations within a step.
//!
//! [`FluidModel`] drives the pore fluid alone; [`CoupledModel`] the fluid and the grains coupled
//! by momentum exchange or partially saturated cells ([`CouplingMethod`]; its module documentation
//! gives the order of a coupled step); [`CoupledSlab`] one rank's part of a coupled model whose
//! lattice is cut into slabs (docs/parallel.md). Quantities
//! leaving this crate are in SI units.

pub mod bench;
mod coupled;
mod coupled_slab;
mod coupling_method;
mod fluid;

pub use coupled::{
    CoupledError, CoupledModel, CoupledSettings, CoupledSnapshot, StepTimes,
    FLUID_STEPS_PER_COUPLING,
};
pub use coupled_slab::CoupledSlab;
pub use coupling_method::{Coupler, CouplingMethod};
pub use fluid::{fluid_summary, FluidModel, FluidSnapshot, FluidSummary, SimError};
