//! Typed errors of the soil layer. Library code never panics on user input; it returns these.

use quicksand_dem::DemError;
use quicksand_sim::CoupledError;
use thiserror::Error;

/// Everything that can be wrong with a deposit, an excitation or a measurement request.
#[derive(Debug, Error)]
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
    /// A file could not be read or written; `line` is 1-based.
    #[error("{what}, line {line}: I/O error: {source}")]
    Io {
        /// The kind of file, as for [`SoilError::Parse`].
        what: &'static str,
        /// 1-based line number.
        line: usize,
        /// The reader's or writer's error.
        #[source]
        source: std::io::Error,
    },
    /// A file parsed, but the record it holds is refused; `line` is 1-based (0 when the problem
    /// is the whole file).
    #[error("{what}, line {line}: {source}")]
    InvalidRecord {
        /// The kind of file, as for [`SoilError::Parse`].
        what: &'static str,
        /// 1-based line number.
        line: usize,
        /// Why the record is refused.
        #[source]
        source: Box<SoilError>,
    },
    /// An output (e.g. a layer history) could not be written.
    #[error("invalid request: writing {what}: {source}")]
    Write {
        /// What was being written (`"history"`).
        what: &'static str,
        /// The writer's error.
        #[source]
        source: std::io::Error,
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
    /// The servo-controlled consolidation of an element test did not reach its target within
    /// the allowed simulated time.
    #[error(
        "specimen not consolidated after {time_s} s: platen stress {stress_pa} Pa (target \
         {target_pa} Pa), unbalanced force ratio {unbalanced_ratio:e} (threshold \
         {unbalanced_threshold:e}); raise the consolidation time or the servo rate"
    )]
    NotConsolidated {
        /// Simulated consolidation time (s).
        time_s: f64,
        /// Platen stress reached (Pa).
        stress_pa: f64,
        /// Target stress (Pa).
        target_pa: f64,
        /// Final unbalanced-force ratio (-).
        unbalanced_ratio: f64,
        /// Its threshold (-).
        unbalanced_threshold: f64,
    },
    /// The coupled model failed during a run (unstable fluid, a grain moving too fast, ...).
    #[error("at fluid step {step}: {source}")]
    Model {
        /// The lattice's step count when the coupled step began.
        step: u64,
        /// The coupled model's error.
        #[source]
        source: CoupledError,
    },
    /// The grain solver refused a set-up.
    #[error(transparent)]
    Grains(#[from] DemError),
}

/// One scalar parameter's range check: (name with its unit suffix, value, whether it is in
/// range, the range in words).
pub(crate) type RangeCheck = (&'static str, f64, bool, &'static str);

/// The first failed check of `checks` as [`SoilError::InvalidParameter`].
pub(crate) fn check_ranges(checks: &[RangeCheck]) -> Result<(), SoilError> {
    match checks.iter().find(|c| !c.2) {
        Some(&(name, value, _, reason)) => Err(SoilError::InvalidParameter {
            name,
            value,
            reason,
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error as _;

    /// The errors that wrap a lower-level one print as the messages they replaced did, and
    /// give that error as their source.
    #[test]
    fn wrapped_errors_keep_their_text_and_their_source() {
        let io = || std::io::Error::new(std::io::ErrorKind::InvalidData, "bad bytes");
        let e = SoilError::Io {
            what: "deposit CSV",
            line: 3,
            source: io(),
        };
        assert_eq!(e.to_string(), "deposit CSV, line 3: I/O error: bad bytes");
        assert_eq!(e.source().unwrap().to_string(), "bad bytes");
        let e = SoilError::InvalidRecord {
            what: "AT2 record",
            line: 0,
            source: Box::new(SoilError::InvalidRequest("no samples".into())),
        };
        assert_eq!(
            e.to_string(),
            "AT2 record, line 0: invalid request: no samples"
        );
        assert_eq!(
            e.source().unwrap().to_string(),
            "invalid request: no samples"
        );
        let e = SoilError::Write {
            what: "history",
            source: io(),
        };
        assert_eq!(e.to_string(), "invalid request: writing history: bad bytes");
        assert!(e.source().is_some());
    }
}
