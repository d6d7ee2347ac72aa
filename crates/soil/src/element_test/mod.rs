//! Laboratory element tests on a DEM cell (issue 22): the constant-volume cyclic simple shear
//! test of liquefaction resistance.
//!
//! - [`cell`]: the specimen, a laterally periodic cell of grains between a rough base and a
//!   rough top platen, consolidated by a servo-controlled platen to a target vertical stress;
//! - [`cyclic_simple_shear`]: the stress-controlled cyclic shear at constant volume (Dyvik et
//!   al. 1987) and its records;
//! - [`undrained`]: the undrained test with the resolved pore fluid (closed lattice box, total
//!   vertical stress held, pore pressure from the lattice);
//! - [`liquefaction`]: the counts of cycles to liquefaction by the pore-pressure and by the
//!   strain criterion, the Seed, Martin & Lysmer (1976) pore-pressure curve, the summary.

pub mod cell;
pub mod cyclic_simple_shear;
pub mod liquefaction;
pub mod undrained;

pub use cell::{element_system, CellSpec, Consolidated, ShearCell};
pub use cyclic_simple_shear::{
    cyclic_simple_shear, invariants, CyclicSimpleShear, CyclicSimpleShearSpec,
    CyclicSimpleShearTest, Drainage, ShearSample, StopReason,
};
pub use liquefaction::{
    first_crossing, half_cycle_pore_pressure, seed_pore_pressure_ratio, CyclicSimpleShearSummary,
};
pub use undrained::{UndrainedFluid, UndrainedNumbers, MIN_SKEMPTON_B};
