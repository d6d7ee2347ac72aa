//! The soil half of a shaking run, called from the coupled run loop
//! ([`crate::run_coupled::run_coupled_with`]): deposit preparation before the coupled model is
//! built, the base-frame shaking job, and the soil files:
//!
//! - `deposit.csv` (the prepared grains, reusable as `grains.file` by other runs) and
//!   `deposit.json` (porosity, void ratio, relative density, coordination, settling record);
//! - `layers.csv`: per layer and record, the measurements of `quicksand_soil::layers`
//!   (docs/outputs.md lists the columns);
//! - `layers_smoothed.csv`: the same with the pore pressures and effective stresses filtered
//!   over the column's acoustic period (`LayerRecorder::smoothed`); the summary, the profiles
//!   and the plots use these;
//! - `profiles.csv`: the smoothed layers at the profile times;
//! - the PNG plots of [`crate::plots::write_shaking_plots`];
//! - the `shaking` member of `summary.json` and `derived.json`'s `soil` member (K_f / (n M),
//!   drainage time over loading period, and the rest of [`ShakingDerived`]).

use std::path::Path;
use std::sync::atomic::Ordering;

use quicksand_dem::SystemSnapshot;

use quicksand_sim::CoupledModel;
use quicksand_soil::column::{column_numbers, ColumnInputs, ColumnNumbers};
use quicksand_soil::deposit::{DepositStats, Deposition, Interval, SettleReport};
use quicksand_soil::deposit_csv::write_deposit_csv;
use quicksand_soil::layers::{Layers, SpectralOptions};
use quicksand_soil::shaking::{Phase, Schedule, ShakingJob};
use serde::Serialize;

use crate::atomic::write_atomic;
use crate::checkpoint::{read_latest, CheckpointError, State, CHECKPOINT_FILE, PREVIOUS_FILE};
use crate::run::{write_state, RunControl, Settling};
use crate::scenario::Scenario;
use crate::shaking_scenario::deposit_from_records;
use crate::IoError;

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
/// [`IoError::Interrupted`]) or `run.checkpoint_every_minutes` have passed; `from` continues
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
) -> Result<DepositionReport, IoError> {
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
    let soil_err = |e: quicksand_soil::SoilError| IoError::Scenario {
        path: origin.to_string(),
        message: format!("deposit: {e}"),
    };
    let mut deposition = Deposition::begin(&spec).map_err(soil_err)?;
    if let Some((snap, path)) = resume {
        deposition
            .restore(snap)
            .map_err(|e| CheckpointError::Mismatch {
                path: path.into(),
                reason: e.to_string(),
            })?;
        tracing::info!(
            "resuming the deposition from {} at {:.4e} s settled",
            path.display(),
            deposition.system().time_s()
        );
    }
    let mut wall = crate::run::WallClock::new(scenario.run.checkpoint_every_minutes);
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
            return Err(IoError::Interrupted {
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
fn remove_checkpoints(out: &Path) -> Result<(), IoError> {
    for name in [CHECKPOINT_FILE, PREVIOUS_FILE] {
        let path = out.join(name);
        match std::fs::remove_file(&path) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(source) => {
                return Err(IoError::File {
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
) -> Result<Option<DepositionReport>, IoError> {
    if control.resume && out.join("deposit.csv").is_file() {
        use_prepared_deposit(scenario, origin, out, files)?;
        return Ok(None);
    }
    let deposit_text = toml::to_string_pretty(&*scenario).map_err(|e| IoError::Scenario {
        path: origin.to_string(),
        message: e.to_string(),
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
) -> Result<DepositionRun, IoError> {
    if control.resume {
        crate::atomic::remove_temporaries(out)?;
    }
    let mut resolved = scenario.clone();
    let mut files = Vec::new();
    let deposition = deposition_phase(&mut resolved, origin, out, &mut files, &control)?;
    files.push("scenario.toml".into());
    let csv = out.join("deposit.csv");
    let text = std::fs::read(&csv).map_err(|source| IoError::File {
        action: "cannot read",
        path: csv.clone(),
        source,
    })?;
    let grains = quicksand_soil::deposit_csv::read_deposit_csv(text.as_slice()).map_err(|e| {
        IoError::Scenario {
            path: csv.display().to_string(),
            message: e.to_string(),
        }
    })?;
    crate::vtk_particles::write_deposit_vtu(&out.join("deposit.vtu"), &grains)?;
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
) -> Result<(), IoError> {
    let path = out.join("deposit.csv");
    if !path.is_file() {
        return Err(IoError::Scenario {
            path: path.display().to_string(),
            message: "cannot resume: the prepared deposit is missing from the run folder".into(),
        });
    }
    files.push("deposit.csv".into());
    if out.join("deposit.json").is_file() {
        files.push("deposit.json".into());
    }
    point_at_deposit(scenario, origin, &path)
}

fn point_at_deposit(scenario: &mut Scenario, origin: &str, csv: &Path) -> Result<(), IoError> {
    let g = scenario.grains.as_mut().ok_or_else(|| IoError::Scenario {
        path: origin.to_string(),
        message: "a [deposit] needs a [grains] section".into(),
    })?;
    // Absolute, so that it does not depend on the scenario's folder or the working directory.
    let csv = std::fs::canonicalize(csv).unwrap_or_else(|_| csv.to_path_buf());
    g.file = Some(csv.display().to_string());
    scenario.deposit = None;
    Ok(())
}

/// Quantities of a shaking run derived before it starts (printed and saved in
/// `derived.json`).
#[derive(Debug, Clone, Serialize)]
pub struct ShakingDerived {
    /// The deposit as the run starts.
    pub deposit: DepositStats,
    /// Stiffness and drainage numbers (`quicksand_soil::column`).
    pub column: ColumnNumbers,
    /// Phase lengths (fluid steps).
    pub schedule: Schedule,
    /// Measurement layers.
    pub layers: Layers,
    /// Peak base acceleration (m/s^2, model units).
    pub peak_base_acceleration_m_s2: f64,
    /// Peak base velocity over the lattice sound speed (-), the Mach number of the shaking.
    pub base_velocity_mach: f64,
    /// The centrifuge g-level N (1 without a centrifuge).
    pub g_level: f64,
    /// How the deposit was prepared (`deposit.json`), when this run prepared it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub deposition: Option<serde_json::Value>,
}

/// The shaking job of a coupled run and its derived quantities.
pub struct ShakingRun {
    job: ShakingJob,
    derived: ShakingDerived,
    profile_times_s: Vec<f64>,
    spectral: SpectralOptions,
    pore_pressure_window_s: f64,
}

impl ShakingRun {
    /// The job of `scenario.shaking` on `model` (as built, before any step).
    pub fn new(
        scenario: &Scenario,
        origin: &str,
        base_dir: &Path,
        model: &CoupledModel,
        deposition: Option<serde_json::Value>,
    ) -> Result<Self, IoError> {
        let sh = scenario
            .shaking
            .as_ref()
            .expect("called for a shaking scenario");
        let soil_err = |key: &str, e: quicksand_soil::SoilError| IoError::Scenario {
            path: origin.to_string(),
            message: format!("{key}: {e}"),
        };
        let excitation = scenario.excitation(origin, base_dir)?;
        let units = model.coupling().grid().units;
        let records = scenario.grain_records(base_dir)?;
        let [nx, ny, nz] = scenario.domain.cells;
        let deposit =
            deposit_from_records(&records, nx as f64 * units.dx_m, ny as f64 * units.dx_m);
        let stats = deposit.stats(None).map_err(|e| soil_err("grains", e))?;
        let top = nz as f64 * units.dx_m;
        if stats.top_m >= top {
            return Err(IoError::Scenario {
                path: origin.to_string(),
                message: format!(
                    "the deposit's highest grain top ({:.4e} m) reaches the lattice top ({top:.4e} \
                     m): give domain.cells a larger nz so that water covers the deposit",
                    stats.top_m
                ),
            });
        }
        let layers = Layers::new(
            stats.base_level_m,
            stats.surface_height_m,
            sh.layer_thickness_m,
        )
        .map_err(|e| soil_err("shaking.layer_thickness_m", e))?;
        let duration = excitation.duration_s();
        let schedule = Schedule::from_durations(units.dt_s, sh.rest_s, duration, 0.0)
            .map_err(|e| soil_err("shaking", e))?;
        let column = column_for(scenario, origin, &units, &stats, top, &excitation)?;
        let prepared = excitation
            .prepared()
            .map_err(|e| soil_err("shaking.excitation", e))?;
        let peak_v = peak_velocity_m_s(&prepared, duration);
        let job = ShakingJob::new(
            prepared,
            schedule,
            layers,
            sh.record_every_steps,
            units.dt_s,
        )
        .map_err(|e| soil_err("shaking", e))?;
        let profile_times_s = if sh.profile_times_s.is_empty() {
            vec![
                0.0,
                duration,
                (scenario.run.steps as f64 * units.dt_s - job.shaking_start_s()).max(duration),
            ]
        } else {
            sh.profile_times_s.clone()
        };
        let nyquist = 0.5 / (sh.record_every_steps as f64 * units.dt_s);
        let period = dominant_period_s(&excitation);
        let spectral = SpectralOptions::band(0.1 / period, (10.0 / period).min(nyquist));
        let g_level = scenario.centrifuge.map_or(1.0, |c| c.g_level);
        Ok(Self {
            derived: ShakingDerived {
                deposit: stats,
                column,
                schedule,
                layers,
                peak_base_acceleration_m_s2: excitation.peak_acceleration_m_s2(),
                base_velocity_mach: peak_v / (units.dx_m / units.dt_s / 3f64.sqrt()),
                g_level,
                deposition,
            },
            pore_pressure_window_s: sh
                .pore_pressure_window_s
                .unwrap_or(column.acoustic_period_s),
            job,
            profile_times_s,
            spectral,
        })
    }

    /// The derived quantities.
    pub fn derived(&self) -> &ShakingDerived {
        &self.derived
    }

    /// Logs the derived quantities a geotechnical user checks before trusting a run.
    pub fn log_start(&self) {
        let c = &self.derived.column;
        let s = &self.derived.schedule;
        tracing::info!(
            "column: porosity {:.3}, coordination {:.2}, sigma'_v(mid) {:.3e} Pa, M ~ {:.3e} Pa, \
             K_f {:.3e} Pa, K_f/(n M) {:.2}, V_s ~ {:.3} m/s, f0 ~ {:.1} Hz",
            self.derived.deposit.porosity,
            self.derived.deposit.coordination,
            c.mid_vertical_effective_stress_pa,
            c.constrained_modulus_pa,
            c.fluid_bulk_modulus_pa,
            c.fluid_to_skeleton_stiffness,
            c.shear_wave_speed_m_s,
            c.fundamental_frequency_hz
        );
        tracing::info!(
            "drainage time {:.3e} s = {:.1} loading periods; base velocity Mach {:.4}; phases: \
             rest {} steps, shaking {} steps, then dissipation; {} layers of {:.3e} m",
            c.drainage_time_s,
            c.drainage_to_loading,
            self.derived.base_velocity_mach,
            s.rest_steps,
            s.shaking_steps,
            self.derived.layers.count,
            self.derived.layers.thickness_m
        );
        if c.fluid_to_skeleton_stiffness < 1.0 {
            tracing::warn!(
                "K_f / (n M) = {:.2} < 1: the lattice fluid is softer than the skeleton, little \
                 excess pore pressure can develop (raise fluid.sound_speed_m_s or soften the grains)",
                c.fluid_to_skeleton_stiffness
            );
        }
        if c.drainage_to_loading < 1.0 {
            tracing::warn!(
                "drainage time / loading period = {:.2} < 1: the column drains faster than it \
                 is loaded (raise the fluid viscosity)",
                c.drainage_to_loading
            );
        }
    }

    /// Refuses a run too short for the rest and the shaking.
    pub fn check_length(&self, origin: &str, total_steps: u64) -> Result<(), IoError> {
        let s = &self.derived.schedule;
        let need = s.rest_steps + s.shaking_steps;
        if total_steps < need {
            return Err(IoError::Value {
                path: origin.to_string(),
                key: "run.steps".into(),
                value: total_steps.to_string(),
                allowed: format!(
                    ">= {need}: shaking.rest_s is {} steps and the excitation {} steps; steps \
                     beyond that are the dissipation phase",
                    s.rest_steps, s.shaking_steps
                ),
            });
        }
        Ok(())
    }

    /// The job's measurement state for a checkpoint (the recorder, in bincode; its floats
    /// round-trip bit for bit).
    pub fn encode_state(&self) -> Vec<u8> {
        bincode::serialize(self.job.recorder()).expect("plain data serialises")
    }

    /// Restores the state of [`Self::encode_state`]; `path` names the checkpoint in errors.
    pub fn restore_state(&mut self, bytes: &[u8], path: &Path) -> Result<(), IoError> {
        use bincode::Options;
        let recorder = bincode::DefaultOptions::new()
            .with_fixint_encoding()
            .with_limit(bytes.len() as u64)
            .deserialize(bytes)
            .map_err(|e| crate::checkpoint::CheckpointError::Mismatch {
                path: path.to_path_buf(),
                reason: format!("shaking measurements: {e}"),
            })?;
        self.job.set_recorder(recorder);
        Ok(())
    }

    /// One coupled step with the base-frame loads.
    pub fn step(&mut self, model: &mut CoupledModel) -> Result<Phase, quicksand_soil::SoilError> {
        self.job.step(model)
    }

    /// Writes `layers.csv` and `profiles.csv` and returns the summary values.
    pub fn finish(
        &self,
        out: &Path,
        files: &mut Vec<String>,
    ) -> Result<quicksand_soil::layers::ShakingSummary, IoError> {
        let raw = self.job.recorder();
        let err = |e: quicksand_soil::SoilError| IoError::Scenario {
            path: out.display().to_string(),
            message: e.to_string(),
        };
        let mut csv = Vec::new();
        raw.write_history_csv(&mut csv).map_err(err)?;
        write_atomic(&out.join("layers.csv"), &csv)?;
        files.push("layers.csv".into());
        let smoothed = raw.smoothed(self.pore_pressure_window_s);
        let rec = &smoothed;
        let mut csv = Vec::new();
        rec.write_history_csv(&mut csv).map_err(err)?;
        write_atomic(&out.join("layers_smoothed.csv"), &csv)?;
        files.push("layers_smoothed.csv".into());
        write_atomic(&out.join("profiles.csv"), self.profiles_csv(rec).as_bytes())?;
        files.push("profiles.csv".into());
        // A base at rest (or with no energy in the band) has no spectral ratio; the rest of
        // the summary stands.
        let summary = match rec.summary(Some(&self.spectral)) {
            Ok(s) => s,
            Err(e) => {
                tracing::warn!("no surface-to-base spectral ratio: {e}");
                rec.summary(None).map_err(err)?
            }
        };
        if let Some(first) = rec.samples().first() {
            let times: Vec<f64> = self
                .profile_times_s
                .iter()
                .map(|t| first.time_s + t)
                .collect();
            for p in crate::plots::write_shaking_plots(rec, &times, out)? {
                if let Some(name) = p.file_name() {
                    files.push(name.to_string_lossy().into_owned());
                }
            }
        }
        for l in &summary.layers {
            tracing::info!(
                "layer at z = {:.4e} m: sigma'_v0 {:.3e} Pa, peak r_u {}, r_u = 0.9 at {}, \
                 coordination {:.2} -> min {:.2}",
                l.z_mid_m,
                l.initial_vertical_effective_stress_pa,
                l.peak_pore_pressure_ratio
                    .map_or("-".into(), |r| format!("{r:.2}")),
                l.time_to_pore_pressure_ratio_0_9_s
                    .map_or("never".into(), |t| format!("{t:.4} s")),
                l.initial_coordination,
                l.min_coordination
            );
        }
        Ok(summary)
    }

    /// The layers at the profile times (nearest record to each), depth below the surface.
    fn profiles_csv(&self, rec: &quicksand_soil::layers::LayerRecorder) -> String {
        let samples = rec.samples();
        let mut s = String::from(
            "profile_time_s,time_s,depth_m,z_mid_m,excess_pore_pressure_pa,pore_pressure_ratio,\
             vertical_effective_stress_pa,shear_stress_xz_pa,shear_strain,volumetric_strain,\
             porosity,coordination\n",
        );
        let Some(first) = samples.first() else {
            return s;
        };
        let top = rec.layers().top_m();
        for &t in &self.profile_times_s {
            let target = first.time_s + t;
            let Some(near) = samples.iter().min_by(|a, b| {
                (a.time_s - target)
                    .abs()
                    .total_cmp(&(b.time_s - target).abs())
            }) else {
                continue;
            };
            for l in &near.layers {
                let ru = l
                    .pore_pressure_ratio
                    .map(|r| r.to_string())
                    .unwrap_or_default();
                s.push_str(&format!(
                    "{t},{},{},{},{},{ru},{},{},{},{},{},{}\n",
                    near.time_s - first.time_s,
                    top - l.state.z_mid_m,
                    l.state.z_mid_m,
                    l.excess_pore_pressure_pa,
                    l.state.vertical_effective_stress_pa,
                    l.state.shear_stress_xz_pa,
                    l.shear_strain,
                    l.volumetric_strain,
                    l.state.porosity,
                    l.state.coordination
                ));
            }
        }
        s
    }
}

/// The stiffness and drainage numbers of `scenario`'s column for the deposit `stats` under a
/// lattice of height `top_m` (`quicksand_soil::column`; K0 = 0.5).
pub fn column_for(
    scenario: &Scenario,
    origin: &str,
    units: &quicksand_units::LatticeUnits,
    stats: &DepositStats,
    top_m: f64,
    excitation: &quicksand_soil::excitation::Excitation,
) -> Result<ColumnNumbers, IoError> {
    let gs = scenario.grains.as_ref().ok_or_else(|| IoError::Scenario {
        path: origin.to_string(),
        message: "a shaking run needs a [grains] section".into(),
    })?;
    let gravity = gs.gravity_m_s2.iter().map(|g| g * g).sum::<f64>().sqrt();
    column_numbers(&ColumnInputs {
        porosity: stats.porosity,
        coordination: stats.coordination.max(1e-3),
        d50_m: stats.d50_m,
        thickness_m: stats.surface_height_m - stats.base_level_m,
        fluid_column_height_m: top_m - stats.base_level_m,
        grain_density_kg_m3: gs.density_kg_m3,
        grain_shear_modulus_pa: gs.youngs_modulus_pa / (2.0 * (1.0 + gs.poisson_ratio)),
        grain_poisson_ratio: gs.poisson_ratio.max(0.0),
        gravity_m_s2: gravity,
        fluid_density_kg_m3: units.density_kg_m3,
        fluid_kinematic_viscosity_m2_s: scenario.fluid.kinematic_viscosity_m2_s,
        fluid_sound_speed_m_s: units.dx_m / units.dt_s / 3f64.sqrt(),
        earth_pressure_coefficient: 0.5,
        loading_period_s: dominant_period_s(excitation),
    })
    .map_err(|e| IoError::Scenario {
        path: origin.to_string(),
        message: format!("shaking: {e}"),
    })
}

/// The period of the dominant component: the largest-amplitude sine, or, for a record, the
/// duration over the number of zero crossings halved.
pub fn dominant_period_s(e: &quicksand_soil::excitation::Excitation) -> f64 {
    use quicksand_soil::excitation::Excitation;
    match e {
        Excitation::Sines { components, .. } => components
            .iter()
            .max_by(|a, b| a.amplitude_g.abs().total_cmp(&b.amplitude_g.abs()))
            .map_or(1.0, |c| 1.0 / c.frequency_hz),
        Excitation::Record(r) => {
            let a = &r.acceleration_m_s2;
            let crossings = a.windows(2).filter(|w| w[0] * w[1] < 0.0).count().max(2);
            2.0 * r.duration_s() / crossings as f64
        }
    }
}

/// Largest |base velocity| over the shaking, sampled at 2,000 points.
pub fn peak_velocity_m_s(
    e: &quicksand_soil::excitation::PreparedExcitation,
    duration_s: f64,
) -> f64 {
    (0..=2000)
        .map(|k| e.state(duration_s * k as f64 / 2000.0).1.abs())
        .fold(0.0, f64::max)
}
