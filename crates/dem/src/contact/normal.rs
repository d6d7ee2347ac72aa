//! Normal elasticity: the spring that pushes two overlapping bodies apart (LAMMPS'
//! `gran_sub_mod_normal`).

use serde::{Deserialize, Serialize};

use super::positive;
use crate::DemError;

/// Normal elastic force model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum NormalModel {
    /// Linear spring F_n = k_n delta (Cundall & Strack 1979).
    LinearSpring {
        /// Normal stiffness (N/m), > 0. See
        /// [`linear_from_restitution_duration`](super::damping::linear_from_restitution_duration).
        stiffness_n_per_m: f64,
    },
    /// Hertz F_n = (4/3) E* sqrt(R*) delta^(3/2), E* from the two [`Material`](crate::Material)s.
    Hertz,
}

impl NormalModel {
    /// Checks the documented ranges.
    pub(crate) fn validate(&self) -> Result<(), DemError> {
        if let NormalModel::LinearSpring { stiffness_n_per_m } = *self {
            positive("stiffness_n_per_m", stiffness_n_per_m)?;
        }
        Ok(())
    }

    /// The numbers of this model for a pair of effective Young's modulus `e_star` (Pa).
    pub(crate) fn resolve(&self, e_star: f64) -> ResolvedNormal {
        match *self {
            NormalModel::LinearSpring { stiffness_n_per_m } => ResolvedNormal::Linear {
                k_n: stiffness_n_per_m,
            },
            NormalModel::Hertz => ResolvedNormal::Hertz { e_star },
        }
    }
}

/// [`NormalModel`] of one material pair, resolved once so the force kernel does no lookups.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum ResolvedNormal {
    Linear { k_n: f64 },
    Hertz { e_star: f64 },
}

/// Elastic normal force of one contact.
#[derive(Debug, Clone, Copy)]
pub(crate) struct NormalResponse {
    /// Elastic normal force magnitude (N), repulsive when > 0.
    pub force_n: f64,
    /// Tangent normal stiffness dF_n/d(delta) (N/m).
    pub stiffness_n_per_m: f64,
}

impl ResolvedNormal {
    /// Elastic force and tangent stiffness at overlap `overlap` (m) of a pair of effective
    /// radius `r_star` (m): k_n delta and k_n, or (2/3) k delta and k = 2 E* sqrt(R* delta).
    #[inline(always)]
    pub(crate) fn response(&self, overlap: f64, r_star: f64) -> NormalResponse {
        let (f_el, k_tan) = match *self {
            ResolvedNormal::Linear { k_n } => (k_n * overlap, k_n),
            ResolvedNormal::Hertz { e_star } => {
                let k = 2.0 * e_star * (r_star * overlap).sqrt();
                (2.0 / 3.0 * k * overlap, k)
            }
        };
        NormalResponse {
            force_n: f_el,
            stiffness_n_per_m: k_tan,
        }
    }

    /// Elastic energy (J) stored at overlap `d` (m) of a pair of effective radius `r_star` (m),
    /// (1/2) k_n delta^2 or (8/15) E* sqrt(R*) delta^(5/2), and the tangent stiffness (N/m) there.
    pub(crate) fn energy(&self, d: f64, r_star: f64) -> (f64, f64) {
        match *self {
            ResolvedNormal::Linear { k_n } => (0.5 * k_n * d * d, k_n),
            ResolvedNormal::Hertz { e_star } => (
                8.0 / 15.0 * e_star * r_star.sqrt() * d.powf(2.5),
                2.0 * e_star * (r_star * d).sqrt(),
            ),
        }
    }

    /// Linear stiffness k_n (N/m), 0 for Hertz.
    pub(crate) fn linear_stiffness(&self) -> f64 {
        match *self {
            ResolvedNormal::Linear { k_n } => k_n,
            ResolvedNormal::Hertz { .. } => 0.0,
        }
    }

    /// Whether the stiffness grows with the overlap (Hertz), so the Rayleigh time bounds the
    /// time step.
    pub(crate) fn is_hertz(&self) -> bool {
        matches!(self, ResolvedNormal::Hertz { .. })
    }
}
