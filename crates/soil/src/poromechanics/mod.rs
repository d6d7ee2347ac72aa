//! Poromechanics of the saturated skeleton: the laboratory tests that tie the coupled model to
//! soil mechanics between the drag tests and the shaking runs (issue 21; docs/soil.md,
//! "Poromechanics").
//!
//! - [`saturated`]: a consolidated specimen (gravity off, uniform stress, under a smooth DEM
//!   platen) saturated with the resolved pore fluid, in a closed box or with a drained top;
//! - [`skempton`]: Skempton's B in undrained one-dimensional loading;
//! - [`darcy`]: a constant-head permeameter on the same grains, held fixed;
//! - [`terzaghi`]: one-dimensional consolidation under a step surcharge, drained at the top.

pub mod darcy;
pub mod saturated;
pub mod skempton;
pub mod terzaghi;

pub use darcy::{darcy_permeability, Darcy, DarcySpec};
pub use terzaghi::{
    consolidation_coefficient_m2_s, consolidation_test, drained_surcharge, terzaghi_degree,
    terzaghi_pressure_ratio, terzaghi_superposed, terzaghi_superposed_mean, terzaghi_t50,
    terzaghi_time_factor, Consolidation, ConsolidationRecord, ConsolidationSpec,
};

pub use saturated::{PoreFluidBase, PoreFluidSpec, PoreFluidTop, SaturatedSpecimen};
pub use skempton::{
    drained_loading, skempton_b, undrained_loading, DrainedLoading, LoadingRecord, PlatenStep,
    UndrainedLoading,
};
