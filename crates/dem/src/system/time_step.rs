//! The critical time step of the grains and their contact laws, and the check of a requested
//! step against its safety fraction.

use super::System;
use crate::particles::Motion;
use crate::DemError;

impl System {
    pub(super) fn update_critical_step(&mut self) {
        let p = &self.particles;
        let mut best = (f64::INFINITY, "no free grains");
        let mut used = vec![false; self.n_mat];
        let mut m_min = f64::INFINITY;
        for i in 0..p.len() {
            if !matches!(p.motion[i], Motion::Free) {
                continue;
            }
            used[p.material[i] as usize] = true;
            m_min = m_min.min(p.mass_kg[i]);
        }
        let mut k_max = 0.0f64;
        let mut hertz = false;
        for a in 0..self.n_mat {
            if !used[a] {
                continue;
            }
            for b in 0..self.n_mat {
                let l = &self.laws[a * self.n_mat + b];
                k_max = k_max.max(l.linear_stiffness_max());
                hertz |= l.normal.is_hertz();
            }
        }
        if k_max > 0.0 && m_min.is_finite() {
            let dt = 2.0 * (0.5 * m_min / k_max).sqrt();
            if dt < best.0 {
                best = (dt, "linear spring: 2 sqrt(m*/k), m* = m_min / 2");
            }
        }
        if hertz {
            for i in 0..p.len() {
                if matches!(p.motion[i], Motion::Free) {
                    let t = self.materials[p.material[i] as usize].rayleigh_time_s(p.radius_m[i]);
                    if t < best.0 {
                        best = (t, "Rayleigh time of the smallest grain");
                    }
                }
            }
        }
        self.critical_step_s = best.0;
        self.critical_criterion = best.1;
    }

    pub(super) fn check_time_step(&self, dt: f64) -> Result<(), DemError> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(DemError::InvalidParameter {
                name: "time_step_s",
                value: dt,
                reason: "must be finite and > 0",
            });
        }
        let limit = self.config.time_step_safety * self.critical_step_s;
        if dt > limit {
            return Err(DemError::TimeStepTooLarge {
                time_step_s: dt,
                limit_s: limit,
                critical_s: self.critical_step_s,
                safety: self.config.time_step_safety,
                criterion: self.critical_criterion,
            });
        }
        Ok(())
    }
}
