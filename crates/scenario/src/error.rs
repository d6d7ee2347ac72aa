//! Errors of reading, checking and assembling a scenario.

use std::path::PathBuf;

use thiserror::Error;

/// What can go wrong reading a scenario or building a model from it.
#[derive(Debug, Error)]
pub enum ScenarioError {
    /// A file could not be read.
    #[error("{action} {path}: {source}")]
    File {
        /// What was attempted ("cannot read scenario", ...).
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
    /// The scenario text is not valid TOML or does not match the section types.
    #[error("{path}: {}", .source.to_string().trim_end())]
    Parse {
        /// The scenario file (or `<embedded default>`).
        path: String,
        /// The reader's error, with line, column and key (boxed: it is large).
        source: Box<toml::de::Error>,
    },
    /// A file the scenario names (a motion record) could not be opened.
    #[error("{path}: {context}: {source}")]
    Named {
        /// The file.
        path: String,
        /// Which key names it, in words.
        context: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The model a section builds refused its values; the model's error is the source.
    #[error("{path}: {context}{source}")]
    Model {
        /// The scenario file, or the file the values come from.
        path: String,
        /// The section or step, as a prefix of the message ("grains: ", "" when none).
        context: String,
        /// The model's error (boxed: the solver crates' errors are large).
        source: Box<ModelError>,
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
}

/// The error of a model built from a scenario, kept as the source of [`ScenarioError::Model`].
#[derive(Debug, Error)]
pub enum ModelError {
    /// The fluid lattice.
    #[error(transparent)]
    Lattice(#[from] quicksand_lbm::LbmError),
    /// The grains.
    #[error(transparent)]
    Grains(#[from] quicksand_dem::DemError),
    /// The coupled model.
    #[error(transparent)]
    Coupled(#[from] quicksand_sim::CoupledError),
    /// The soil crate (deposit, excitation, records, column numbers).
    #[error(transparent)]
    Soil(#[from] quicksand_soil::SoilError),
}

impl ScenarioError {
    /// The wrapper of a model error met while building from scenario `path`, its message
    /// prefixed by `context`.
    pub(crate) fn model<E: Into<ModelError>>(
        path: impl Into<String>,
        context: impl Into<String>,
    ) -> impl FnOnce(E) -> Self {
        let (path, context) = (path.into(), context.into());
        move |e| ScenarioError::Model {
            path,
            context,
            source: Box::new(e.into()),
        }
    }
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
