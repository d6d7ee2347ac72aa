//! Input and output: the scenario file and its checks (`quicksand check`), VTK XML for ParaView (fluid fields and grains), CSV time
//! series, PNG plots of shaking runs and the run loop that writes them.

pub mod atomic;
pub mod check;
pub mod checkpoint;
pub mod cost;
pub mod coupled_scenario;
pub mod error;
pub mod grain_file;
pub mod plots;
pub mod run;
pub mod run_coupled;
pub mod run_shaking;
pub mod scenario;
pub mod schema;
pub mod series;
pub mod shaking_scenario;
pub mod vtk;
pub mod vtk_particles;

pub use error::IoError;
