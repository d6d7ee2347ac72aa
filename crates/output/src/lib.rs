//! Writers of results, and nothing else: files written atomically ([`atomic`]), CSV time series
//! cut back on resume ([`series`]), VTK XML for ParaView (the fluid image, grains, contacts and
//! `.pvd` series, [`vtk`]), PNG plots of a shaking run's layer records ([`plots`]) and of a
//! sweep's CSR-N_L curve ([`sweep_plot`]), and the checkpoint container ([`checkpoint`]: magic,
//! versions, checksum, atomic rename; each model encodes its own state). Which file is written
//! when is the run's business (`quicksand-run`).

pub mod atomic;
pub mod checkpoint;
pub mod error;
pub mod plots;
pub mod series;
pub mod sweep_plot;
pub mod vtk;

pub use error::OutputError;
