//! The coupled model: pore fluid and grains advanced together.
//!
//! One coupled step is one interval of two fluid steps (one AA step pair; the fluid kernel
//! completes the bounce-back of both in its second step, so the momentum exchange is known per
//! pair):
//!
//! 1. grains -> lattice: kinematics and covered nodes (`MomentumExchange::prepare`), or solid
//!    fractions with the partially saturated cells method (`PartiallySaturatedCells::prepare`),
//!    as [`CoupledSettings::method`] selects;
//! 2. two fluid steps, stability guard;
//! 3. lattice -> grains: mean hydrodynamic force and torque over the pair, plus buoyancy
//!    -rho_f V g (gravity acts on the grains only, so the lattice pressure is the excess pore
//!    pressure; `../shared/reference/scaling.md`), plus the normal lubrication correction of
//!    close contacts where [`CoupledSettings::lubrication`] asks for it, set as the grains'
//!    external load;
//! 4. as many DEM sub-steps as the DEM stability limit needs to cover the two fluid steps, the
//!    fluid load held constant over them.

use glam::DVec3;
use quicksand_coupling::{CouplingError, Grid, HydroLoad, Lubrication};
use quicksand_dem::{DemError, System};
use quicksand_lbm::{guard, BodySurface, CoverMass, LatticeD3Q15};
use quicksand_units::LatticeUnits;
use thiserror::Error;

use crate::{Coupler, CouplingMethod, SimError};

mod snapshot;

pub use snapshot::CoupledSnapshot;

/// Errors of the coupled model.
#[derive(Debug, Error)]
pub enum CoupledError {
    /// The fluid refused a parameter or became unstable.
    #[error(transparent)]
    Fluid(#[from] SimError),
    /// The coupling refused the grains' state.
    #[error(transparent)]
    Coupling(#[from] CouplingError),
    /// The grain solver refused a parameter.
    #[error(transparent)]
    Grains(#[from] DemError),
    /// The run on several ranks failed (decomposition, communication).
    #[error(transparent)]
    Parallel(#[from] quicksand_parallel::ParallelError),
}

/// Fluid steps per coupled step (one AA pair).
pub const FLUID_STEPS_PER_COUPLING: u64 = 2;

/// Settings of the coupled model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoupledSettings {
    /// Run the stability guard every this many fluid steps (>= 1).
    pub guard_every: u64,
    /// Largest accepted Mach number.
    pub mach_limit: f64,
    /// Add buoyancy -rho_f V g to every grain (on by default: gravity is kept out of the fluid).
    pub buoyancy: bool,
    /// Give grains the momentum of the nodes they cover and uncover (off by default, see
    /// `quicksand_coupling::MomentumExchange::cover_impulse`).
    pub cover_impulse: bool,
    /// Fluid-grain coupling (default: momentum exchange).
    pub method: CouplingMethod,
    /// How the fluid bounces back from the grains' surfaces with momentum exchange (default:
    /// half-way; `quicksand_lbm::BodySurface`, docs/coupling.md "Grain surfaces").
    pub surface: BodySurface,
    /// Normal lubrication correction of gaps below the lattice's resolution (default: none;
    /// `quicksand_coupling::lubrication`, docs/coupling.md "Close-contact correction").
    pub lubrication: Option<Lubrication>,
    /// What covering and refilling nodes do with their mass with momentum exchange (default:
    /// the fluid keeps its density, `quicksand_lbm::CoverMass::KeepDensity`; docs/coupling.md,
    /// "Covering and uncovering").
    pub cover_mass: CoverMass,
}

impl Default for CoupledSettings {
    fn default() -> Self {
        Self {
            guard_every: 100,
            mach_limit: 0.3,
            buoyancy: true,
            cover_impulse: false,
            method: CouplingMethod::default(),
            surface: BodySurface::default(),
            lubrication: None,
            cover_mass: CoverMass::default(),
        }
    }
}

/// Fluid and grains coupled by momentum exchange or partially saturated cells.
pub struct CoupledModel {
    lattice: LatticeD3Q15,
    grains: System,
    mex: Coupler,
    settings: CoupledSettings,
    sub_steps: usize,
    loads: Vec<HydroLoad>,
    initial_mass: f64,
    fluid_body_force_n_m3: DVec3,
    base_acceleration_m_s2: DVec3,
    times: StepTimes,
}

/// Wall-clock time spent in the parts of [`CoupledModel::step`] since the model was built (s).
/// Timings only: they never feed back into the state.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct StepTimes {
    /// Fluid steps (the lattice kernel, moving-body links included) and the stability guard.
    pub fluid_s: f64,
    /// Grains to lattice (mapping, covering and uncovering nodes) and lattice to grains (loads,
    /// buoyancy, base-frame and lubrication forces).
    pub coupling_s: f64,
    /// The DEM sub-steps.
    pub grains_s: f64,
}

impl StepTimes {
    /// Adds one coupled step's marks: its start, the start of its fluid steps, of its loads and
    /// of its DEM sub-steps, and its end.
    pub(crate) fn add(&mut self, [t0, t1, t2, t3, t4]: [std::time::Instant; 5]) {
        self.coupling_s += (t1 - t0).as_secs_f64() + (t3 - t2).as_secs_f64();
        self.fluid_s += (t2 - t1).as_secs_f64();
        self.grains_s += (t4 - t3).as_secs_f64();
    }
}

/// The fluid's body-force density (lattice units) for the body force `f_n_m3` (N/m^3) in the
/// frame of a base accelerating at `a_base` (m/s^2): f - rho_f a.
pub(crate) fn fluid_body_force_lu(units: LatticeUnits, f_n_m3: DVec3, a_base: DVec3) -> [f64; 3] {
    let f = f_n_m3 - units.density_kg_m3 * a_base;
    f.to_array().map(|v| units.force_density_lu(v))
}

impl CoupledModel {
    /// Joins a prepared lattice (fluid state, faces, resting obstacles) and a grain system whose
    /// box coincides with the lattice box placed at `origin_m`. The DEM time step is reduced to
    /// the largest that divides two fluid steps into whole sub-steps without exceeding the step
    /// the grain system was built with (which it has checked against its stability limit).
    pub fn new(
        lattice: LatticeD3Q15,
        units: LatticeUnits,
        origin_m: DVec3,
        mut grains: System,
        settings: CoupledSettings,
    ) -> Result<Self, CoupledError> {
        if let Some(l) = &settings.lubrication {
            l.validate()?;
        }
        let faces = lattice.faces();
        let periodic = [0, 2, 4].map(|f| matches!(faces[f], quicksand_lbm::FaceBoundary::Periodic));
        let grid = Grid {
            origin_m,
            units,
            dims: lattice.dims(),
            periodic,
        };
        let interval_s = FLUID_STEPS_PER_COUPLING as f64 * units.dt_s;
        let dt_dem = grains.config().time_step_s;
        let sub_steps = (interval_s / dt_dem * (1.0 - 1e-12)).ceil().max(1.0) as usize;
        grains.set_time_step(interval_s / sub_steps as f64)?;
        let mut model = Self {
            lattice,
            grains,
            mex: Coupler::new(
                settings.method,
                grid,
                settings.cover_impulse,
                settings.surface,
                settings.cover_mass,
            ),
            settings,
            sub_steps,
            loads: Vec::new(),
            initial_mass: 0.0,
            fluid_body_force_n_m3: DVec3::ZERO,
            base_acceleration_m_s2: DVec3::ZERO,
            times: StepTimes::default(),
        };
        model
            .mex
            .place(&mut model.lattice, model.grains.particles())?;
        model.initial_mass = model.lattice.total_mass();
        Ok(model)
    }

    /// Advances one coupled step (two fluid steps and the DEM sub-steps that cover them).
    pub fn step(&mut self) -> Result<(), CoupledError> {
        let t0 = std::time::Instant::now();
        let mut withheld = [0.0; 3];
        if self.lattice.steps() > 0 {
            self.mex
                .prepare(&mut self.lattice, self.grains.particles())?;
            withheld = self.mex.withheld_momentum_lu();
        }
        // The momentum covering and refilling took from the fluid and gave no grain goes back to
        // the fluid over this interval as a uniform body force (Guo forcing adds exactly F per
        // fluid cell and step): the total momentum is kept, and no link near a grain feels it
        // as a jolt (handing it to the nodes next to the grain did make the force spiky,
        // docs/coupling.md).
        let returning = withheld != [0.0; 3];
        if returning {
            let per_cell =
                FLUID_STEPS_PER_COUPLING as f64 * self.lattice.fluid_cells().max(1) as f64;
            let f = self.lattice.body_force();
            self.lattice
                .set_body_force([0, 1, 2].map(|a| f[a] + withheld[a] / per_cell));
        }
        let t1 = std::time::Instant::now();
        for _ in 0..FLUID_STEPS_PER_COUPLING {
            self.lattice.step();
            if self.lattice.steps() % self.settings.guard_every.max(1) == 0 {
                guard::check(&self.lattice, self.settings.mach_limit)
                    .map_err(|e| CoupledError::Fluid(SimError::Fluid(e)))?;
            }
        }
        if returning {
            self.apply_fluid_body_force();
        }
        let t2 = std::time::Instant::now();
        self.loads = self.mex.loads(&self.lattice);
        apply_loads(
            &mut self.grains,
            &self.loads,
            &self.settings,
            self.mex.grid().units,
            self.base_acceleration_m_s2,
        );
        let t3 = std::time::Instant::now();
        self.grains.run(self.sub_steps);
        self.times.add([t0, t1, t2, t3, std::time::Instant::now()]);
        Ok(())
    }

    /// The fluid's body-force density set by [`Self::set_fluid_body_force_n_m3`] (N/m^3).
    pub fn fluid_body_force_n_m3(&self) -> DVec3 {
        self.fluid_body_force_n_m3
    }

    /// Wall-clock time spent in the parts of the step so far.
    pub fn step_times(&self) -> StepTimes {
        self.times
    }

    /// Sets the fluid's body-force density (N/m^3), e.g. a mean pressure gradient.
    pub fn set_fluid_body_force_n_m3(&mut self, f: [f64; 3]) {
        self.fluid_body_force_n_m3 = DVec3::from_array(f);
        self.apply_fluid_body_force();
    }

    /// Solves in the frame of a base accelerating at `a` (m/s^2) from the next step on: every
    /// free grain gets the inertial force -m a and the fluid the body force -rho_f a, on top of
    /// the fluid body force set by [`Self::set_fluid_body_force_n_m3`]
    /// (`../shared/reference/scaling.md`, base-frame option; `docs/soil.md`). The buoyancy
    /// stays -rho_f V g: the fluid's pressure gradient that balances -rho_f a is resolved by
    /// the lattice, and the grains feel it through the momentum exchange. Zero (the default)
    /// is an inertial frame.
    pub fn set_base_acceleration_m_s2(&mut self, a: DVec3) {
        self.base_acceleration_m_s2 = a;
        self.apply_fluid_body_force();
    }

    /// Sets the velocity (m/s) of the lattice's moving-wall face `face` (0..6: x-, x+, y-, y+,
    /// z-, z+) from the next step on, e.g. to follow a DEM platen. A normal component makes
    /// the face a piston of sub-cell stroke (`quicksand_lbm::Lattice::set_moving_wall_velocity_lu`).
    pub fn set_moving_wall_velocity_m_s(
        &mut self,
        face: usize,
        velocity_m_s: DVec3,
    ) -> Result<(), CoupledError> {
        let u = self.mex.grid().units;
        self.lattice
            .set_moving_wall_velocity_lu(face, velocity_m_s.to_array().map(|v| u.velocity_lu(v)))
            .map_err(|e| CoupledError::Fluid(SimError::Fluid(e)))
    }

    /// The base acceleration of [`Self::set_base_acceleration_m_s2`] (m/s^2).
    pub fn base_acceleration_m_s2(&self) -> DVec3 {
        self.base_acceleration_m_s2
    }

    fn apply_fluid_body_force(&mut self) {
        self.lattice.set_body_force(fluid_body_force_lu(
            self.mex.grid().units,
            self.fluid_body_force_n_m3,
            self.base_acceleration_m_s2,
        ));
    }

    /// The settings the model was built with.
    pub fn settings(&self) -> &CoupledSettings {
        &self.settings
    }

    /// The lattice.
    pub fn lattice(&self) -> &LatticeD3Q15 {
        &self.lattice
    }

    /// The grains.
    pub fn grains(&self) -> &System {
        &self.grains
    }

    /// The grains, mutable (e.g. to prescribe motion).
    pub fn grains_mut(&mut self) -> &mut System {
        &mut self.grains
    }

    /// The coupling state.
    pub fn coupling(&self) -> &Coupler {
        &self.mex
    }

    /// Hydrodynamic load of the last coupled step on each grain, by id (SI).
    pub fn hydro_loads(&self) -> &[HydroLoad] {
        &self.loads
    }

    /// DEM sub-steps per coupled step.
    pub fn sub_steps(&self) -> usize {
        self.sub_steps
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.lattice.steps() as f64 * self.mex.grid().units.dt_s
    }

    /// Domain-wide fluid measurements (SI).
    pub fn fluid_summary(&self) -> crate::FluidSummary {
        crate::fluid::fluid_summary(&self.lattice, &self.mex.grid().units, self.initial_mass)
    }

    /// Total fluid mass relative to its value at construction, minus one.
    pub fn relative_mass_change(&self) -> f64 {
        self.lattice.total_mass() / self.initial_mass - 1.0
    }
}

/// Sets every grain's external load for the DEM sub-steps of a coupled step: the hydrodynamic
/// load `loads` (by id), buoyancy -rho_f V g where the settings ask for it, the lubrication
/// correction of close contacts, and the base frame's inertial force -m a_base.
pub(crate) fn apply_loads(
    grains: &mut System,
    loads: &[HydroLoad],
    settings: &CoupledSettings,
    units: LatticeUnits,
    a_base: DVec3,
) {
    let rho_f = units.density_kg_m3;
    let g = grains.config().gravity_m_s2;
    let lubrication = settings.lubrication.map(|l| l.forces(grains, units.dx_m));
    let p = grains.particles_mut();
    for i in 0..p.len() {
        let l = loads[p.id[i] as usize];
        let volume = 4.0 / 3.0 * std::f64::consts::PI * p.radius_m[i].powi(3);
        let b = if settings.buoyancy {
            -rho_f * volume * g
        } else {
            DVec3::ZERO
        };
        let close = lubrication
            .as_ref()
            .and_then(|f| f.get(p.id[i] as usize))
            .map_or(DVec3::ZERO, |f| f.force_n);
        p.external_force_n[i] = l.force_n + b + close - p.mass_kg[i] * a_base;
        p.external_torque_n_m[i] = l.torque_n_m;
    }
}
