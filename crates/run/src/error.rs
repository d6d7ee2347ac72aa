//! Errors of a run. Lower-level errors are kept as sources, so that `{e:#}`-style reporters and
//! `std::error::Error::source` walk the chain; each variant's message is the one line the CLI
//! prints.

use std::path::PathBuf;

use quicksand_output::checkpoint::CheckpointError;
use quicksand_output::OutputError;
use quicksand_scenario::ScenarioError;
use thiserror::Error;

/// What can go wrong running a scenario.
#[derive(Debug, Error)]
pub enum RunError {
    /// The scenario could not be read, checked or assembled.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A result file could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A checkpoint could not be written, read or used.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// A file of the run folder could not be read or removed.
    #[error("{action} {path}: {source}")]
    File {
        /// What was attempted.
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The resolved scenario could not be written as TOML.
    #[error("{origin}: {source}")]
    Resolve {
        /// The scenario file.
        origin: String,
        /// The serialiser's error.
        source: toml::ser::Error,
    },
    /// A fluid step failed (the stability guard stopped it).
    #[error("{origin}: {source}")]
    Fluid {
        /// The scenario file.
        origin: String,
        /// The fluid model's error.
        source: quicksand_sim::SimError,
    },
    /// A decomposed run could not be set up or its ranks could not communicate.
    #[error("{origin}: {source}")]
    Parallel {
        /// The scenario file.
        origin: String,
        /// The decomposition's error.
        source: quicksand_parallel::ParallelError,
    },
    /// Another rank of a decomposed run failed; this rank stopped with it.
    #[error("rank {rank}: {message}")]
    OnRank {
        /// The lowest rank that failed.
        rank: usize,
        /// Its error, as it printed it.
        message: String,
    },
    /// A coupled step failed.
    #[error("{origin}: at fluid step {step}: {source}")]
    Coupled {
        /// The scenario file.
        origin: String,
        /// Fluid steps done before the failing coupled step.
        step: u64,
        /// The coupled model's error (boxed: it is large).
        source: Box<quicksand_sim::CoupledError>,
    },
    /// The soil job (deposition, shaking, layer records) failed.
    #[error("{origin}: {context}{source}")]
    Soil {
        /// The scenario file, or the file being read or written.
        origin: String,
        /// What was being done, as a prefix of the message ("deposit: ", "" when none).
        context: String,
        /// The soil crate's error (boxed: it is large).
        source: Box<quicksand_soil::SoilError>,
    },
    /// A run of a sweep failed; the run's error is the source.
    #[error("sweep run {folder}: {source}")]
    SweepRun {
        /// The run's folder in the sweep's output folder.
        folder: String,
        /// What went wrong in the run.
        source: Box<RunError>,
    },
    /// `--resume` of a sweep whose file gives other runs than the ones in the folder.
    #[error(
        "cannot resume the sweep: {origin} gives other runs than {} saved in its folder (resume \
         without a file to continue the saved sweep, or run the new one into another folder)",
        .saved.display()
    )]
    SweepMismatch {
        /// The sweep file given.
        origin: String,
        /// The sweep file saved in the output folder.
        saved: PathBuf,
    },
    /// A run kind that has no checkpoints was asked to resume.
    #[error(
        "{origin}: {what} cannot be resumed (it writes no checkpoints); start it again in a new \
         folder"
    )]
    NotResumable {
        /// The scenario file.
        origin: String,
        /// The run kind, in words.
        what: &'static str,
    },
    /// A run without checkpoints was asked to stop (SIGINT, SIGTERM) and stopped after writing
    /// its records so far.
    #[error(
        "{origin}: stopped {when}; the records so far are in {}; this run kind cannot be \
         resumed",
        .folder.display()
    )]
    Stopped {
        /// The scenario file.
        origin: String,
        /// Where, in words.
        when: String,
        /// The output folder.
        folder: PathBuf,
    },
    /// A sweep was asked to stop (SIGINT, SIGTERM) during a run that writes no checkpoints (an
    /// element test): that run starts again from its beginning when the sweep is resumed.
    #[error(
        "sweep stopped in {run} {when}; that run writes no checkpoints and starts again from its \
         beginning: continue the sweep with `quicksand run --resume {}`",
        .folder.display()
    )]
    SweepStopped {
        /// The folder of the stopped run in the sweep's folder.
        run: String,
        /// Where, in words.
        when: String,
        /// The sweep's output folder.
        folder: PathBuf,
    },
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
}

impl RunError {
    /// A soil error met while running `origin`, its message prefixed by `context`.
    pub(crate) fn soil(
        origin: impl Into<String>,
        context: impl Into<String>,
    ) -> impl FnOnce(quicksand_soil::SoilError) -> Self {
        let (origin, context) = (origin.into(), context.into());
        move |source| RunError::Soil {
            origin,
            context,
            source: Box::new(source),
        }
    }
}
