//! How a run is started, watched and stopped: resuming, the stop flag a signal handler sets,
//! progress callbacks and the wall-clock checkpoint timer.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// Progress callback: (steps done, steps total), called after every step.
pub type Progress<'a> = &'a mut dyn FnMut(u64, u64);

/// Wall-clock checkpoint timer (`run.checkpoint_every_minutes`).
pub struct WallClock {
    every_s: f64,
    last: Instant,
}

impl WallClock {
    /// A timer firing every `minutes` (never for 0 or less).
    pub fn new(minutes: f64) -> Self {
        Self {
            every_s: 60.0 * minutes,
            last: Instant::now(),
        }
    }

    /// Whether a checkpoint is due now; restarts the interval when it is.
    pub fn due(&mut self) -> bool {
        if self.every_s > 0.0 && self.last.elapsed().as_secs_f64() >= self.every_s {
            self.last = Instant::now();
            return true;
        }
        false
    }
}

/// How far a deposition's settling is, reported after every settling interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settling {
    /// Simulated settling time so far (s).
    pub settled_s: f64,
    /// DEM steps so far.
    pub dem_steps: u64,
    /// Kinetic energy ratio now and its threshold (-), see `SettleCriteria`.
    pub kinetic_energy_ratio: [f64; 2],
    /// Unbalanced-force ratio now and its threshold (-).
    pub unbalanced_force_ratio: [f64; 2],
}

/// How a run starts and when it stops early.
#[derive(Clone, Copy, Default)]
pub struct RunControl<'a> {
    /// Continue from the newest checkpoint in the output folder (its scenario must be this
    /// one) instead of starting anew: the time series is cut back to the checkpoint's step and
    /// the run goes on, so that its files end as those of an uninterrupted run.
    pub resume: bool,
    /// When this becomes `true` (set by a SIGINT or SIGTERM handler), the run writes a
    /// checkpoint after the current step and returns [`crate::RunError::Interrupted`].
    pub stop: Option<&'a AtomicBool>,
    /// Told the state of a deposition after each settling interval (a progress display).
    pub settling: Option<&'a dyn Fn(&Settling)>,
}

impl std::fmt::Debug for RunControl<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunControl")
            .field("resume", &self.resume)
            .field("stop", &self.stop)
            .field("settling", &self.settling.map(|_| "Fn(&Settling)"))
            .finish()
    }
}
