//! Poromechanics of the saturated skeleton: the laboratory tests that tie the coupled model to
//! soil mechanics between the drag tests and the shaking runs (issue 21; docs/soil.md,
//! "Poromechanics").
//!
//! - [`saturated`]: a consolidated specimen (gravity off, uniform stress, under a smooth DEM
//!   platen) saturated with the resolved pore fluid, in a closed box or with a drained top;
//! - [`skempton`]: Skempton's B in undrained one-dimensional loading.

pub mod saturated;
pub mod skempton;

pub use saturated::{PoreFluidSpec, PoreFluidTop, SaturatedSpecimen};
pub use skempton::{
    drained_loading, skempton_b, undrained_loading, DrainedLoading, LoadingRecord, PlatenStep,
    UndrainedLoading,
};
