//! `grains.csv`: per grain (in id order) and record, position, velocity, spin and the
//! hydrodynamic force and torque (the mean over the last coupled step), at the initial state
//! and every `run.csv_every_steps`.

use std::path::Path;

use quicksand_output::series::CsvSeries;
use quicksand_sim::CoupledModel;

use super::{open_csv, Reporter};
use crate::RunError;

/// Columns of `grains.csv`.
pub const GRAIN_COLUMNS: [&str; 18] = [
    "step", "time_s", "id", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s", "wx_rad_s",
    "wy_rad_s", "wz_rad_s", "fx_n", "fy_n", "fz_n", "tx_n_m", "ty_n_m", "tz_n_m",
];

/// File name in the output folder.
const FILE: &str = "grains.csv";

/// Writes `grains.csv`.
pub struct GrainsCsv<'a> {
    out: &'a Path,
    every_steps: u64,
    csv: Option<CsvSeries>,
}

impl<'a> GrainsCsv<'a> {
    /// The series in folder `out`, a record every `every_steps` fluid steps.
    pub fn new(out: &'a Path, every_steps: u64) -> Self {
        Self {
            out,
            every_steps,
            csv: None,
        }
    }
}

impl Reporter<CoupledModel> for GrainsCsv<'_> {
    fn every_steps(&self) -> u64 {
        self.every_steps
    }

    fn start(
        &mut self,
        model: &CoupledModel,
        start_step: u64,
        files: &mut Vec<String>,
    ) -> Result<(), RunError> {
        self.csv = Some(open_csv(self.out, FILE, &GRAIN_COLUMNS, start_step, files)?);
        if start_step == 0 {
            self.record(model, files)?;
        }
        Ok(())
    }

    fn record(&mut self, m: &CoupledModel, _: &mut Vec<String>) -> Result<(), RunError> {
        let g = self.csv.as_mut().expect("started before recording");
        let f = m.fluid_summary();
        let p = m.grains().particles();
        let loads = m.hydro_loads();
        let mut order: Vec<usize> = (0..p.len()).collect();
        order.sort_by_key(|&i| p.id[i]);
        for i in order {
            let l = loads.get(p.id[i] as usize).copied().unwrap_or_default();
            let (x, v, w) = (
                p.position_m[i],
                p.velocity_m_s[i],
                p.angular_velocity_rad_s[i],
            );
            g.record(&[
                f.step as f64,
                f.time_s,
                p.id[i] as f64,
                x.x,
                x.y,
                x.z,
                v.x,
                v.y,
                v.z,
                w.x,
                w.y,
                w.z,
                l.force_n.x,
                l.force_n.y,
                l.force_n.z,
                l.torque_n_m.x,
                l.torque_n_m.y,
                l.torque_n_m.z,
            ])?;
        }
        Ok(())
    }
}
