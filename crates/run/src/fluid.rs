//! The run loop of a fluid scenario and the files it writes into the output folder:
//!
//! - `scenario.toml`: the scenario as resolved (defaults filled in);
//! - `derived.json`: derived quantities in physical and lattice units;
//! - `fluid_summary.csv`: domain-wide time series (SI units in the column names);
//! - `fluid_NNNNNN.vti` + `fluid.pvd`: fields for ParaView;
//! - `summary.json`: final values, including the Darcy permeability when a body force drives
//!   the flow;
//! - `checkpoint.qsc`, `checkpoint.prev.qsc`: every `run.checkpoint_every_steps` steps and when
//!   stopped, for [`RunControl::resume`] (`quicksand_output::checkpoint`, `docs/checkpoints.md`).

use std::path::Path;
use std::sync::atomic::Ordering;
use std::time::Instant;

use quicksand_scenario::assemble::Built;
use quicksand_sim::{FluidModel, FluidSummary};
use quicksand_units::{DerivedFluid, Warning};
use serde::Serialize;

use crate::checkpoints::{interrupted, list_checkpoints, write_state};
use crate::control::{Progress, RunControl, WallClock};
use crate::reporters::{FieldsVtk, FluidSummaryCsv, Reporters};
use crate::RunError;
use quicksand_output::atomic::write_atomic;
use quicksand_output::checkpoint::{read_latest, CheckpointError, State};
use quicksand_scenario::Scenario;

pub use crate::reporters::fluid_summary::SUMMARY_COLUMNS;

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

/// Runs `scenario` and writes results into `out` (which must exist and be writable).
pub fn run_fluid(
    scenario: &Scenario,
    origin: &str,
    out: &Path,
    progress: Progress<'_>,
) -> Result<RunReport, RunError> {
    run_fluid_with(scenario, origin, out, progress, RunControl::default())
}

/// [`run_fluid`], resumed from a checkpoint or stoppable as `control` says.
pub fn run_fluid_with(
    scenario: &Scenario,
    origin: &str,
    out: &Path,
    progress: Progress<'_>,
    control: RunControl<'_>,
) -> Result<RunReport, RunError> {
    let mut built = scenario.build(origin)?;
    let mut files = Vec::new();
    let resolved = toml::to_string_pretty(scenario).map_err(|source| RunError::Resolve {
        origin: origin.to_string(),
        source,
    })?;
    let start = if control.resume {
        quicksand_output::atomic::remove_temporaries(out)?;
        resume_fluid(&mut built.model, out, &resolved)?
    } else {
        0
    };
    write_inputs(scenario, &built, &resolved, out, &mut files)?;
    let mut reporters = fluid_reporters(scenario, &built, out);
    reporters.start(&built.model, start, &mut files)?;
    let total = scenario.run.steps;
    let checkpoint_every = scenario.run.checkpoint_every_steps;
    let mut wall = WallClock::new(scenario.run.checkpoint_every_minutes);
    let mut stepping_s = 0.0;
    for step in start + 1..=total {
        let ts = Instant::now();
        built.model.step().map_err(|source| RunError::Fluid {
            origin: origin.to_string(),
            source,
        })?;
        stepping_s += ts.elapsed().as_secs_f64();
        reporters.after_step(&built.model, step, total, &mut files)?;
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
    reporters.finish(&mut files)?;
    finish_run(
        scenario,
        &built.model,
        out,
        files,
        stepping_s,
        total - start,
    )
}

/// Writes `scenario.toml` (the scenario as resolved) and `derived.json` into `out`.
pub(crate) fn write_inputs(
    scenario: &Scenario,
    built: &Built,
    resolved: &str,
    out: &Path,
    files: &mut Vec<String>,
) -> Result<(), RunError> {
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
    Ok(())
}

/// The outputs of a fluid run, in their order: `fluid_summary.csv`, the fluid VTK series.
pub(crate) fn fluid_reporters<'a>(
    scenario: &Scenario,
    built: &Built,
    out: &'a Path,
) -> Reporters<'a, FluidModel> {
    let mut reporters = Reporters::new(1);
    reporters
        .add(FluidSummaryCsv::new(out, scenario.run.csv_every_steps))
        .add(FieldsVtk::new(
            out,
            scenario.run.vtk_every_steps,
            1,
            built.derived.units,
            false,
        ));
    reporters
}

/// Lists the checkpoints, forms the final report of `model` after `steps` steps that took
/// `stepping_s` and writes it as `summary.json`.
pub(crate) fn finish_run(
    scenario: &Scenario,
    model: &FluidModel,
    out: &Path,
    mut files: Vec<String>,
    stepping_s: f64,
    steps: u64,
) -> Result<RunReport, RunError> {
    list_checkpoints(out, &mut files);
    let final_state = model.summary();
    let f = scenario.fluid.body_force_n_m3;
    let fmag = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
    let darcy = (fmag > 0.0).then(|| {
        let us = final_state.superficial_velocity_m_s;
        let along = (0..3).map(|a| us[a] * f[a]).sum::<f64>() / fmag;
        scenario.fluid.density_kg_m3 * scenario.fluid.kinematic_viscosity_m2_s * along / fmag
    });
    let cells = model.lattice().dims().cells() as f64;
    let report = RunReport {
        final_state,
        darcy_permeability_m2: darcy,
        wall_s: stepping_s,
        mlups: cells * steps as f64 / stepping_s / 1e6,
        files: {
            files.push("summary.json".to_string());
            files
        },
    };
    let json = serde_json::to_string_pretty(&report).expect("plain data serialises");
    write_atomic(&out.join("summary.json"), json.as_bytes())?;
    Ok(report)
}

/// Restores `model` from the newest checkpoint in `out`, which must belong to the scenario
/// `resolved`; returns the step it continues from.
pub(crate) fn resume_fluid(
    model: &mut FluidModel,
    out: &Path,
    resolved: &str,
) -> Result<u64, RunError> {
    let latest = read_latest(out, Some(resolved))?;
    if let Some(e) = &latest.skipped {
        tracing::warn!("{e}; resuming from {}", latest.path.display());
    }
    let snap = latest.checkpoint.into_fluid(&latest.path)?;
    model
        .restore(&snap)
        .map_err(|e| CheckpointError::Mismatch {
            path: latest.path.clone(),
            context: "",
            source: Box::new(e),
        })?;
    tracing::info!(
        "resuming from {} at step {}",
        latest.path.display(),
        model.lattice().steps()
    );
    Ok(model.lattice().steps())
}
