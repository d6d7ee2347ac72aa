//! The ParaView series of a run: the fluid field (`fluid_NNNNNN.vti`, numbered by fluid step,
//! listed in `fluid.pvd`) and, in a coupled run, the grains (`grains_NNNNNN.vtu`, numbered by
//! snapshot, listed in `grains.pvd`), every `run.vtk_every_steps` and at the last step. Both
//! are listed with the fluid's time (steps x dt), so that a resumed run lists the same.

use std::path::Path;

use quicksand_output::vtk::fluid::write_fluid_vti;
use quicksand_output::vtk::grains::write_vtu;
use quicksand_output::vtk::PvdSeries;
use quicksand_units::LatticeUnits;

use super::{due, ModelView, Reporter};
use crate::RunError;

/// Writes the fluid (and grain) snapshots and their `.pvd` series.
pub struct FieldsVtk<'a> {
    out: &'a Path,
    every_steps: u64,
    stride: u64,
    units: LatticeUnits,
    fluid: PvdSeries,
    grains: Option<PvdSeries>,
    snapshot: usize,
}

impl<'a> FieldsVtk<'a> {
    /// The series in folder `out`, a snapshot every `every_steps` fluid steps of a run
    /// advancing `stride` steps at a time; with `grains`, the grain files too.
    pub fn new(
        out: &'a Path,
        every_steps: u64,
        stride: u64,
        units: LatticeUnits,
        grains: bool,
    ) -> Self {
        Self {
            out,
            every_steps,
            stride: stride.max(1),
            units,
            fluid: PvdSeries::new(out.join("fluid.pvd")),
            grains: grains.then(|| PvdSeries::new(out.join("grains.pvd"))),
            snapshot: 0,
        }
    }
}

impl<M: ModelView + ?Sized> Reporter<M> for FieldsVtk<'_> {
    fn every_steps(&self) -> u64 {
        self.every_steps
    }

    fn start(&mut self, _: &M, start_step: u64, files: &mut Vec<String>) -> Result<(), RunError> {
        // The files up to the checkpoint are there; the series list them again.
        let mut s = self.stride;
        while s <= start_step {
            if due(self.every_steps, s, self.stride) {
                let t = s as f64 * self.units.dt_s;
                let name = format!("fluid_{s:06}.vti");
                self.fluid.push(t, &name)?;
                files.push(name);
                if let Some(pvd) = self.grains.as_mut() {
                    let name = format!("grains_{:06}.vtu", self.snapshot);
                    pvd.push(t, &name)?;
                    files.push(name);
                    self.snapshot += 1;
                }
            }
            s += self.stride;
        }
        // A run resumed from a checkpoint at its last step (one that its stop criterion ended,
        // or one stopped between its last checkpoint and its summary) wrote its final state
        // there as well, off the series' interval.
        let name = format!("fluid_{start_step:06}.vti");
        if start_step > 0
            && !due(self.every_steps, start_step, self.stride)
            && self.out.join(&name).is_file()
        {
            let t = start_step as f64 * self.units.dt_s;
            self.fluid.push(t, &name)?;
            files.push(name);
            if let Some(pvd) = self.grains.as_mut() {
                let name = format!("grains_{:06}.vtu", self.snapshot);
                pvd.push(t, &name)?;
                files.push(name);
                self.snapshot += 1;
            }
        }
        Ok(())
    }

    fn record(&mut self, m: &M, files: &mut Vec<String>) -> Result<(), RunError> {
        let t = m.time_s();
        let name = format!("fluid_{:06}.vti", m.lattice().steps());
        write_fluid_vti(&self.out.join(&name), m.lattice(), &self.units)?;
        self.fluid.push(t, &name)?;
        tracing::debug!("wrote {name} (t = {t:.4e} s)");
        files.push(name);
        if let (Some(pvd), Some(sys)) = (self.grains.as_mut(), m.grains()) {
            let name = format!("grains_{:06}.vtu", self.snapshot);
            write_vtu(&self.out.join(&name), sys)?;
            pvd.push(t, &name)?;
            files.push(name);
            self.snapshot += 1;
        }
        Ok(())
    }

    fn finish(&mut self, files: &mut Vec<String>) -> Result<(), RunError> {
        files.push("fluid.pvd".to_string());
        if self.grains.is_some() {
            files.push("grains.pvd".to_string());
        }
        Ok(())
    }
}
