//! The run loop of a fluid scenario and the files it writes into the output folder:
//!
//! - `scenario.toml`: the scenario as resolved (defaults filled in);
//! - `derived.json`: derived quantities in physical and lattice units;
//! - `fluid_summary.csv`: domain-wide time series (SI units in the column names);
//! - `fluid_NNNNNN.vti` + `fluid.pvd`: fields for ParaView;
//! - `summary.json`: final values, including the Darcy permeability when a body force drives
//!   the flow;
//! - `checkpoint.qsc`, `checkpoint.prev.qsc`: every `run.checkpoint_every_steps` steps and when
//!   stopped, for [`RunControl::resume`] (`crate::checkpoint`, `docs/checkpoints.md`).

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use quicksand_lbm::LatticeD3Q15;
use quicksand_sim::FluidSummary;
use quicksand_units::{DerivedFluid, LatticeUnits, Warning};
use serde::Serialize;

use crate::atomic::write_atomic;
use crate::checkpoint::{
    read_latest, write_checkpoint, Checkpoint, CheckpointError, State, CHECKPOINT_FILE,
    PREVIOUS_FILE,
};
use crate::scenario::Scenario;
use crate::series::CsvSeries;
use crate::vtk::{write_image, CellField, PvdSeries};
use crate::IoError;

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

/// What a finished run reports (also written as `summary.json`).
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    /// Final domain-wide measurements.
    pub final_state: FluidSummary,
    /// Darcy permeability k = rho nu U_s / f along the body force (m^2), if a force drives flow.
    pub darcy_permeability_m2: Option<f64>,
    /// Wall-clock time of the stepping (s).
    pub wall_s: f64,
    /// Million lattice-cell updates per second achieved.
    pub mlups: f64,
    /// Files written, relative to the output folder.
    pub files: Vec<String>,
}

/// Derived quantities as saved in `derived.json`.
#[derive(Debug, Serialize)]
struct DerivedFile<'a> {
    derived: &'a DerivedFluid,
    cells: [usize; 3],
    fluid_cells: usize,
    warnings: &'a [Warning],
}

/// Progress callback: (steps done, steps total), called after every step.
pub type Progress<'a> = &'a mut dyn FnMut(u64, u64);

/// Wall-clock checkpoint timer (`run.checkpoint_every_minutes`).
pub(crate) struct WallClock {
    every_s: f64,
    last: Instant,
}

impl WallClock {
    /// A timer firing every `minutes` (never for 0 or less).
    pub(crate) fn new(minutes: f64) -> Self {
        Self {
            every_s: 60.0 * minutes,
            last: Instant::now(),
        }
    }

    /// Whether a checkpoint is due now; restarts the interval when it is.
    pub(crate) fn due(&mut self) -> bool {
        if self.every_s > 0.0 && self.last.elapsed().as_secs_f64() >= self.every_s {
            self.last = Instant::now();
            return true;
        }
        false
    }
}

/// How far a deposition's settling is, reported after every settling interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settling {
    /// Simulated settling time so far (s).
    pub settled_s: f64,
    /// DEM steps so far.
    pub dem_steps: u64,
    /// Kinetic energy ratio now and its threshold (-), see `SettleCriteria`.
    pub kinetic_energy_ratio: [f64; 2],
    /// Unbalanced-force ratio now and its threshold (-).
    pub unbalanced_force_ratio: [f64; 2],
}

/// How a run starts and when it stops early.
#[derive(Clone, Copy, Default)]
pub struct RunControl<'a> {
    /// Continue from the newest checkpoint in the output folder (its scenario must be this
    /// one) instead of starting anew: the time series is cut back to the checkpoint's step and
    /// the run goes on, so that its files end as those of an uninterrupted run.
    pub resume: bool,
    /// When this becomes `true` (set by a SIGINT or SIGTERM handler), the run writes a
    /// checkpoint after the current step and returns [`IoError::Interrupted`].
    pub stop: Option<&'a AtomicBool>,
    /// Told the state of a deposition after each settling interval (a progress display).
    pub settling: Option<&'a dyn Fn(&Settling)>,
}

impl std::fmt::Debug for RunControl<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunControl")
            .field("resume", &self.resume)
            .field("stop", &self.stop)
            .field("settling", &self.settling.map(|_| "Fn(&Settling)"))
            .finish()
    }
}

/// Runs `scenario` and writes results into `out` (which must exist and be writable).
pub fn run_fluid(
    scenario: &Scenario,
    origin: &str,
    out: &Path,
    progress: Progress<'_>,
) -> Result<RunReport, IoError> {
    run_fluid_with(scenario, origin, out, progress, RunControl::default())
}

/// [`run_fluid`], resumed from a checkpoint or stoppable as `control` says.
pub fn run_fluid_with(
    scenario: &Scenario,
    origin: &str,
    out: &Path,
    progress: Progress<'_>,
    control: RunControl<'_>,
) -> Result<RunReport, IoError> {
    let mut built = scenario.build(origin)?;
    let mut files = Vec::new();
    let resolved = toml::to_string_pretty(scenario).map_err(|e| IoError::Scenario {
        path: origin.to_string(),
        message: e.to_string(),
    })?;
    let start = if control.resume {
        crate::atomic::remove_temporaries(out)?;
        resume_fluid(&mut built.model, out, &resolved)?
    } else {
        0
    };
    write_atomic(&out.join("scenario.toml"), resolved.as_bytes())?;
    files.push("scenario.toml".to_string());
    let derived_json = serde_json::to_string_pretty(&DerivedFile {
        derived: &built.derived,
        cells: scenario.domain.cells,
        fluid_cells: built.model.lattice().fluid_cells(),
        warnings: &built.warnings,
    })
    .expect("plain data serialises");
    write_atomic(&out.join("derived.json"), derived_json.as_bytes())?;
    files.push("derived.json".to_string());

    let csv_path = out.join("fluid_summary.csv");
    let mut csv = if start > 0 {
        CsvSeries::resume(&csv_path, &SUMMARY_COLUMNS, start)?
    } else {
        CsvSeries::create(&csv_path, &SUMMARY_COLUMNS)?
    };
    files.push("fluid_summary.csv".to_string());
    let mut pvd = PvdSeries::new(out.join("fluid.pvd"));
    let record = |csv: &mut CsvSeries, s: &FluidSummary| {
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
        ])
    };
    let write_vtk = |pvd: &mut PvdSeries, files: &mut Vec<String>, lat: &LatticeD3Q15, t: f64| {
        let name = format!("fluid_{:06}.vti", lat.steps());
        write_fluid_vti(&out.join(&name), lat, &built.derived.units)?;
        pvd.push(t, &name)?;
        tracing::debug!("wrote {name} (t = {t:.4e} s)");
        files.push(name);
        Ok::<(), IoError>(())
    };
    let vtk_every = scenario.run.vtk_every_steps;
    if start == 0 {
        record(&mut csv, &built.model.summary())?;
    } else if vtk_every > 0 {
        // The field files up to the checkpoint are there; the series lists them again, with
        // the times `FluidModel::time_s` gave them.
        let dt = built.model.units().dt_s;
        for s in (vtk_every..=start).step_by(vtk_every as usize) {
            let name = format!("fluid_{s:06}.vti");
            pvd.push(s as f64 * dt, &name)?;
            files.push(name);
        }
    }
    let total = scenario.run.steps;
    let checkpoint_every = scenario.run.checkpoint_every_steps;
    let mut wall = WallClock::new(scenario.run.checkpoint_every_minutes);
    let mut stepping_s = 0.0;
    for step in start + 1..=total {
        let ts = Instant::now();
        built.model.step().map_err(|e| IoError::Scenario {
            path: origin.to_string(),
            message: e.to_string(),
        })?;
        stepping_s += ts.elapsed().as_secs_f64();
        if step % scenario.run.csv_every_steps == 0 || step == total {
            record(&mut csv, &built.model.summary())?;
        }
        let vtk_due = scenario.run.vtk_every_steps > 0 && step % scenario.run.vtk_every_steps == 0;
        if vtk_due || step == total {
            let t = built.model.time_s();
            write_vtk(&mut pvd, &mut files, built.model.lattice(), t)?;
        }
        let stop = control.stop.is_some_and(|s| s.load(Ordering::Relaxed));
        if stop || (checkpoint_every > 0 && step % checkpoint_every == 0) || wall.due() {
            write_state(out, &resolved, step, || {
                State::Fluid(Box::new(built.model.snapshot()))
            })?;
        }
        // Every step: the callback decides how often to report, and costs far less than a step.
        progress(step, total);
        if stop && step < total {
            return Err(interrupted(out, step));
        }
    }
    files.push("fluid.pvd".to_string());
    list_checkpoints(out, &mut files);
    let final_state = built.model.summary();
    let f = scenario.fluid.body_force_n_m3;
    let fmag = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
    let darcy = (fmag > 0.0).then(|| {
        let us = final_state.superficial_velocity_m_s;
        let along = (0..3).map(|a| us[a] * f[a]).sum::<f64>() / fmag;
        scenario.fluid.density_kg_m3 * scenario.fluid.kinematic_viscosity_m2_s * along / fmag
    });
    let cells = built.model.lattice().dims().cells() as f64;
    let report = RunReport {
        final_state,
        darcy_permeability_m2: darcy,
        wall_s: stepping_s,
        mlups: cells * (total - start) as f64 / stepping_s / 1e6,
        files: {
            files.push("summary.json".to_string());
            files
        },
    };
    let json = serde_json::to_string_pretty(&report).expect("plain data serialises");
    write_atomic(&out.join("summary.json"), json.as_bytes())?;
    Ok(report)
}

/// Writes a checkpoint of `state()` for the run of scenario `resolved` at `step` into `out`.
pub(crate) fn write_state(
    out: &Path,
    resolved: &str,
    step: u64,
    state: impl FnOnce() -> State,
) -> Result<(), IoError> {
    let path = write_checkpoint(out, &Checkpoint::new(resolved.to_string(), state()))?;
    tracing::debug!("wrote {} at step {step}", path.display());
    Ok(())
}

/// The error a run stopped by a signal after `step` returns (its checkpoint is in `out`).
pub(crate) fn interrupted(out: &Path, step: u64) -> IoError {
    IoError::Interrupted {
        step,
        when: format!("after step {step}"),
        checkpoint: out.join(CHECKPOINT_FILE),
        folder: out.to_path_buf(),
    }
}

/// Adds the checkpoint files present in `out` to a run's file list.
pub(crate) fn list_checkpoints(out: &Path, files: &mut Vec<String>) {
    for f in [CHECKPOINT_FILE, PREVIOUS_FILE] {
        if out.join(f).exists() {
            files.push(f.to_string());
        }
    }
}

/// Restores `model` from the newest checkpoint in `out`, which must belong to the scenario
/// `resolved`; returns the step it continues from.
fn resume_fluid(
    model: &mut quicksand_sim::FluidModel,
    out: &Path,
    resolved: &str,
) -> Result<u64, IoError> {
    let latest = read_latest(out, Some(resolved))?;
    if let Some(e) = &latest.skipped {
        tracing::warn!("{e}; resuming from {}", latest.path.display());
    }
    let snap = latest.checkpoint.into_fluid(&latest.path)?;
    model
        .restore(&snap)
        .map_err(|e| CheckpointError::Mismatch {
            path: latest.path.clone(),
            reason: e.to_string(),
        })?;
    tracing::info!(
        "resuming from {} at step {}",
        latest.path.display(),
        model.lattice().steps()
    );
    Ok(model.lattice().steps())
}

/// Writes density, excess pressure, velocity and the solid flag of every cell.
pub fn write_fluid_vti(
    path: &Path,
    lat: &LatticeD3Q15,
    units: &LatticeUnits,
) -> Result<(), IoError> {
    let d = lat.dims();
    let m = lat.all_moments();
    let rho = units.density_kg_m3;
    let density: Vec<f64> = m.iter().map(|c| c.density * rho).collect();
    let pressure: Vec<f64> = (0..d.cells())
        .map(|c| {
            if lat.is_solid(c) {
                0.0
            } else {
                units.pressure_pa((m[c].density - 1.0) / 3.0)
            }
        })
        .collect();
    let velocity: Vec<f64> = m
        .iter()
        .flat_map(|c| c.velocity.map(|v| units.velocity_m_s(v)))
        .collect();
    let solid: Vec<f64> = lat.flags().iter().map(|&f| f as f64).collect();
    write_image(
        path,
        [d.nx, d.ny, d.nz],
        [0.0; 3],
        units.dx_m,
        vec![
            CellField {
                name: "density_kg_m3".into(),
                components: 1,
                data: density,
            },
            CellField {
                name: "excess_pressure_pa".into(),
                components: 1,
                data: pressure,
            },
            CellField {
                name: "velocity_m_s".into(),
                components: 3,
                data: velocity,
            },
            CellField {
                name: "solid".into(),
                components: 1,
                data: solid,
            },
        ],
    )
}
