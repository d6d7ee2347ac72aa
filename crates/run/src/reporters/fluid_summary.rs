//! `fluid_summary.csv`: the domain-wide fluid measurements of a fluid run, one row per record
//! (`run.csv_every_steps`) and at the initial state.

use std::path::Path;

use quicksand_output::series::CsvSeries;
use quicksand_sim::FluidModel;

use super::{open_csv, Reporter};
use crate::RunError;

/// Header of `fluid_summary.csv`.
pub const SUMMARY_COLUMNS: [&str; 9] = [
    "step",
    "time_s",
    "superficial_velocity_x_m_s",
    "superficial_velocity_y_m_s",
    "superficial_velocity_z_m_s",
    "mean_excess_pressure_pa",
    "max_speed_m_s",
    "max_mach",
    "relative_mass_change",
];

/// File name in the output folder.
const FILE: &str = "fluid_summary.csv";

/// Writes `fluid_summary.csv`.
pub struct FluidSummaryCsv<'a> {
    out: &'a Path,
    every_steps: u64,
    csv: Option<CsvSeries>,
}

impl<'a> FluidSummaryCsv<'a> {
    /// The series in folder `out`, a record every `every_steps` fluid steps.
    pub fn new(out: &'a Path, every_steps: u64) -> Self {
        Self {
            out,
            every_steps,
            csv: None,
        }
    }
}

impl Reporter<FluidModel> for FluidSummaryCsv<'_> {
    fn every_steps(&self) -> u64 {
        self.every_steps
    }

    fn start(
        &mut self,
        model: &FluidModel,
        start_step: u64,
        files: &mut Vec<String>,
    ) -> Result<(), RunError> {
        self.csv = Some(open_csv(
            self.out,
            FILE,
            &SUMMARY_COLUMNS,
            start_step,
            files,
        )?);
        if start_step == 0 {
            self.record(model, files)?;
        }
        Ok(())
    }

    fn record(&mut self, model: &FluidModel, _: &mut Vec<String>) -> Result<(), RunError> {
        let csv = self.csv.as_mut().expect("started before recording");
        let s = model.summary();
        csv.record(&[
            s.step as f64,
            s.time_s,
            s.superficial_velocity_m_s[0],
            s.superficial_velocity_m_s[1],
            s.superficial_velocity_m_s[2],
            s.mean_excess_pressure_pa,
            s.max_speed_m_s,
            s.max_mach,
            s.relative_mass_change,
        ])?;
        Ok(())
    }
}
