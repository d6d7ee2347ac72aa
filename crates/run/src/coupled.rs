//! The run loop of a coupled fluid-grain scenario and the files it writes:
//!
//! - `scenario.toml`, `derived.json` (with the DEM step, sub-steps and grain resolution);
//! - `coupled_summary.csv`: domain-wide fluid measurements, the probes, the grains' kinetic
//!   energy, per record;
//! - `grains.csv`: per grain and record, position, velocity, spin and the hydrodynamic force and
//!   torque (the mean over the last coupled step);
//! - `fluid_NNNNNN.vti` + `fluid.pvd`, `grains_NNNNNN.vtu` + `grains.pvd`;
//! - `summary.json`.
//!
//! A coupled step is two fluid steps (`quicksand_sim::FLUID_STEPS_PER_COUPLING`), so an odd
//! `run.steps` is rounded up to the next even number, and records fall on the first coupled step
//! at or after each multiple of their interval.

use std::path::Path;
use std::sync::atomic::Ordering;
use std::time::Instant;

use quicksand_output::atomic::write_atomic;
use quicksand_output::checkpoint::{check_scenario, read_latest, CheckpointError, Latest, State};
use quicksand_scenario::sections::soil::ExcitationSpec;
use quicksand_scenario::Scenario;
use quicksand_sim::{CoupledModel, FluidSummary, FLUID_STEPS_PER_COUPLING};
use serde::Serialize;

use crate::checkpoints::{interrupted, list_checkpoints, write_state};
use crate::control::{Progress, RunControl, WallClock};
use crate::reporters::{due, CoupledSummaryCsv, FieldsVtk, GrainsCsv, Reporters};
use crate::shaking::ShakingRun;
use crate::RunError;

pub use crate::reporters::coupled_summary::COUPLED_COLUMNS;
pub use crate::reporters::grains_csv::GRAIN_COLUMNS;

/// What a finished coupled run reports (also `summary.json`).
#[derive(Debug, Clone, Serialize)]
pub struct CoupledReport {
    /// Final fluid measurements.
    pub final_state: FluidSummary,
    /// Number of grains.
    pub grains: usize,
    /// DEM sub-steps per coupled step.
    pub dem_sub_steps: usize,
    /// Wall-clock time of the stepping loop (s): the steps and the records, VTK files and
    /// checkpoints written between them; the sum of `time_breakdown_s`.
    pub wall_s: f64,
    /// Million lattice-cell updates per second of the steps alone (output left out, so that it
    /// compares with `quicksand bench`), counting all cells.
    pub mlups: f64,
    /// Wall-clock time of the stepping loop by part (s): fluid, coupling and grains from the
    /// model, output the records and files written during the loop.
    pub time_breakdown_s: TimeBreakdown,
    /// Per-run values of a shaking run (`[shaking]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shaking: Option<quicksand_soil::layers::ShakingSummary>,
    /// Files written, relative to the output folder.
    pub files: Vec<String>,
}

/// Where the stepping's wall-clock time went (s).
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct TimeBreakdown {
    /// Fluid steps and stability guard.
    pub fluid_s: f64,
    /// Grain-to-lattice mapping and lattice-to-grain loads.
    pub coupling_s: f64,
    /// DEM sub-steps.
    pub grains_s: f64,
    /// Records, VTK files and checkpoints written during the stepping, and the shaking job's
    /// layer measurements.
    pub output_s: f64,
}

#[derive(Serialize)]
struct DerivedCoupled<'a> {
    derived: &'a quicksand_units::DerivedFluid,
    cells: [usize; 3],
    fluid_cells: usize,
    grains: usize,
    smallest_radius_cells: f64,
    dem_critical_step_s: f64,
    dem_critical_criterion: &'static str,
    dem_time_step_s: f64,
    dem_sub_steps: usize,
    warnings: &'a [quicksand_units::Warning],
}

/// Runs a coupled scenario (one with `[grains]`) and writes results into `out`; grain files are
/// read relative to `base_dir`.
pub fn run_coupled(
    scenario: &Scenario,
    origin: &str,
    base_dir: &Path,
    out: &Path,
    progress: Progress<'_>,
) -> Result<CoupledReport, RunError> {
    run_coupled_with(
        scenario,
        origin,
        base_dir,
        out,
        progress,
        RunControl::default(),
    )
}

/// [`run_coupled`], resumed from a checkpoint or stoppable as `control` says: checkpoints are
/// written every `run.checkpoint_every_steps` fluid steps (at the first coupled step at or after
/// each multiple) and when stopped; a resumed run cuts its CSV files back to the checkpoint's
/// step and ends with the same files as an uninterrupted one.
pub fn run_coupled_with(
    scenario: &Scenario,
    origin: &str,
    base_dir: &Path,
    out: &Path,
    progress: Progress<'_>,
    control: RunControl<'_>,
) -> Result<CoupledReport, RunError> {
    if control.resume {
        quicksand_output::atomic::remove_temporaries(out)?;
    }
    let Prepared {
        scenario,
        mut files,
        deposition,
        own_deposit,
    } = prepare(scenario, origin, base_dir, out, &control, true)?;
    let scenario = &scenario;
    let built = scenario.build_coupled(origin, base_dir)?;
    let mut model = built.model;
    let units = built.derived.units;
    let mut job = match &scenario.shaking {
        Some(_) => Some(ShakingRun::new(
            scenario, origin, base_dir, &model, deposition,
        )?),
        None => None,
    };
    let resolved = toml::to_string_pretty(scenario).map_err(|source| RunError::Resolve {
        origin: origin.to_string(),
        source,
    })?;
    // Of the model as built, so that a resumed run writes the same derived.json.
    let fluid_cells = model.lattice().fluid_cells();
    let start = if control.resume {
        coupled_checkpoint(out, &resolved, own_deposit)?
    } else {
        None
    };
    let start = match start {
        Some(latest) => restore(latest, &mut model, job.as_mut())?,
        None => 0,
    };
    write_coupled_inputs(
        scenario,
        &built.derived,
        built.dem_critical_step_s,
        &built.warnings,
        &model,
        fluid_cells,
        job.as_ref(),
        &resolved,
        out,
        &mut files,
    )?;

    let pair = FLUID_STEPS_PER_COUPLING;
    let mut total = scenario.run.steps.div_ceil(pair) * pair;
    if let Some(j) = &job {
        j.check_length(origin, total)?;
        // A run resumed from the checkpoint of the step its stop criterion ended it at.
        if j.stop_met() {
            total = total.min(start);
        }
    }
    let every = (scenario.run.csv_every_steps, scenario.run.vtk_every_steps);
    let mut reporters = Reporters::new(pair);
    reporters
        .add(CoupledSummaryCsv::new(out, every.0, &scenario.probe, units))
        .add(GrainsCsv::new(out, every.0))
        .add(FieldsVtk::new(out, every.1, pair, units, true));
    reporters.start(&model, start, &mut files)?;
    let checkpoint_every = scenario.run.checkpoint_every_steps;
    let mut wall = WallClock::new(scenario.run.checkpoint_every_minutes);
    let mut stepping_s = 0.0;
    let mut output_s = 0.0;
    let mut step = start;
    while step < total {
        let ts = Instant::now();
        match job.as_mut() {
            Some(j) => {
                j.step(&mut model).map_err(RunError::soil(origin, ""))?;
            }
            None => model.step().map_err(|source| RunError::Coupled {
                origin: origin.to_string(),
                step: model.lattice().steps(),
                source: Box::new(source),
            })?,
        }
        stepping_s += ts.elapsed().as_secs_f64();
        let to = Instant::now();
        step += pair;
        // shaking.stop_at_dissipated_fraction reached: this step is the last.
        if job.as_ref().is_some_and(|j| j.stop_met()) {
            total = step;
        }
        reporters.after_step(&model, step, total, &mut files)?;
        let stop = control.stop.is_some_and(|s| s.load(Ordering::Relaxed));
        if stop || due(checkpoint_every, step, pair) || wall.due() {
            write_state(out, &resolved, step, || match &job {
                Some(j) => State::Shaking(Box::new(model.snapshot()), j.encode_state()),
                None => State::Coupled(Box::new(model.snapshot())),
            })?;
        }
        output_s += to.elapsed().as_secs_f64();
        progress(step, total);
        if stop && step < total {
            return Err(interrupted(out, step));
        }
    }
    reporters.finish(&mut files)?;
    let shaking = match job.as_mut() {
        Some(j) => Some(j.finish(out, &mut files, step)?),
        None => None,
    };
    list_checkpoints(out, &mut files);
    files.push("summary.json".to_string());
    let cells = model.lattice().dims().cells() as f64;
    let t = model.step_times();
    let time_breakdown_s = TimeBreakdown {
        fluid_s: t.fluid_s,
        coupling_s: t.coupling_s,
        grains_s: t.grains_s,
        // The shaking job's layer records happen inside its step, outside the model's parts.
        output_s: output_s + (stepping_s - t.fluid_s - t.coupling_s - t.grains_s).max(0.0),
    };
    tracing::info!(
        "time: fluid {:.1} s, coupling {:.1} s, grains {:.1} s, output {:.1} s",
        time_breakdown_s.fluid_s,
        time_breakdown_s.coupling_s,
        time_breakdown_s.grains_s,
        time_breakdown_s.output_s
    );
    let report = CoupledReport {
        time_breakdown_s,
        final_state: model.fluid_summary(),
        grains: model.grains().particles().len(),
        dem_sub_steps: model.sub_steps(),
        wall_s: stepping_s + output_s,
        mlups: cells * (total - start) as f64 / stepping_s.max(1e-12) / 1e6,
        shaking,
        files,
    };
    let json = serde_json::to_string_pretty(&report).expect("plain data serialises");
    write_atomic(&out.join("summary.json"), json.as_bytes())?;
    Ok(report)
}

/// Names a shaking record's file by its absolute path in the resolved scenario, so that the
/// run can be run again, or resumed, from the output folder (the grain file is made absolute
/// where the deposit is sorted out).
/// Writes `scenario.toml` (the scenario as resolved, `resolved`) and `derived.json` (the
/// derived quantities, the lattice and DEM numbers of `model`, and the shaking job's soil
/// numbers where there is a job) into `out`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn write_coupled_inputs(
    scenario: &Scenario,
    derived_fluid: &quicksand_units::DerivedFluid,
    dem_critical_step_s: (f64, &'static str),
    warnings: &[quicksand_units::Warning],
    model: &CoupledModel,
    fluid_cells: usize,
    job: Option<&ShakingRun>,
    resolved: &str,
    out: &Path,
    files: &mut Vec<String>,
) -> Result<(), RunError> {
    write_atomic(&out.join("scenario.toml"), resolved.as_bytes())?;
    files.push("scenario.toml".to_string());
    let p = model.grains().particles();
    let derived = DerivedCoupled {
        derived: derived_fluid,
        cells: scenario.domain.cells,
        fluid_cells,
        grains: p.len(),
        smallest_radius_cells: p.radius_m.iter().fold(f64::INFINITY, |a, &r| a.min(r))
            / derived_fluid.units.dx_m,
        dem_critical_step_s: dem_critical_step_s.0,
        dem_critical_criterion: dem_critical_step_s.1,
        dem_time_step_s: model.grains().config().time_step_s,
        dem_sub_steps: model.sub_steps(),
        warnings,
    };
    let mut json = serde_json::to_value(&derived).expect("plain data serialises");
    if let Some(j) = job {
        json["soil"] = serde_json::to_value(j.derived()).expect("plain data serialises");
        j.log_start();
    }
    let json = serde_json::to_string_pretty(&json).expect("plain data serialises");
    write_atomic(&out.join("derived.json"), json.as_bytes())?;
    files.push("derived.json".to_string());

    Ok(())
}

/// A coupled scenario made ready to build: its deposit prepared, its file names absolute.
pub(crate) struct Prepared {
    /// The scenario as resolved (`grains.file` names the deposit's CSV where it had
    /// `[deposit]`).
    pub scenario: Scenario,
    /// The files written so far.
    pub files: Vec<String>,
    /// The deposition report (`deposit.json`'s contents), where this run prepared its deposit
    /// now or before it was resumed.
    pub deposition: Option<serde_json::Value>,
    /// Whether the grains are the deposit this run prepared (now or before it was resumed).
    pub own_deposit: bool,
}

/// Makes `scenario` ready to build into `out`: prepares its deposit (`[deposit]`;
/// [`crate::deposition::deposition_phase`]) where `deposit_here`, or else uses the one
/// already in `out` (on the ranks of a decomposed run but the first, once that has prepared
/// it), and makes the grain and record files absolute (grain files relative to `base_dir`).
pub(crate) fn prepare(
    scenario: &Scenario,
    origin: &str,
    base_dir: &Path,
    out: &Path,
    control: &RunControl<'_>,
    deposit_here: bool,
) -> Result<Prepared, RunError> {
    let mut scenario = scenario.clone();
    absolute_record_path(&mut scenario, base_dir);
    let mut files = Vec::new();
    let had_deposit = scenario.deposit.is_some();
    let deposition = match (had_deposit, deposit_here) {
        (true, true) => {
            crate::deposition::deposition_phase(&mut scenario, origin, out, &mut files, control)?
        }
        (true, false) => {
            crate::deposition::use_prepared_deposit(&mut scenario, origin, out, &mut files)?;
            None
        }
        (false, _) => None,
    };
    // Whether the grains are the deposit this run prepared (now or before it was resumed).
    let mut own_deposit = had_deposit;
    if let Some(file) = scenario.grains.as_mut().and_then(|g| g.file.as_mut()) {
        let p = base_dir.join(&*file);
        *file = std::fs::canonicalize(&p).unwrap_or(p).display().to_string();
        // A run resumed from its folder's resolved scenario.toml reads its own deposit.csv.
        let own = std::fs::canonicalize(out.join("deposit.csv")).ok();
        if !had_deposit && own.is_some_and(|o| o.display().to_string() == *file) {
            own_deposit = true;
            files.push("deposit.csv".into());
            if out.join("deposit.json").is_file() {
                files.push("deposit.json".into());
            }
        }
    }
    // A resumed run lists the deposition its first part did.
    let deposition = match deposition {
        Some(r) => Some(serde_json::to_value(r).expect("plain data serialises")),
        None if control.resume || !deposit_here => std::fs::read(out.join("deposit.json"))
            .ok()
            .and_then(|b| serde_json::from_slice(&b).ok()),
        None => None,
    };
    Ok(Prepared {
        scenario,
        files,
        deposition,
        own_deposit,
    })
}

fn absolute_record_path(scenario: &mut Scenario, base_dir: &Path) {
    if let Some(sh) = scenario.shaking.as_mut() {
        if let ExcitationSpec::Record { file, .. } = &mut sh.excitation {
            let p = base_dir.join(&*file);
            *file = std::fs::canonicalize(&p).unwrap_or(p).display().to_string();
        }
    }
}

/// Restores `model` (and the shaking `job`'s measurements) from the checkpoint `latest`;
/// returns the fluid step the run continues from.
pub(crate) fn restore(
    latest: Latest,
    model: &mut CoupledModel,
    job: Option<&mut ShakingRun>,
) -> Result<u64, RunError> {
    if let Some(e) = &latest.skipped {
        tracing::warn!("{e}; resuming from {}", latest.path.display());
    }
    let snap = match job {
        Some(j) => {
            let (snap, state) = latest.checkpoint.into_shaking(&latest.path)?;
            j.restore_state(&state, &latest.path)?;
            snap
        }
        None => latest.checkpoint.into_coupled(&latest.path)?,
    };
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

/// The checkpoint a resumed coupled run continues from, which must belong to the scenario
/// `resolved`. A run that prepared its deposit (`had_deposit`; also when resumed from the
/// resolved scenario, which names that deposit's CSV) and was stopped before its first coupled
/// checkpoint has none, or only its deposition's (kind "grains", left when stopped between
/// writing deposit.csv and removing it): it starts its coupled part from step 0.
pub(crate) fn coupled_checkpoint(
    out: &Path,
    resolved: &str,
    had_deposit: bool,
) -> Result<Option<Latest>, RunError> {
    match read_latest(out, None) {
        Err(CheckpointError::File { source, .. })
            if had_deposit && source.kind() == std::io::ErrorKind::NotFound =>
        {
            Ok(None)
        }
        Err(e) => Err(e.into()),
        Ok(l) if had_deposit && matches!(l.checkpoint.state, State::Grains(_)) => Ok(None),
        Ok(l) => {
            check_scenario(&l.path, &l.checkpoint.scenario, resolved)?;
            Ok(Some(l))
        }
    }
}
