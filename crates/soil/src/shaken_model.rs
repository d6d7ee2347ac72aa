//! What a shaking run steps and measures ([`crate::shaking::ShakingJob::step`]): the coupled
//! model whole, or one rank's slab of it with the grains replicated ([`SlabOnRanks`], issue 23).
//! Both give the same layer states bit for bit: the lattice's share of the measurements is
//! summed plane by plane and combined in the whole lattice's plane order
//! ([`crate::layers::LatticeLayers`]).

use glam::DVec3;
use quicksand_dem::System;
use quicksand_parallel::{Comm, ParallelError};
use quicksand_sim::{CoupledError, CoupledModel, CoupledSlab};

use crate::layers::{
    measure_model, measure_with_lattice, plane_sums, LatticeLayers, LayerState, Layers, PlaneSums,
};
use crate::SoilError;

/// A coupled model a shaking job drives. On ranks every method is called on every rank in the
/// same order; [`ShakenModel::step`] and [`ShakenModel::measure`] are collective.
pub trait ShakenModel {
    /// Fluid steps taken.
    fn fluid_steps(&self) -> u64;
    /// Simulated time (s).
    fn time_s(&self) -> f64;
    /// Sets the base's acceleration (m/s^2) for the coming steps (the base-frame loads).
    fn set_base_acceleration_m_s2(&mut self, a: DVec3);
    /// One coupled step.
    fn step(&mut self) -> Result<(), CoupledError>;
    /// The grains.
    fn grains(&self) -> &System;
    /// The layer states of `layers` now ([`measure_model`]).
    fn measure(&self, layers: &Layers) -> Result<Vec<LayerState>, SoilError>;
}

impl ShakenModel for CoupledModel {
    fn fluid_steps(&self) -> u64 {
        self.lattice().steps()
    }

    fn time_s(&self) -> f64 {
        CoupledModel::time_s(self)
    }

    fn set_base_acceleration_m_s2(&mut self, a: DVec3) {
        CoupledModel::set_base_acceleration_m_s2(self, a);
    }

    fn step(&mut self) -> Result<(), CoupledError> {
        CoupledModel::step(self)
    }

    fn grains(&self) -> &System {
        CoupledModel::grains(self)
    }

    fn measure(&self, layers: &Layers) -> Result<Vec<LayerState>, SoilError> {
        measure_model(self, layers)
    }
}

/// One rank's slab of a coupled model with the ranks' transport: every rank steps its slab and
/// all grains, and every rank gets the same layer states (each rank sums its own planes, rank
/// 0 combines them and sends the layer values back), so each keeps the same records.
pub struct SlabOnRanks<'a> {
    /// This rank's part.
    pub part: &'a mut CoupledSlab,
    /// The ranks.
    pub comm: &'a dyn Comm,
}

impl ShakenModel for SlabOnRanks<'_> {
    fn fluid_steps(&self) -> u64 {
        self.part.slab().steps()
    }

    fn time_s(&self) -> f64 {
        self.part.time_s()
    }

    fn set_base_acceleration_m_s2(&mut self, a: DVec3) {
        self.part.set_base_acceleration_m_s2(a);
    }

    fn step(&mut self) -> Result<(), CoupledError> {
        self.part.step(self.comm)
    }

    fn grains(&self) -> &System {
        self.part.grains()
    }

    fn measure(&self, layers: &Layers) -> Result<Vec<LayerState>, SoilError> {
        let comm_error = |e: quicksand_parallel::CommError| SoilError::Model {
            step: self.fluid_steps(),
            source: ParallelError::from(e).into(),
        };
        let slab = self.part.slab();
        let grid = self.part.grid();
        let bodies = crate::layers::bodies(self.part.grains());
        let local: Vec<usize> = slab.owned_planes().collect();
        let global: Vec<usize> = local.iter().map(|&k| slab.planes()[k]).collect();
        let nz = slab.global_dims().nz;
        let mine = plane_sums(
            slab.lattice(),
            grid,
            Some(layers),
            bodies,
            &local,
            &global,
            nz,
        );
        let mut data = Vec::new();
        for p in &mine {
            p.encode(&mut data);
        }
        let garbled = || SoilError::InvalidRequest("a rank sent garbled layer sums".into());
        // The ranks own consecutive planes in rank order, so their parts concatenate in the
        // whole lattice's plane order.
        let mut values = match self.comm.gather(0, &data).map_err(comm_error)? {
            Some(parts) => {
                let mut all = Vec::new();
                for part in &parts {
                    all.extend(PlaneSums::decode_all(part).ok_or_else(garbled)?);
                }
                LatticeLayers::combine(&all, grid, layers.count, bodies).encode()
            }
            None => Vec::new(),
        };
        self.comm.broadcast(0, &mut values).map_err(comm_error)?;
        let lattice = LatticeLayers::decode(&values, layers.count).ok_or_else(garbled)?;
        let rho_f = crate::layers::fluid_density_kg_m3(self.part.settings(), grid);
        measure_with_lattice(self.part.grains(), layers, &lattice, rho_f)
    }
}
