//! What the reporters that serve both kinds of run read of a model.

use quicksand_dem::System;
use quicksand_lbm::LatticeD3Q15;
use quicksand_sim::{CoupledModel, FluidModel};

/// The state a reporter reads: the lattice, the time and, in a coupled run, the grains.
pub trait ModelView {
    /// The fluid lattice.
    fn lattice(&self) -> &LatticeD3Q15;
    /// Physical time now (s): fluid steps times dt.
    fn time_s(&self) -> f64;
    /// The grains, in a coupled run.
    fn grains(&self) -> Option<&System>;
}

impl ModelView for FluidModel {
    fn lattice(&self) -> &LatticeD3Q15 {
        FluidModel::lattice(self)
    }
    fn time_s(&self) -> f64 {
        FluidModel::time_s(self)
    }
    fn grains(&self) -> Option<&System> {
        None
    }
}

impl ModelView for CoupledModel {
    fn lattice(&self) -> &LatticeD3Q15 {
        CoupledModel::lattice(self)
    }
    fn time_s(&self) -> f64 {
        CoupledModel::time_s(self)
    }
    fn grains(&self) -> Option<&System> {
        Some(CoupledModel::grains(self))
    }
}
