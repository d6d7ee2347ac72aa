//! The base: the frame the grain velocities are expressed in and the base's own motion.

use serde::{Deserialize, Serialize};

/// The frame the grain velocities are expressed in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Frame {
    /// The base moves; velocities are laboratory ones.
    #[default]
    Laboratory,
    /// The base is at rest; velocities are relative to it (base-frame inertial loads).
    Base,
}

/// The base's laboratory motion along x at a record time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct BaseState {
    /// Acceleration (m/s^2).
    pub acceleration_m_s2: f64,
    /// Velocity (m/s).
    pub velocity_m_s: f64,
    /// Displacement (m).
    pub displacement_m: f64,
}

impl BaseState {
    /// From an (acceleration, velocity, displacement) triple such as
    /// [`crate::excitation::Excitation::state`].
    pub fn from_tuple(s: (f64, f64, f64)) -> Self {
        Self {
            acceleration_m_s2: s.0,
            velocity_m_s: s.1,
            displacement_m: s.2,
        }
    }
}
