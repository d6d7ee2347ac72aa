//! Contact laws, split LAMMPS-style (the GRANULAR package's `gran_sub_mod_*`) into four
//! independent sub-models, one file each: normal elasticity ([`normal`]), normal damping
//! ([`damping`]), tangential friction ([`tangential`]) and rolling resistance ([`rolling`]).
//! Each file holds its enum of parameters, tagged for serde by `model`, and its response
//! computation, a function of the pair's resolved numbers returning its force or moment;
//! nothing shares scratch state. The per-contact state (tangential spring, rolling moment)
//! lives apart from the parameters, aligned with the neighbour list ([`crate::NeighbourList`])
//! and the system's wall contacts (MercuryDPM-style separation of species parameters from
//! interaction history). [`law`] composes the four into the [`ContactLaw`] of a material pair
//! and evaluates them in order.

use glam::DVec3;

use crate::DemError;

pub mod damping;
pub mod law;
pub mod normal;
pub mod rolling;
pub mod tangential;

pub use damping::{
    hertz_damping_ratio, linear_damping_ratio, linear_from_restitution_duration, DampingModel,
    LinearParameters,
};
pub use law::ContactLaw;
pub use normal::NormalModel;
pub use rolling::RollingModel;
pub use tangential::TangentialModel;

pub(crate) use law::{pair_response, PairLaw};

/// `Ok` for finite `v` > 0, else the range error of parameter `name`.
fn positive(name: &'static str, v: f64) -> Result<(), DemError> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(DemError::InvalidParameter {
            name,
            value: v,
            reason: "must be finite and > 0",
        })
    }
}

/// `Ok` for finite `v` >= 0, else the range error of parameter `name`.
fn non_negative(name: &'static str, v: f64) -> Result<(), DemError> {
    if v >= 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(DemError::InvalidParameter {
            name,
            value: v,
            reason: "must be finite and >= 0",
        })
    }
}

/// `Ok` for a restitution coefficient in (0, 1], else its range error.
fn restitution_in_range(v: f64) -> Result<(), DemError> {
    if v > 0.0 && v <= 1.0 {
        Ok(())
    } else {
        Err(DemError::InvalidParameter {
            name: "restitution",
            value: v,
            reason: "must lie in (0, 1]",
        })
    }
}

/// Rotates a history vector into the plane normal to `n` keeping its length: projection, then
/// rescaling by |old| / |projected|. When the out-of-plane part is below 1e-5 of the length
/// (a rotation of less than 1e-5 rad since the last step), the rescaling differs from 1 by less
/// than 5e-11 and is skipped (a division and a square root off the kernel's critical path).
#[inline(always)]
fn rotate_into_plane(old: DVec3, n: DVec3) -> DVec3 {
    let a = old.dot(n);
    let s = old - a * n;
    let old2 = old.length_squared();
    if a * a > 1e-10 * old2 {
        let p2 = s.length_squared();
        if p2 > 0.0 {
            return s * (old2 / p2).sqrt();
        }
    }
    s
}
