//! The scenario file and everything known about a scenario before it runs: its sections (plain
//! data read by serde, unknown keys refused), the schema that documents and checks them, the
//! checks of `quicksand check` (every problem at once, located), the derived quantities and the
//! cost model, and the assembly of the fluid, coupled and soil models from a scenario.
//!
//! Dependencies point one way: `sections` <- `scenario` <- `assemble`, `schema` <- `check`,
//! `cost` <- `check`. Nothing here runs a simulation or writes a result file.

pub mod assemble;
pub mod check;
pub mod cost;
pub mod error;
pub mod grain_file;
pub mod scenario;
pub mod schema;
pub mod sections;
pub mod sweep;

pub use error::ScenarioError;
pub use scenario::{Scenario, DEFAULT_SCENARIO, FLUID_EXAMPLE};
