//! Typed errors of the soil layer. Library code never panics on user input; it returns these.

use quicksand_dem::DemError;
use thiserror::Error;

/// Everything that can be wrong with a deposit, an excitation or a measurement request.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SoilError {
    /// A scalar parameter lies outside its documented range.
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// Field name, with its unit suffix.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// The valid range, in words.
        reason: &'static str,
    },
    /// A request is inconsistent (wrong lengths, empty tables, ...).
    #[error("invalid request: {0}")]
    InvalidRequest(String),
    /// A file could not be parsed; `line` is 1-based (0 when the problem is the whole file).
    #[error("{what}, line {line}: {message}")]
    Parse {
        /// The kind of file (`"deposit CSV"`, `"AT2 record"`, `"acceleration CSV"`).
        what: &'static str,
        /// 1-based line number.
        line: usize,
        /// What is wrong, with the offending text.
        message: String,
    },
    /// Random placement could not fit all grains into the generation box.
    #[error(
        "could not place grain {placed} of {requested} without overlap after {attempts} attempts; \
         enlarge the generation height or lower the number of grains"
    )]
    PlacementFailed {
        /// Grains placed so far.
        placed: usize,
        /// Grains requested.
        requested: usize,
        /// Attempts spent on the grain that failed.
        attempts: usize,
    },
    /// Settling did not meet its thresholds within the allowed simulated time.
    #[error(
        "deposit not settled after {time_s} s: kinetic energy ratio {kinetic_ratio:e} \
         (threshold {kinetic_threshold:e}), unbalanced force ratio {unbalanced_ratio:e} \
         (threshold {unbalanced_threshold:e})"
    )]
    NotSettled {
        /// Simulated settling time (s).
        time_s: f64,
        /// Final kinetic energy ratio (-).
        kinetic_ratio: f64,
        /// Its threshold (-).
        kinetic_threshold: f64,
        /// Final unbalanced force ratio (-).
        unbalanced_ratio: f64,
        /// Its threshold (-).
        unbalanced_threshold: f64,
    },
    /// The coupled model failed during a run (unstable fluid, a grain moving too fast, ...).
    #[error("{0}")]
    Model(String),
    /// The grain solver refused a set-up.
    #[error(transparent)]
    Grains(#[from] DemError),
}
