//! Rolling resistance: the elastic-plastic moment that opposes the relative rolling of two
//! bodies in contact (LAMMPS' `gran_sub_mod_rolling`).

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::{non_negative, rotate_into_plane};
use crate::DemError;

/// Rolling-resistance model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum RollingModel {
    /// Free rolling.
    None,
    /// Elastic-plastic spring-dashpot ("type C" of Ai, Chen, Rotter & Ooi 2011, Powder Technol.
    /// 206:269, eqs. 15-20): rolling spring k_r = 2.25 k_n mu_r^2 R*^2 acting on the relative
    /// rotation, moment limited to mu_r R* F_n, viscous part 2 eta_r sqrt(I_r k_r) active only
    /// below the limit.
    ElasticPlastic {
        /// Rolling friction coefficient mu_r (-), >= 0 (sands: 0.05-0.3).
        rolling_friction: f64,
        /// Rolling damping ratio eta_r (-), >= 0; Ai et al. (2011) use 0.3.
        damping_ratio: f64,
    },
}

impl RollingModel {
    /// Checks the documented ranges.
    pub(crate) fn validate(&self) -> Result<(), DemError> {
        if let RollingModel::ElasticPlastic {
            rolling_friction,
            damping_ratio,
        } = *self
        {
            non_negative("rolling_friction", rolling_friction)?;
            non_negative("damping_ratio", damping_ratio)?;
        }
        Ok(())
    }

    /// The numbers of this model, `None` for free rolling.
    pub(crate) fn resolve(&self) -> Option<ResolvedRolling> {
        match *self {
            RollingModel::None => None,
            RollingModel::ElasticPlastic {
                rolling_friction,
                damping_ratio,
            } => Some(ResolvedRolling {
                mu_r: rolling_friction,
                eta_r: damping_ratio,
            }),
        }
    }
}

/// [`RollingModel::ElasticPlastic`] of one material pair, resolved once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ResolvedRolling {
    pub mu_r: f64,
    pub eta_r: f64,
}

impl ResolvedRolling {
    /// Rolling resistance, elastic-plastic spring-dashpot (Ai et al. 2011, type C): the spring
    /// moment `m` on `i` (N m) is rotated into the tangent plane, loaded by -k_r w_r dt with the
    /// relative rolling velocity w_r = (w_i - w_j) projected on the tangent plane, and capped at
    /// mu_r R* F_n; the viscous part -2 eta_r sqrt(I_r k_r) w_r acts only below the cap. Returns
    /// the moment on `i`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn response(
        &self,
        dt: f64,
        n: DVec3,
        k_n: f64,
        r_star: f64,
        f_n: f64,
        w_rel: DVec3,
        inv_ir: f64,
        m: &mut DVec3,
    ) -> DVec3 {
        let k_r = 2.25 * k_n * self.mu_r * self.mu_r * r_star * r_star;
        let wr = w_rel - w_rel.dot(n) * n;
        let mut s = rotate_into_plane(*m, n);
        s -= k_r * dt * wr;
        let limit = self.mu_r * r_star * f_n.max(0.0);
        let s2 = s.length_squared();
        if s2 > limit * limit {
            if s2 > 0.0 {
                s *= limit / s2.sqrt();
            }
            *m = s;
            s
        } else {
            *m = s;
            let c_r = if inv_ir > 0.0 {
                2.0 * self.eta_r * (k_r / inv_ir).sqrt()
            } else {
                0.0
            };
            s - c_r * wr
        }
    }
}
