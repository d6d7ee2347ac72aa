//! `coupled_summary.csv`: the domain-wide fluid measurements of a coupled run, the grains'
//! kinetic energy and one column per `[[probe]]`, one row per record (`run.csv_every_steps`)
//! and at the initial state.

use std::path::Path;

use quicksand_output::series::CsvSeries;
use quicksand_scenario::sections::grains::Probe;
use quicksand_sim::CoupledModel;
use quicksand_units::LatticeUnits;

use super::{open_csv, Reporter};
use crate::RunError;

/// Fixed columns of `coupled_summary.csv` (probe columns follow).
pub const COUPLED_COLUMNS: [&str; 8] = [
    "step",
    "time_s",
    "superficial_velocity_x_m_s",
    "superficial_velocity_y_m_s",
    "superficial_velocity_z_m_s",
    "mean_excess_pressure_pa",
    "relative_mass_change",
    "grain_kinetic_energy_j",
];

/// File name in the output folder.
const FILE: &str = "coupled_summary.csv";

/// Writes `coupled_summary.csv`.
pub struct CoupledSummaryCsv<'a> {
    out: &'a Path,
    every_steps: u64,
    probes: &'a [Probe],
    units: LatticeUnits,
    csv: Option<CsvSeries>,
}

impl<'a> CoupledSummaryCsv<'a> {
    /// The series in folder `out`, a record every `every_steps` fluid steps, with a column for
    /// each of `probes`, converted to SI with `units`.
    pub fn new(out: &'a Path, every_steps: u64, probes: &'a [Probe], units: LatticeUnits) -> Self {
        Self {
            out,
            every_steps,
            probes,
            units,
            csv: None,
        }
    }
}

impl Reporter<CoupledModel> for CoupledSummaryCsv<'_> {
    fn every_steps(&self) -> u64 {
        self.every_steps
    }

    fn start(
        &mut self,
        model: &CoupledModel,
        start_step: u64,
        files: &mut Vec<String>,
    ) -> Result<(), RunError> {
        let mut columns: Vec<String> = COUPLED_COLUMNS.iter().map(|s| s.to_string()).collect();
        columns.extend(self.probes.iter().enumerate().map(|(k, p)| p.column(k)));
        let columns: Vec<&str> = columns.iter().map(|s| s.as_str()).collect();
        self.csv = Some(open_csv(self.out, FILE, &columns, start_step, files)?);
        if start_step == 0 {
            self.record(model, files)?;
        }
        Ok(())
    }

    fn record(&mut self, m: &CoupledModel, _: &mut Vec<String>) -> Result<(), RunError> {
        let f = m.fluid_summary();
        let mut row = vec![
            f.step as f64,
            f.time_s,
            f.superficial_velocity_m_s[0],
            f.superficial_velocity_m_s[1],
            f.superficial_velocity_m_s[2],
            f.mean_excess_pressure_pa,
            f.relative_mass_change,
            grain_kinetic_energy_j(m),
        ];
        row.extend(self.probes.iter().map(|p| probe_value(m, p, &self.units)));
        let csv = self.csv.as_mut().expect("started before recording");
        csv.record(&row)?;
        Ok(())
    }
}

/// Translational plus rotational kinetic energy of the grains (J).
fn grain_kinetic_energy_j(m: &CoupledModel) -> f64 {
    let p = m.grains().particles();
    (0..p.len())
        .map(|i| {
            let inertia = 0.4 * p.mass_kg[i] * p.radius_m[i] * p.radius_m[i];
            0.5 * p.mass_kg[i] * p.velocity_m_s[i].length_squared()
                + 0.5 * inertia * p.angular_velocity_rad_s[i].length_squared()
        })
        .sum()
}

/// The value of one probe (SI).
fn probe_value(m: &CoupledModel, probe: &Probe, units: &LatticeUnits) -> f64 {
    match *probe {
        Probe::PressureSlab { z_min_m, z_max_m } => {
            let lat = m.lattice();
            let d = lat.dims();
            let (mut sum, mut n) = (0.0, 0usize);
            for z in 0..d.nz {
                let zc = (z as f64 + 0.5) * units.dx_m;
                if zc < z_min_m || zc > z_max_m {
                    continue;
                }
                for y in 0..d.ny {
                    for x in 0..d.nx {
                        let c = d.index(x, y, z);
                        if !lat.is_solid(c) {
                            sum += (lat.moments(c).density - 1.0) / 3.0;
                            n += 1;
                        }
                    }
                }
            }
            if n == 0 {
                f64::NAN
            } else {
                units.pressure_pa(sum / n as f64)
            }
        }
    }
}
