//! A shaking run of a saturated column as a sequence of phases on a coupled model: rest
//! (relaxation to hydrostatic equilibrium after saturation), shaking, and dissipation after the
//! shaking, all in the frame of the base (`crate::scaling`, `../shared/reference/scaling.md`).
//!
//! [`ShakingJob::step`] sets the base-frame inertial loads for the coming coupled step from the
//! excitation at the step's midpoint (the midpoint rule keeps the impulse of a sine exact to
//! second order in the step), advances the model one coupled step and records the layers when
//! due. The first record is taken at the start of the shaking: it is the reference of the
//! excess pore pressure, of sigma'_v0 and of the strains. The driver that owns the model (the
//! io crate's run loop) writes the files.

use glam::DVec3;
use quicksand_sim::FLUID_STEPS_PER_COUPLING;
use serde::{Deserialize, Serialize};

use crate::excitation::PreparedExcitation;
use crate::layers::{BaseState, Frame, LayerRecorder, Layers};
use crate::shaken_model::ShakenModel;
use crate::SoilError;

/// The phase of a shaking run at a fluid step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// At rest after saturation: acoustic transients and the initial drainage die out.
    Rest,
    /// Under base shaking.
    Shaking,
    /// After the shaking: excess pore pressure dissipates.
    Dissipation,
}

impl Phase {
    /// Lower-case name, as in logs.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Rest => "rest",
            Phase::Shaking => "shaking",
            Phase::Dissipation => "dissipation",
        }
    }
}

/// Lengths of the phases in fluid steps, each a whole number of coupled steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Schedule {
    /// Rest before the shaking (fluid steps).
    pub rest_steps: u64,
    /// Shaking (fluid steps).
    pub shaking_steps: u64,
    /// After the shaking (fluid steps).
    pub dissipation_steps: u64,
}

impl Schedule {
    /// The schedule for phase durations in seconds at fluid step `dt_s`, each rounded up to
    /// whole coupled steps (the shaking to at least one).
    pub fn from_durations(
        dt_s: f64,
        rest_s: f64,
        shaking_s: f64,
        dissipation_s: f64,
    ) -> Result<Self, SoilError> {
        let steps = |name: &'static str, t: f64| -> Result<u64, SoilError> {
            if !(t >= 0.0 && t.is_finite()) {
                return Err(SoilError::InvalidParameter {
                    name,
                    value: t,
                    reason: "must be finite and >= 0",
                });
            }
            let pairs = (t / (FLUID_STEPS_PER_COUPLING as f64 * dt_s) - 1e-9)
                .ceil()
                .max(0.0);
            Ok(pairs as u64 * FLUID_STEPS_PER_COUPLING)
        };
        Ok(Self {
            rest_steps: steps("rest_s", rest_s)?,
            shaking_steps: steps("shaking duration", shaking_s)?.max(FLUID_STEPS_PER_COUPLING),
            dissipation_steps: steps("dissipation_s", dissipation_s)?,
        })
    }

    /// All fluid steps.
    pub fn total_steps(&self) -> u64 {
        self.rest_steps + self.shaking_steps + self.dissipation_steps
    }

    /// The phase of the coupled step that starts at fluid step `step`.
    pub fn phase_at(&self, step: u64) -> Phase {
        if step < self.rest_steps {
            Phase::Rest
        } else if step < self.rest_steps + self.shaking_steps {
            Phase::Shaking
        } else {
            Phase::Dissipation
        }
    }
}

/// The shaking run's state besides the model: excitation, schedule and the layer recorder.
#[derive(Debug, Clone)]
pub struct ShakingJob {
    excitation: PreparedExcitation,
    schedule: Schedule,
    recorder: LayerRecorder,
    record_every_steps: u64,
    dt_s: f64,
}

impl ShakingJob {
    /// A job on `layers`, recording every `record_every_steps` fluid steps (>= 1) from the
    /// start of the shaking; `dt_s` is the fluid step (s).
    pub fn new(
        excitation: PreparedExcitation,
        schedule: Schedule,
        layers: Layers,
        record_every_steps: u64,
        dt_s: f64,
    ) -> Result<Self, SoilError> {
        if record_every_steps == 0 {
            return Err(SoilError::InvalidParameter {
                name: "record_every_steps",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        if !(dt_s > 0.0 && dt_s.is_finite()) {
            return Err(SoilError::InvalidParameter {
                name: "dt_s",
                value: dt_s,
                reason: "must be finite and > 0",
            });
        }
        Ok(Self {
            excitation,
            schedule,
            recorder: LayerRecorder::new(layers, Frame::Base),
            record_every_steps,
            dt_s,
        })
    }

    /// The schedule.
    pub fn schedule(&self) -> &Schedule {
        &self.schedule
    }

    /// The recorder (records from the start of the shaking on).
    pub fn recorder(&self) -> &LayerRecorder {
        &self.recorder
    }

    /// Replaces the recorder, e.g. by one restored from a checkpoint.
    pub fn set_recorder(&mut self, recorder: LayerRecorder) {
        self.recorder = recorder;
    }

    /// Time of the shaking start on the model's clock (s).
    pub fn shaking_start_s(&self) -> f64 {
        self.schedule.rest_steps as f64 * self.dt_s
    }

    /// The base's laboratory motion at model time `t_s`: at rest before the shaking, the
    /// excitation during it, and the excitation's final state after it (a sine of whole cycles
    /// with whole ramps ends at rest; a baseline-corrected record ends with zero velocity).
    pub fn base_state(&self, t_s: f64) -> BaseState {
        let t = (t_s - self.shaking_start_s()).min(self.excitation.excitation().duration_s());
        if t <= 0.0 {
            return BaseState::default();
        }
        let mut s = BaseState::from_tuple(self.excitation.state(t));
        if t_s - self.shaking_start_s() > self.excitation.excitation().duration_s() {
            s.acceleration_m_s2 = 0.0;
        }
        s
    }

    /// Whether a record falls on fluid step `step`: the shaking start, every
    /// `record_every_steps` after it (the first coupled step at or after each multiple) and the
    /// last step.
    pub fn record_due(&self, step: u64) -> bool {
        let start = self.schedule.rest_steps;
        if step < start {
            return false;
        }
        if step == start || step == self.schedule.total_steps() {
            return true;
        }
        let (k, e) = (step - start, self.record_every_steps);
        k / e > (k - FLUID_STEPS_PER_COUPLING) / e
    }

    /// Takes the record at the model's current step if one is due (the first one at the
    /// shaking start, before any shaking step). Returns whether it recorded.
    pub fn record_if_due<M: ShakenModel + ?Sized>(&mut self, model: &M) -> Result<bool, SoilError> {
        let step = model.fluid_steps();
        if !self.record_due(step) || self.recorded_at(model.time_s()) {
            return Ok(false);
        }
        let base = self.base_state(model.time_s());
        let states = model.measure(self.recorder.layers())?;
        self.recorder
            .record(model.time_s(), model.grains(), states, base)?;
        Ok(true)
    }

    fn recorded_at(&self, t_s: f64) -> bool {
        self.recorder
            .samples()
            .last()
            .is_some_and(|s| s.time_s >= t_s)
    }

    /// One coupled step: base-frame loads from the excitation at the step's midpoint, the
    /// model's step, and the record if one is due. Errors of the model come back as
    /// [`SoilError::Model`].
    pub fn step<M: ShakenModel + ?Sized>(&mut self, model: &mut M) -> Result<Phase, SoilError> {
        self.record_if_due(model)?;
        let step = model.fluid_steps();
        let phase = self.schedule.phase_at(step);
        let mid = model.time_s() + 0.5 * FLUID_STEPS_PER_COUPLING as f64 * self.dt_s;
        let a = match phase {
            Phase::Shaking => self.base_state(mid).acceleration_m_s2,
            _ => 0.0,
        };
        model.set_base_acceleration_m_s2(DVec3::new(a, 0.0, 0.0));
        model
            .step()
            .map_err(|source| SoilError::Model { step, source })?;
        self.record_if_due(model)?;
        Ok(phase)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::excitation::Excitation;

    #[test]
    fn schedule_rounds_to_coupled_steps_and_names_phases() {
        let s = Schedule::from_durations(1e-3, 0.0101, 0.02, 0.0).unwrap();
        assert_eq!(s.rest_steps, 12);
        assert_eq!(s.shaking_steps, 20);
        assert_eq!(s.total_steps(), 32);
        assert_eq!(s.phase_at(0), Phase::Rest);
        assert_eq!(s.phase_at(12), Phase::Shaking);
        assert_eq!(s.phase_at(32), Phase::Dissipation);
        assert!(Schedule::from_durations(1e-3, -1.0, 0.02, 0.0).is_err());
    }

    #[test]
    fn base_is_at_rest_outside_the_shaking_and_follows_it_inside() {
        let e = Excitation::sine(0.1, 10.0, 2.0, 0.0, 0.0).unwrap();
        let sched = Schedule::from_durations(1e-3, 0.1, 0.2, 0.1).unwrap();
        let layers = Layers::new(0.0, 1.0, 0.5).unwrap();
        let job = ShakingJob::new(e.prepared().unwrap(), sched, layers, 10, 1e-3).unwrap();
        assert_eq!(job.base_state(0.05), BaseState::default());
        let inside = job.base_state(0.1 + 0.025);
        let expected = e.state(0.025);
        assert_eq!(inside.acceleration_m_s2, expected.0);
        let after = job.base_state(0.35);
        assert_eq!(after.acceleration_m_s2, 0.0);
        assert!(after.velocity_m_s.abs() < 1e-12);
        assert!(job.record_due(100) && !job.record_due(98) && job.record_due(110));
        assert!(!job.record_due(112) && job.record_due(400));
    }
}
