//! Settling: the criteria of a deposit at rest (kinetic energy and unbalanced-force ratios),
//! the check interval, and settling a grain system until the criteria hold.

use quicksand_dem::measure::total_kinetic_energy_j;
use quicksand_dem::{Motion, System};
use serde::{Deserialize, Serialize};

use crate::SoilError;

/// When a settling run counts as at rest.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SettleCriteria {
    /// Largest kinetic energy ratio (-): total kinetic energy of the grains over sum m |g| d50,
    /// the energy every grain gains falling one median diameter. Default 1e-6: the rms grain
    /// speed is then about 0.14 % of the speed after a one-diameter fall.
    pub kinetic_energy_ratio: f64,
    /// Largest unbalanced-force ratio (-): mean norm of the net force (contacts, weight and
    /// external loads) on the free grains over the mean contact force norm (the measure of
    /// Yade's `unbalancedForce`; Smilauer et al. 2021, Yade documentation). Default 0.01, the
    /// customary quasi-static threshold.
    pub unbalanced_force_ratio: f64,
    /// Give up after this much simulated time (s), > 0. Default 5 s.
    pub max_time_s: f64,
    /// Test the criteria every this much simulated time (s), > 0. Default 0.005 s.
    pub check_interval_s: f64,
}

impl Default for SettleCriteria {
    fn default() -> Self {
        Self {
            kinetic_energy_ratio: 1e-6,
            unbalanced_force_ratio: 0.01,
            max_time_s: 5.0,
            check_interval_s: 0.005,
        }
    }
}

/// The state reached by [`settle`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SettleReport {
    /// Simulated settling time (s).
    pub time_s: f64,
    /// DEM steps taken.
    pub steps: u64,
    /// Final kinetic energy ratio (-), see [`SettleCriteria::kinetic_energy_ratio`].
    pub kinetic_energy_ratio: f64,
    /// Final unbalanced-force ratio (-), see [`SettleCriteria::unbalanced_force_ratio`].
    pub unbalanced_force_ratio: f64,
}

/// Settles a grain system at its configured gravity until the criteria hold; `d50_m` scales the
/// kinetic energy ratio. The system's own local damping is used.
pub fn settle(
    sys: &mut System,
    criteria: &SettleCriteria,
    d50_m: f64,
) -> Result<SettleReport, SoilError> {
    if !(d50_m > 0.0 && d50_m.is_finite()) {
        return Err(SoilError::InvalidParameter {
            name: "d50_m",
            value: d50_m,
            reason: "must be finite and > 0",
        });
    }
    let (t0, s0) = (sys.time_s(), sys.steps());
    loop {
        if let Interval::Settled(r) = settle_interval(sys, criteria, d50_m, t0, s0)? {
            return Ok(r);
        }
    }
}

/// Where settling stands after one check interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Interval {
    /// The criteria hold.
    Settled(SettleReport),
    /// Not yet: the two ratios of [`SettleCriteria`] now.
    Settling {
        /// Kinetic energy ratio (-).
        kinetic_energy_ratio: f64,
        /// Unbalanced-force ratio (-).
        unbalanced_force_ratio: f64,
    },
}

/// One check interval of [`settle`] counted from simulated time `t0_s` and step `s0`: runs the
/// interval, then says whether the criteria hold; an error if the time is up.
pub(super) fn settle_interval(
    sys: &mut System,
    criteria: &SettleCriteria,
    d50_m: f64,
    t0_s: f64,
    s0: u64,
) -> Result<Interval, SoilError> {
    let dt = sys.config().time_step_s;
    let every = ((criteria.check_interval_s / dt).round() as usize).max(1);
    sys.run(every);
    sys.ensure_forces();
    let (ke, ub) = settle_ratios(sys, d50_m);
    let elapsed = sys.time_s() - t0_s;
    if ke <= criteria.kinetic_energy_ratio && ub <= criteria.unbalanced_force_ratio {
        return Ok(Interval::Settled(SettleReport {
            time_s: elapsed,
            steps: sys.steps() - s0,
            kinetic_energy_ratio: ke,
            unbalanced_force_ratio: ub,
        }));
    }
    if elapsed >= criteria.max_time_s || ke.is_nan() {
        return Err(SoilError::NotSettled {
            time_s: elapsed,
            kinetic_ratio: ke,
            kinetic_threshold: criteria.kinetic_energy_ratio,
            unbalanced_ratio: ub,
            unbalanced_threshold: criteria.unbalanced_force_ratio,
        });
    }
    Ok(Interval::Settling {
        kinetic_energy_ratio: ke,
        unbalanced_force_ratio: ub,
    })
}

/// (kinetic energy ratio, unbalanced-force ratio) of a system, see [`SettleCriteria`]. The
/// unbalanced ratio is infinite while no contact carries force (grains still falling).
pub fn settle_ratios(sys: &System, d50_m: f64) -> (f64, f64) {
    let p = sys.particles();
    let g = sys.config().gravity_m_s2;
    let (mut net_sum, mut n_free, mut weight_scale) = (0.0, 0usize, 0.0);
    for i in 0..p.len() {
        if !matches!(p.motion[i], Motion::Free) {
            continue;
        }
        let f = p.force_n[i] + p.mass_kg[i] * g + p.external_force_n[i];
        net_sum += f.length();
        n_free += 1;
        weight_scale += p.mass_kg[i] * g.length() * d50_m;
    }
    let (mut c_sum, mut c_n) = (0.0, 0usize);
    sys.for_each_contact(|c| {
        c_sum += c.force_on_i_n.length();
        c_n += 1;
    });
    let ke = if weight_scale > 0.0 {
        total_kinetic_energy_j(sys) / weight_scale
    } else {
        0.0
    };
    let ub = if n_free == 0 {
        0.0
    } else if c_n == 0 || c_sum == 0.0 {
        f64::INFINITY
    } else {
        (net_sum / n_free as f64) / (c_sum / c_n as f64)
    };
    (ke, ub)
}
