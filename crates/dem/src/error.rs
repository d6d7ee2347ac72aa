//! Typed errors of the grain solver. Library code never panics on user input; it returns these.

use std::sync::Arc;

use thiserror::Error;

/// Everything that can be wrong with a DEM set-up or a request to it.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DemError {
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
    /// The time step exceeds the chosen safety fraction of the critical time step.
    #[error(
        "time step {time_step_s:e} s exceeds the allowed {limit_s:e} s \
         (safety fraction {safety} of the critical step {critical_s:e} s, {criterion})"
    )]
    TimeStepTooLarge {
        /// Requested step (s).
        time_step_s: f64,
        /// Largest accepted step (s) = `safety * critical_s`.
        limit_s: f64,
        /// Critical step (s) of the stiffest contact and the smallest grain.
        critical_s: f64,
        /// The safety fraction in force.
        safety: f64,
        /// Which estimate set the critical step (linear spring or Rayleigh time).
        criterion: &'static str,
    },
    /// A particle refers to a material that was not declared.
    #[error("material id {material} out of range (only {count} materials declared)")]
    UnknownMaterial {
        /// Offending material id.
        material: usize,
        /// Number of declared materials.
        count: usize,
    },
    /// No contact law was given for a pair of materials that can meet.
    #[error("no contact law for material pair ({a}, {b})")]
    MissingContactLaw {
        /// First material id.
        a: usize,
        /// Second material id.
        b: usize,
    },
    /// The periodic box is too small for the largest grain plus the skin (minimum image would
    /// become ambiguous, or a periodic z would have fewer than three cell layers).
    #[error("periodic box {length_m} m along {axis} is smaller than {cells} times the interaction range {range_m} m")]
    BoxTooSmall {
        /// `"x"`, `"y"` or `"z"`.
        axis: &'static str,
        /// Box length (m).
        length_m: f64,
        /// Largest centre distance at which two grains are listed (m).
        range_m: f64,
        /// Required number of interaction ranges along the axis (2 for x and y, 3 for a
        /// periodic z).
        cells: usize,
    },
    /// Array lengths of a particle set disagree.
    #[error("particle array `{name}` has length {len}, expected {expected}")]
    LengthMismatch {
        /// Field name.
        name: &'static str,
        /// Its length.
        len: usize,
        /// Number of particles.
        expected: usize,
    },
    /// A position, velocity or other state value is not finite.
    #[error("non-finite value in `{name}` of particle {index}")]
    NonFinite {
        /// Field name.
        name: &'static str,
        /// Particle index.
        index: usize,
    },
    /// A request to a measurement or benchmark is inconsistent.
    #[error("invalid request: {0}")]
    InvalidRequest(String),
    /// The thread pool of a benchmark could not be built.
    #[error("thread pool of {threads} threads could not be built")]
    ThreadPool {
        /// Requested number of threads, >= 1.
        threads: usize,
        /// Rayon's reason.
        #[source]
        source: ThreadPoolError,
    },
}

/// Why rayon could not build a thread pool, shared so that [`DemError`] stays `Clone`; two are
/// equal when they are the same failure.
#[derive(Debug, Clone, Error)]
#[error(transparent)]
pub struct ThreadPoolError(Arc<rayon::ThreadPoolBuildError>);

impl PartialEq for ThreadPoolError {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

impl From<rayon::ThreadPoolBuildError> for ThreadPoolError {
    fn from(e: rayon::ThreadPoolBuildError) -> Self {
        Self(Arc::new(e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thread_pool_failure_keeps_rayon_reason_as_source() {
        // Touching the global pool initialises it, so building it again must fail.
        rayon::current_num_threads();
        let e = rayon::ThreadPoolBuilder::new().build_global().unwrap_err();
        let reason = e.to_string();
        let err = DemError::ThreadPool {
            threads: 2,
            source: e.into(),
        };
        let source = std::error::Error::source(&err).expect("source kept");
        assert_eq!(source.to_string(), reason);
        assert!(!err.to_string().contains(&reason));
        assert_eq!(err.clone(), err);
    }
}
