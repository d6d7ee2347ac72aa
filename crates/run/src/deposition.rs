//! The deposition half of a soil run, called from the coupled run loop
//! ([`crate::coupled::run_coupled_with`]) before the coupled model is built, or run alone
//! ([`run_deposition`]): the deposit of `[deposit]` prepared (resumably, one settling interval
//! at a time), written as `deposit.csv` (the prepared grains, reusable as `grains.file` by other
//! runs) and `deposit.json` (porosity, void ratio, relative density, coordination, settling
//! record), and the scenario pointed at it.

use std::path::Path;
use std::sync::atomic::Ordering;

use quicksand_dem::SystemSnapshot;

use quicksand_soil::deposit::{DepositStats, Deposition, Interval, SettleReport};
use quicksand_soil::deposit_csv::write_deposit_csv;
use serde::Serialize;

use crate::checkpoints::write_state;
use crate::control::{RunControl, Settling, WallClock};
use quicksand_output::atomic::write_atomic;
use quicksand_output::checkpoint::{
    read_latest, CheckpointError, State, CHECKPOINT_FILE, PREVIOUS_FILE,
};
use quicksand_scenario::Scenario;
use quicksand_scenario::ScenarioError;

use crate::RunError;

/// How the deposit of `[deposit]` was prepared (`deposit.json`).
#[derive(Debug, Clone, Serialize)]
pub struct DepositionReport {
    /// Porosity, void ratio and the like.
    pub stats: DepositStats,
    /// How settling ended.
    pub settle: SettleReport,
    /// Grains removed by levelling.
    pub removed_by_levelling: usize,
    /// Wall-clock time of the preparation (s).
    pub wall_s: f64,
}

/// Prepares the deposit of `scenario.deposit`, writes `deposit.json` and then `deposit.csv`
/// into `out` (the CSV last: its presence means the phase is complete), and points the
/// scenario's `grains.file` at the CSV (dropping `[deposit]`, so that the resolved scenario
/// runs, and resumes, from the saved grains).
///
/// Settling proceeds one check interval at a time (`SettleCriteria::check_interval_s`).
/// Between intervals a checkpoint of the grain system (kind "grains", saved with the scenario
/// text `deposit_text`) is written when `stop` is set (the run then returns
/// [`RunError::Interrupted`]) or `run.checkpoint_every_minutes` have passed; `from` continues
/// from such a checkpoint's system. The checkpoints are removed once `deposit.csv` is written,
/// since it replaces them. A resumed deposition ends bitwise as an uninterrupted one.
pub fn prepare_deposit(
    scenario: &mut Scenario,
    origin: &str,
    out: &Path,
    files: &mut Vec<String>,
    resume: Option<(&SystemSnapshot, &Path)>,
    control: &RunControl<'_>,
    deposit_text: &str,
) -> Result<DepositionReport, RunError> {
    let spec = scenario.deposit_spec(origin)?;
    let level = scenario.deposit.as_ref().and_then(|d| d.level_height_m);
    let t0 = std::time::Instant::now();
    tracing::info!(
        "deposition: {} grains settling {} under {:.4} m/s^2",
        spec.grain_count,
        match spec.settling {
            quicksand_soil::deposit::Settling::Dry => "dry",
            _ => "submerged",
        },
        spec.settling_gravity_m_s2()
    );
    let soil_err = |source| RunError::Soil {
        origin: origin.to_string(),
        context: "deposit: ".into(),
        source: Box::new(source),
    };
    let mut deposition = Deposition::begin(&spec).map_err(soil_err)?;
    if let Some((snap, path)) = resume {
        deposition
            .restore(snap)
            .map_err(|e| CheckpointError::Mismatch {
                path: path.into(),
                context: "",
                source: Box::new(e),
            })?;
        tracing::info!(
            "resuming the deposition from {} at {:.4e} s settled",
            path.display(),
            deposition.system().time_s()
        );
    }
    let mut wall = WallClock::new(scenario.run.checkpoint_every_minutes);
    let mut last_log = std::time::Instant::now();
    let settle = loop {
        let (ke, ub) = match deposition.advance().map_err(soil_err)? {
            Interval::Settled(r) => break r,
            Interval::Settling {
                kinetic_energy_ratio,
                unbalanced_force_ratio,
            } => (kinetic_energy_ratio, unbalanced_force_ratio),
        };
        let sys = deposition.system();
        if let Some(tell) = control.settling {
            tell(&Settling {
                settled_s: sys.time_s(),
                dem_steps: sys.steps(),
                kinetic_energy_ratio: [ke, spec.criteria.kinetic_energy_ratio],
                unbalanced_force_ratio: [ub, spec.criteria.unbalanced_force_ratio],
            });
        }
        let stopped = control.stop.is_some_and(|s| s.load(Ordering::Relaxed));
        if stopped || wall.due() {
            write_state(out, deposit_text, 0, || {
                State::Grains(Box::new(sys.snapshot()))
            })?;
        }
        if stopped {
            return Err(RunError::Interrupted {
                step: 0,
                when: format!("during deposition, {:.4e} s settled", sys.time_s()),
                checkpoint: out.join(CHECKPOINT_FILE),
                folder: out.to_path_buf(),
            });
        }
        if last_log.elapsed().as_secs_f64() >= DEPOSITION_LOG_EVERY_S {
            last_log = std::time::Instant::now();
            tracing::info!(
                "deposition: {:.4e} s settled ({} DEM steps), kinetic energy ratio {ke:.2e} \
                 (target {:.1e}), unbalanced force ratio {ub:.2e} (target {:.1e})",
                sys.time_s(),
                sys.steps(),
                spec.criteria.kinetic_energy_ratio,
                spec.criteria.unbalanced_force_ratio
            );
        }
    };
    let mut prepared = deposition.finish(settle).map_err(soil_err)?;
    let removed = match level {
        Some(h) => prepared.deposit.level(h).map_err(soil_err)?,
        None => 0,
    };
    let limits = spec.max_void_ratio.zip(spec.min_void_ratio);
    let stats = prepared.deposit.stats(limits).map_err(soil_err)?;
    let report = DepositionReport {
        stats,
        settle: prepared.settle,
        removed_by_levelling: removed,
        wall_s: t0.elapsed().as_secs_f64(),
    };
    let json = serde_json::to_string_pretty(&report).expect("plain data serialises");
    write_atomic(&out.join("deposit.json"), json.as_bytes())?;
    let mut csv = Vec::new();
    write_deposit_csv(&mut csv, &prepared.deposit.grains).map_err(soil_err)?;
    let path = out.join("deposit.csv");
    write_atomic(&path, &csv)?;
    files.push("deposit.csv".into());
    files.push("deposit.json".into());
    remove_checkpoints(out)?;
    tracing::info!(
        "deposit: porosity {:.3}, void ratio {:.3}, coordination {:.2}, surface at {:.4e} m, \
         settled in {:.3} s simulated ({:.1} s wall)",
        stats.porosity,
        stats.void_ratio,
        stats.coordination,
        stats.surface_height_m,
        report.settle.time_s,
        report.wall_s
    );
    point_at_deposit(scenario, origin, &path)?;
    Ok(report)
}

/// Seconds of wall time between the deposition's progress lines.
const DEPOSITION_LOG_EVERY_S: f64 = 10.0;

/// Removes the checkpoint files of `out` (those of a finished deposition).
fn remove_checkpoints(out: &Path) -> Result<(), RunError> {
    for name in [CHECKPOINT_FILE, PREVIOUS_FILE] {
        let path = out.join(name);
        match std::fs::remove_file(&path) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(source) => {
                return Err(RunError::File {
                    action: "cannot remove",
                    path,
                    source,
                })
            }
        }
    }
    Ok(())
}

/// The deposition phase of a run whose scenario has `[deposit]`: prepares the deposit
/// ([`prepare_deposit`]), continuing a checkpointed deposition when resuming, or, when a resumed
/// run's deposit is complete (`deposit.csv` present), uses it ([`use_prepared_deposit`]) and
/// returns `None`. Either way `scenario` leaves resolved (`grains.file` names the CSV). Before
/// settling starts the scenario is written as `scenario.toml`, so that a run stopped during
/// deposition resumes from its folder.
pub fn deposition_phase(
    scenario: &mut Scenario,
    origin: &str,
    out: &Path,
    files: &mut Vec<String>,
    control: &RunControl<'_>,
) -> Result<Option<DepositionReport>, RunError> {
    if control.resume && out.join("deposit.csv").is_file() {
        use_prepared_deposit(scenario, origin, out, files)?;
        return Ok(None);
    }
    let deposit_text = toml::to_string_pretty(&*scenario).map_err(|source| RunError::Resolve {
        origin: origin.to_string(),
        source,
    })?;
    write_atomic(&out.join("scenario.toml"), deposit_text.as_bytes())?;
    // A run stopped before its first deposition checkpoint starts its deposition again.
    let latest = match control.resume {
        true => match read_latest(out, Some(&deposit_text)) {
            Err(CheckpointError::File { source, .. })
                if source.kind() == std::io::ErrorKind::NotFound =>
            {
                None
            }
            r => Some(r?),
        },
        false => None,
    };
    let from = match latest {
        Some(l) => Some((l.checkpoint.into_grains(&l.path)?, l.path)),
        None => None,
    };
    let from = from.as_ref().map(|(s, p)| (s, p.as_path()));
    prepare_deposit(scenario, origin, out, files, from, control, &deposit_text).map(Some)
}

/// What a deposition-only run (`run.stop_after = "deposition"`) writes as `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct DepositionRun {
    /// The deposition (`None` when a resumed run found it complete).
    pub deposition: Option<DepositionReport>,
    /// Grains in the deposit, base included.
    pub grains: usize,
    /// The files written, by name.
    pub files: Vec<String>,
}

/// Runs only the deposition of a scenario with `[deposit]` (`run.stop_after =
/// "deposition"`): `deposit.csv` and `deposit.json` as [`deposition_phase`] writes them, the
/// deposit for ParaView as `deposit.vtu`, `scenario.toml` (as given, with `[deposit]`) and
/// `summary.json`. Shaking runs reuse the deposit by naming `deposit.csv` as `grains.file`.
pub fn run_deposition(
    scenario: &Scenario,
    origin: &str,
    out: &Path,
    control: RunControl<'_>,
) -> Result<DepositionRun, RunError> {
    if control.resume {
        quicksand_output::atomic::remove_temporaries(out)?;
    }
    let mut resolved = scenario.clone();
    let mut files = Vec::new();
    let deposition = deposition_phase(&mut resolved, origin, out, &mut files, &control)?;
    files.push("scenario.toml".into());
    let csv = out.join("deposit.csv");
    let text = std::fs::read(&csv).map_err(|source| RunError::File {
        action: "cannot read",
        path: csv.clone(),
        source,
    })?;
    let grains = quicksand_soil::deposit_csv::read_deposit_csv(text.as_slice()).map_err(|e| {
        RunError::Soil {
            origin: csv.display().to_string(),
            context: String::new(),
            source: Box::new(e),
        }
    })?;
    quicksand_output::vtk::grains::write_deposit_vtu(&out.join("deposit.vtu"), &grains)?;
    files.push("deposit.vtu".into());
    files.push("summary.json".into());
    let run = DepositionRun {
        deposition,
        grains: grains.len(),
        files,
    };
    let json = serde_json::to_string_pretty(&run).expect("plain data serialises");
    write_atomic(&out.join("summary.json"), json.as_bytes())?;
    Ok(run)
}

/// For a resumed run of a scenario with `[deposit]`: uses the `deposit.csv` its first part
/// wrote into `out`, as [`prepare_deposit`] had.
pub fn use_prepared_deposit(
    scenario: &mut Scenario,
    origin: &str,
    out: &Path,
    files: &mut Vec<String>,
) -> Result<(), RunError> {
    let path = out.join("deposit.csv");
    if !path.is_file() {
        return Err(ScenarioError::Scenario {
            path: path.display().to_string(),
            message: "cannot resume: the prepared deposit is missing from the run folder".into(),
        }
        .into());
    }
    files.push("deposit.csv".into());
    if out.join("deposit.json").is_file() {
        files.push("deposit.json".into());
    }
    point_at_deposit(scenario, origin, &path)
}

fn point_at_deposit(scenario: &mut Scenario, origin: &str, csv: &Path) -> Result<(), RunError> {
    let g = scenario
        .grains
        .as_mut()
        .ok_or_else(|| ScenarioError::Scenario {
            path: origin.to_string(),
            message: "a [deposit] needs a [grains] section".into(),
        })?;
    // Absolute, so that it does not depend on the scenario's folder or the working directory.
    let csv = std::fs::canonicalize(csv).unwrap_or_else(|_| csv.to_path_buf());
    g.file = Some(csv.display().to_string());
    scenario.deposit = None;
    Ok(())
}
