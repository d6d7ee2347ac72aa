//! The touching contacts of the current state as measurements see them, and the elastic energy
//! they store.

use glam::DVec3;

use super::System;
use crate::contact::pair_response;
use crate::particles::Motion;

/// One contact as seen by measurements.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactInfo {
    /// Particle index `i`.
    pub i: usize,
    /// Partner index, `None` for a wall contact.
    pub j: Option<usize>,
    /// Wall index for a wall contact.
    pub wall: Option<usize>,
    /// Unit normal from `i` towards the partner.
    pub normal: DVec3,
    /// Branch vector (m): centre of `i` to centre of `j` (minimum image), or to the contact
    /// point on the wall.
    pub branch_m: DVec3,
    /// Overlap (m), > 0.
    pub overlap_m: f64,
    /// Contact force on `i` (N).
    pub force_on_i_n: DVec3,
    /// Tangential spring displacement (m), the contact history: displacement of the partner's
    /// contact point relative to `i`'s, so the elastic tangential force on `i` is k_t times it.
    pub tangential_spring_m: DVec3,
}

impl System {
    /// Calls `f` for every touching contact (grain pairs and grain-wall), with the force of the
    /// current state evaluated without changing the history.
    pub fn for_each_contact(&self, mut f: impl FnMut(ContactInfo)) {
        let p = &self.particles;
        let n_mat = self.n_mat;
        for i in 0..p.len() {
            let xi = p.position_m[i];
            let ri = p.radius_m[i];
            for e in self.list.row(i) {
                let j = self.list.partner[e] as usize;
                let d = self.bx.separation(xi, p.position_m[j]);
                let rs = ri + p.radius_m[j];
                let dist = d.length();
                if dist >= rs {
                    continue;
                }
                let nrm = d / dist;
                let law = &self.laws[p.material[i] as usize * n_mat + p.material[j] as usize];
                let mut ht = self.list.tangential_m[e];
                let out = pair_response(
                    law,
                    0.0,
                    nrm,
                    rs - dist,
                    ri * p.radius_m[j] / rs,
                    1.0 / (p.inv_mass_per_kg[i] + p.inv_mass_per_kg[j]),
                    p.velocity_m_s[j]
                        - p.velocity_m_s[i]
                        - (ri * p.angular_velocity_rad_s[i]
                            + p.radius_m[j] * p.angular_velocity_rad_s[j])
                            .cross(nrm),
                    &mut ht,
                );
                f(ContactInfo {
                    i,
                    j: Some(j),
                    wall: None,
                    normal: nrm,
                    branch_m: d,
                    overlap_m: rs - dist,
                    force_on_i_n: out.force_i,
                    tangential_spring_m: ht,
                });
            }
        }
        for (w_idx, w) in self.walls.iter().enumerate() {
            let (u, vw) = w.motion.state(self.time_s);
            let pt = w.point_m + u;
            for i in 0..p.len() {
                if !matches!(p.motion[i], Motion::Free) {
                    continue;
                }
                let ri = p.radius_m[i];
                let h = (p.position_m[i] - pt).dot(w.normal);
                if h >= ri {
                    continue;
                }
                let nrm = -w.normal;
                let law = &self.laws[p.material[i] as usize * n_mat + w.material as usize];
                let mut ht = self.wall_tangential[i * self.walls.len() + w_idx];
                let out = pair_response(
                    law,
                    0.0,
                    nrm,
                    ri - h,
                    ri,
                    p.mass_kg[i],
                    vw - p.velocity_m_s[i] - (ri * p.angular_velocity_rad_s[i]).cross(nrm),
                    &mut ht,
                );
                f(ContactInfo {
                    i,
                    j: None,
                    wall: Some(w_idx),
                    normal: nrm,
                    branch_m: nrm * h,
                    overlap_m: ri - h,
                    force_on_i_n: out.force_i,
                    tangential_spring_m: ht,
                });
            }
        }
    }

    /// Elastic energy stored in the normal and tangential springs (J): (1/2) k_n delta^2 or
    /// (8/15) E* sqrt(R*) delta^(5/2) per contact, plus (1/2) k_t |xi|^2 of the tangential
    /// spring displacement xi (exact for the linear spring, the current-stiffness estimate for
    /// Mindlin).
    pub fn elastic_energy_j(&self) -> f64 {
        let p = &self.particles;
        let mut e = 0.0;
        self.for_each_contact(|c| {
            let mi = p.material[c.i] as usize;
            let (mj, r_star) = match (c.j, c.wall) {
                (Some(j), _) => (
                    p.material[j] as usize,
                    p.radius_m[c.i] * p.radius_m[j] / (p.radius_m[c.i] + p.radius_m[j]),
                ),
                (None, Some(w)) => (self.walls[w].material as usize, p.radius_m[c.i]),
                _ => return,
            };
            let law = &self.laws[mi * self.n_mat + mj];
            let d = c.overlap_m;
            let (en, k_tan) = law.normal.energy(d, r_star);
            let kt = law.tangential.stiffness(k_tan);
            e += en + 0.5 * kt * c.tangential_spring_m.length_squared();
        });
        e
    }
}
