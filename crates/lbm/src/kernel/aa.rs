//! The optimised in-place stream-collide kernel: AA pattern on one lattice copy.
//!
//! Population i of cell c lives at `pops[i * stride + layout.of(c)]`. The AA pattern (Bailey,
//! Myre, Walsh, Lilja and Saar 2009) alternates two kinds of step so that a single copy suffices:
//!
//! - **even step** (purely local): read f_i(c) from slot i, collide, write f*_i to slot -i of the
//!   same cell;
//! - **odd step**: read f_i(c) from slot -i of the upstream cell c - e_i, collide, write f*_i to
//!   slot i of the downstream cell c + e_i, which leaves the lattice in natural order again.
//!
//! In both steps the set of memory locations a cell reads is the set it writes, and no two cells
//! share one, so the update is race-free in place and independent of the order in which cells are
//! visited: results are bitwise identical for any thread count. All streaming, and therefore all
//! boundary handling, happens in the odd step: a link that ends in a wall reads and writes the
//! cell's own opposite slot instead (half-way bounce-back); populations arriving through a
//! pressure face are set by a local closure (in both steps, see [`close_pressure`]).
//!
//! Cells are visited by x-rows. Each row carries precomputed runs: runs of fluid cells for the
//! even step and runs of "interior" cells (all links lead to fluid or to resting obstacle cells,
//! see [`ObstacleLink`]) for the odd step, which go through the `W`-lane vector path; the
//! remaining fluid cells of a row take the general per-link path. Partially saturated cells
//! (solid fraction > 0, [`crate::psm`]) take the general path in both steps: they stream as fluid
//! cells and collide with the PSM operator.
//!
//! The periodic seam in x is handled without branching the vector path: at the end of its even
//! step each row copies the populations that will cross the seam into its ghost cells (x = -1
//! and x = nx), so the odd step's contiguous loads at x - 1 and x + 1 read the right values. The
//! odd step's contiguous stores at the seam land in the ghost cells (scratch) and the seam lanes
//! are stored once more, to their real wrapped location. Every real slot therefore always holds
//! the state, and no copy-back pass is needed. A link into a solid across the seam puts its
//! bounce-back value into the ghost cell the vector load reads (`seam` of the link) and takes the
//! population sent into the solid from the solid's real slot, where the seam store put it.

use crate::body::{
    cross, exchanged, interpolated_link, link_force, wall_fraction, BodyMotion, BodySurface,
    Periods, NO_BODY,
};
use crate::boundary::{classify, Dims, FaceBoundary, Link};
use crate::kernel::plan::Plan;
use crate::kernel::{collide, CollideParams};
use crate::psm::{collide_partial, weighting, PartialCells};
use crate::storage::MemLayout;
use crate::{Real, Stencil};

/// Everything a row update needs, shared by all threads.
pub struct Ctx<'a, T: Real> {
    /// Base of the population buffer.
    pub pops: *mut T,
    /// Elements between population arrays.
    pub stride: usize,
    /// Lattice extent.
    pub dims: Dims,
    /// Cell positions within the population arrays.
    pub layout: MemLayout,
    /// `true` if x is periodic (the ghost cells are in use).
    pub x_periodic: bool,
    /// Face boundaries.
    pub faces: &'a [FaceBoundary; 6],
    /// Solid flags (non-zero = solid).
    pub flags: &'a [u8],
    /// Which cells take which path.
    pub plan: &'a Plan,
    /// Collision constants.
    pub params: CollideParams<T>,
    /// Moving bodies.
    pub bodies: Bodies<'a>,
    /// Partially saturated cells.
    pub partial: Partial<'a>,
    /// Per-row momentum sums: row r writes `(*exchange.add(r))[k]` for its body slot k (force,
    /// then torque, then the mass the moving-wall corrections put into the fluid; lattice units,
    /// summed over the two time steps of a pair: the even step clears them, both steps add their
    /// PSM loads, the odd step the bounce-back of both).
    pub exchange: *mut Vec<[f64; 7]>,
}

/// The partially saturated cells as the kernels see them.
#[derive(Clone, Copy)]
pub struct Partial<'a> {
    /// Solid fraction and owner per cell.
    pub cells: &'a PartialCells,
    /// Viscous relaxation time tau^+ of the weighting function B (lattice units, > 1/2).
    pub tau_plus: f64,
    /// Body-force density (lattice units), for the fluid velocity of the solid term.
    pub force: [f64; 3],
}

/// The moving bodies as the kernels see them.
#[derive(Clone, Copy)]
pub struct Bodies<'a> {
    /// Body owning each solid cell ([`NO_BODY`] for resting obstacles).
    pub owner: &'a [u32],
    /// Body kinematics.
    pub motion: &'a [BodyMotion],
    /// Periodic lengths for lever arms.
    pub periods: Periods,
    /// The node coordinate along z of each z-plane, in a slab of a larger lattice
    /// (`Lattice::set_slab_geometry`), so that the bodies' geometry is computed in the
    /// coordinates of the whole lattice; empty: plane z is at z.
    pub z_nodes: &'a [f64],
    /// How populations bounce back from the bodies' surfaces.
    pub surface: BodySurface,
    /// Body radii (lattice spacings), for [`BodySurface::Interpolated`].
    pub radius: &'a [f64],
    /// Per-row scratch of interpolated links, one [`LinkScratch`] per body link of the row
    /// plan (row r writes only `(*saved.add(r))`).
    pub saved: *mut Vec<LinkScratch>,
}

impl Bodies<'_> {
    /// Node coordinate along z of plane `z`.
    #[inline(always)]
    pub fn node_z(&self, z: usize) -> f64 {
        self.z_nodes.get(z).copied().unwrap_or(z as f64)
    }

    /// The body owning the solid cell reached from `pos` along `d`, if the link stays inside the
    /// domain (possibly across periodic faces).
    #[inline(always)]
    fn at(
        &self,
        dims: &Dims,
        faces: &[FaceBoundary; 6],
        pos: [usize; 3],
        d: [i32; 3],
    ) -> Option<u32> {
        let mut n = [0usize; 3];
        for a in 0..3 {
            let ext = dims.extent(a) as i64;
            let c = pos[a] as i64 + d[a] as i64;
            if (c < 0 || c >= ext)
                && !matches!(faces[2 * a + usize::from(c >= ext)], FaceBoundary::Periodic)
            {
                return None;
            }
            n[a] = c.rem_euclid(ext) as usize;
        }
        let b = self.owner[dims.index(n[0], n[1], n[2])];
        (b != NO_BODY).then_some(b)
    }

    /// Surface velocity of body `b` at the midpoint of the link from `pos` along `d`, and the
    /// lever arm from the body's centre.
    #[inline(always)]
    fn link_velocity(&self, b: u32, pos: [usize; 3], d: [i32; 3]) -> ([f64; 3], [f64; 3]) {
        let node = [pos[0] as f64, pos[1] as f64, self.node_z(pos[2])];
        let p = [0, 1, 2].map(|a| node[a] + 0.5 * d[a] as f64);
        self.motion[b as usize].surface_velocity(p, &self.periods)
    }
}

/// Geometry of an interpolated link of body `b` from fluid node `pos` towards its solid node
/// along `back` = e_o: the wall fraction q, the wall point's velocity and lever arm, and the
/// moving-wall term 6 w_i (e_i . u_w) for the population that comes back (weight `w6` = 6 w_i).
#[inline(always)]
fn interpolated_geometry(
    bodies: &Bodies<'_>,
    b: u32,
    pos: [f64; 3],
    back: [f64; 3],
    w6: f64,
) -> (f64, [f64; 3], [f64; 3], f64) {
    let m = &bodies.motion[b as usize];
    let e_o = back.map(|v| v as i32);
    let s = [pos[0] + back[0], pos[1] + back[1], pos[2] + back[2]];
    let radius = bodies.radius.get(b as usize).copied().unwrap_or(0.0);
    let (q, arm) = wall_fraction(s, e_o, m.centre_lu, radius, &bodies.periods);
    let u = m.velocity_at_arm(arm);
    let corr = -w6 * (back[0] * u[0] + back[1] * u[1] + back[2] * u[2]);
    (q, u, arm, corr)
}

/// What an interpolated link carries through a step pair: `[f*_i(x), q, r_w]`, the even step's
/// post-collision population leaving x away from the wall (saved by [`even_row`], since the
/// cell x + e_i may overwrite it before the odd step needs it), the wall fraction and the wall
/// point's lever arm (computed once per pair by [`moving_before_interpolated`], read by the odd
/// step's completions).
pub type LinkScratch = [f64; 5];

/// Memory offset of cell `c` in row `row` (a multiplication, not the division of
/// `MemLayout::of`).
#[inline(always)]
fn solid_offset<T: Real>(ctx: &Ctx<'_, T>, c: u32, row: u32) -> usize {
    ctx.layout.row(row as usize) + (c - row * ctx.dims.nx as u32) as usize
}

/// Memory offset the vector path reads a link's population from, `solid_offset` of its solid
/// cell, or of the ghost cell standing for it across the periodic x seam (`seam` = -1: x = -1
/// for a solid at x = nx - 1; 1: x = nx for a solid at x = 0).
#[inline(always)]
fn upstream_offset<T: Real>(ctx: &Ctx<'_, T>, c: u32, row: u32, seam: i8) -> usize {
    solid_offset(ctx, c, row).wrapping_add_signed(seam as isize * ctx.dims.nx as isize)
}

/// Body links per segment of a row's odd step: the stack buffer that carries each link's
/// correction and lever geometry from [`moving_before`] to [`moving_after`] (16 KiB).
const LINK_SEGMENT: usize = 512;

/// How many links ahead [`moving_before`] prefetches the slots of.
const LINK_PREFETCH: usize = 8;

/// Bounce-back from a moving body (Ladd 1994), first half, before the vector path: on each link
/// the population arriving from the body is the one the fluid cell sent towards it in the even
/// step plus 6 w_i (e_i . u_b), u_b the surface velocity at the link midpoint.
///
/// The momentum of both round trips of the pair (`link_force`, Wen et al. 2014) is summed here
/// except the part carried by the population the odd step sends, which [`moving_after`] adds
/// from `buf`: per link the correction and r x (-e_i), r the lever arm. With the link's
/// populations v1 (even step) and v2 (odd step) and c the correction, the two link forces sum to
/// -e_i (2 v1 + 2 c) + 2 c u_b + (-e_i) 2 v2, and the mass the corrections inject to 2 c.
///
/// # Safety
/// The slots of every link are its own (see
/// [`ObstacleLink`](crate::kernel::plan::ObstacleLink)); `links.len() <= LINK_SEGMENT`.
#[inline(always)]
unsafe fn moving_before<T: Real, S: Stencil<Q>, const Q: usize>(
    ctx: &Ctx<'_, T>,
    links: &[crate::kernel::plan::BodyLink],
    y: usize,
    z: usize,
    row: usize,
    sums: &mut [[f64; 7]],
    buf: &mut [std::mem::MaybeUninit<[f64; 4]>; LINK_SEGMENT],
) {
    let (yf, zf) = (y as f64, ctx.bodies.node_z(z));
    // Per-direction constants as tables (the direction is a run-time value here).
    let tab: [([f64; 3], f64, usize, usize); Q] = std::array::from_fn(|i| {
        let e = S::E[i];
        (
            [-e[0], -e[1], -e[2]].map(|v| v as f64),
            6.0 * S::W[i],
            i * ctx.stride + row,
            S::OPP[i] * ctx.stride,
        )
    });
    for (k, (l, slot)) in links.iter().zip(buf.iter_mut()).enumerate() {
        // Both slots of a link are usually outside the cache (the solid's in another row):
        // fetch those of a link a few places ahead so that the misses overlap.
        // The link list itself streams from memory too.
        prefetch(links.as_ptr().wrapping_add(k + 4 * LINK_PREFETCH));
        if let Some(a) = links.get(k + LINK_PREFETCH) {
            let (_, _, own, opp) = tab[a.dir as usize];
            prefetch(ctx.pops.wrapping_add(own + a.x as usize));
            prefetch(
                ctx.pops
                    .wrapping_add(opp + upstream_offset(ctx, a.solid, a.solid_row, a.seam)),
            );
        }
        let (back, w6, own, opp) = tab[l.dir as usize];
        let p = [
            l.x as f64 + 0.5 * back[0],
            yf + 0.5 * back[1],
            zf + 0.5 * back[2],
        ];
        let (u, arm) = ctx.bodies.motion[l.body as usize].surface_velocity(p, &ctx.bodies.periods);
        let corr = w6 * (-back[0] * u[0] + -back[1] * u[1] + -back[2] * u[2]);
        let from = own + l.x as usize;
        let to = opp + upstream_offset(ctx, l.solid, l.solid_row, l.seam);
        let v = (*ctx.pops.add(from)).to_f64();
        *ctx.pops.add(to) = T::from_f64(v + corr);
        let g = cross(arm, back);
        slot.write([corr, g[0], g[1], g[2]]);
        if let Some(sum) = sums.get_mut(l.slot as usize) {
            let s = 2.0 * v + 2.0 * corr;
            let c2 = 2.0 * corr;
            let f = [0, 1, 2].map(|a| back[a] * s + u[a] * c2);
            add_load(sum, f, arm, c2);
        }
    }
}

/// Second half of [`moving_before`], after the vector path: bounces the population the odd step
/// sent into the body back with the same correction and adds its momentum.
///
/// # Safety
/// As [`moving_before`], for the same links and the buffer it filled.
#[inline(always)]
unsafe fn moving_after<T: Real, S: Stencil<Q>, const Q: usize>(
    ctx: &Ctx<'_, T>,
    links: &[crate::kernel::plan::BodyLink],
    row: usize,
    sums: &mut [[f64; 7]],
    buf: &[std::mem::MaybeUninit<[f64; 4]>; LINK_SEGMENT],
) {
    let tab: [([f64; 3], usize, usize); Q] = std::array::from_fn(|i| {
        let e = S::E[i];
        (
            [-e[0], -e[1], -e[2]].map(|v| v as f64),
            i * ctx.stride + row,
            S::OPP[i] * ctx.stride,
        )
    });
    for (l, slot) in links.iter().zip(buf.iter()) {
        let [corr, g0, g1, g2] = slot.assume_init();
        let (back, own, opp) = tab[l.dir as usize];
        let to = own + l.x as usize;
        let from = opp + solid_offset(ctx, l.solid, l.solid_row);
        let v = (*ctx.pops.add(from)).to_f64();
        *ctx.pops.add(to) = T::from_f64(v + corr);
        if let Some(sum) = sums.get_mut(l.slot as usize) {
            let s = 2.0 * v;
            sum[0] += back[0] * s;
            sum[1] += back[1] * s;
            sum[2] += back[2] * s;
            sum[3] += g0 * s;
            sum[4] += g1 * s;
            sum[5] += g2 * s;
        }
    }
}

/// [`moving_before`] for [`BodySurface::Interpolated`]: the population arriving from the body in
/// the odd step is the interpolated bounce-back ([`interpolated_link`]) of the even step's
/// post-collision populations, f*_o(x) (slot i of x), f*_o(x + e_i) (slot i of x + e_i, which
/// the odd step reads as the population arriving at x along e_o, so it belongs to x) and
/// f*_i(x) (saved by [`even_row`] in `scratch`, since it belongs to the cell x + e_i). The
/// link's momentum of the even step is added to its row slot, and its wall fraction and lever
/// arm are kept in `scratch` for the odd step's completions.
///
/// # Safety
/// As [`moving_before`]; `scratch` holds the row's scratch of these links.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
unsafe fn moving_before_interpolated<T: Real, S: Stencil<Q>, const Q: usize>(
    ctx: &Ctx<'_, T>,
    links: &[crate::kernel::plan::BodyLink],
    y: usize,
    z: usize,
    row: usize,
    sums: &mut [[f64; 7]],
    scratch: &mut [LinkScratch],
) {
    let (yf, zf) = (y as f64, ctx.bodies.node_z(z));
    let tab: [([f64; 3], f64, usize, usize); Q] = std::array::from_fn(|i| {
        let e = S::E[i];
        (
            [-e[0], -e[1], -e[2]].map(|v| v as f64),
            6.0 * S::W[i],
            i * ctx.stride,
            S::OPP[i] * ctx.stride,
        )
    });
    for (k, (l, sc)) in links.iter().zip(scratch.iter_mut()).enumerate() {
        // As in `moving_before`: the slots are mostly outside the cache, so fetch those of a
        // link a few places ahead.
        prefetch(links.as_ptr().wrapping_add(k + 4 * LINK_PREFETCH));
        if let Some(a) = links.get(k + LINK_PREFETCH) {
            let (_, _, own, opp) = tab[a.dir as usize];
            prefetch(ctx.pops.wrapping_add(own + row + a.x as usize));
            prefetch(
                ctx.pops
                    .wrapping_add(opp + upstream_offset(ctx, a.solid, a.solid_row, a.seam)),
            );
            prefetch(
                ctx.pops
                    .wrapping_add(own + solid_offset(ctx, a.second, a.second_row)),
            );
        }
        let (back, w6, own, opp) = tab[l.dir as usize];
        let pos = [l.x as f64, yf, zf];
        let (q, u, arm, corr) = interpolated_geometry(&ctx.bodies, l.body, pos, back, w6);
        let out = (*ctx.pops.add(own + row + l.x as usize)).to_f64();
        let far = l.second_fluid.then(|| {
            (*ctx
                .pops
                .add(own + solid_offset(ctx, l.second, l.second_row)))
            .to_f64()
        });
        let v = interpolated_link(q, out, sc[0], far, corr);
        let to = opp + upstream_offset(ctx, l.solid, l.solid_row, l.seam);
        *ctx.pops.add(to) = T::from_f64(v);
        *sc = [sc[0], q, arm[0], arm[1], arm[2]];
        if let Some(sum) = sums.get_mut(l.slot as usize) {
            let (f, m) = exchanged(back.map(|v| v as i32), out, v, u);
            add_load(sum, f, arm, m);
        }
    }
}

/// [`moving_after`] for [`BodySurface::Interpolated`]: links without a second fluid node are
/// completed here (the odd step's f*_i(x), in slot i of x + e_i, is written by x itself); links
/// with one need f*_o(x + e_i), which the cell x + e_i writes in its own odd step, and are
/// completed after all rows by [`odd_links_after`].
///
/// # Safety
/// As [`moving_after`], with the scratch [`moving_before_interpolated`] filled.
#[inline(always)]
unsafe fn moving_after_interpolated<T: Real, S: Stencil<Q>, const Q: usize>(
    ctx: &Ctx<'_, T>,
    links: &[crate::kernel::plan::BodyLink],
    row: usize,
    sums: &mut [[f64; 7]],
    scratch: &[LinkScratch],
) {
    for (l, sc) in links.iter().zip(scratch) {
        if !l.second_fluid {
            complete_odd_link::<T, S, Q>(ctx, l, sc, row, false, sums);
        }
    }
}

/// The odd step's interpolated link `l` (scratch `sc`, fluid node in the row at memory offset
/// `row`): f*_o(x) from slot o of the solid node, f*_i(x) from slot i of x + e_i and, with
/// `far`, f*_o(x + e_i) from slot o of x; the rule's population is written to slot i of x and
/// the link's momentum added to its row slot in `sums`.
///
/// # Safety
/// As [`moving_after`]; with `far`, after every row's odd step.
#[inline(always)]
unsafe fn complete_odd_link<T: Real, S: Stencil<Q>, const Q: usize>(
    ctx: &Ctx<'_, T>,
    l: &crate::kernel::plan::BodyLink,
    sc: &LinkScratch,
    row: usize,
    far: bool,
    sums: &mut [[f64; 7]],
) {
    let [_, q, a0, a1, a2] = *sc;
    let i = l.dir as usize;
    let e = S::E[i];
    let back = [-e[0], -e[1], -e[2]];
    let arm = [a0, a1, a2];
    let u = ctx.bodies.motion[l.body as usize].velocity_at_arm(arm);
    let corr = 6.0 * S::W[i] * dot(e, u);
    let o = S::OPP[i];
    let out = (*ctx
        .pops
        .add(o * ctx.stride + solid_offset(ctx, l.solid, l.solid_row)))
    .to_f64();
    let far = far.then(|| (*ctx.pops.add(o * ctx.stride + row + l.x as usize)).to_f64());
    let own = (*ctx
        .pops
        .add(i * ctx.stride + solid_offset(ctx, l.second, l.second_row)))
    .to_f64();
    let v = interpolated_link(q, out, own, far, corr);
    *ctx.pops.add(i * ctx.stride + row + l.x as usize) = T::from_f64(v);
    if let Some(sum) = sums.get_mut(l.slot as usize) {
        let (f, m) = exchanged(back, out, v, u);
        add_load(sum, f, arm, m);
    }
}

/// Completes the odd step's interpolated links that have a second fluid node, after every row's
/// odd step: their rule needs f*_o(x + e_i), which the cell x + e_i writes in its own odd step.
/// Read where the odd step put them: f*_o(x) in slot o of the solid node, f*_o(x + e_i) in
/// slot o of x, f*_i(x) in slot i of x + e_i. Each link writes only slot i of x, which no other
/// link reads (a link reading it as its f*_o(x + e_i) or f*_i(x) would have its solid node at
/// x + e_i or at x), so rows may run concurrently. The link's momentum is added to the row's
/// slot.
///
/// # Safety
/// As [`odd_row`], called for each row once after all rows' odd step.
pub unsafe fn odd_links_after<T: Real, S: Stencil<Q>, const Q: usize>(ctx: &Ctx<'_, T>, r: usize) {
    let row_plan = &ctx.plan.rows[r];
    if row_plan.moving.is_empty() {
        return;
    }
    let sums = &mut *ctx.exchange.add(r);
    let scratch = &*ctx.bodies.saved.add(r);
    let row = ctx.layout.row(r);
    let links = &row_plan.moving;
    for (k, (l, sc)) in links.iter().zip(scratch).enumerate() {
        if let Some(a) = links.get(k + LINK_PREFETCH) {
            let i = a.dir as usize;
            let o = S::OPP[i];
            prefetch(
                ctx.pops
                    .wrapping_add(o * ctx.stride + solid_offset(ctx, a.solid, a.solid_row)),
            );
            prefetch(ctx.pops.wrapping_add(o * ctx.stride + row + a.x as usize));
            prefetch(ctx.pops.wrapping_add(i * ctx.stride + row + a.x as usize));
            prefetch(
                ctx.pops
                    .wrapping_add(i * ctx.stride + solid_offset(ctx, a.second, a.second_row)),
            );
        }
        if l.second_fluid {
            complete_odd_link::<T, S, Q>(ctx, l, sc, row, true, sums);
        }
    }
}

/// Adds force `f` at lever arm `r`, and the mass `injected` into the fluid, into a row's slot.
#[inline(always)]
fn add_load(sum: &mut [f64; 7], f: [f64; 3], r: [f64; 3], injected: f64) {
    let t = cross(r, f);
    for a in 0..3 {
        sum[a] += f[a];
        sum[3 + a] += t[a];
    }
    sum[6] += injected;
}

// SAFETY: the raw pointer is only dereferenced at locations owned by one cell per step (see the
// module documentation), so rows may be processed concurrently.
unsafe impl<T: Real> Sync for Ctx<'_, T> {}

/// Real destinations of the populations that cross the periodic x seam in an odd step.
pub struct Seam<const Q: usize> {
    /// Cells per row.
    pub nx: usize,
    /// For directions with e_x = -1: where the value leaving cell x = 0 really goes (x = nx - 1).
    pub lo: [usize; Q],
    /// For directions with e_x = +1: where the value leaving cell x = nx - 1 goes (x = 0).
    pub hi: [usize; Q],
}

/// How far ahead of the current cell each population stream is prefetched. With 15-27 streams
/// per core the hardware prefetcher alone leaves the loads waiting on memory; a few lines ahead
/// per stream covers the memory latency at the per-core bandwidth (8 lines measured best: +30 %
/// over none, against 4 and 16 lines).
const PREFETCH_BYTES: usize = 8 * 64;

/// Hints the CPU to fetch the cache line holding `p`. Never faults, whatever the address.
#[inline(always)]
fn prefetch<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: prefetch instructions do not access memory architecturally and never fault.
    unsafe {
        std::arch::x86_64::_mm_prefetch(p as *const i8, std::arch::x86_64::_MM_HINT_T0);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

/// Loads `W` lanes per population from `rd[i] + x + l`, collides, stores to `wr[i] + x + l`,
/// and, in an odd step across the periodic x seam, stores the seam lanes to their real
/// destinations too.
///
/// # Safety
/// All `rd[i] + x + l` and `wr[i] + x + l` must be in the buffer and owned by the cells of this
/// chunk (ghost cells count as owned by the cell whose seam link they stand for).
#[inline(always)]
unsafe fn chunk<T: Real, S: Stencil<Q>, const Q: usize, const W: usize>(
    pops: *mut T,
    rd: &[usize; Q],
    wr: &[usize; Q],
    x: usize,
    p: &CollideParams<T>,
    seam: Option<&Seam<Q>>,
) {
    let mut f = [[T::default(); W]; Q];
    crate::unroll_q!(i < Q, {
        prefetch(pops.wrapping_add(rd[i] + x + PREFETCH_BYTES / std::mem::size_of::<T>()));
        f[i] = std::ptr::read_unaligned(pops.add(rd[i] + x) as *const [T; W]);
    });
    collide::<T, S, Q, W>(&mut f, p);
    crate::unroll_q!(i < Q, {
        std::ptr::write_unaligned(pops.add(wr[i] + x) as *mut [T; W], f[i]);
    });
    // The seam lanes are copied from where the vector store just put them (the ghost cells), so
    // that no lane of `f` is indexed at run time, which would force `f` out of registers.
    if let Some(seam) = seam {
        if x == 0 {
            crate::unroll_q!(i < Q, {
                if S::E[i][0] == -1 {
                    *pops.add(seam.lo[i]) = *pops.add(wr[i]);
                }
            });
        }
        if x + W >= seam.nx {
            crate::unroll_q!(i < Q, {
                if S::E[i][0] == 1 {
                    *pops.add(seam.hi[i]) = *pops.add(wr[i] + seam.nx - 1);
                }
            });
        }
    }
}

/// Updates cells `x .. end` with chunks of `W` lanes, then of 8, 4, 2 and 1 lanes for the
/// remainder, so that short runs and row ends still use vector instructions.
///
/// # Safety
/// As [`chunk`] for every cell of the range.
#[inline(always)]
unsafe fn chunks<T: Real, S: Stencil<Q>, const Q: usize, const W: usize>(
    pops: *mut T,
    rd: &[usize; Q],
    wr: &[usize; Q],
    mut x: usize,
    end: usize,
    p: &CollideParams<T>,
    seam: Option<&Seam<Q>>,
) {
    while x + W <= end {
        chunk::<T, S, Q, W>(pops, rd, wr, x, p, seam);
        x += W;
    }
    if W > 8 && x + 8 <= end {
        chunk::<T, S, Q, 8>(pops, rd, wr, x, p, seam);
        x += 8;
    }
    if W > 4 && x + 4 <= end {
        chunk::<T, S, Q, 4>(pops, rd, wr, x, p, seam);
        x += 4;
    }
    if W > 2 && x + 2 <= end {
        chunk::<T, S, Q, 2>(pops, rd, wr, x, p, seam);
        x += 2;
    }
    while x < end {
        chunk::<T, S, Q, 1>(pops, rd, wr, x, p, seam);
        x += 1;
    }
}

/// Even step of row `r`: collide every fluid cell in place, then fill the row's ghost cells
/// with the values the odd step will read across the periodic x seam.
///
/// # Safety
/// `ctx.pops` must point to `Q * ctx.stride` valid elements; concurrent calls must be for
/// different rows.
#[inline(always)]
pub unsafe fn even_row<T: Real, S: Stencil<Q>, const Q: usize, const W: usize>(
    ctx: &Ctx<'_, T>,
    r: usize,
) {
    let base = ctx.layout.row(r);
    let mut rd = [0usize; Q];
    let mut wr = [0usize; Q];
    for i in 0..Q {
        rd[i] = i * ctx.stride + base;
        wr[i] = S::OPP[i] * ctx.stride + base;
    }
    let row_plan = &ctx.plan.rows[r];
    let sums = &mut *ctx.exchange.add(r);
    for s in sums.iter_mut() {
        *s = [0.0; 7];
    }
    for &[s, e] in &row_plan.fluid {
        chunks::<T, S, Q, W>(
            ctx.pops,
            &rd,
            &wr,
            s as usize,
            e as usize,
            &ctx.params,
            None,
        );
    }
    for &x in row_plan.pressure.iter().chain(&row_plan.partial) {
        even_cell_general::<T, S, Q>(ctx, x as usize, r, &row_plan.bodies, sums);
    }
    if ctx.bodies.surface == BodySurface::Interpolated && !row_plan.moving.is_empty() {
        // f*_i(x) of every body link, from slot -i of x, before the cell x + e_i's odd step
        // may overwrite it.
        let saved = &mut *ctx.bodies.saved.add(r);
        for (v, l) in saved.iter_mut().zip(&row_plan.moving) {
            v[0] = (*ctx
                .pops
                .add(S::OPP[l.dir as usize] * ctx.stride + base + l.x as usize))
            .to_f64();
        }
    }
    if ctx.x_periodic {
        let nx = ctx.dims.nx;
        for k in 0..Q {
            let a = k * ctx.stride + base;
            // Slot k is read at x - 1 by cells at x = 0 when e_k points to -x, at x + 1 by
            // cells at x = nx - 1 when it points to +x.
            match S::E[k][0] {
                -1 => *ctx.pops.add(a - 1) = *ctx.pops.add(a + nx - 1),
                1 => *ctx.pops.add(a + nx) = *ctx.pops.add(a),
                _ => {}
            }
        }
    }
}

/// Index of the row at (y + dy, z + dz), wrapped periodically on both axes. Only used for
/// interior cells, whose links stay inside the domain or cross periodic faces.
#[inline(always)]
fn row_index(dims: &Dims, y: usize, z: usize, dy: i32, dz: i32) -> usize {
    let wrap = |c: usize, d: i32, n: usize| (c as i64 + d as i64).rem_euclid(n as i64) as usize;
    wrap(y, dy, dims.ny) + dims.ny * wrap(z, dz, dims.nz)
}

/// Odd step of row `r`.
///
/// # Safety
/// As [`even_row`].
#[inline(always)]
pub unsafe fn odd_row<T: Real, S: Stencil<Q>, const Q: usize, const W: usize>(
    ctx: &Ctx<'_, T>,
    r: usize,
) {
    let dims = &ctx.dims;
    let (y, z) = (r % dims.ny, r / dims.ny);
    let row_plan = &ctx.plan.rows[r];
    let sums = &mut *ctx.exchange.add(r);
    if !row_plan.interior.is_empty() {
        // Upstream (read) and downstream (write) row offsets of every direction, shifted by
        // -e_x and +e_x: the x = -1 and x = nx positions are the ghost cells.
        let mut rd = [0usize; Q];
        let mut wr = [0usize; Q];
        let mut seam = Seam {
            nx: dims.nx,
            lo: [0; Q],
            hi: [0; Q],
        };
        for i in 0..Q {
            let e = S::E[i];
            let src = ctx.layout.row(row_index(dims, y, z, -e[1], -e[2]));
            let dst = ctx.layout.row(row_index(dims, y, z, e[1], e[2]));
            rd[i] = (S::OPP[i] * ctx.stride + src).wrapping_add_signed(-(e[0] as isize));
            wr[i] = (i * ctx.stride + dst).wrapping_add_signed(e[0] as isize);
            seam.lo[i] = i * ctx.stride + dst + dims.nx - 1;
            seam.hi[i] = i * ctx.stride + dst;
        }
        let seam = ctx.x_periodic.then_some(&seam);
        let row = ctx.layout.row(r);
        for l in &row_plan.obstacle {
            let i = l.dir as usize;
            let solid = S::OPP[i] * ctx.stride + upstream_offset(ctx, l.solid, l.solid_row, l.seam);
            *ctx.pops.add(solid) = *ctx.pops.add(i * ctx.stride + row + l.x as usize);
        }
        // Bounce-back from a moving body (Ladd 1994) around the vector path, in segments of
        // whole cells whose links fit the stack buffer (`moving_before`, `moving_after`).
        let moving = &row_plan.moving;
        let mut buf = [std::mem::MaybeUninit::<[f64; 4]>::uninit(); LINK_SEGMENT];
        let (mut k0, mut x0, mut run) = (0usize, 0u32, 0usize);
        loop {
            let (k1, x1) = if moving.len() - k0 <= LINK_SEGMENT {
                (moving.len(), dims.nx as u32)
            } else {
                // Cut before the first link of the cell that would not fit (a cell has fewer
                // than Q links, so the segment is never empty).
                let mut k1 = k0 + LINK_SEGMENT;
                while moving[k1 - 1].x == moving[k1].x {
                    k1 -= 1;
                }
                (k1, moving[k1].x)
            };
            let seg = &moving[k0..k1];
            let interpolated = ctx.bodies.surface == BodySurface::Interpolated;
            if interpolated {
                let scratch = &mut (&mut *ctx.bodies.saved.add(r))[k0..k1];
                moving_before_interpolated::<T, S, Q>(ctx, seg, y, z, row, sums, scratch);
            } else {
                moving_before::<T, S, Q>(ctx, seg, y, z, row, sums, &mut buf);
            }
            let runs = &row_plan.interior;
            while run < runs.len() && runs[run][0] < x1 {
                let [s, e] = runs[run];
                let (s, e) = (s.max(x0), e.min(x1));
                chunks::<T, S, Q, W>(
                    ctx.pops,
                    &rd,
                    &wr,
                    s as usize,
                    e as usize,
                    &ctx.params,
                    seam,
                );
                if runs[run][1] > x1 {
                    break;
                }
                run += 1;
            }
            if interpolated {
                let scratch = &(&*ctx.bodies.saved.add(r))[k0..k1];
                moving_after_interpolated::<T, S, Q>(ctx, seg, row, sums, scratch);
            } else {
                moving_after::<T, S, Q>(ctx, seg, row, sums, &buf);
            }
            if k1 == moving.len() {
                break;
            }
            (k0, x0) = (k1, x1);
        }
        for l in &row_plan.obstacle {
            let i = l.dir as usize;
            let solid = S::OPP[i] * ctx.stride + solid_offset(ctx, l.solid, l.solid_row);
            *ctx.pops.add(i * ctx.stride + row + l.x as usize) = *ctx.pops.add(solid);
        }
    }
    for &x in &row_plan.boundary {
        odd_cell_general::<T, S, Q>(ctx, x as usize, y, z, &row_plan.bodies, sums);
    }
}

/// Reads the (weight-shifted) populations arriving at cell (x, y, z) in an odd step, resolving
/// every link; populations arriving through a pressure face are set by [`close_pressure`].
/// Populations arriving from a moving body carry the moving-wall correction; `on_load(body,
/// force, lever arm, injected mass)` receives the momentum each such link exchanges and the mass
/// its correction puts into the fluid.
///
/// # Safety
/// `pops` must point to `Q * stride` valid elements.
#[allow(clippy::too_many_arguments)]
#[inline]
pub unsafe fn gather_odd<T: Real, S: Stencil<Q>, const Q: usize>(
    pops: *const T,
    stride: usize,
    layout: &MemLayout,
    dims: &Dims,
    faces: &[FaceBoundary; 6],
    flags: &[u8],
    bodies: &Bodies<'_>,
    pos: [usize; 3],
    mut on_load: impl FnMut(u32, [f64; 3], [f64; 3], f64),
) -> [T; Q] {
    let c = layout.of(dims.index(pos[0], pos[1], pos[2]));
    let mut f = [T::default(); Q];
    let mut open = None;
    let mut unknown = [false; Q];
    for (i, fi) in f.iter_mut().enumerate() {
        let e = S::E[i];
        let back = [-e[0], -e[1], -e[2]];
        *fi = match classify(dims, faces, pos, back, |n| flags[n] != 0) {
            Link::Fluid(n) => *pops.add(S::OPP[i] * stride + layout.of(n)),
            Link::Bounce(u) => match bodies.at(dims, faces, pos, back) {
                Some(b) => {
                    let (u, arm) = bodies.link_velocity(b, pos, back);
                    let corr = 6.0 * S::W[i] * dot(e, u);
                    let v = (*pops.add(i * stride + c)).to_f64();
                    on_load(b, link_force(back, v, -corr, u), arm, corr);
                    T::from_f64(v + corr)
                }
                None => {
                    let corr = 6.0 * S::W[i] * dot(e, u);
                    *pops.add(i * stride + c) + T::from_f64(corr)
                }
            },
            Link::Open(rho) => {
                unknown[i] = true;
                open = Some(rho);
                T::default()
            }
        };
    }
    if let Some(rho) = open {
        close_pressure_shifted::<T, S, Q>(&mut f, &unknown, rho);
    }
    f
}

/// The links of cell `pos` that arrive through a pressure face, and that face's density.
pub fn pressure_links<S: Stencil<Q>, const Q: usize>(
    dims: &Dims,
    faces: &[FaceBoundary; 6],
    flags: &[u8],
    pos: [usize; 3],
) -> Option<([bool; Q], f64)> {
    // Only pressure faces open links; without one there is nothing to find.
    if !faces
        .iter()
        .any(|f| matches!(f, FaceBoundary::Pressure { .. }))
    {
        return None;
    }
    let mut unknown = [false; Q];
    let mut open = None;
    for (i, u) in unknown.iter_mut().enumerate() {
        let e = S::E[i];
        if let Link::Open(rho) =
            classify(dims, faces, pos, [-e[0], -e[1], -e[2]], |n| flags[n] != 0)
        {
            *u = true;
            open = Some(rho);
        }
    }
    open.map(|rho| (unknown, rho))
}

/// Density-imposing closure for the populations arriving through a pressure face, after Zou and
/// He (1997, Phys. Fluids 9:1591): the unknown populations are the bounce-back of the known
/// opposite ones plus the equilibrium difference, f_i = f_-i + 6 w_i rho_b (e_i . u), which
/// bounces back the non-equilibrium part (so the shear stress of the cell is kept), with the
/// velocity u along the face normal chosen so that the cell's density is exactly rho_b. The
/// normal is the weighted mean direction of the unknown links, which for a plane face is the face
/// normal and also covers the cells next to a wall, where some of the links through the face are
/// bounce-back links. The pressure is imposed at the cell centres of the boundary layer; the
/// tangential velocity there is left free (Zou and He's transverse correction is not applied).
pub fn close_pressure<S: Stencil<Q>, const Q: usize>(
    f: &mut [f64; Q],
    unknown: &[bool; Q],
    rho_b: f64,
) {
    let mut s = [0.0; 3];
    let mut known = 0.0;
    let mut mirrored = 0.0;
    for i in 0..Q {
        if unknown[i] {
            for (a, sa) in s.iter_mut().enumerate() {
                *sa += S::W[i] * S::E[i][a] as f64;
            }
            mirrored += f[S::OPP[i]];
        } else {
            known += f[i];
        }
    }
    let norm = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
    if norm == 0.0 {
        return;
    }
    let alpha = (rho_b - known - mirrored) / (6.0 * rho_b * norm);
    let u = s.map(|v| alpha * v / norm);
    for i in 0..Q {
        if unknown[i] {
            f[i] = f[S::OPP[i]] + 6.0 * S::W[i] * rho_b * dot(S::E[i], u);
        }
    }
}

/// [`close_pressure`] on weight-shifted values of the storage type.
fn close_pressure_shifted<T: Real, S: Stencil<Q>, const Q: usize>(
    f: &mut [T; Q],
    unknown: &[bool; Q],
    rho_b: f64,
) {
    let mut g = [0.0; Q];
    for i in 0..Q {
        g[i] = f[i].to_f64() + S::W[i];
    }
    close_pressure::<S, Q>(&mut g, unknown, rho_b);
    for i in 0..Q {
        if unknown[i] {
            f[i] = T::from_f64(g[i] - S::W[i]);
        }
    }
}

/// Even step of a cell off the vector path: a cell with links through a pressure face (its own
/// slots hold the populations in natural order except those arriving through the face, which the
/// closure sets before the collision) or a partially saturated cell (PSM collision, its load
/// added to the row's sums).
///
/// # Safety
/// As [`even_row`].
// Inlined into the dispatched row functions, so that the collision's mul_add compiles to FMA
// instructions rather than calls to the software fma.
#[inline(always)]
unsafe fn even_cell_general<T: Real, S: Stencil<Q>, const Q: usize>(
    ctx: &Ctx<'_, T>,
    x: usize,
    r: usize,
    row_bodies: &[u32],
    sums: &mut [[f64; 7]],
) {
    let dims = &ctx.dims;
    let (y, z) = (r % dims.ny, r / dims.ny);
    let m = ctx.layout.row(r) + x;
    let mut f = [[T::default(); 1]; Q];
    let mut g = [T::default(); Q];
    for i in 0..Q {
        g[i] = *ctx.pops.add(i * ctx.stride + m);
    }
    if let Some((unknown, rho)) = pressure_links::<S, Q>(dims, ctx.faces, ctx.flags, [x, y, z]) {
        close_pressure_shifted::<T, S, Q>(&mut g, &unknown, rho);
    }
    for i in 0..Q {
        f[i][0] = g[i];
    }
    collide::<T, S, Q, 1>(&mut f, &ctx.params);
    partial_update::<T, S, Q>(ctx, [x, y, z], &g, &mut f, row_bodies, sums);
    for i in 0..Q {
        *ctx.pops.add(S::OPP[i] * ctx.stride + m) = f[i][0];
    }
}

/// Replaces the fluid collision `f` of cell `pos` (pre-collision values `pre`) by the PSM update
/// if the cell is partially saturated, and adds the solid's load to its row slot.
#[inline]
fn partial_update<T: Real, S: Stencil<Q>, const Q: usize>(
    ctx: &Ctx<'_, T>,
    pos: [usize; 3],
    pre: &[T; Q],
    f: &mut [[T; 1]; Q],
    row_bodies: &[u32],
    sums: &mut [[f64; 7]],
) {
    let c = ctx.dims.index(pos[0], pos[1], pos[2]);
    let eps = ctx.partial.cells.fraction(c);
    if eps <= 0.0 {
        return;
    }
    let body = ctx.partial.cells.owner(c);
    let centre = [pos[0] as f64, pos[1] as f64, ctx.bodies.node_z(pos[2])];
    let (u_s, arm) = match ctx.bodies.motion.get(body as usize) {
        Some(m) => m.surface_velocity(centre, &ctx.bodies.periods),
        None => ([0.0; 3], [0.0; 3]),
    };
    let g_pre: [f64; Q] = std::array::from_fn(|i| pre[i].to_f64());
    let mut g_post: [f64; Q] = std::array::from_fn(|i| f[i][0].to_f64());
    let b = weighting(eps, ctx.partial.tau_plus);
    let load = collide_partial::<S, Q>(&g_pre, &mut g_post, b, u_s, ctx.partial.force);
    for i in 0..Q {
        f[i][0] = T::from_f64(g_post[i]);
    }
    if body != NO_BODY {
        if let Some(k) = row_bodies.iter().position(|&v| v == body) {
            add_load(&mut sums[k], load, arm, 0.0);
        }
    }
}

#[inline]
fn dot(e: [i32; 3], u: [f64; 3]) -> f64 {
    e[0] as f64 * u[0] + e[1] as f64 * u[1] + e[2] as f64 * u[2]
}

/// Odd step of one cell with boundary links; the momentum it exchanges with bodies is added to
/// the row's sums (`row_bodies` maps a body to its slot).
///
/// # Safety
/// As [`odd_row`].
// Inlined into the dispatched row functions, so that the collision's mul_add compiles to FMA
// instructions rather than calls to the software fma.
#[inline(always)]
unsafe fn odd_cell_general<T: Real, S: Stencil<Q>, const Q: usize>(
    ctx: &Ctx<'_, T>,
    x: usize,
    y: usize,
    z: usize,
    row_bodies: &[u32],
    sums: &mut [[f64; 7]],
) {
    let dims = &ctx.dims;
    let c = ctx.layout.of(dims.index(x, y, z));
    let load = |sums: &mut [[f64; 7]], b: u32, f: [f64; 3], arm: [f64; 3], injected: f64| {
        if let Some(k) = row_bodies.iter().position(|&v| v == b) {
            add_load(&mut sums[k], f, arm, injected);
        }
    };
    let f_in = gather_odd::<T, S, Q>(
        ctx.pops,
        ctx.stride,
        &ctx.layout,
        dims,
        ctx.faces,
        ctx.flags,
        &ctx.bodies,
        [x, y, z],
        |b, f, arm, injected| load(sums, b, f, arm, injected),
    );
    let mut f = [[T::default(); 1]; Q];
    for i in 0..Q {
        f[i][0] = f_in[i];
    }
    collide::<T, S, Q, 1>(&mut f, &ctx.params);
    partial_update::<T, S, Q>(ctx, [x, y, z], &f_in, &mut f, row_bodies, sums);
    for i in 0..Q {
        let out = f[i][0];
        let e = S::E[i];
        match classify(dims, ctx.faces, [x, y, z], e, |n| ctx.flags[n] != 0) {
            Link::Fluid(n) => *ctx.pops.add(i * ctx.stride + ctx.layout.of(n)) = out,
            Link::Bounce(u) => match ctx.bodies.at(dims, ctx.faces, [x, y, z], e) {
                Some(b) => {
                    let (u, arm) = ctx.bodies.link_velocity(b, [x, y, z], e);
                    let corr = 6.0 * S::W[i] * dot(e, u);
                    let v = out.to_f64();
                    load(sums, b, link_force(e, v, corr, u), arm, -corr);
                    *ctx.pops.add(S::OPP[i] * ctx.stride + c) = T::from_f64(v - corr);
                }
                None => {
                    let corr = 6.0 * S::W[i] * dot(e, u);
                    *ctx.pops.add(S::OPP[i] * ctx.stride + c) = out - T::from_f64(corr);
                }
            },
            // Leaves through a pressure face: the closure replaces what would come back.
            Link::Open(_) => {}
        }
    }
}

macro_rules! dispatched {
    ($name:ident, $generic:ident, $features:literal) => {
        /// Row update compiled for one instruction-set level.
        ///
        /// # Safety
        /// As the generic row function, and the CPU must support the enabled features.
        #[target_feature(enable = $features)]
        pub unsafe fn $name<T: Real, S: Stencil<Q>, const Q: usize, const W: usize>(
            ctx: &Ctx<'_, T>,
            r: usize,
        ) {
            $generic::<T, S, Q, W>(ctx, r)
        }
    };
}

dispatched!(even_row_avx512, even_row, "avx512f,avx512vl,avx2,fma");
dispatched!(odd_row_avx512, odd_row, "avx512f,avx512vl,avx2,fma");
dispatched!(even_row_avx2, even_row, "avx2,fma");
dispatched!(odd_row_avx2, odd_row, "avx2,fma");
