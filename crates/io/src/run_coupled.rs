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
use std::time::Instant;

use quicksand_sim::{CoupledModel, FluidSummary, FLUID_STEPS_PER_COUPLING};
use serde::Serialize;

use std::sync::atomic::Ordering;

use crate::atomic::write_atomic;
use crate::checkpoint::{check_scenario, read_latest, CheckpointError, State};
use crate::coupled_scenario::Probe;
use crate::run::{
    interrupted, list_checkpoints, write_fluid_vti, write_state, Progress, RunControl,
};
use crate::scenario::Scenario;
use crate::series::CsvSeries;
use crate::vtk::PvdSeries;
use crate::vtk_particles::write_vtu;
use crate::IoError;

/// Columns of `grains.csv`.
pub const GRAIN_COLUMNS: [&str; 18] = [
    "step", "time_s", "id", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s", "wx_rad_s",
    "wy_rad_s", "wz_rad_s", "fx_n", "fy_n", "fz_n", "tx_n_m", "ty_n_m", "tz_n_m",
];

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
) -> Result<CoupledReport, IoError> {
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
) -> Result<CoupledReport, IoError> {
    if control.resume {
        crate::atomic::remove_temporaries(out)?;
    }
    // The resolved scenario names the grain file by its absolute path, so that it can be run
    // again, or resumed, from the output folder.
    let mut scenario = scenario.clone();
    if let Some(sh) = scenario.shaking.as_mut() {
        if let crate::shaking_scenario::ExcitationSpec::Record { file, .. } = &mut sh.excitation {
            let p = base_dir.join(&*file);
            *file = std::fs::canonicalize(&p).unwrap_or(p).display().to_string();
        }
    }
    let mut files = Vec::new();
    let had_deposit = scenario.deposit.is_some();
    let deposition = match had_deposit {
        true => {
            crate::run_shaking::deposition_phase(&mut scenario, origin, out, &mut files, &control)?
        }
        false => None,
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
    let scenario = &scenario;
    let built = scenario.build_coupled(origin, base_dir)?;
    let mut model = built.model;
    let units = built.derived.units;
    // A resumed run lists the deposition its first part did.
    let deposition = match deposition {
        Some(r) => Some(serde_json::to_value(r).expect("plain data serialises")),
        None if control.resume => std::fs::read(out.join("deposit.json"))
            .ok()
            .and_then(|b| serde_json::from_slice(&b).ok()),
        None => None,
    };
    let mut job = match &scenario.shaking {
        Some(_) => Some(crate::run_shaking::ShakingRun::new(
            scenario, origin, base_dir, &model, deposition,
        )?),
        None => None,
    };
    let resolved = toml::to_string_pretty(scenario).map_err(|e| IoError::Scenario {
        path: origin.to_string(),
        message: e.to_string(),
    })?;
    // Of the model as built, so that a resumed run writes the same derived.json.
    let fluid_cells = model.lattice().fluid_cells();
    let start = if control.resume {
        coupled_checkpoint(out, &resolved, own_deposit)?
    } else {
        None
    };
    let start = if let Some(latest) = start {
        if let Some(e) = &latest.skipped {
            tracing::warn!("{e}; resuming from {}", latest.path.display());
        }
        let snap = match job.as_mut() {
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
                reason: e.to_string(),
            })?;
        tracing::info!(
            "resuming from {} at step {}",
            latest.path.display(),
            model.lattice().steps()
        );
        model.lattice().steps()
    } else {
        0
    };
    write_atomic(&out.join("scenario.toml"), resolved.as_bytes())?;
    files.push("scenario.toml".to_string());
    let p = model.grains().particles();
    let derived = DerivedCoupled {
        derived: &built.derived,
        cells: scenario.domain.cells,
        fluid_cells,
        grains: p.len(),
        smallest_radius_cells: p.radius_m.iter().fold(f64::INFINITY, |a, &r| a.min(r)) / units.dx_m,
        dem_critical_step_s: built.dem_critical_step_s.0,
        dem_critical_criterion: built.dem_critical_step_s.1,
        dem_time_step_s: model.grains().config().time_step_s,
        dem_sub_steps: model.sub_steps(),
        warnings: &built.warnings,
    };
    let mut json = serde_json::to_value(&derived).expect("plain data serialises");
    if let Some(j) = &job {
        json["soil"] = serde_json::to_value(j.derived()).expect("plain data serialises");
        j.log_start();
    }
    let json = serde_json::to_string_pretty(&json).expect("plain data serialises");
    write_atomic(&out.join("derived.json"), json.as_bytes())?;
    files.push("derived.json".to_string());

    let mut columns: Vec<String> = COUPLED_COLUMNS.iter().map(|s| s.to_string()).collect();
    columns.extend(scenario.probe.iter().enumerate().map(|(k, p)| p.column(k)));
    let col_refs: Vec<&str> = columns.iter().map(|s| s.as_str()).collect();
    let (summary_path, grains_path) = (out.join("coupled_summary.csv"), out.join("grains.csv"));
    let (mut summary_csv, mut grains_csv) = if start > 0 {
        (
            CsvSeries::resume(&summary_path, &col_refs, start)?,
            CsvSeries::resume(&grains_path, &GRAIN_COLUMNS, start)?,
        )
    } else {
        (
            CsvSeries::create(&summary_path, &col_refs)?,
            CsvSeries::create(&grains_path, &GRAIN_COLUMNS)?,
        )
    };
    files.push("coupled_summary.csv".to_string());
    files.push("grains.csv".to_string());
    let mut fluid_pvd = PvdSeries::new(out.join("fluid.pvd"));
    let mut grain_pvd = PvdSeries::new(out.join("grains.pvd"));

    let pair = FLUID_STEPS_PER_COUPLING;
    let total = scenario.run.steps.div_ceil(pair) * pair;
    if let Some(j) = &job {
        j.check_length(origin, total)?;
    }
    let record = |m: &CoupledModel, s: &mut CsvSeries, g: &mut CsvSeries| {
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
        row.extend(scenario.probe.iter().map(|p| probe_value(m, p, &units)));
        s.record(&row)?;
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
        Ok::<(), IoError>(())
    };
    let mut grain_index = 0usize;
    let due = |every: u64, step: u64| every > 0 && step / every > (step - pair) / every;
    if start == 0 {
        record(&model, &mut summary_csv, &mut grains_csv)?;
    } else {
        // The field files up to the checkpoint are there; the series list them again.
        let mut s = pair;
        while s <= start {
            if due(scenario.run.vtk_every_steps, s) {
                let name = format!("fluid_{s:06}.vti");
                fluid_pvd.push(s as f64 * units.dt_s, &name)?;
                files.push(name);
                grain_pvd.push(
                    s as f64 * units.dt_s,
                    &format!("grains_{:06}.vtu", grain_index),
                )?;
                files.push(format!("grains_{grain_index:06}.vtu"));
                grain_index += 1;
            }
            s += pair;
        }
    }
    let mut snapshot = grain_index;
    let mut write_vtk = |m: &CoupledModel, files: &mut Vec<String>, snapshot: &mut usize| {
        let name = format!("fluid_{:06}.vti", m.lattice().steps());
        write_fluid_vti(&out.join(&name), m.lattice(), &units)?;
        fluid_pvd.push(m.time_s(), &name)?;
        files.push(name);
        // Listed with the fluid's time (steps x dt), so that a resumed run lists the same.
        let grains = format!("grains_{:06}.vtu", *snapshot);
        write_vtu(&out.join(&grains), m.grains())?;
        grain_pvd.push(m.time_s(), &grains)?;
        files.push(grains);
        *snapshot += 1;
        Ok::<(), IoError>(())
    };
    let checkpoint_every = scenario.run.checkpoint_every_steps;
    let mut wall = crate::run::WallClock::new(scenario.run.checkpoint_every_minutes);
    let mut stepping_s = 0.0;
    let mut output_s = 0.0;
    let mut step = start;
    while step < total {
        let ts = Instant::now();
        match job.as_mut() {
            Some(j) => {
                j.step(&mut model).map_err(|e| IoError::Scenario {
                    path: origin.to_string(),
                    message: e.to_string(),
                })?;
            }
            None => model.step().map_err(|e| IoError::Scenario {
                path: origin.to_string(),
                message: format!("at fluid step {}: {e}", model.lattice().steps()),
            })?,
        }
        stepping_s += ts.elapsed().as_secs_f64();
        let to = Instant::now();
        step += pair;
        if due(scenario.run.csv_every_steps, step) || step == total {
            record(&model, &mut summary_csv, &mut grains_csv)?;
        }
        if due(scenario.run.vtk_every_steps, step) || step == total {
            write_vtk(&model, &mut files, &mut snapshot)?;
        }
        let stop = control.stop.is_some_and(|s| s.load(Ordering::Relaxed));
        if stop || due(checkpoint_every, step) || wall.due() {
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
    files.push("fluid.pvd".to_string());
    files.push("grains.pvd".to_string());
    let shaking = match &job {
        Some(j) => Some(j.finish(out, &mut files)?),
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

/// The checkpoint a resumed coupled run continues from, which must belong to the scenario
/// `resolved`. A run that prepared its deposit (`had_deposit`; also when resumed from the
/// resolved scenario, which names that deposit's CSV) and was stopped before its first coupled
/// checkpoint has none, or only its deposition's (kind "grains", left when stopped between
/// writing deposit.csv and removing it): it starts its coupled part from step 0.
fn coupled_checkpoint(
    out: &Path,
    resolved: &str,
    had_deposit: bool,
) -> Result<Option<crate::checkpoint::Latest>, IoError> {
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
fn probe_value(m: &CoupledModel, probe: &Probe, units: &quicksand_units::LatticeUnits) -> f64 {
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
