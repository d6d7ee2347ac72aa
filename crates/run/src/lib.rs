//! The application layer: a scenario run from start to end, writing its results. The fluid run
//! ([`fluid`]), the coupled run ([`coupled`]) with the soil job's deposition ([`deposition`])
//! and shaking ([`shaking`]) halves, each resumable from its checkpoints ([`checkpoints`]) and
//! controlled as [`control`] says, the fluid and the coupled run also on several ranks ([`fluid_ranks`], [`coupled_ranks`]); and the DEM-only element tests ([`element_test`]). What a
//! run writes while it steps is a list of [`reporters`], one per output, each with its own
//! interval. [`job`] picks the run of a scenario's kind; [`sweep`] runs every combination of a
//! `[sweep]` and combines their results.
//!
//! The scenario is read, checked and assembled by `quicksand-scenario`; files are written by
//! `quicksand-output`; the order of operations inside a step is `quicksand-sim`'s.

pub mod bench;
pub mod checkpoints;
pub mod control;
pub mod coupled;
pub mod coupled_ranks;
pub mod deposition;
pub mod element_test;
pub mod error;
pub mod fluid;
pub mod fluid_ranks;
pub mod job;
pub mod reporters;
pub mod shaking;
pub mod sweep;

pub use control::{Progress, RunControl, Settling};
pub use error::RunError;
