//! Velocity-Verlet integration: the fused pass over blocks of grains (half kicks, drift, wall
//! contacts), the step loop and the closing half kick.

use glam::DVec3;
use rayon::prelude::*;

use super::{System, SERIAL_BELOW, WALL_BLOCK};
use crate::boundary::Wall;
use crate::contact::{pair_response, PairLaw};

impl System {
    /// One fused pass over fixed blocks of grains (block size independent of the thread count):
    /// `half_kicks` half kicks with the stored forces (0, 1 or 2), a drift by `drift_dt` (0 for
    /// none), then forces and torques reset to the wall contacts at time `self.time_s` (history
    /// advanced by `hist_dt`). Returns the largest squared displacement since the last build.
    fn block_pass(&mut self, half_kicks: u32, drift_dt: f64, hist_dt: f64) -> f64 {
        let n = self.particles.len();
        let t = self.time_s;
        for (w, st) in self.walls.iter().zip(self.wall_state.iter_mut()) {
            let (u, v) = w.motion.state(t);
            *st = (w.point_m + u, v);
        }
        let nw = self.walls.len();
        let p = &mut self.particles;
        let ctx = BlockCtx {
            half_dt: 0.5 * self.config.time_step_s,
            half_kicks,
            drift_dt,
            hist_dt,
            gravity: self.config.gravity_m_s2,
            alpha: self.config.local_damping,
            walls: &self.walls,
            state: &self.wall_state,
            radius: &p.radius_m,
            mass: &p.mass_kg,
            inv_mass: &p.inv_mass_per_kg,
            inv_inertia: &p.inv_inertia,
            external_force: &p.external_force_n,
            external_torque: &p.external_torque_n_m,
            material: &p.material,
            reference: &self.list.reference_position_m,
            laws: &self.laws,
            n_mat: self.n_mat,
        };
        let wt_len = if nw == 0 { WALL_BLOCK } else { WALL_BLOCK * nw };
        let mut empty_t: [DVec3; 0] = [];
        let mut empty_p: [DVec3; 0] = [];
        let (wt, wp): (&mut [DVec3], &mut [DVec3]) = if nw == 0 {
            (&mut empty_t, &mut empty_p)
        } else {
            (&mut self.wall_tangential, &mut self.wall_partial)
        };
        let body = |b: usize,
                    x: &mut [DVec3],
                    v: &mut [DVec3],
                    w: &mut [DVec3],
                    f: &mut [DVec3],
                    tq: &mut [DVec3],
                    ht: &mut [DVec3],
                    hr: Option<&mut [DVec3]>,
                    part: &mut [DVec3]| {
            block_body(&ctx, b * WALL_BLOCK, x, v, w, f, tq, ht, hr, part)
        };
        let max_d2 = if n >= SERIAL_BELOW {
            let it = p
                .position_m
                .par_chunks_mut(WALL_BLOCK)
                .zip(p.velocity_m_s.par_chunks_mut(WALL_BLOCK))
                .zip(p.angular_velocity_rad_s.par_chunks_mut(WALL_BLOCK))
                .zip(p.force_n.par_chunks_mut(WALL_BLOCK))
                .zip(p.torque_n_m.par_chunks_mut(WALL_BLOCK))
                .enumerate();
            if nw == 0 {
                it.map(|(b, ((((x, v), w), f), tq))| {
                    body(b, x, v, w, f, tq, &mut [], None, &mut [])
                })
                .reduce(|| 0.0, f64::max)
            } else if self.has_rolling {
                it.zip(wt.par_chunks_mut(wt_len))
                    .zip(self.wall_rolling.par_chunks_mut(wt_len))
                    .zip(wp.par_chunks_mut(nw))
                    .map(|((((b, ((((x, v), w), f), tq)), ht), hr), part)| {
                        body(b, x, v, w, f, tq, ht, Some(hr), part)
                    })
                    .reduce(|| 0.0, f64::max)
            } else {
                it.zip(wt.par_chunks_mut(wt_len))
                    .zip(wp.par_chunks_mut(nw))
                    .map(|(((b, ((((x, v), w), f), tq)), ht), part)| {
                        body(b, x, v, w, f, tq, ht, None, part)
                    })
                    .reduce(|| 0.0, f64::max)
            }
        } else {
            let hr = if self.has_rolling && nw > 0 {
                Some(&mut self.wall_rolling[..])
            } else {
                None
            };
            body(
                0,
                &mut p.position_m,
                &mut p.velocity_m_s,
                &mut p.angular_velocity_rad_s,
                &mut p.force_n,
                &mut p.torque_n_m,
                wt,
                hr,
                if nw == 0 { &mut [] } else { &mut wp[..nw] },
            )
        };
        if nw > 0 {
            let blocks = if n >= SERIAL_BELOW {
                n.div_ceil(WALL_BLOCK)
            } else {
                1
            };
            for (w, total) in self.wall_force_n.iter_mut().enumerate() {
                *total = DVec3::ZERO;
                for b in 0..blocks {
                    *total += self.wall_partial[b * nw + w];
                }
            }
        }
        max_d2
    }

    /// Runs `n` velocity-Verlet steps: per step a half kick, drift, list rebuild when some grain
    /// moved more than half the skin, forces at the new positions, half kick. The closing half
    /// kick of one step and the opening one of the next are applied in the same pass over the
    /// grains (the same arithmetic as two passes). Rotation integrates the angular velocity
    /// (spheres need no orientation). Parallel inside the caller's rayon pool; the result does
    /// not depend on the number of threads.
    pub fn run(&mut self, n: usize) {
        if n == 0 {
            return;
        }
        self.ensure_forces();
        let dt = self.config.time_step_s;
        let half_skin2 = (0.5 * self.config.skin_m).powi(2);
        for k in 0..n {
            self.time_s += dt;
            self.steps += 1;
            let max_d2 = self.block_pass(if k == 0 { 1 } else { 2 }, dt, dt);
            if max_d2 > half_skin2 {
                // Rebuild carries forces and wall history over by permutation.
                self.rebuild();
            }
            self.pair_forces(dt);
        }
        self.kick_only();
    }

    /// Advances one step (see [`System::run`]).
    pub fn step(&mut self) {
        self.run(1);
    }

    /// The closing half kick.
    fn kick_only(&mut self) {
        let g = self.config.gravity_m_s2;
        let alpha = self.config.local_damping;
        let h = 0.5 * self.config.time_step_s;
        let p = &mut self.particles;
        let (f, t, im, ii, m) = (
            &p.force_n,
            &p.torque_n_m,
            &p.inv_mass_per_kg,
            &p.inv_inertia,
            &p.mass_kg,
        );
        let (fe, te) = (&p.external_force_n, &p.external_torque_n_m);
        for i in 0..p.velocity_m_s.len() {
            if im[i] == 0.0 {
                continue;
            }
            half_kick(
                &mut p.velocity_m_s[i],
                &mut p.angular_velocity_rad_s[i],
                f[i] + g * m[i] + fe[i],
                t[i] + te[i],
                im[i],
                ii[i],
                alpha,
                h,
            );
        }
    }

    /// Makes sure forces correspond to the current state (after construction or edits).
    pub fn ensure_forces(&mut self) {
        if !self.forces_valid {
            self.block_pass(0, 0.0, 0.0);
            self.pair_forces(0.0);
        }
    }
}

/// Componentwise sign that maps zero (and NaN) to zero, unlike `f64::signum`.
trait SignumOrZero {
    fn signum_or_zero(self) -> Self;
}

impl SignumOrZero for DVec3 {
    #[inline(always)]
    fn signum_or_zero(self) -> Self {
        let s = |x: f64| {
            if x > 0.0 {
                1.0
            } else if x < 0.0 {
                -1.0
            } else {
                0.0
            }
        };
        DVec3::new(s(self.x), s(self.y), s(self.z))
    }
}

/// One half kick of a free grain: v += (F + m g) dt/2 / m, w += T dt/2 / I, with Cundall local
/// damping F_c -= alpha |F_c| sign(v_c) per component when `alpha > 0`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn half_kick(
    v: &mut DVec3,
    w: &mut DVec3,
    mut f: DVec3,
    mut t: DVec3,
    inv_m: f64,
    inv_i: f64,
    alpha: f64,
    half_dt: f64,
) {
    if alpha > 0.0 {
        f -= alpha * f.abs() * v.signum_or_zero();
        t -= alpha * t.abs() * w.signum_or_zero();
    }
    *v += f * (inv_m * half_dt);
    *w += t * (inv_i * half_dt);
}

/// Read-only inputs of the fused block pass ([`System::block_pass`]).
struct BlockCtx<'a> {
    half_dt: f64,
    half_kicks: u32,
    drift_dt: f64,
    hist_dt: f64,
    gravity: DVec3,
    alpha: f64,
    walls: &'a [Wall],
    state: &'a [(DVec3, DVec3)],
    radius: &'a [f64],
    mass: &'a [f64],
    inv_mass: &'a [f64],
    inv_inertia: &'a [f64],
    external_force: &'a [DVec3],
    external_torque: &'a [DVec3],
    material: &'a [u16],
    reference: &'a [DVec3],
    laws: &'a [PairLaw],
    n_mat: usize,
}

/// One block of the fused pass, grains `start..start + x.len()`: half kicks, drift, then the
/// forces and torques reset to the wall contacts, with this block's wall history (`tang`,
/// `roll`) and wall force partial sums (`partial`). Returns the largest squared displacement
/// since the last build.
#[allow(clippy::too_many_arguments)]
fn block_body(
    ctx: &BlockCtx,
    start: usize,
    x: &mut [DVec3],
    v: &mut [DVec3],
    w: &mut [DVec3],
    force: &mut [DVec3],
    torque: &mut [DVec3],
    tang: &mut [DVec3],
    mut roll: Option<&mut [DVec3]>,
    partial: &mut [DVec3],
) -> f64 {
    let nw = ctx.walls.len();
    for p in partial.iter_mut() {
        *p = DVec3::ZERO;
    }
    let mut max_d2 = 0.0f64;
    for k in 0..x.len() {
        let i = start + k;
        let im = ctx.inv_mass[i];
        if im != 0.0 {
            let fg = force[k] + ctx.gravity * ctx.mass[i] + ctx.external_force[i];
            let tg = torque[k] + ctx.external_torque[i];
            for _ in 0..ctx.half_kicks {
                half_kick(
                    &mut v[k],
                    &mut w[k],
                    fg,
                    tg,
                    im,
                    ctx.inv_inertia[i],
                    ctx.alpha,
                    ctx.half_dt,
                );
            }
        }
        // Fixed grains have zero velocity, so one update serves every motion kind.
        if ctx.drift_dt != 0.0 {
            x[k] += v[k] * ctx.drift_dt;
        }
        max_d2 = max_d2.max((x[k] - ctx.reference[i]).length_squared());
        let mut fi = DVec3::ZERO;
        let mut ti = DVec3::ZERO;
        if nw > 0 && im != 0.0 {
            let xi = x[k];
            let ri = ctx.radius[i];
            for (wi, wall) in ctx.walls.iter().enumerate() {
                let (pt, vw) = ctx.state[wi];
                let h = (xi - pt).dot(wall.normal);
                let he = k * nw + wi;
                if h >= ri {
                    if tang[he] != DVec3::ZERO {
                        tang[he] = DVec3::ZERO;
                    }
                    if let Some(r) = roll.as_deref_mut() {
                        r[he] = DVec3::ZERO;
                    }
                    continue;
                }
                let nrm = -wall.normal;
                let law = &ctx.laws[ctx.material[i] as usize * ctx.n_mat + wall.material as usize];
                let wk = w[k];
                let v_rel = vw - v[k] - (ri * wk).cross(nrm);
                let out = pair_response(
                    law,
                    ctx.hist_dt,
                    nrm,
                    ri - h,
                    ri,
                    ctx.mass[i],
                    v_rel,
                    &mut tang[he],
                );
                let mut t = ri * nrm.cross(out.tangential_i);
                if let (Some(rl), Some(r)) = (&law.rolling, roll.as_deref_mut()) {
                    let inv_ir = 1.0 / (1.4 * ctx.mass[i] * ri * ri);
                    t += rl.response(
                        ctx.hist_dt,
                        nrm,
                        out.k_tangent,
                        ri,
                        out.normal_force,
                        wk,
                        inv_ir,
                        &mut r[he],
                    );
                }
                fi += out.force_i;
                ti += t;
                partial[wi] -= out.force_i;
            }
        }
        force[k] = fi;
        torque[k] = ti;
    }
    max_d2
}
