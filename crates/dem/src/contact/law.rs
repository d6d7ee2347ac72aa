//! The contact law of a pair of materials and its composer, which calls the sub-models in the
//! order normal, damping, tangential (LAMMPS' `GranularModel::calculate_forces`); the pair
//! loops then call the rolling sub-model with the composer's normal force and stiffness, since
//! it needs the spins and its own history, and one test of `law.rolling` there keeps the pair
//! loop as fast as before the split (docs/performance.md).

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::damping::{DampingModel, ResolvedDamping};
use super::normal::{NormalModel, ResolvedNormal};
use super::rolling::{ResolvedRolling, RollingModel};
use super::tangential::{ResolvedTangential, TangentialModel};
use crate::material::{effective_shear_modulus_pa, effective_youngs_modulus_pa, Material};
use crate::DemError;

/// The contact law of one pair of materials.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactLaw {
    /// Normal elasticity.
    pub normal: NormalModel,
    /// Normal dissipation.
    pub damping: DampingModel,
    /// Tangential friction.
    pub tangential: TangentialModel,
    /// Rolling resistance.
    pub rolling: RollingModel,
}

impl ContactLaw {
    /// Elastic frictionless linear spring of stiffness `stiffness_n_per_m`.
    pub fn linear_elastic(stiffness_n_per_m: f64) -> Self {
        Self {
            normal: NormalModel::LinearSpring { stiffness_n_per_m },
            damping: DampingModel::None,
            tangential: TangentialModel::Frictionless,
            rolling: RollingModel::None,
        }
    }

    /// Linear spring-dashpot of normal stiffness `stiffness_n_per_m` with damping from
    /// `restitution`, and a Cundall-Strack tangential spring of 2/7 of the normal stiffness
    /// capped by Coulomb friction `friction`. The ratio 2/7 makes the normal and tangential
    /// oscillation periods of a solid sphere equal (the usual choice for linear laws, e.g. in
    /// LAMMPS' granular benchmarks). No rolling resistance; set `rolling` to add it.
    pub fn linear_frictional(stiffness_n_per_m: f64, restitution: f64, friction: f64) -> Self {
        Self {
            normal: NormalModel::LinearSpring { stiffness_n_per_m },
            damping: DampingModel::LinearViscous { restitution },
            tangential: TangentialModel::LinearHistory {
                stiffness_t_per_m: 2.0 / 7.0 * stiffness_n_per_m,
                friction,
            },
            rolling: RollingModel::None,
        }
    }

    /// Hertz-Mindlin with Thornton (2013) damping for restitution `restitution` and Coulomb
    /// friction `friction`.
    pub fn hertz_mindlin(restitution: f64, friction: f64) -> Self {
        Self {
            normal: NormalModel::Hertz,
            damping: if restitution == 1.0 {
                DampingModel::None
            } else {
                DampingModel::HertzNonlinear { restitution }
            },
            tangential: TangentialModel::Mindlin { friction },
            rolling: RollingModel::None,
        }
    }

    /// Checks the documented ranges.
    pub fn validate(&self) -> Result<(), DemError> {
        self.normal.validate()?;
        self.damping.validate()?;
        self.tangential.validate()?;
        self.rolling.validate()
    }
}

/// Numbers of one material pair, resolved once so the force kernel does no lookups.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PairLaw {
    pub normal: ResolvedNormal,
    pub damping: ResolvedDamping,
    pub tangential: ResolvedTangential,
    pub rolling: Option<ResolvedRolling>,
}

impl PairLaw {
    pub(crate) fn resolve(law: &ContactLaw, a: &Material, b: &Material) -> Self {
        let e_star = effective_youngs_modulus_pa(a, b);
        let g_star = effective_shear_modulus_pa(a, b);
        Self {
            normal: law.normal.resolve(e_star),
            damping: law.damping.resolve(&law.normal),
            tangential: law.tangential.resolve(&law.normal, e_star, g_star),
            rolling: law.rolling.resolve(),
        }
    }

    /// Largest linear stiffness (N/m), 0 for Hertz.
    pub(crate) fn linear_stiffness_max(&self) -> f64 {
        let kn = self.normal.linear_stiffness();
        let kt = self.tangential.linear_stiffness();
        kn.max(kt)
    }
}

/// Result of one contact evaluation.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PairOutput {
    /// Total contact force on `i` (N).
    pub force_i: DVec3,
    /// Tangential part of it (N).
    pub tangential_i: DVec3,
    /// Normal force magnitude (N), >= 0 unless the law allows tension: the rolling model's
    /// cap.
    pub normal_force: f64,
    /// Tangent normal stiffness dF_n/d(delta) (N/m): the rolling model's stiffness.
    pub k_tangent: f64,
}

/// One contact: the normal elastic force, plus the dashpot and clamped at zero when the law
/// forbids tension, then the tangential force (history in `spring_m`, see
/// [`ResolvedTangential::response`]); the rolling moment ([`ResolvedRolling::response`]) is the
/// caller's, from the returned normal force and stiffness. `n` points from `i` to its partner, `overlap` (m) > 0,
/// `r_star` (m) and `m_star` (kg) are the effective radius and mass, `v_rel` (m/s) is the
/// velocity of the partner's contact point relative to `i`'s, `dt` (s) the history increment.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn pair_response(
    law: &PairLaw,
    dt: f64,
    n: DVec3,
    overlap: f64,
    r_star: f64,
    m_star: f64,
    v_rel: DVec3,
    spring_m: &mut DVec3,
) -> PairOutput {
    let el = law.normal.response(overlap, r_star);
    let k_tan = el.stiffness_n_per_m;
    let vn = v_rel.dot(n);
    let damped = law.damping.response(el.force_n, k_tan, m_star, vn);
    let f_n = damped.force_n;
    let (force_i, tangential_i) = match law.tangential.response(
        dt,
        n,
        v_rel,
        vn,
        k_tan,
        f_n,
        damped.dashpot_n_s_per_m,
        spring_m,
    ) {
        None => (-f_n * n, DVec3::ZERO),
        Some(f_t) => (f_t - f_n * n, f_t),
    };
    PairOutput {
        force_i,
        tangential_i,
        normal_force: f_n,
        k_tangent: k_tan,
    }
}
