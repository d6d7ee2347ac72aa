//! The momentum exchange method for moving grains (the seed paper's coupling).
//!
//! Per coupling interval of two fluid steps (one AA step pair, see `quicksand_lbm::kernel::aa`):
//!
//! 1. [`MomentumExchange::prepare`] converts every grain's position, velocity and spin to
//!    lattice units, refuses grains that move too fast for the bounce-back, and re-maps the
//!    nodes the grains cover. Nodes a grain uncovers are refilled with the equilibrium at the
//!    grain's surface velocity and the surrounding fluid density; the fluid keeps its density
//!    (covered nodes' mass leaves with them) and only the mass of the moving-wall corrections is
//!    returned, by default ([`MomentumExchange::cover_mass`], `quicksand_lbm::CoverMass`).
//! 2. The caller advances the fluid two steps: links into a grain bounce back with Ladd's
//!    moving-wall correction at the link midpoint, and each link's exchanged momentum is summed
//!    in the Galilean-invariant form of Wen et al. (2014, J. Comput. Phys. 266:161).
//! 3. [`MomentumExchange::loads`] returns the mean hydrodynamic force and torque per fluid step
//!    on each grain over the interval in SI (optionally with the cover/uncover momentum spread
//!    over it, see [`MomentumExchange::cover_impulse`]).
//!
//! Forces are those of the fluid's excess over its reference state (density 1): the uniform
//! reference pressure exerts no net force on a fully wetted grain and is not applied across grain
//! contacts. Gravity is kept out of the fluid (`../shared/reference/scaling.md`); the caller adds
//! buoyancy, -rho_f V g, to each grain.

use glam::DVec3;
use quicksand_dem::Particles;
use quicksand_lbm::{
    BodyLoad, BodyMotion, BodySurface, CoverMass, Lattice, Real, Stencil, NO_BODY,
};

use crate::mapping::{map_grains, map_grains_planes, MapScratch};
use crate::{CouplingError, Grid};

mod snapshot;

pub use snapshot::ExchangeSnapshot;

/// Largest grain surface speed, in lattice spacings per fluid step, accepted by default. The
/// moving bounce-back is first-order accurate in the wall velocity's compressibility error
/// (Ladd 1994) and a grain crossing more than a small fraction of a cell per step makes the
/// cover/uncover pulses large; 0.1 is the usual bound (also Mach ~0.17).
pub const DEFAULT_MAX_SURFACE_SPEED_LU: f64 = 0.1;

/// Smallest grain radius in lattice spacings accepted by default: below ~2 the sphere is a few
/// nodes and its hydrodynamic radius is ill defined (Ladd 1994 used 1.5-8.5; 4+ for 5 % drag).
pub const DEFAULT_MIN_RADIUS_CELLS: f64 = 2.0;

/// Hydrodynamic force and torque on one grain (SI).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HydroLoad {
    /// Force (N).
    pub force_n: DVec3,
    /// Torque about the grain's centre (N m).
    pub torque_n_m: DVec3,
}

/// State of the momentum exchange coupling between intervals.
#[derive(Debug, Clone)]
pub struct MomentumExchange {
    grid: Grid,
    cover: Vec<u32>,
    scratch: MapScratch,
    motion: Vec<BodyMotion>,
    radius_lu: Vec<f64>,
    impulse: Vec<BodyLoad>,
    /// How populations bounce back from the grains' surfaces (docs/coupling.md, "Grain
    /// surfaces"); set on the lattice at every mapping.
    pub surface: BodySurface,
    /// Largest accepted surface speed (lattice spacings per fluid step).
    pub max_surface_speed_lu: f64,
    /// Smallest accepted radius (lattice spacings).
    pub min_radius_cells: f64,
    /// Give the grain the momentum of the nodes it covers and take from it that of the nodes it
    /// refills (Aidun, Lu and Ding 1998). Off by default, as in Wen et al. (2014), whose
    /// Galilean-invariant link sum needs no such term: the term's mean over a crossing is near
    /// zero but it makes the force spiky (measured on the `galilean_invariance` set-up, a = 6,
    /// Re = 1, the sphere moving at 0.01 lattice units obliquely: largest deviation of the force
    /// from its mean 15 % with it, 3.4 % without; the mean drag moved by 0.2 %).
    pub cover_impulse: bool,
    /// What covering and refilling do with the nodes' mass (default: the fluid keeps its
    /// density, `quicksand_lbm::CoverMass::KeepDensity`; docs/coupling.md, "Covering and
    /// uncovering").
    pub cover_mass: CoverMass,
}

impl MomentumExchange {
    /// A coupling for a lattice placed by `grid`.
    pub fn new(grid: Grid) -> Self {
        Self {
            grid,
            cover: vec![NO_BODY; grid.dims.cells()],
            scratch: MapScratch::default(),
            motion: Vec::new(),
            radius_lu: Vec::new(),
            impulse: Vec::new(),
            surface: BodySurface::default(),
            max_surface_speed_lu: DEFAULT_MAX_SURFACE_SPEED_LU,
            min_radius_cells: DEFAULT_MIN_RADIUS_CELLS,
            cover_impulse: false,
            cover_mass: CoverMass::default(),
        }
    }

    /// The lattice placement.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Places the grains into the fluid at the start: as [`MomentumExchange::prepare`], but the
    /// fluid the grains displace leaves the box (the fluid keeps its density).
    pub fn place<T: Real, S: Stencil<Q>, const Q: usize>(
        &mut self,
        lattice: &mut Lattice<T, S, Q>,
        grains: &Particles,
    ) -> Result<(), CouplingError> {
        self.map(lattice, grains, CoverMass::Displace)
    }

    /// Starts an interval: sets the grains' kinematics on the lattice and re-maps covered nodes.
    /// Call with the lattice after an even number of steps.
    pub fn prepare<T: Real, S: Stencil<Q>, const Q: usize>(
        &mut self,
        lattice: &mut Lattice<T, S, Q>,
        grains: &Particles,
    ) -> Result<(), CouplingError> {
        self.map(lattice, grains, self.cover_mass)
    }

    fn map<T: Real, S: Stencil<Q>, const Q: usize>(
        &mut self,
        lattice: &mut Lattice<T, S, Q>,
        grains: &Particles,
        mass: CoverMass,
    ) -> Result<(), CouplingError> {
        self.set_kinematics(lattice, grains)?;
        map_grains(&self.grid, grains, &mut self.cover, &mut self.scratch);
        self.impulse = lattice.cover_cells_with(&self.cover, mass)?;
        Ok(())
    }

    /// [`MomentumExchange::prepare`] for a slab of the lattice, up to the covering: sets the
    /// grains' kinematics on the slab's lattice (`lattice`, whose bodies' geometry is in the
    /// whole lattice's node coordinates, `quicksand_lbm::Lattice::set_slab_geometry`) and
    /// maps the nodes of its planes, the whole lattice's planes `planes`, into
    /// [`MomentumExchange::cover`]. The caller covers them (on every slab together) and hands
    /// the grains' momentum received to [`MomentumExchange::set_impulse`].
    pub fn map_planes<T: Real, S: Stencil<Q>, const Q: usize>(
        &mut self,
        lattice: &mut Lattice<T, S, Q>,
        grains: &Particles,
        planes: &[usize],
    ) -> Result<(), CouplingError> {
        self.set_kinematics(lattice, grains)?;
        let d = self.grid.dims;
        self.cover.resize(planes.len() * d.nx * d.ny, NO_BODY);
        map_grains_planes(
            &self.grid,
            grains,
            planes,
            &mut self.cover,
            &mut self.scratch,
        );
        Ok(())
    }

    /// The momentum (lattice units) each grain received from the nodes it covered and refilled
    /// at the last mapping, where the caller covered them ([`MomentumExchange::map_planes`]).
    pub fn set_impulse(&mut self, impulse: Vec<BodyLoad>) {
        self.impulse = impulse;
    }

    /// Grain kinematics, radii and surface rule onto the lattice.
    fn set_kinematics<T: Real, S: Stencil<Q>, const Q: usize>(
        &mut self,
        lattice: &mut Lattice<T, S, Q>,
        grains: &Particles,
    ) -> Result<(), CouplingError> {
        self.grid.body_motions(
            grains,
            self.min_radius_cells,
            self.max_surface_speed_lu,
            &mut self.motion,
        )?;
        lattice.set_body_motion(&self.motion);
        self.radius_lu.clear();
        self.radius_lu.resize(self.motion.len(), 0.0);
        for (&id, &r) in grains.id.iter().zip(&grains.radius_m) {
            self.radius_lu[id as usize] = r / self.grid.units.dx_m;
        }
        lattice.set_body_radii(&self.radius_lu);
        lattice.set_body_surface(self.surface);
        Ok(())
    }

    /// Ends an interval (two fluid steps after [`MomentumExchange::prepare`]): the mean force
    /// and torque per step on each grain over the interval, indexed by grain id (SI).
    pub fn loads<T: Real, S: Stencil<Q>, const Q: usize>(
        &self,
        lattice: &Lattice<T, S, Q>,
    ) -> Vec<HydroLoad> {
        self.loads_from(&lattice.body_loads())
    }

    /// [`MomentumExchange::loads`] from the lattice's body loads `body` (lattice units, as
    /// `quicksand_lbm::Lattice::body_loads` gives them, or gathered from slabs).
    pub fn loads_from(&self, body: &[BodyLoad]) -> Vec<HydroLoad> {
        let u = self.grid.units;
        let per_step = if self.cover_impulse { 0.5 } else { 0.0 };
        body.iter()
            .enumerate()
            .map(|(b, l)| {
                let imp = self.impulse.get(b).copied().unwrap_or_default();
                let f = [0, 1, 2].map(|a| l.force_lu[a] + imp.force_lu[a] * per_step);
                let t = [0, 1, 2].map(|a| l.torque_lu[a] + imp.torque_lu[a] * per_step);
                HydroLoad {
                    force_n: DVec3::from_array(f.map(|v| u.force_n(v))),
                    torque_n_m: DVec3::from_array(t.map(|v| u.torque_n_m(v))),
                }
            })
            .collect()
    }

    /// The momentum (lattice units) that covering and refilling nodes took from the fluid at
    /// the last [`MomentumExchange::prepare`] and that no grain receives (all of it without
    /// [`MomentumExchange::cover_impulse`], none with it): the caller returns it to the fluid
    /// (`quicksand_sim::CoupledModel` as a uniform body force over the interval), so that the
    /// total momentum of fluid and grains is kept.
    pub fn withheld_momentum_lu(&self) -> [f64; 3] {
        if self.cover_impulse {
            return [0.0; 3];
        }
        self.impulse
            .iter()
            .fold([0.0; 3], |acc, l| [0, 1, 2].map(|a| acc[a] + l.force_lu[a]))
    }

    /// Nodes covered by grains: `cover()[c]` is a grain id or [`NO_BODY`].
    pub fn cover(&self) -> &[u32] {
        &self.cover
    }
}
