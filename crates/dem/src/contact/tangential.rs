//! Tangential friction: the Cundall-Strack spring on the accumulated tangential displacement,
//! its dashpot and the Coulomb limit (LAMMPS' `gran_sub_mod_tangential`).

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::normal::NormalModel;
use super::{non_negative, positive, rotate_into_plane};
use crate::DemError;

/// Tangential (friction) model. Both spring models use the Cundall-Strack history: the
/// tangential spring displacement is carried from step to step, rotated into the current
/// tangent plane (keeping its length), incremented by v_t dt and truncated at the Coulomb limit. The
/// tangential dashpot uses the same damping ratio as the normal one (Thornton 2015 and Yade use
/// beta_t = beta_n) and acts only while the contact sticks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum TangentialModel {
    /// No tangential force.
    Frictionless,
    /// Linear tangential spring k_t with Coulomb limit mu F_n.
    LinearHistory {
        /// Tangential stiffness (N/m), > 0. A common choice is 2/7 k_n (equal normal and
        /// tangential oscillation periods, Schaefer, Dippel & Wolf 1996).
        stiffness_t_per_m: f64,
        /// Coulomb friction coefficient (-), >= 0.
        friction: f64,
    },
    /// Mindlin no-slip spring k_t = 8 G* sqrt(R* delta) with Coulomb limit mu F_n (Di Renzo & Di
    /// Maio 2004 "no-slip" variant, as in LIGGGHTS/Yade Hertz-Mindlin).
    Mindlin {
        /// Coulomb friction coefficient (-), >= 0.
        friction: f64,
    },
}

impl TangentialModel {
    /// Checks the documented ranges.
    pub(crate) fn validate(&self) -> Result<(), DemError> {
        match *self {
            TangentialModel::Frictionless => {}
            TangentialModel::LinearHistory {
                stiffness_t_per_m,
                friction,
            } => {
                positive("stiffness_t_per_m", stiffness_t_per_m)?;
                non_negative("friction", friction)?;
            }
            TangentialModel::Mindlin { friction } => non_negative("friction", friction)?,
        }
        Ok(())
    }

    /// The numbers of this model next to the normal model `normal`, for a pair of effective
    /// Young's modulus `e_star` (Pa) and effective shear modulus `g_star` (Pa).
    pub(crate) fn resolve(
        &self,
        normal: &NormalModel,
        e_star: f64,
        g_star: f64,
    ) -> ResolvedTangential {
        match *self {
            TangentialModel::Frictionless => ResolvedTangential::Frictionless,
            TangentialModel::LinearHistory {
                stiffness_t_per_m,
                friction,
            } => {
                let k_n = match *normal {
                    NormalModel::LinearSpring { stiffness_n_per_m } => stiffness_n_per_m,
                    NormalModel::Hertz => stiffness_t_per_m,
                };
                ResolvedTangential::Linear {
                    k_t: stiffness_t_per_m,
                    mu: friction,
                    kt_over_kn_sqrt: (stiffness_t_per_m / k_n).sqrt(),
                }
            }
            TangentialModel::Mindlin { friction } => ResolvedTangential::Mindlin {
                kt_over_kn: 4.0 * g_star / e_star,
                mu: friction,
                kt_over_kn_sqrt: (4.0 * g_star / e_star).sqrt(),
            },
        }
    }
}

/// [`TangentialModel`] of one material pair, resolved once so the force kernel does no lookups.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum ResolvedTangential {
    Frictionless,
    /// `kt_over_kn_sqrt` = sqrt(k_t / k_n) scales the normal dashpot to the tangential one.
    Linear {
        k_t: f64,
        mu: f64,
        kt_over_kn_sqrt: f64,
    },
    /// `kt_over_kn` = 8 G* / (2 E*) = 4 G* / E*: Mindlin's tangential stiffness over the Hertz
    /// tangent normal stiffness.
    Mindlin {
        kt_over_kn: f64,
        mu: f64,
        kt_over_kn_sqrt: f64,
    },
}

impl ResolvedTangential {
    /// Tangential stiffness k_t (N/m) next to the tangent normal stiffness `k_tan` (N/m); 0 when
    /// frictionless.
    pub(crate) fn stiffness(&self, k_tan: f64) -> f64 {
        match *self {
            ResolvedTangential::Frictionless => 0.0,
            ResolvedTangential::Linear { k_t, .. } => k_t,
            ResolvedTangential::Mindlin { kt_over_kn, .. } => kt_over_kn * k_tan,
        }
    }

    /// Linear tangential stiffness k_t (N/m), 0 for the other models.
    pub(crate) fn linear_stiffness(&self) -> f64 {
        match *self {
            ResolvedTangential::Linear { k_t, .. } => k_t,
            _ => 0.0,
        }
    }

    /// Tangential force on `i` (N), `None` when frictionless (the history is then left alone).
    /// The history is the tangential displacement xi (m) in `spring_m`: rotated into the current
    /// tangent plane keeping its length, incremented by v_t dt, with elastic force k_t xi on `i`
    /// (k_t the current stiffness: the total-displacement form of LAMMPS/LIGGGHTS). When
    /// k_t |xi| exceeds mu F_n the contact slides: xi is truncated to the Coulomb limit and the
    /// tangential dashpot is inactive (as in Yade's Mindlin law), so a sliding contact transmits
    /// exactly mu F_n; otherwise the dashpot c_t v_t is added (the sum again capped at mu F_n),
    /// c_t being the normal dashpot `c_n` (N s/m) times sqrt(k_t / k_n). `n` points from `i` to
    /// its partner, `v_rel` (m/s) is the velocity of the partner's contact point relative to
    /// `i`'s and `vn` its normal component, `k_tan` (N/m) the tangent normal stiffness, `f_n`
    /// (N) the normal force, `dt` (s) the history increment.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn response(
        &self,
        dt: f64,
        n: DVec3,
        v_rel: DVec3,
        vn: f64,
        k_tan: f64,
        f_n: f64,
        c_n: f64,
        spring_m: &mut DVec3,
    ) -> Option<DVec3> {
        let (k_t, mu, kt_ratio) = match *self {
            ResolvedTangential::Frictionless => return None,
            ResolvedTangential::Linear {
                k_t,
                mu,
                kt_over_kn_sqrt,
            } => (k_t, mu, kt_over_kn_sqrt),
            ResolvedTangential::Mindlin {
                kt_over_kn,
                mu,
                kt_over_kn_sqrt,
            } => (kt_over_kn * k_tan, mu, kt_over_kn_sqrt),
        };
        let c_t = c_n * kt_ratio;
        let v_t = v_rel - vn * n;
        let mut s = rotate_into_plane(*spring_m, n);
        s += dt * v_t;
        let limit = mu * f_n.max(0.0);
        let el2 = s.length_squared() * k_t * k_t;
        let f_t = if el2 > limit * limit {
            s *= limit / el2.sqrt();
            s * k_t
        } else {
            let f = k_t * s + c_t * v_t;
            let f2 = f.length_squared();
            if f2 > limit * limit {
                f * (limit / f2.sqrt())
            } else {
                f
            }
        };
        *spring_m = s;
        Some(f_t)
    }
}
