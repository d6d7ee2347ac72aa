//! Errors of writing results.

use std::path::PathBuf;

use thiserror::Error;

/// What can go wrong writing a result file or a checkpoint.
#[derive(Debug, Error)]
pub enum OutputError {
    /// A file could not be read or written.
    #[error("{action} {path}: {source}")]
    File {
        /// What was attempted ("cannot write", "cannot create folder", ...).
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A plot could not be drawn or encoded (or there was nothing to plot).
    #[error("cannot draw plot {}: {message}", .path.display())]
    Plot {
        /// The file, or the output folder when no plot could be started.
        path: PathBuf,
        /// What is missing.
        message: String,
    },
    /// A plot could not be drawn.
    #[error("cannot draw plot {}: {source}", .path.display())]
    Draw {
        /// The file.
        path: PathBuf,
        /// The plotting library's error.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A plot could not be encoded as PNG.
    #[error("cannot draw plot {}: {source}", .path.display())]
    Png {
        /// The file.
        path: PathBuf,
        /// The encoder's error.
        source: png::EncodingError,
    },
    /// A VTK file could not be encoded.
    #[error("cannot encode VTK file {path}: {source}")]
    Vtk {
        /// The file.
        path: PathBuf,
        /// The encoder's error.
        source: vtkio::Error,
    },
}
