//! Errors of input and output.

use std::path::PathBuf;

use thiserror::Error;

/// What can go wrong reading a scenario or writing results.
#[derive(Debug, Error)]
pub enum IoError {
    /// A file could not be read or written.
    #[error("{action} {path}: {source}")]
    File {
        /// What was attempted ("cannot read", "cannot write", ...).
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The scenario text is not valid TOML or does not match the schema.
    #[error("{path}: {message}")]
    Scenario {
        /// The scenario file (or `<embedded default>`).
        path: String,
        /// What is wrong, with line and key where known.
        message: String,
    },
    /// A value is out of range.
    #[error("{path}: {key} = {value}: {allowed}")]
    Value {
        /// The scenario file.
        path: String,
        /// The key.
        key: String,
        /// The value as written.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// `quicksand check` found problems; every one is listed.
    #[error("{path}: not runnable, {} found:{}", plural(problems.len()), list(problems))]
    Invalid {
        /// The scenario file.
        path: String,
        /// Every problem, located.
        problems: Vec<crate::check::Finding>,
    },
    /// A checkpoint could not be written, read or used.
    #[error(transparent)]
    Checkpoint(#[from] crate::checkpoint::CheckpointError),
    /// The run was asked to stop (SIGINT, SIGTERM) and stopped after writing a checkpoint.
    #[error(
        "run interrupted {when}; checkpoint written to {}: continue with \
         `quicksand run --resume {}`",
        .checkpoint.display(),
        .folder.display()
    )]
    Interrupted {
        /// Fluid steps taken (0 while the deposit is being prepared).
        step: u64,
        /// Where, in words ("after step 120", "during deposition, 0.035 s settled").
        when: String,
        /// The checkpoint written.
        checkpoint: PathBuf,
        /// The output folder.
        folder: PathBuf,
    },
    /// A plot could not be drawn or encoded (or there was nothing to plot).
    #[error("cannot draw plot {}: {message}", .path.display())]
    Plot {
        /// The file, or the output folder when no plot could be started.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A VTK file could not be encoded.
    #[error("cannot encode VTK file {path}: {message}")]
    Vtk {
        /// The file.
        path: PathBuf,
        /// The encoder's message.
        message: String,
    },
}

fn plural(n: usize) -> String {
    if n == 1 {
        "1 problem".into()
    } else {
        format!("{n} problems")
    }
}

fn list(problems: &[crate::check::Finding]) -> String {
    problems.iter().map(|p| format!("\n  {p}")).collect()
}
