//! Normal damping: the dashpot in parallel with the normal spring, and the damping ratios that
//! give a target coefficient of restitution (LAMMPS' `gran_sub_mod_damping`).

use serde::{Deserialize, Serialize};

use super::normal::NormalModel;
use super::restitution_in_range;
use crate::DemError;

/// Normal dissipation model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum DampingModel {
    /// Elastic contact: no dissipation.
    None,
    /// Linear dashpot F_d = 2 zeta sqrt(m* k_n) d(delta)/dt with zeta = -ln e / sqrt(pi^2 + ln^2 e),
    /// exact for the linear spring when the contact may pull during restitution (no clamp of the
    /// total normal force), which this model does so that the closed form of the reference README
    /// holds. Intended for [`NormalModel::LinearSpring`].
    LinearViscous {
        /// Target normal coefficient of restitution e (-), in (0, 1].
        restitution: f64,
    },
    /// Nonlinear (Tsuji-type) dashpot for Hertz: F_d = 2 beta sqrt(m* k) d(delta)/dt with the
    /// tangent stiffness k = 2 E* sqrt(R* delta), the total normal force clamped at zero (no
    /// attraction) and beta(e) from Thornton, Cummins & Cleary (2013), eqs. B6-B7, the fit that
    /// makes the rebound restitution equal e for exactly this no-tension model.
    HertzNonlinear {
        /// Target normal coefficient of restitution e (-), in (0, 1].
        restitution: f64,
    },
}

impl DampingModel {
    /// Checks the documented ranges.
    pub(crate) fn validate(&self) -> Result<(), DemError> {
        match *self {
            DampingModel::None => Ok(()),
            DampingModel::LinearViscous { restitution: e }
            | DampingModel::HertzNonlinear { restitution: e } => restitution_in_range(e),
        }
    }

    /// The numbers of this model next to the normal model `normal`: an elastic Hertz contact
    /// does not pull either.
    pub(crate) fn resolve(&self, normal: &NormalModel) -> ResolvedDamping {
        let (damping_ratio, no_tension) = match *self {
            DampingModel::None => (0.0, matches!(normal, NormalModel::Hertz)),
            DampingModel::LinearViscous { restitution } => {
                (linear_damping_ratio(restitution), false)
            }
            DampingModel::HertzNonlinear { restitution } => {
                (hertz_damping_ratio(restitution), true)
            }
        };
        ResolvedDamping {
            damping_ratio,
            no_tension,
        }
    }
}

/// [`DampingModel`] of one material pair, resolved once so the force kernel does no lookups.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ResolvedDamping {
    /// Damping ratio (zeta or beta), 0 for elastic.
    pub damping_ratio: f64,
    /// Clamp the total normal force at zero (no attraction).
    pub no_tension: bool,
}

/// Damped normal force of one contact.
#[derive(Debug, Clone, Copy)]
pub(crate) struct DampingResponse {
    /// Total normal force magnitude (N), >= 0 unless the law allows tension.
    pub force_n: f64,
    /// Normal dashpot coefficient c_n = 2 zeta sqrt(m* k) (N s/m), which the tangential
    /// dashpot scales.
    pub dashpot_n_s_per_m: f64,
}

impl ResolvedDamping {
    /// Adds the dashpot -c_n v_n to the elastic normal force `f_el` (N) of tangent stiffness
    /// `k_tan` (N/m) for a pair of effective mass `m_star` (kg) approaching at `vn` (m/s, the
    /// normal component of the partner's velocity relative to `i`'s), then clamps the total at
    /// zero when the law forbids tension.
    #[inline(always)]
    pub(crate) fn response(&self, f_el: f64, k_tan: f64, m_star: f64, vn: f64) -> DampingResponse {
        let zeta = self.damping_ratio;
        let sqrt_mk = if zeta > 0.0 {
            (m_star * k_tan).sqrt()
        } else {
            0.0
        };
        let c_n = 2.0 * zeta * sqrt_mk;
        let mut f_n = f_el - c_n * vn;
        if self.no_tension && f_n < 0.0 {
            f_n = 0.0;
        }
        DampingResponse {
            force_n: f_n,
            dashpot_n_s_per_m: c_n,
        }
    }
}

/// Damping ratio zeta = -ln e / sqrt(pi^2 + ln^2 e) of a linear spring-dashpot with restitution e
/// (tension allowed); inverse of e = exp(-zeta pi / sqrt(1 - zeta^2)).
pub fn linear_damping_ratio(restitution: f64) -> f64 {
    if restitution >= 1.0 {
        return 0.0;
    }
    let l = restitution.ln();
    -l / (std::f64::consts::PI * std::f64::consts::PI + l * l).sqrt()
}

/// Damping ratio beta(e) of the Hertz nonlinear dashpot without tension: Thornton, Cummins &
/// Cleary (2013), Powder Technol. 233:30, eqs. B6-B7 (coefficients h1..h10 of their table 2).
/// Valid for e in (0, 1]; e is clamped below at 0.001 as in the source fit.
pub fn hertz_damping_ratio(restitution: f64) -> f64 {
    if restitution >= 1.0 {
        return 0.0;
    }
    let e = restitution.max(0.001);
    const H: [f64; 10] = [
        -6.918798, -16.41105, 146.8049, -796.4559, 2928.711, -7206.864, 11494.29, -11342.18,
        6276.757, -1489.915,
    ];
    let mut poly = 0.0;
    for h in H.iter().rev() {
        poly = e * (h + poly);
    }
    let alpha = poly;
    (1.0 / (1.0 - (1.0 + e) * (1.0 + e) * alpha.exp()) - 1.0).sqrt()
}

/// Linear spring-dashpot parameters from measurable quantities.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LinearParameters {
    /// Normal stiffness k_n (N/m).
    pub stiffness_n_per_m: f64,
    /// Damping ratio zeta (-).
    pub damping_ratio: f64,
    /// Dashpot coefficient c = 2 zeta sqrt(m* k_n) (N s/m).
    pub dashpot_n_s_per_m: f64,
}

/// Converts a target restitution e and contact duration t_c (s) of a pair of effective mass
/// `effective_mass_kg` into k_n and damping: t_c = pi / (w0 sqrt(1 - zeta^2)), w0 = sqrt(k / m*),
/// so k = m* (pi^2 + ln^2 e) / t_c^2 (reference README, linear spring-dashpot).
pub fn linear_from_restitution_duration(
    restitution: f64,
    contact_duration_s: f64,
    effective_mass_kg: f64,
) -> Result<LinearParameters, DemError> {
    if !(restitution > 0.0 && restitution <= 1.0) {
        return Err(DemError::InvalidParameter {
            name: "restitution",
            value: restitution,
            reason: "must lie in (0, 1]",
        });
    }
    for (name, v) in [
        ("contact_duration_s", contact_duration_s),
        ("effective_mass_kg", effective_mass_kg),
    ] {
        if !(v > 0.0 && v.is_finite()) {
            return Err(DemError::InvalidParameter {
                name,
                value: v,
                reason: "must be finite and > 0",
            });
        }
    }
    let l = restitution.ln();
    let k = effective_mass_kg * (std::f64::consts::PI.powi(2) + l * l)
        / (contact_duration_s * contact_duration_s);
    let zeta = linear_damping_ratio(restitution);
    Ok(LinearParameters {
        stiffness_n_per_m: k,
        damping_ratio: zeta,
        dashpot_n_s_per_m: 2.0 * zeta * (effective_mass_kg * k).sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_conversion_round_trip() {
        let p = linear_from_restitution_duration(0.5, 1e-4, 2e-3).unwrap();
        let w0 = (p.stiffness_n_per_m / 2e-3).sqrt();
        let tc = std::f64::consts::PI / (w0 * (1.0 - p.damping_ratio.powi(2)).sqrt());
        assert!((tc / 1e-4 - 1.0).abs() < 1e-12);
        let e = (-p.damping_ratio * std::f64::consts::PI / (1.0 - p.damping_ratio.powi(2)).sqrt())
            .exp();
        assert!((e - 0.5).abs() < 1e-12);
    }

    #[test]
    fn rejects_bad_restitution() {
        assert!(linear_from_restitution_duration(1.5, 1e-4, 1.0).is_err());
        assert!(linear_from_restitution_duration(0.5, -1.0, 1.0).is_err());
    }

    #[test]
    fn thornton_beta_is_zero_for_elastic_and_grows_with_dissipation() {
        assert_eq!(hertz_damping_ratio(1.0), 0.0);
        assert!(hertz_damping_ratio(0.2) > hertz_damping_ratio(0.8));
    }
}
