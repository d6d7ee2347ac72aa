//! The coupled step on one rank's slab of the lattice (issue 23, docs/parallel.md): the fluid
//! decomposed into z-slabs, the grains replicated on every rank.
//!
//! Every rank holds all grains and advances them with the same loads, so their states stay
//! equal without being communicated: the DEM's results do not depend on the thread count, and
//! for columns of a few thousand grains it is a few per cent of the coupled step. Each rank
//! maps the grains onto its own planes (`map_grains_planes`, in the whole lattice's node
//! coordinates), the covering rule's sums and the hydrodynamic loads are gathered and added
//! in the undivided lattice's order (`FluidSlab::cover_cells`, `FluidSlab::body_loads`), and
//! the order of operations is [`CoupledModel::step`]'s. So a coupled model stepped slab by
//! slab is, bit for bit, the model stepped whole, on any number of ranks.
//!
//! Momentum exchange only; the partially saturated cells are not decomposed.

use glam::DVec3;
use quicksand_coupling::{HydroLoad, MomentumExchange};
use quicksand_dem::System;
use quicksand_lbm::LatticeSnapshot;
use quicksand_parallel::slabs::MOVING_BODY_HALO_PLANES;
use quicksand_parallel::{Comm, FluidSlab, ParallelError, SlabPartition};

use crate::coupled::{apply_loads, fluid_body_force_lu};
use crate::{
    CoupledError, CoupledModel, CoupledSettings, CoupledSnapshot, Coupler, StepTimes,
    FLUID_STEPS_PER_COUPLING,
};

/// One rank's part of a coupled model: its slab of the lattice and all the grains.
pub struct CoupledSlab {
    slab: FluidSlab,
    partition: SlabPartition,
    grains: System,
    mex: MomentumExchange,
    settings: CoupledSettings,
    sub_steps: usize,
    loads: Vec<HydroLoad>,
    fluid_body_force_n_m3: DVec3,
    base_acceleration_m_s2: DVec3,
    times: StepTimes,
}

impl CoupledSlab {
    /// Rank `rank`'s part, of `ranks`, of `model` (which every rank builds alike, or restores
    /// from the same checkpoint).
    pub fn new(model: &CoupledModel, ranks: usize, rank: usize) -> Result<Self, CoupledError> {
        let Coupler::MomentumExchange(whole) = model.coupling() else {
            return Err(ParallelError::NotDecomposed {
                what: "partially saturated cells",
            }
            .into());
        };
        let global = model.lattice().snapshot();
        let partition = FluidSlab::partition_with_halo(&global, ranks, MOVING_BODY_HALO_PLANES)?;
        let mut slab = FluidSlab::new(&global, &partition, rank)?;
        let mut mex = whole.clone();
        // The kinematics, radii and surface rule the whole lattice got at its last mapping;
        // the covering is the slab's as cut.
        let planes = slab.planes().to_vec();
        mex.map_planes(slab.lattice_mut(), model.grains().particles(), &planes)?;
        Ok(Self {
            slab,
            partition,
            grains: model.grains().clone(),
            mex,
            settings: *model.settings(),
            sub_steps: model.sub_steps(),
            loads: model.hydro_loads().to_vec(),
            fluid_body_force_n_m3: model.fluid_body_force_n_m3(),
            base_acceleration_m_s2: model.base_acceleration_m_s2(),
            times: StepTimes::default(),
        })
    }

    /// [`CoupledModel::step`] on every rank. Collective.
    pub fn step(&mut self, comm: &dyn Comm) -> Result<(), CoupledError> {
        let t0 = std::time::Instant::now();
        let mut withheld = [0.0; 3];
        if self.slab.steps() > 0 {
            let planes = self.slab.planes().to_vec();
            self.mex
                .map_planes(self.slab.lattice_mut(), self.grains.particles(), &planes)?;
            let impulse = self
                .slab
                .cover_cells(comm, self.mex.cover(), self.mex.cover_mass)?;
            self.mex.set_impulse(impulse);
            withheld = self.mex.withheld_momentum_lu();
        }
        let returning = withheld != [0.0; 3];
        if returning {
            let per_cell = FLUID_STEPS_PER_COUPLING as f64 * self.slab.fluid_cells().max(1) as f64;
            let f = self.slab.lattice().body_force();
            self.slab
                .lattice_mut()
                .set_body_force([0, 1, 2].map(|a| f[a] + withheld[a] / per_cell));
        }
        let t1 = std::time::Instant::now();
        for _ in 0..FLUID_STEPS_PER_COUPLING {
            self.slab.step(comm)?;
            if self.slab.steps() % self.settings.guard_every.max(1) == 0 {
                self.slab.check_stability(comm, self.settings.mach_limit)?;
            }
        }
        if returning {
            let f = fluid_body_force_lu(
                self.mex.grid().units,
                self.fluid_body_force_n_m3,
                self.base_acceleration_m_s2,
            );
            self.slab.lattice_mut().set_body_force(f);
        }
        let t2 = std::time::Instant::now();
        let body = self.slab.body_loads(comm)?;
        self.loads = self.mex.loads_from(&body);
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

    /// Wall-clock time this rank spent in the parts of the step so far (as
    /// [`CoupledModel::step_times`]).
    pub fn step_times(&self) -> StepTimes {
        self.times
    }

    /// The whole model's complete state gathered on `root` (`None` elsewhere): the lattice
    /// and the covering map from every rank's planes, the grains, loads and coupling
    /// kinematics this rank holds as every rank does; `template` is the whole model's
    /// snapshot the parts were made from (geometry, physics, initial mass). What
    /// [`CoupledModel::snapshot`] of the model stepped whole gives at this step, so that
    /// outputs and checkpoints are written from it. Collective.
    pub fn gather_snapshot(
        &self,
        comm: &dyn Comm,
        root: usize,
        template: Option<&CoupledSnapshot>,
    ) -> Result<Option<CoupledSnapshot>, CoupledError> {
        let lattice =
            self.slab
                .gather(comm, root, &self.partition, template.map(|t| &t.lattice))?;
        let cover: Vec<f64> = self.mex.cover().iter().map(|&c| f64::from(c)).collect();
        let cover = self.slab.gather_cells(comm, root, &cover)?;
        let (Some(lattice), Some(cover), Some(t)) = (lattice, cover, template) else {
            return Ok(None);
        };
        let mut coupling = self.mex.snapshot();
        coupling.cover = cover.into_iter().map(|c| c as u32).collect();
        Ok(Some(CoupledSnapshot {
            lattice,
            grains: self.grains.snapshot(),
            coupling,
            sub_steps: self.sub_steps as u64,
            loads: self.loads.clone(),
            initial_mass: t.initial_mass,
        }))
    }

    /// Sets the base's acceleration (m/s^2) from the next step on, as
    /// [`CoupledModel::set_base_acceleration_m_s2`] (every rank alike).
    pub fn set_base_acceleration_m_s2(&mut self, a: DVec3) {
        self.base_acceleration_m_s2 = a;
        let f = fluid_body_force_lu(self.mex.grid().units, self.fluid_body_force_n_m3, a);
        self.slab.lattice_mut().set_body_force(f);
    }

    /// Time (s) since the model's start: its fluid steps times the fluid step.
    pub fn time_s(&self) -> f64 {
        self.slab.steps() as f64 * self.mex.grid().units.dt_s
    }

    /// The lattice-grain mapping's geometry and units.
    pub fn grid(&self) -> &quicksand_coupling::Grid {
        self.mex.grid()
    }

    /// The settings the model was built with.
    pub fn settings(&self) -> &CoupledSettings {
        &self.settings
    }

    /// The grains (the same on every rank).
    pub fn grains(&self) -> &System {
        &self.grains
    }

    /// Hydrodynamic load of the last coupled step on each grain, by id (SI).
    pub fn hydro_loads(&self) -> &[HydroLoad] {
        &self.loads
    }

    /// This rank's slab of the lattice.
    pub fn slab(&self) -> &FluidSlab {
        &self.slab
    }

    /// The whole lattice's state gathered on `root` (`None` elsewhere), with `template` the
    /// whole lattice's snapshot the slabs were cut from (its geometry and physics). Collective.
    pub fn gather_lattice(
        &self,
        comm: &dyn Comm,
        root: usize,
        template: Option<&LatticeSnapshot<f64>>,
    ) -> Result<Option<LatticeSnapshot<f64>>, CoupledError> {
        Ok(self.slab.gather(comm, root, &self.partition, template)?)
    }
}
