//! The parallel chunk scheduler of the grain-pair forces: even and odd chunks of whole cell
//! layers in two phases, each chunk processed serially, so the result is bitwise independent of
//! the thread count.

use glam::DVec3;

use super::{System, SERIAL_BELOW};
use crate::contact::{pair_response, PairLaw};
use crate::neighbour::PeriodicBox;

impl System {
    /// Adds the grain-pair contact forces (history advanced by `dt`) to the wall forces left by
    /// [`System::block_pass`].
    pub(super) fn pair_forces(&mut self, dt: f64) {
        let n = self.particles.len();
        let p = &mut self.particles;
        let (force, torque) = (&mut p.force_n, &mut p.torque_n_m);
        let ctx = KernelCtx {
            bx: self.bx,
            dt,
            position: &p.position_m,
            velocity: &p.velocity_m_s,
            omega: &p.angular_velocity_rad_s,
            radius: &p.radius_m,
            inv_mass: &p.inv_mass_per_kg,
            material: &p.material,
            row_start: &self.list.row_start,
            partner: &self.list.partner,
            chunk_start: &self.list.chunk_start,
            laws: &self.laws,
            n_mat: self.n_mat,
            rolling: self.has_rolling,
            parallel: n >= SERIAL_BELOW,
        };
        let n_chunks = ctx.chunk_start.len() - 1;
        let wrap = self.bx.periodic_z() && n_chunks >= 2;
        for parity in 0..2 {
            if parity >= n_chunks {
                break;
            }
            let p0 = ctx.cs(parity);
            let h0 = ctx.row_start[p0] as usize;
            let hr: &mut [DVec3] = if self.has_rolling {
                &mut self.list.rolling_n_m[h0..]
            } else {
                &mut []
            };
            // In the odd phase chunk 0 is idle and the last chunk (odd, the count being even)
            // gets its forces for the pairs across the z boundary.
            let (f_lo, f_hi) = force.split_at_mut(p0);
            let (t_lo, t_hi) = torque.split_at_mut(p0);
            let (wrap_force, wrap_torque): (&mut [DVec3], &mut [DVec3]) = if wrap && parity == 1 {
                (f_lo, t_lo)
            } else {
                (&mut [], &mut [])
            };
            let slices = MutSlices {
                force: f_hi,
                torque: t_hi,
                base: p0,
                tangential: &mut self.list.tangential_m[h0..],
                rolling: hr,
                hbase: h0,
                wrap_force,
                wrap_torque,
            };
            let n_tasks = (n_chunks - parity).div_ceil(2);
            run_tasks(&ctx, parity, n_tasks, slices);
        }
        self.forces_valid = true;
    }
}

/// Read-only inputs of the pair-force kernel, shared by all chunk tasks.
struct KernelCtx<'a> {
    bx: PeriodicBox,
    dt: f64,
    position: &'a [DVec3],
    velocity: &'a [DVec3],
    omega: &'a [DVec3],
    radius: &'a [f64],
    inv_mass: &'a [f64],
    material: &'a [u16],
    row_start: &'a [u32],
    partner: &'a [u32],
    chunk_start: &'a [usize],
    laws: &'a [PairLaw],
    n_mat: usize,
    rolling: bool,
    parallel: bool,
}

impl KernelCtx<'_> {
    /// Start of chunk `k`, or n beyond the last chunk.
    #[inline]
    fn cs(&self, k: usize) -> usize {
        self.chunk_start[k.min(self.chunk_start.len() - 1)]
    }
}

/// The disjoint mutable state of a range of chunks: forces and torques of grains `base..`,
/// history of entries `hbase..`, and, for the range that holds the last chunk of a periodic-z
/// list in the odd phase, the forces and torques of chunk 0 (`wrap_*`, indexed from grain 0),
/// which the top layer's cross-boundary pairs write.
struct MutSlices<'a> {
    force: &'a mut [DVec3],
    torque: &'a mut [DVec3],
    base: usize,
    tangential: &'a mut [DVec3],
    rolling: &'a mut [DVec3],
    hbase: usize,
    wrap_force: &'a mut [DVec3],
    wrap_torque: &'a mut [DVec3],
}

impl<'a> MutSlices<'a> {
    /// Splits at grain `p` and entry `h`; the wrap slices go with the upper part.
    fn split(self, p: usize, h: usize) -> (MutSlices<'a>, MutSlices<'a>) {
        let (f0, f1) = self.force.split_at_mut(p - self.base);
        let (t0, t1) = self.torque.split_at_mut(p - self.base);
        let (h0, h1) = self.tangential.split_at_mut(h - self.hbase);
        let (r0, r1) = if self.rolling.is_empty() {
            (&mut [][..], &mut [][..])
        } else {
            self.rolling.split_at_mut(h - self.hbase)
        };
        (
            MutSlices {
                force: f0,
                torque: t0,
                base: self.base,
                tangential: h0,
                rolling: r0,
                hbase: self.hbase,
                wrap_force: &mut [],
                wrap_torque: &mut [],
            },
            MutSlices {
                force: f1,
                torque: t1,
                base: p,
                tangential: h1,
                rolling: r1,
                hbase: h,
                wrap_force: self.wrap_force,
                wrap_torque: self.wrap_torque,
            },
        )
    }
}

/// Processes `n_tasks` chunks `k0, k0 + 2, ...`; chunk `k` writes forces of chunks `k` and
/// `k + 1` only (the last chunk of a periodic-z list also chunk 0, their count then being even),
/// so tasks of one parity are independent and each chunk is processed serially in a fixed
/// order: the result is bitwise independent of the thread count.
fn run_tasks(ctx: &KernelCtx, k0: usize, n_tasks: usize, s: MutSlices) {
    if n_tasks == 0 {
        return;
    }
    if n_tasks == 1 {
        // Only the task of the last chunk of a periodic-z list in the odd phase holds wrap
        // slices; every other chunk runs the kernel without the partner-below-base test.
        if s.wrap_force.is_empty() {
            process_chunk::<false>(ctx, k0, s);
        } else {
            process_chunk::<true>(ctx, k0, s);
        }
        return;
    }
    let half = n_tasks / 2;
    let km = k0 + 2 * half;
    let p = ctx.cs(km);
    let h = ctx.row_start[p] as usize;
    let (l, r) = s.split(p, h);
    if ctx.parallel {
        rayon::join(
            || run_tasks(ctx, k0, half, l),
            || run_tasks(ctx, km, n_tasks - half, r),
        );
    } else {
        run_tasks(ctx, k0, half, l);
        run_tasks(ctx, km, n_tasks - half, r);
    }
}

/// Contact forces of the rows of chunk `k`. `WRAP`: partners below the slice base are grains
/// of chunk 0 reached across the periodic z boundary, written through the wrap slices.
fn process_chunk<const WRAP: bool>(ctx: &KernelCtx, k: usize, s: MutSlices) {
    let (start, end) = (ctx.cs(k), ctx.cs(k + 1));
    let base = s.base;
    let hbase = s.hbase;
    let (force, torque, tang, roll) = (s.force, s.torque, s.tangential, s.rolling);
    let (wrap_force, wrap_torque) = (s.wrap_force, s.wrap_torque);
    for i in start..end {
        let xi = ctx.position[i];
        let vi = ctx.velocity[i];
        let wi = ctx.omega[i];
        let ri = ctx.radius[i];
        let imi = ctx.inv_mass[i];
        let mrow = ctx.material[i] as usize * ctx.n_mat;
        let mut fi = DVec3::ZERO;
        let mut ti = DVec3::ZERO;
        let (e0, e1) = (ctx.row_start[i] as usize, ctx.row_start[i + 1] as usize);
        for e in e0..e1 {
            let j = ctx.partner[e] as usize;
            let d = ctx.bx.separation(xi, ctx.position[j]);
            let rj = ctx.radius[j];
            let rs = ri + rj;
            let r2 = d.length_squared();
            let he = e - hbase;
            if r2 >= rs * rs {
                if tang[he] != DVec3::ZERO {
                    tang[he] = DVec3::ZERO;
                }
                if ctx.rolling && roll[he] != DVec3::ZERO {
                    roll[he] = DVec3::ZERO;
                }
                continue;
            }
            let dist = r2.sqrt();
            let nrm = d * (1.0 / dist);
            let overlap = rs - dist;
            let law = &ctx.laws[mrow + ctx.material[j] as usize];
            let r_star = ri * rj / rs;
            let imj = ctx.inv_mass[j];
            let m_star = 1.0 / (imi + imj);
            let wj = ctx.omega[j];
            let v_rel = ctx.velocity[j] - vi - (ri * wi + rj * wj).cross(nrm);
            let out = pair_response(
                law,
                ctx.dt,
                nrm,
                overlap,
                r_star,
                m_star,
                v_rel,
                &mut tang[he],
            );
            let tn = nrm.cross(out.tangential_i);
            let mut ti_c = ri * tn;
            let mut tj_c = rj * tn;
            if let Some(rl) = &law.rolling {
                let inv_ir = imi / (1.4 * ri * ri) + imj / (1.4 * rj * rj);
                let m = rl.response(
                    ctx.dt,
                    nrm,
                    out.k_tangent,
                    r_star,
                    out.normal_force,
                    wi - wj,
                    inv_ir,
                    &mut roll[he],
                );
                ti_c += m;
                tj_c -= m;
            }
            fi += out.force_i;
            ti += ti_c;
            if WRAP && j < base {
                wrap_force[j] -= out.force_i;
                wrap_torque[j] += tj_c;
            } else {
                force[j - base] -= out.force_i;
                torque[j - base] += tj_c;
            }
        }
        force[i - base] += fi;
        torque[i - base] += ti;
    }
}
