//! The fluid lattice: populations, solid flags, boundaries and the time step.

use std::any::TypeId;
use std::marker::PhantomData;

use rayon::prelude::*;

use crate::body::{BodyLoad, BodyMotion, BodySurface, Periods, NO_BODY};
use crate::boundary::{Dims, FaceBoundary};
use crate::kernel::aa::{self, Bodies, Ctx, Partial};
use crate::kernel::plan::{mark_neighbour_rows, CellChange, Plan};
use crate::kernel::CollideParams;
use crate::psm::PartialCells;
use crate::storage::{padded_stride, MemLayout, PopulationBuffer};
use crate::{Collision, LbmError, Real, Relaxation, Stencil};

mod snapshot;

pub use snapshot::LatticeSnapshot;

/// Instruction-set level the kernels were dispatched to at construction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimdLevel {
    /// AVX-512 F/VL with FMA.
    Avx512,
    /// AVX2 with FMA.
    Avx2,
    /// Whatever the compilation target allows (SSE2 on x86-64).
    Baseline,
}

impl SimdLevel {
    /// The best level this CPU supports.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512vl")
                && std::arch::is_x86_feature_detected!("fma")
            {
                return SimdLevel::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                return SimdLevel::Avx2;
            }
        }
        SimdLevel::Baseline
    }
}

/// What [`Lattice::cover_cells_with`] does with the mass of the cells bodies cover and the
/// cells it refills where they leave.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CoverMass {
    /// The covered cells' mass leaves the fluid and the refilled cells' mass is new, and the
    /// moving-wall injection is kept: bodies placed into a prepared fluid displace their volume
    /// of it out of the box, as if the box had been filled around them.
    Displace,
    /// Covered minus refilled mass, and the moving-wall injection, are returned as a uniform
    /// density shift: the total fluid mass is conserved to rounding. In a closed box the mean
    /// pressure then follows the number of fluid cells, so a body whose cell count changes as
    /// it crosses the lattice (the staircase) changes the pressure by K_f dN / N_f.
    Conserve,
    /// The fluid keeps its density when the bodies' cell count changes: mass is conserved as
    /// with `Conserve`, except that a net change of the number of covered cells (the
    /// staircase of a grain crossing the lattice, or overlapping another) takes its cells out
    /// of the fluid, or gives them to it, at the reference density 1. A rigid grain's volume
    /// does not change as it moves, so a change of its cell count is no change of pore volume
    /// and must make no pore pressure; the pore fluid is squeezed only by the bodies' moving
    /// surfaces and by moving faces. The mass so taken out is counted
    /// ([`Lattice::covering_mass`]); the mean density then stays where it was to
    /// (rho - 1) dN / N_f, the second order.
    #[default]
    KeepDensity,
}

/// Values per cell in the covering terms of [`Lattice::cover_cells_local`]: kind (0 covered,
/// 1 refilled), body, mass, momentum to the body (3), lever arm (3).
pub const COVER_TERM: usize = 9;

/// The whole lattice's totals [`Lattice::finish_cover`] needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoverTotals {
    /// Mass the moving-wall corrections injected over the last step pair
    /// ([`Lattice::injected_mass`]).
    pub injected_mass: f64,
    /// Fluid cells after the covering (what the density shift spreads over).
    pub fluid_cells: usize,
}

/// Geometry and physics of a lattice, all in lattice units.
#[derive(Debug, Clone, PartialEq)]
pub struct LatticeConfig {
    /// Extent in cells (each at least 1; an axis with a wall or pressure face needs at least 2).
    pub dims: Dims,
    /// Boundary of each face, order x-, x+, y-, y+, z-, z+.
    pub faces: [FaceBoundary; 6],
    /// Collision operator.
    pub collision: Collision,
    /// Viscous relaxation time tau (> 1/2).
    pub tau: f64,
}

/// A D3Qq lattice with populations stored as `T`.
pub struct Lattice<T: Real, S: Stencil<Q>, const Q: usize> {
    dims: Dims,
    faces: [FaceBoundary; 6],
    collision: Collision,
    relax: Relaxation,
    flags: Vec<u8>,
    /// Number of zero entries of `flags`, kept with them (so that the density shift of every
    /// step pair needs no count over the lattice).
    fluid: usize,
    pops: PopulationBuffer<T>,
    stride: usize,
    layout: MemLayout,
    force: [f64; 3],
    steps: u64,
    /// `true` after an even AA step: populations sit in the opposite slots of their cell.
    swapped: bool,
    plan: Plan,
    dirty_rows: Vec<bool>,
    plan_dirty: bool,
    owner: Vec<u32>,
    bodies: Vec<BodyMotion>,
    body_radius: Vec<f64>,
    surface: BodySurface,
    saved: Vec<Vec<aa::LinkScratch>>,
    partial: PartialCells,
    exchange: Vec<Vec<[f64; 7]>>,
    covering_mass: f64,
    /// The node coordinate along z of each plane and the periods of the whole lattice, for a
    /// slab of one ([`Lattice::set_slab_geometry`]); no planes and `None` otherwise.
    z_nodes: Vec<f64>,
    slab_periods: Option<Periods>,
    simd: SimdLevel,
    _stencil: PhantomData<S>,
}

/// Density and velocity of one cell, lattice units.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CellMoments {
    /// Density (reference 1).
    pub density: f64,
    /// Half-force corrected velocity (sum f e + F/2) / rho.
    pub velocity: [f64; 3],
}

impl<T: Real, S: Stencil<Q>, const Q: usize> Lattice<T, S, Q> {
    /// Allocates a lattice filled with fluid at rest at density 1.
    pub fn new(config: &LatticeConfig) -> Result<Self, LbmError> {
        let d = config.dims;
        if d.nx == 0 || d.ny == 0 || d.nz == 0 {
            return Err(LbmError::InvalidDimensions {
                nx: d.nx,
                ny: d.ny,
                nz: d.nz,
                allowed: "at least one cell along every axis",
            });
        }
        let cells =
            d.nx.checked_mul(d.ny)
                .and_then(|v| v.checked_mul(d.nz))
                .unwrap_or(usize::MAX);
        if cells > (u32::MAX as usize) {
            return Err(LbmError::InvalidDimensions {
                nx: d.nx,
                ny: d.ny,
                nz: d.nz,
                allowed: "at most 2^32 cells per lattice (split larger domains)",
            });
        }
        for (a, axis) in ['x', 'y', 'z'].into_iter().enumerate() {
            let lo = matches!(config.faces[2 * a], FaceBoundary::Periodic);
            let hi = matches!(config.faces[2 * a + 1], FaceBoundary::Periodic);
            if lo != hi {
                return Err(LbmError::UnpairedPeriodic { axis });
            }
        }
        for f in &config.faces {
            if let FaceBoundary::Pressure { density_lu } = f {
                if !(density_lu.is_finite() && *density_lu > 0.0) {
                    return Err(LbmError::InvalidParameter {
                        name: "density_lu",
                        value: *density_lu,
                        allowed: "a positive finite density (reference 1)",
                    });
                }
            }
        }
        let relax = config.collision.relaxation(config.tau)?;
        let layout = MemLayout::new::<T>(d.nx);
        let stride = padded_stride::<T>(d.rows() * layout.pitch, Q);
        let bytes = (Q * stride).saturating_mul(std::mem::size_of::<T>());
        if bytes > physical_memory_bytes() {
            return Err(LbmError::InvalidDimensions {
                nx: d.nx,
                ny: d.ny,
                nz: d.nz,
                allowed: "a lattice whose populations fit in this machine's memory",
            });
        }
        let pops = PopulationBuffer::zeroed(Q * stride).ok_or(LbmError::InvalidDimensions {
            nx: d.nx,
            ny: d.ny,
            nz: d.nz,
            allowed: "a lattice that fits in memory",
        })?;
        let mut lat = Self {
            dims: d,
            faces: config.faces,
            collision: config.collision,
            relax,
            flags: vec![0; d.cells()],
            fluid: d.cells(),
            pops,
            stride,
            layout,
            force: [0.0; 3],
            steps: 0,
            swapped: false,
            plan: Plan::default(),
            dirty_rows: vec![false; d.rows()],
            plan_dirty: true,
            owner: vec![NO_BODY; d.cells()],
            bodies: Vec::new(),
            body_radius: Vec::new(),
            surface: BodySurface::default(),
            saved: vec![Vec::new(); d.rows()],
            partial: PartialCells::default(),
            exchange: vec![Vec::new(); d.rows()],
            covering_mass: 0.0,
            z_nodes: Vec::new(),
            slab_periods: None,
            simd: SimdLevel::detect(),
            _stencil: PhantomData,
        };
        lat.fill_equilibrium(|_| (1.0, [0.0; 3]));
        Ok(lat)
    }

    /// Lattice extent.
    pub fn dims(&self) -> Dims {
        self.dims
    }

    /// Face boundaries.
    pub fn faces(&self) -> &[FaceBoundary; 6] {
        &self.faces
    }

    /// Sets the velocity (lattice units) of the moving wall on face `face` (0..6 as in
    /// [`LatticeConfig::faces`]: x-, x+, y-, y+, z-, z+) from the next step on. The kernel reads
    /// the wall velocity every step, so the plan is not rebuilt.
    ///
    /// A velocity component normal to the face is allowed: the wall stays at its lattice
    /// position and Ladd's moving-wall term then lets the mass flux rho_0 u_n (per unit area
    /// and time) through it, the fluid a piston at that face would displace. This is the
    /// linear-acoustic (transpiration) model of a piston, valid while the wall's displacement
    /// stays far below one cell (e.g. the platen of an undrained loading test, whose strain is
    /// of order 1e-4).
    pub fn set_moving_wall_velocity_lu(
        &mut self,
        face: usize,
        velocity_lu: [f64; 3],
    ) -> Result<(), LbmError> {
        let speed = velocity_lu.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !(speed.is_finite() && speed < 0.1) {
            return Err(LbmError::InvalidParameter {
                name: "velocity_lu",
                value: speed,
                allowed: "a finite wall speed below 0.1 in lattice units (Mach < 0.17)",
            });
        }
        match self.faces.get_mut(face) {
            Some(FaceBoundary::MovingWall { velocity_lu: v }) => {
                *v = velocity_lu;
                Ok(())
            }
            _ => Err(LbmError::InvalidParameter {
                name: "face",
                value: face as f64,
                allowed: "a face (0..6) built as a moving wall",
            }),
        }
    }

    /// Collision operator.
    pub fn collision(&self) -> Collision {
        self.collision
    }

    /// Relaxation rates.
    pub fn relaxation(&self) -> Relaxation {
        self.relax
    }

    /// Time steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Instruction-set level in use.
    pub fn simd(&self) -> SimdLevel {
        self.simd
    }

    /// Restricts the kernels to a lower instruction-set level (for testing and comparison).
    pub fn set_simd(&mut self, level: SimdLevel) {
        let best = SimdLevel::detect();
        self.simd = match (best, level) {
            (SimdLevel::Baseline, _) => SimdLevel::Baseline,
            (SimdLevel::Avx2, SimdLevel::Avx512) => SimdLevel::Avx2,
            (_, l) => l,
        };
    }

    /// Uniform body-force density F (lattice units, force per volume), applied by Guo forcing.
    pub fn set_body_force(&mut self, force_lu: [f64; 3]) {
        self.force = force_lu;
    }

    /// Current body-force density (lattice units).
    pub fn body_force(&self) -> [f64; 3] {
        self.force
    }

    /// `true` if cell `c` (linear index) is solid.
    pub fn is_solid(&self, c: usize) -> bool {
        self.flags[c] != 0
    }

    /// Solid flags, one per cell (non-zero = solid).
    pub fn flags(&self) -> &[u8] {
        &self.flags
    }

    /// Marks cell (x, y, z) solid or fluid. A cell turned back to fluid is refilled with the
    /// equilibrium at density 1 and zero velocity.
    pub fn set_solid(&mut self, x: usize, y: usize, z: usize, solid: bool) -> Result<(), LbmError> {
        let d = self.dims;
        if x >= d.nx || y >= d.ny || z >= d.nz {
            return Err(LbmError::OutOfBounds {
                x,
                y,
                z,
                nx: d.nx,
                ny: d.ny,
                nz: d.nz,
            });
        }
        let c = d.index(x, y, z);
        let was = self.flags[c] != 0;
        self.flags[c] = u8::from(solid);
        self.fluid = self.fluid + usize::from(was) - usize::from(solid);
        self.owner[c] = NO_BODY;
        if was && !solid {
            let feq = equilibrium::<S, Q>(1.0, [0.0; 3]);
            self.write_cell(c, &feq);
        }
        if was != solid {
            self.mark_dirty(y, z);
        }
        Ok(())
    }

    fn mark_dirty(&mut self, y: usize, z: usize) {
        mark_neighbour_rows(&self.dims, &self.faces, y, z, &mut self.dirty_rows);
        self.plan_dirty = true;
    }

    /// Periodic lengths of the axes (lattice units), `None` where bounded.
    pub fn periods(&self) -> Periods {
        let d = self.dims;
        Periods([0, 1, 2].map(|a| {
            matches!(self.faces[2 * a], FaceBoundary::Periodic).then_some(d.extent(a) as f64)
        }))
    }

    /// Makes this lattice a slab of a larger one for the bodies' geometry: its plane z is plane
    /// `planes[z]` of the whole lattice, whose periodic lengths are `periods`. Body centres
    /// ([`BodyMotion::centre_lu`]) are then node coordinates of the whole lattice, and every
    /// link midpoint, wall distance and lever arm is computed from the same numbers as there
    /// (a halo plane across a periodic seam has the coordinate of the plane it copies, not one
    /// beyond the period, whose minimum image would round differently). Faces the slab shares
    /// with other slabs are not periodic in the slab, whatever the whole lattice's are.
    pub fn set_slab_geometry(
        &mut self,
        planes: &[usize],
        periods: Periods,
    ) -> Result<(), LbmError> {
        if planes.len() != self.dims.nz {
            return Err(LbmError::InvalidParameter {
                name: "slab planes",
                value: planes.len() as f64,
                allowed: "one plane of the whole lattice per z-plane of the slab",
            });
        }
        self.z_nodes = planes.iter().map(|&z| z as f64).collect();
        self.slab_periods = Some(periods);
        Ok(())
    }

    /// Periodic lengths the bodies' geometry uses: the whole lattice's in a slab, else
    /// [`Lattice::periods`].
    pub fn body_periods(&self) -> Periods {
        self.slab_periods.unwrap_or_else(|| self.periods())
    }

    /// Sets the kinematics of the moving bodies (lattice units); body `b` is `motion[b]`.
    pub fn set_body_motion(&mut self, motion: &[BodyMotion]) {
        self.bodies.clear();
        self.bodies.extend_from_slice(motion);
    }

    /// Kinematics of the moving bodies.
    pub fn body_motion(&self) -> &[BodyMotion] {
        &self.bodies
    }

    /// Sets the radius of each moving body (lattice spacings; body `b` is a sphere of radius
    /// `radius_lu[b]` about its `BodyMotion::centre_lu`), which [`BodySurface::Interpolated`]
    /// needs for each link's wall distance. A body without a radius gives its links q = 1/2.
    /// Like the kinematics this is set by the coupling before every step pair, so it is not
    /// part of the snapshot.
    pub fn set_body_radii(&mut self, radius_lu: &[f64]) {
        self.body_radius.clear();
        self.body_radius.extend_from_slice(radius_lu);
    }

    /// Chooses how populations bounce back from the bodies (default half-way).
    pub fn set_body_surface(&mut self, surface: BodySurface) {
        self.surface = surface;
    }

    /// How populations bounce back from the bodies.
    pub fn body_surface(&self) -> BodySurface {
        self.surface
    }

    /// The kernel's current per-row plan (re-planned lazily at the next step if marked dirty).
    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// Body owning each cell ([`NO_BODY`] for fluid cells and resting obstacles).
    pub fn owners(&self) -> &[u32] {
        &self.owner
    }

    /// Sets the partially saturated cells (Noble and Torczynski 1998, see [`crate::psm`]):
    /// `fraction[c]` is the solid volume fraction eps of cell `c` in [0, 1] (0: plain fluid) and
    /// `owner[c]` the body it belongs to, an index below the number of bodies given to
    /// [`Lattice::set_body_motion`], or [`NO_BODY`] for a resting solid. Cells marked solid
    /// (obstacles, bodies coupled by bounce-back) ignore their fraction. As for
    /// [`Lattice::cover_cells`], the storage must be in natural order (an even number of steps
    /// taken), since the load of a body is summed over a step pair. No population is changed: a
    /// cell a body leaves simply goes on as fluid. Only the rows whose partially saturated cells
    /// or owners changed are re-planned.
    pub fn set_partial_cells(&mut self, fraction: &[f64], owner: &[u32]) -> Result<(), LbmError> {
        let d = self.dims;
        if fraction.len() != d.cells() || owner.len() != d.cells() {
            return Err(LbmError::InvalidParameter {
                name: "solid fractions",
                value: fraction.len().min(owner.len()) as f64,
                allowed: "one fraction and one owner per lattice cell",
            });
        }
        if self.swapped {
            return Err(LbmError::InvalidParameter {
                name: "steps",
                value: self.steps as f64,
                allowed: "partially saturated cells change only after an even number of steps",
            });
        }
        if let Some(&e) = fraction.iter().find(|e| !(0.0..=1.0).contains(*e)) {
            return Err(LbmError::InvalidParameter {
                name: "solid fraction",
                value: e,
                allowed: "a solid volume fraction in [0, 1]",
            });
        }
        let nb = self.bodies.len();
        if let Some(&b) = owner.iter().find(|&&b| b != NO_BODY && b as usize >= nb) {
            return Err(LbmError::InvalidParameter {
                name: "body index",
                value: b as f64,
                allowed: "an index below the number of bodies set by set_body_motion",
            });
        }
        if self.partial.fraction.is_empty() {
            self.partial.fraction = vec![0.0; d.cells()];
            self.partial.owner = vec![NO_BODY; d.cells()];
        }
        let nx = d.nx;
        for (r, dirty) in self.dirty_rows.iter_mut().enumerate() {
            let cells = r * nx..(r + 1) * nx;
            let old_f = &self.partial.fraction[cells.clone()];
            let old_o = &self.partial.owner[cells.clone()];
            let changed = (0..nx).any(|x| {
                let (a, b) = (old_f[x] > 0.0, fraction[r * nx + x] > 0.0);
                a != b || (b && old_o[x] != owner[r * nx + x])
            });
            if changed {
                *dirty = true;
                self.plan_dirty = true;
            }
        }
        self.partial.fraction.copy_from_slice(fraction);
        self.partial.owner.copy_from_slice(owner);
        Ok(())
    }

    /// The partially saturated cells (empty until [`Lattice::set_partial_cells`] is called).
    pub fn partial_cells(&self) -> &PartialCells {
        &self.partial
    }

    /// Replaces the cells covered by moving bodies: `cover[c]` is the body covering cell `c` or
    /// [`NO_BODY`]. Resting obstacle cells (set by [`Lattice::set_solid`]) stay as they are. Every
    /// body index used must be below the number of bodies given to
    /// [`Lattice::set_body_motion`], and the storage must be in natural order (an even number of
    /// steps taken), where the coupling acts.
    ///
    /// Cells a body uncovers are refilled with the equilibrium at the body's surface velocity
    /// there and the mean density of the fluid cells around them (weights w_i); cells it covers
    /// give their momentum to the body (Aidun, Lu and Ding 1998, J. Fluid Mech. 373:287). The
    /// mass of covered and refilled cells is returned to the fluid as a uniform density shift
    /// (rest population of every fluid cell), so the total fluid mass is conserved to rounding;
    /// [`CoverMass`] names the alternatives. The same shift takes back the mass the moving-wall
    /// corrections injected over the last step pair ([`Lattice::injected_mass`]), so call this
    /// once per step pair. Returns the momentum (lattice units) each body received, with its
    /// torque.
    pub fn cover_cells(&mut self, cover: &[u32]) -> Result<Vec<BodyLoad>, LbmError> {
        self.cover_cells_with(cover, CoverMass::Conserve)
    }

    /// [`Lattice::cover_cells`], choosing what happens to the mass of the covered and refilled
    /// cells (`mass`).
    pub fn cover_cells_with(
        &mut self,
        cover: &[u32],
        mass: CoverMass,
    ) -> Result<Vec<BodyLoad>, LbmError> {
        let mut terms = Vec::new();
        self.cover_cells_local(cover, 0..self.dims.cells(), &mut terms)?;
        let totals = CoverTotals {
            injected_mass: self.injected_mass(),
            fluid_cells: self.fluid_cells(),
        };
        Ok(self.finish_cover(&terms, mass, totals))
    }

    /// The first half of [`Lattice::cover_cells_with`], for a slab of a larger lattice: applies
    /// `cover` to every cell, refills the cells bodies leave, and appends to `terms` what the
    /// cells of `counted` (linear indices: the slab's own cells, not its halos) add to the
    /// covering balance, [`COVER_TERM`] values each, those of covered cells first, each group
    /// in cell order. The terms of every slab, concatenated in the whole lattice's cell order,
    /// are what [`Lattice::finish_cover`] sums.
    pub fn cover_cells_local(
        &mut self,
        cover: &[u32],
        counted: std::ops::Range<usize>,
        terms: &mut Vec<f64>,
    ) -> Result<(), LbmError> {
        let d = self.dims;
        if cover.len() != d.cells() {
            return Err(LbmError::InvalidParameter {
                name: "cover",
                value: cover.len() as f64,
                allowed: "one entry per lattice cell",
            });
        }
        if self.swapped {
            return Err(LbmError::InvalidParameter {
                name: "steps",
                value: self.steps as f64,
                allowed: "bodies move between steps only after an even number of steps",
            });
        }
        let nb = self.bodies.len();
        // A step pair changes few cells: blocks whose owners are unchanged (a memcmp) are
        // skipped, the rest searched cell by cell, in parallel and collected in block order.
        // b + 1 maps NO_BODY to 0, so one vectorised maximum per block checks every entry; the
        // search for the offending one runs only on error.
        const BLOCK: usize = 1 << 14;
        let per_block: Vec<(u32, Vec<usize>)> = self
            .owner
            .par_chunks(BLOCK)
            .zip(cover.par_chunks(BLOCK))
            .enumerate()
            .map(|(k, (a, b))| {
                let top = b.iter().map(|&v| v.wrapping_add(1)).max().unwrap_or(0);
                let changed = if a == b {
                    Vec::new()
                } else {
                    (0..a.len())
                        .filter(|&j| a[j] != b[j])
                        .map(|j| k * BLOCK + j)
                        .collect()
                };
                (top, changed)
            })
            .collect();
        let top = per_block.iter().map(|p| p.0).max().unwrap_or(0);
        if top as usize > nb {
            let b = cover
                .iter()
                .copied()
                .find(|&b| b != NO_BODY && b as usize >= nb)
                .unwrap_or(top - 1);
            return Err(LbmError::InvalidParameter {
                name: "body index",
                value: b as f64,
                allowed: "an index below the number of bodies set by set_body_motion",
            });
        }
        let periods = self.body_periods();
        let z_nodes = &self.z_nodes;
        // (cell, body that left it) and (cell, body that now covers it).
        let mut uncovered = Vec::new();
        let mut covered = Vec::new();
        let mut changes = Vec::new();
        for c in per_block.into_iter().flat_map(|p| p.1) {
            let (old, new) = (self.owner[c], cover[c]);
            if old == new || (old == NO_BODY && self.flags[c] != 0) {
                continue;
            }
            if old == NO_BODY {
                covered.push((c, new));
            } else if new == NO_BODY {
                uncovered.push((c, old));
            }
            changes.push(CellChange {
                cell: c,
                flipped: old == NO_BODY || new == NO_BODY,
            });
            self.owner[c] = new;
        }
        let node = |c: usize| {
            let (x, y, z) = d.coords(c);
            [
                x as f64,
                y as f64,
                z_nodes.get(z).copied().unwrap_or(z as f64),
            ]
        };
        let mut push = |kind: f64, b: u32, m: f64, f: [f64; 3], arm: [f64; 3]| {
            terms.extend_from_slice(&[
                kind,
                f64::from(b),
                m,
                f[0],
                f[1],
                f[2],
                arm[0],
                arm[1],
                arm[2],
            ]);
        };
        for &(c, b) in &covered {
            let f = self.populations(c);
            let mut j = [0.0; 3];
            for i in 0..Q {
                for a in 0..3 {
                    j[a] += f[i] * S::E[i][a] as f64;
                }
            }
            let arm = periods.min_image(node(c), self.bodies[b as usize].centre_lu);
            if counted.contains(&c) {
                push(0.0, b, f.iter().sum::<f64>(), j, arm);
            }
        }
        // Refill densities from the cells that are fluid both before and after this update.
        for &(c, _) in &covered {
            self.flags[c] = 1;
        }
        self.fluid -= covered.len();
        let mut refill = Vec::with_capacity(uncovered.len());
        for &(c, b) in &uncovered {
            let (x, y, z) = d.coords(c);
            let (mut wsum, mut rsum) = (0.0, 0.0);
            for i in 1..Q {
                let link = crate::boundary::classify(&d, &self.faces, [x, y, z], S::E[i], |n| {
                    self.flags[n] != 0
                });
                if let crate::Link::Fluid(n) = link {
                    wsum += S::W[i];
                    rsum += S::W[i] * self.populations(n).iter().sum::<f64>();
                }
            }
            let rho = if wsum > 0.0 { rsum / wsum } else { 1.0 };
            let (u, arm) = self.bodies[b as usize].surface_velocity(node(c), &periods);
            if counted.contains(&c) {
                push(1.0, b, rho, u.map(|v| -rho * v), arm);
            }
            refill.push((rho, u));
        }
        for (&(c, _), &(rho, u)) in uncovered.iter().zip(&refill) {
            self.flags[c] = 0;
            self.write_cell(c, &equilibrium::<S, Q>(rho, u));
        }
        self.fluid += uncovered.len();
        if !changes.is_empty() {
            self.plan.update_cells::<S, Q>(
                &d,
                &self.faces,
                &self.flags,
                &self.owner,
                &self.partial,
                &changes,
                &mut self.dirty_rows,
            );
            self.plan_dirty = true;
        }
        Ok(())
    }

    /// The second half of [`Lattice::cover_cells_with`]: sums the covering `terms` (of every
    /// slab, in the whole lattice's cell order, as [`Lattice::cover_cells_local`] lists them)
    /// into each body's momentum received and the mass balance, and returns the mass as a
    /// uniform density shift over the `totals.fluid_cells` fluid cells of the whole lattice.
    pub fn finish_cover(
        &mut self,
        terms: &[f64],
        mass: CoverMass,
        totals: CoverTotals,
    ) -> Vec<BodyLoad> {
        let mut loads = vec![BodyLoad::default(); self.bodies.len()];
        let mut mass_change = 0.0;
        let (mut covered, mut uncovered) = (0usize, 0usize);
        // The covered cells' terms first, then the uncovered ones', each in cell order.
        for kind in [0.0, 1.0] {
            for t in terms.chunks_exact(COVER_TERM).filter(|t| t[0] == kind) {
                let b = t[1] as usize;
                if let Some(l) = loads.get_mut(b) {
                    add_load(l, [t[3], t[4], t[5]], [t[6], t[7], t[8]]);
                }
                if kind == 0.0 {
                    mass_change += t[2];
                    covered += 1;
                } else {
                    mass_change -= t[2];
                    uncovered += 1;
                }
            }
        }
        let returned = match mass {
            CoverMass::Displace => 0.0,
            CoverMass::Conserve => mass_change - totals.injected_mass,
            CoverMass::KeepDensity => {
                let net = covered as f64 - uncovered as f64;
                self.covering_mass += net;
                mass_change - net - totals.injected_mass
            }
        };
        if returned != 0.0 {
            self.shift_density(returned, totals.fluid_cells);
        }
        loads
    }

    /// Adds `mass` (lattice units) to the fluid as a uniform density shift of every fluid cell,
    /// through the rest population (which is slot 0 in both AA parities).
    fn shift_density(&mut self, mass: f64, n: usize) {
        if n == 0 {
            return;
        }
        let delta = T::from_f64(mass / n as f64);
        let nx = self.dims.nx;
        let pitch = self.layout.pitch;
        let lead = self.layout.row(0);
        let flags = &self.flags;
        let rest = &mut self.pops.as_mut_slice()[lead..self.stride];
        // Row r's cells sit at lead + r * pitch + x (see `MemLayout`); one row per chunk, at
        // least 64 rows per task (a row of a small lattice is a few dozen cells).
        rest.par_chunks_mut(pitch)
            .zip(flags.par_chunks(nx))
            .with_min_len(64)
            .for_each(|(slots, row_flags)| {
                for (v, &f) in slots.iter_mut().zip(row_flags) {
                    if f == 0 {
                        *v += delta;
                    }
                }
            });
    }

    /// Sets every cell to the equilibrium of `init(cell index) = (density, velocity)` and the
    /// storage to natural order.
    pub fn fill_equilibrium(&mut self, init: impl Fn(usize) -> (f64, [f64; 3])) {
        self.swapped = false;
        for c in 0..self.dims.cells() {
            let (rho, u) = init(c);
            let feq = equilibrium::<S, Q>(rho, u);
            self.write_cell(c, &feq);
        }
    }

    /// Writes populations of cell `c` into its own slots: in natural order, or as post-collision
    /// values in the opposite slots while the storage is swapped.
    fn write_cell(&mut self, c: usize, f: &[f64; Q]) {
        let stride = self.stride;
        let swapped = self.swapped;
        let m = self.layout.of(c);
        let p = self.pops.as_mut_slice();
        for (i, v) in f.iter().enumerate() {
            let slot = if swapped { S::OPP[i] } else { i };
            p[slot * stride + m] = T::from_f64(*v - S::W[i]);
        }
    }

    /// Advances one time step (collide and stream, with all boundaries).
    pub fn step(&mut self) {
        if self.plan_dirty {
            let nd = self.dirty_rows.iter().filter(|&&d| d).count();
            if nd > 0 || self.plan.rows.len() != self.dims.rows() {
                self.plan.rebuild::<S, Q>(
                    &self.dims,
                    &self.faces,
                    &self.flags,
                    &self.owner,
                    &self.partial,
                    &self.dirty_rows,
                );
            }
            for (r, row) in self.plan.rows.iter().enumerate() {
                if self.exchange[r].len() != row.bodies.len() {
                    self.exchange[r].resize(row.bodies.len(), [0.0; 7]);
                }
            }
            self.dirty_rows.fill(false);
            self.plan_dirty = false;
        }
        if self.surface == BodySurface::Interpolated {
            // One scratch entry per body link of every row; checked every step, since a
            // restored plan or a surface switched on between steps changes them without
            // re-planning.
            for (saved, row) in self.saved.iter_mut().zip(&self.plan.rows) {
                if saved.len() != row.moving.len() {
                    saved.resize(row.moving.len(), [0.0; 5]);
                }
            }
        }
        if TypeId::of::<T>() == TypeId::of::<f32>() {
            self.step_lanes::<16>();
        } else {
            self.step_lanes::<8>();
        }
        self.steps += 1;
        self.swapped = !self.swapped;
    }

    fn step_lanes<const W: usize>(&mut self) {
        let even = !self.swapped;
        let simd = self.simd;
        let ctx = Ctx {
            pops: self.pops.as_mut_ptr(),
            stride: self.stride,
            dims: self.dims,
            layout: self.layout,
            x_periodic: matches!(self.faces[0], FaceBoundary::Periodic),
            faces: &self.faces,
            flags: &self.flags,
            plan: &self.plan,
            params: CollideParams::new(&self.relax, self.force),
            bodies: Bodies {
                owner: &self.owner,
                motion: &self.bodies,
                periods: self.body_periods(),
                z_nodes: &self.z_nodes,
                surface: self.surface,
                radius: &self.body_radius,
                saved: self.saved.as_mut_ptr(),
            },
            partial: Partial {
                cells: &self.partial,
                tau_plus: 1.0 / self.relax.omega_plus,
                force: self.force,
            },
            exchange: self.exchange.as_mut_ptr(),
        };
        let rows = self.dims.rows();
        let min_len = (rows / 64).max(1);
        (0..rows)
            .into_par_iter()
            .with_min_len(min_len)
            .for_each(|r| {
                // SAFETY: each row is visited once per step; the AA pattern makes the locations a
                // row touches disjoint from every other row's (module docs of `kernel::aa`), and the
                // CPU supports the dispatched features (checked by `SimdLevel::detect`).
                unsafe {
                    match (simd, even) {
                        (SimdLevel::Avx512, true) => aa::even_row_avx512::<T, S, Q, W>(&ctx, r),
                        (SimdLevel::Avx512, false) => aa::odd_row_avx512::<T, S, Q, W>(&ctx, r),
                        (SimdLevel::Avx2, true) => aa::even_row_avx2::<T, S, Q, W>(&ctx, r),
                        (SimdLevel::Avx2, false) => aa::odd_row_avx2::<T, S, Q, W>(&ctx, r),
                        (SimdLevel::Baseline, true) => aa::even_row::<T, S, Q, W>(&ctx, r),
                        (SimdLevel::Baseline, false) => aa::odd_row::<T, S, Q, W>(&ctx, r),
                    }
                }
            });
        if !even && self.surface == BodySurface::Interpolated && !self.bodies.is_empty() {
            (0..rows)
                .into_par_iter()
                .with_min_len(min_len)
                .for_each(|r| {
                    // SAFETY: after every row's odd step; each link writes only its own
                    // fluid slot and reads slots no other link writes (`odd_links_after`).
                    unsafe { aa::odd_links_after::<T, S, Q>(&ctx, r) }
                });
        }
    }

    /// Mass (lattice units) the moving-wall corrections put into the fluid over the last step
    /// pair. It vanishes for a body whose surface is wetted all round (the corrections sum to
    /// zero over a closed surface) but not where a body's cells touch a wall or another body;
    /// [`Lattice::cover_cells`] takes it back out with the covering balance, so that the fluid
    /// mass stays exact.
    pub fn injected_mass(&self) -> f64 {
        if self.steps == 0 {
            return 0.0;
        }
        let mut per_row = Vec::with_capacity(self.exchange.len());
        self.row_injected_mass(0..self.dims.rows(), &mut per_row);
        pairwise_sum(&per_row)
    }

    /// The mass the moving-wall corrections of each of rows `rows` injected over the last step
    /// pair, appended to `out` in row order: the rows of several slabs, concatenated in the
    /// whole lattice's row order, have the pairwise sum [`Lattice::injected_mass`] of the
    /// undivided lattice.
    pub fn row_injected_mass(&self, rows: std::ops::Range<usize>, out: &mut Vec<f64>) {
        out.extend(
            self.exchange[rows]
                .iter()
                .map(|sums| sums.iter().map(|s| s[6]).sum::<f64>()),
        );
    }

    /// Fluid mass (lattice units) that [`CoverMass::KeepDensity`] updates took out of the fluid
    /// with the net change of the covered cells' number (one per cell) since this lattice was
    /// built or restored: the lattice's total mass plus this is conserved to rounding.
    pub fn covering_mass(&self) -> f64 {
        self.covering_mass
    }

    /// Mean force and torque per time step the fluid exerted on each body over the last two
    /// steps (lattice units; torque about the body's centre), from the bounce-back links and the
    /// partially saturated cells together. The AA kernel completes the bounce-back of both
    /// steps of a pair in its odd step, so the exchange is known per pair: call after an even
    /// number of steps. Summed per row, then over rows in a fixed order, so
    /// the result does not depend on the thread count.
    pub fn body_loads(&self) -> Vec<BodyLoad> {
        let mut entries = Vec::new();
        self.row_exchange(0..self.dims.rows(), &mut entries);
        self.loads_from_row_exchange(&entries)
    }

    /// The momentum sums of rows `rows` (x-row indices) in their last odd step, appended to
    /// `out` in the order [`Lattice::body_loads`] adds them: row by row, each row's bodies in
    /// its slot order, 8 values each (the body index, then force and torque sums and the
    /// injected mass). The rows of several slabs, concatenated in the whole lattice's row
    /// order, give [`Lattice::loads_from_row_exchange`] the undivided lattice's loads.
    pub fn row_exchange(&self, rows: std::ops::Range<usize>, out: &mut Vec<f64>) {
        if self.steps == 0 {
            return;
        }
        for (row, sums) in self
            .plan
            .rows
            .iter()
            .zip(&self.exchange)
            .take(rows.end)
            .skip(rows.start)
        {
            for (&b, s) in row.bodies.iter().zip(sums) {
                out.push(f64::from(b));
                out.extend_from_slice(s);
            }
        }
    }

    /// The loads of [`Lattice::body_loads`] from row sums as [`Lattice::row_exchange`] lists
    /// them.
    pub fn loads_from_row_exchange(&self, entries: &[f64]) -> Vec<BodyLoad> {
        let mut out = vec![BodyLoad::default(); self.bodies.len()];
        Self::add_row_exchange(entries, &mut out);
        out
    }

    /// Adds the row sums `entries` (as [`Lattice::row_exchange`] lists them) to the loads
    /// `loads`, entry by entry in their order: the loads of the rows before them, added
    /// further, are those of [`Lattice::loads_from_row_exchange`] over all the rows bit for
    /// bit, so slabs can pass the running loads from one to the next instead of gathering
    /// their rows.
    pub fn add_row_exchange(entries: &[f64], loads: &mut [BodyLoad]) {
        for e in entries.chunks_exact(8) {
            if let Some(l) = loads.get_mut(e[0] as usize) {
                for a in 0..3 {
                    l.force_lu[a] += 0.5 * e[1 + a];
                    l.torque_lu[a] += 0.5 * e[4 + a];
                }
            }
        }
    }

    /// Pre-collision populations of cell `c` at the current time, in natural order, whatever
    /// the AA parity. Between the two steps of a pair (odd step count) the populations arriving
    /// from a moving body are given by the half-way rule whatever [`BodySurface`] is in use:
    /// the interpolated ones are only formed by the odd step.
    pub fn populations(&self, c: usize) -> [f64; Q] {
        let mut out = [0.0; Q];
        if !self.swapped {
            let p = self.pops.as_slice();
            let m = self.layout.of(c);
            for (i, o) in out.iter_mut().enumerate() {
                *o = p[i * self.stride + m].to_f64() + S::W[i];
            }
            let (x, y, z) = self.dims.coords(c);
            if let Some((unknown, rho)) =
                aa::pressure_links::<S, Q>(&self.dims, &self.faces, &self.flags, [x, y, z])
            {
                aa::close_pressure::<S, Q>(&mut out, &unknown, rho);
            }
        } else {
            let (x, y, z) = self.dims.coords(c);
            // SAFETY: the buffer holds Q * stride elements and `gather_odd` only reads.
            let f = unsafe {
                aa::gather_odd::<T, S, Q>(
                    self.pops.as_slice().as_ptr(),
                    self.stride,
                    &self.layout,
                    &self.dims,
                    &self.faces,
                    &self.flags,
                    &Bodies {
                        owner: &self.owner,
                        motion: &self.bodies,
                        periods: self.body_periods(),
                        z_nodes: &self.z_nodes,
                        surface: BodySurface::HalfWay,
                        radius: &self.body_radius,
                        saved: std::ptr::null_mut(),
                    },
                    [x, y, z],
                    |_, _, _, _| {},
                )
            };
            for (i, (o, v)) in out.iter_mut().zip(f).enumerate() {
                *o = v.to_f64() + S::W[i];
            }
        }
        out
    }

    /// Density and half-force corrected velocity of cell `c` (lattice units). Solid cells report
    /// density 0 and velocity 0.
    pub fn moments(&self, c: usize) -> CellMoments {
        if self.flags[c] != 0 {
            return CellMoments::default();
        }
        moments::<S, Q>(&self.populations(c), self.force)
    }

    /// Deviatoric viscous stress of cell `c` (lattice units, xx yy zz xy xz yz) from the
    /// non-equilibrium populations: sigma = -(1 - omega^+/2) sum (f_i - f_i^eq) e_i e_i
    /// (Krueger et al. 2017, The Lattice Boltzmann Method, Eq. 3.91 family).
    pub fn viscous_stress(&self, c: usize) -> [f64; 6] {
        if self.flags[c] != 0 {
            return [0.0; 6];
        }
        let f = self.populations(c);
        let m = moments::<S, Q>(&f, self.force);
        let feq = equilibrium::<S, Q>(m.density, m.velocity);
        let pref = -(1.0 - 0.5 * self.relax.omega_plus);
        let pairs = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];
        let mut s = [0.0; 6];
        for (k, (a, b)) in pairs.into_iter().enumerate() {
            s[k] = pref
                * (0..Q)
                    .map(|i| (f[i] - feq[i]) * (S::E[i][a] * S::E[i][b]) as f64)
                    .sum::<f64>();
        }
        s
    }

    /// Density and velocity of every cell, computed in parallel.
    pub fn all_moments(&self) -> Vec<CellMoments> {
        (0..self.dims.cells())
            .into_par_iter()
            .map(|c| self.moments(c))
            .collect()
    }

    /// Total fluid mass (sum of all populations of fluid cells, lattice units), summed per row
    /// and then over rows in a fixed order so that the result does not depend on threads.
    ///
    /// In both AA parities every population of the closed system is stored in a slot of a fluid
    /// cell, so the number of fluid cells (the weights of each cell sum to 1) plus the sum of the
    /// weight-shifted values over fluid slots is the total mass.
    pub fn total_mass(&self) -> f64 {
        let p = self.pops.as_slice();
        let nx = self.dims.nx;
        let per_row: Vec<f64> = (0..self.dims.rows())
            .into_par_iter()
            .map(|r| {
                let mut s = 0.0;
                for x in 0..nx {
                    let c = r * nx + x;
                    if self.flags[c] == 0 {
                        let m = self.layout.of(c);
                        for i in 0..Q {
                            s += p[i * self.stride + m].to_f64();
                        }
                    }
                }
                s
            })
            .collect();
        self.fluid_cells() as f64 + pairwise_sum(&per_row)
    }

    /// Number of fluid cells.
    pub fn fluid_cells(&self) -> usize {
        self.fluid
    }

    /// Number of fluid cells counted over the flags (what [`Lattice::fluid_cells`] keeps).
    fn count_fluid(flags: &[u8]) -> usize {
        flags
            .par_chunks(1 << 16)
            .map(|f| f.iter().filter(|&&f| f == 0).count())
            .sum()
    }

    /// Appends the raw stored values of the z-planes `planes` to `out`, slot-major as in
    /// [`LatticeSnapshot::populations`] (slot `i` of the k-th cell of the range at
    /// `i * len + k`, `len` the range's cell count). For the halo exchange of a lattice split into
    /// slabs along z: every slot of a plane is copied, so that the receiving slab's copy of the
    /// plane is in the same state as its owner's. Either AA parity: the values are those a
    /// snapshot takes (the x seam's ghost cells are not part of the state).
    pub fn copy_planes_out(
        &self,
        planes: std::ops::Range<usize>,
        out: &mut Vec<T>,
    ) -> Result<(), LbmError> {
        self.check_planes(&planes, false)?;
        let (nx, ny) = (self.dims.nx, self.dims.ny);
        let p = self.pops.as_slice();
        out.reserve(Q * nx * ny * planes.len());
        // Row by row: each row's cells are contiguous in a population array.
        let rows = planes.start * ny..planes.end * ny;
        for i in 0..Q {
            let base = i * self.stride;
            for r in rows.clone() {
                let a = base + self.layout.row(r);
                out.extend_from_slice(&p[a..a + nx]);
            }
        }
        Ok(())
    }

    /// Overwrites the z-planes from `first` on with `values`, laid out as
    /// [`Lattice::copy_planes_out`] writes them (their number follows from the length). The
    /// solid flags are not touched: the planes must come from a lattice with the same
    /// geometry there. Between step pairs only (even step count): after an even step the x
    /// seam's ghost cells would hold copies of the values replaced.
    pub fn copy_planes_in(&mut self, first: usize, values: &[T]) -> Result<(), LbmError> {
        let plane = self.dims.nx * self.dims.ny;
        let n = values.len() / (Q * plane);
        if n * Q * plane != values.len() {
            return Err(LbmError::InvalidParameter {
                name: "plane values",
                value: values.len() as f64,
                allowed: "a whole number of planes of Q values per cell",
            });
        }
        self.check_planes(&(first..first + n), true)?;
        let (stride, layout) = (self.stride, self.layout);
        let (nx, ny) = (self.dims.nx, self.dims.ny);
        let p = self.pops.as_mut_slice();
        let len = n * plane;
        for i in 0..Q {
            let src = &values[i * len..(i + 1) * len];
            for (k, row) in src.chunks_exact(nx).enumerate() {
                let a = i * stride + layout.row(first * ny + k);
                p[a..a + nx].copy_from_slice(row);
            }
        }
        Ok(())
    }

    fn check_planes(
        &self,
        planes: &std::ops::Range<usize>,
        natural_parity: bool,
    ) -> Result<(), LbmError> {
        if natural_parity && self.swapped {
            return Err(LbmError::InvalidParameter {
                name: "step count",
                value: self.steps as f64,
                allowed: "an even step count (planes are copied between step pairs)",
            });
        }
        if planes.start > planes.end || planes.end > self.dims.nz {
            return Err(LbmError::OutOfBounds {
                x: 0,
                y: 0,
                z: planes.end,
                nx: self.dims.nx,
                ny: self.dims.ny,
                nz: self.dims.nz,
            });
        }
        Ok(())
    }

    /// Bytes of population storage.
    pub fn population_bytes(&self) -> usize {
        self.pops.len() * std::mem::size_of::<T>()
    }
}

/// Physical memory of this machine (bytes), or `usize::MAX` if unknown. Allocations are lazy,
/// so without this check an oversized lattice would be accepted and killed on first touch.
fn physical_memory_bytes() -> usize {
    // SAFETY: sysconf has no preconditions; a negative result means "unknown".
    let (pages, size) = unsafe {
        (
            libc::sysconf(libc::_SC_PHYS_PAGES),
            libc::sysconf(libc::_SC_PAGESIZE),
        )
    };
    if pages > 0 && size > 0 {
        (pages as usize).saturating_mul(size as usize)
    } else {
        usize::MAX
    }
}

/// Pairwise (cascade) summation in a fixed order: error O(log n) ulp instead of O(n).
pub fn pairwise_sum(v: &[f64]) -> f64 {
    if v.len() <= 16 {
        return v.iter().sum();
    }
    let (a, b) = v.split_at(v.len() / 2);
    pairwise_sum(a) + pairwise_sum(b)
}

/// The equilibrium of the seed's Eq. 4 in lattice units (C = 1):
/// f_i^eq = w_i rho [1 + 3 e.u + 9/2 (e.u)^2 - 3/2 u.u].
pub fn equilibrium<S: Stencil<Q>, const Q: usize>(rho: f64, u: [f64; 3]) -> [f64; Q] {
    let usq = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    let mut f = [0.0; Q];
    for (i, fi) in f.iter_mut().enumerate() {
        let e = S::E[i];
        let eu = e[0] as f64 * u[0] + e[1] as f64 * u[1] + e[2] as f64 * u[2];
        *fi = S::W[i] * rho * (1.0 + 3.0 * eu + 4.5 * eu * eu - 1.5 * usq);
    }
    f
}

/// Density (seed Eq. 6) and half-force corrected velocity of a population set.
pub fn moments<S: Stencil<Q>, const Q: usize>(f: &[f64; Q], force: [f64; 3]) -> CellMoments {
    let rho: f64 = f.iter().sum();
    let mut j = [0.0; 3];
    for i in 0..Q {
        for (a, ja) in j.iter_mut().enumerate() {
            *ja += f[i] * S::E[i][a] as f64;
        }
    }
    CellMoments {
        density: rho,
        velocity: [0, 1, 2].map(|a| (j[a] + 0.5 * force[a]) / rho),
    }
}

/// Adds momentum `f` at lever arm `r` to a body load.
fn add_load(load: &mut BodyLoad, f: [f64; 3], r: [f64; 3]) {
    let t = crate::body::cross(r, f);
    for a in 0..3 {
        load.force_lu[a] += f[a];
        load.torque_lu[a] += t[a];
    }
}
