//! The soil half of a shaking run, called from the coupled run loop
//! ([`crate::coupled::run_coupled_with`]; the deposit is prepared before, in
//! [`crate::deposition`]): the base-frame shaking job and the soil files:
//!
//! - `layers.csv`: per layer and record, the measurements of `quicksand_soil::layers`
//!   (docs/outputs.md lists the columns);
//! - `layers_smoothed.csv`: the same with the pore pressures and effective stresses filtered
//!   over the column's acoustic period (`LayerRecorder::smoothed`); the summary, the profiles
//!   and the plots use these;
//! - `profiles.csv`: the smoothed layers at the profile times;
//! - the PNG plots of [`quicksand_output::plots::write_shaking_plots`];
//! - the `shaking` member of `summary.json` and `derived.json`'s `soil` member (K_f / (n M),
//!   drainage time over loading period, and the rest of [`ShakingDerived`]).

use std::path::Path;

use quicksand_sim::CoupledModel;
use quicksand_soil::column::ColumnNumbers;
use quicksand_soil::deposit::DepositStats;
use quicksand_soil::layers::{DissipationStop, Layers, SpectralOptions};
use quicksand_soil::shaken_model::ShakenModel;
use quicksand_soil::shaking::{Phase, Schedule, ShakingJob};
use serde::Serialize;

use quicksand_output::atomic::write_atomic;
use quicksand_scenario::assemble::soil::deposit_from_records;
use quicksand_scenario::Scenario;
use quicksand_scenario::ScenarioError;

use crate::RunError;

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
    /// Whether the profile times are the defaults (start, end of shaking, end of run).
    default_profiles: bool,
    spectral: SpectralOptions,
    pore_pressure_window_s: f64,
    /// `shaking.stop_at_dissipated_fraction`.
    stop_fraction: Option<f64>,
    /// End of the shaking on the model's clock (s).
    shaking_end_s: f64,
    /// Whether the stop criterion holds on the records so far.
    stop_met: bool,
}

impl ShakingRun {
    /// The job of `scenario.shaking` on `model` (as built, before any step).
    pub fn new(
        scenario: &Scenario,
        origin: &str,
        base_dir: &Path,
        model: &CoupledModel,
        deposition: Option<serde_json::Value>,
    ) -> Result<Self, RunError> {
        let sh = scenario
            .shaking
            .as_ref()
            .expect("called for a shaking scenario");
        let soil_err = |key: &str, source: quicksand_soil::SoilError| RunError::Soil {
            origin: origin.to_string(),
            context: format!("{key}: "),
            source: Box::new(source),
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
            return Err(ScenarioError::Scenario {
                path: origin.to_string(),
                message: format!(
                    "the deposit's highest grain top ({:.4e} m) reaches the lattice top ({top:.4e} \
                     m): give domain.cells a larger nz so that water covers the deposit",
                    stats.top_m
                ),
            }
            .into());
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
        let column = quicksand_scenario::assemble::soil::column_for(
            scenario,
            origin,
            &units,
            &stats,
            top,
            &excitation,
        )?;
        let prepared = excitation
            .prepared()
            .map_err(|e| soil_err("shaking.excitation", e))?;
        let peak_v = prepared.peak_velocity_m_s(duration);
        let job = ShakingJob::new(
            prepared,
            schedule,
            layers,
            sh.record_every_steps,
            units.dt_s,
        )
        .map_err(|e| soil_err("shaking", e))?;
        let profile_times_s = if sh.profile_times_s.is_empty() {
            // The start and end of the shaking, and the end of the run unless the run ends
            // with the shaking (a dissipation under 5 % of the shaking's duration would draw a
            // second profile indistinguishable from the end of shaking).
            let end_s =
                (scenario.run.steps as f64 * units.dt_s - job.shaking_start_s()).max(duration);
            let mut times = vec![0.0, duration];
            if end_s - duration > 0.05 * duration {
                times.push(end_s);
            }
            times
        } else {
            sh.profile_times_s.clone()
        };
        let nyquist = 0.5 / (sh.record_every_steps as f64 * units.dt_s);
        let period = excitation.dominant_period_s();
        let spectral = SpectralOptions::band(0.1 / period, (10.0 / period).min(nyquist));
        let g_level = scenario.centrifuge.map_or(1.0, |c| c.g_level);
        let shaking_end_s = job.shaking_start_s() + schedule.shaking_steps as f64 * units.dt_s;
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
            default_profiles: sh.profile_times_s.is_empty(),
            spectral,
            stop_fraction: sh.stop_at_dissipated_fraction,
            shaking_end_s,
            stop_met: false,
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
    pub fn check_length(&self, origin: &str, total_steps: u64) -> Result<(), RunError> {
        let s = &self.derived.schedule;
        let need = s.rest_steps + s.shaking_steps;
        if total_steps < need {
            return Err(ScenarioError::Value {
                path: origin.to_string(),
                key: "run.steps".into(),
                value: total_steps.to_string(),
                allowed: format!(
                    ">= {need}: shaking.rest_s is {} steps and the excitation {} steps; steps \
                     beyond that are the dissipation phase",
                    s.rest_steps, s.shaking_steps
                ),
            }
            .into());
        }
        Ok(())
    }

    /// The job's measurement state for a checkpoint (the recorder, in bincode; its floats
    /// round-trip bit for bit).
    pub fn encode_state(&self) -> Vec<u8> {
        bincode::serialize(self.job.recorder()).expect("plain data serialises")
    }

    /// Restores the state of [`Self::encode_state`]; `path` names the checkpoint in errors.
    pub fn restore_state(&mut self, bytes: &[u8], path: &Path) -> Result<(), RunError> {
        use bincode::Options;
        let recorder = bincode::DefaultOptions::new()
            .with_fixint_encoding()
            .with_limit(bytes.len() as u64)
            .deserialize(bytes)
            .map_err(
                |e| quicksand_output::checkpoint::CheckpointError::Mismatch {
                    path: path.to_path_buf(),
                    context: "shaking measurements: ",
                    source: e,
                },
            )?;
        self.job.set_recorder(recorder);
        self.stop_met = self.criterion_met();
        Ok(())
    }

    /// One coupled step with the base-frame loads; the stop criterion is evaluated at each new
    /// layer record.
    pub fn step<M: ShakenModel + ?Sized>(
        &mut self,
        model: &mut M,
    ) -> Result<Phase, quicksand_soil::SoilError> {
        let records = self.job.recorder().samples().len();
        let phase = self.job.step(model)?;
        if self.job.recorder().samples().len() != records {
            self.stop_met = self.criterion_met();
        }
        Ok(phase)
    }

    /// Whether `shaking.stop_at_dissipated_fraction` has been reached on the records so far (a
    /// pure function of them, so that a resumed run stops at the record an uninterrupted one
    /// stops at); the run then ends.
    pub fn stop_met(&self) -> bool {
        self.stop_met
    }

    /// The stop criterion on the current records: the dissipated fraction of the filtered
    /// depth-mean excess pore pressure has reached `stop_fraction` at some final record after
    /// the shaking (`LayerRecorder::dissipation_history`).
    fn criterion_met(&self) -> bool {
        let Some(f) = self.stop_fraction else {
            return false;
        };
        let rec = self.job.recorder();
        if rec
            .samples()
            .last()
            .is_none_or(|s| s.time_s < self.shaking_end_s)
        {
            return false;
        }
        rec.dissipation_history(self.pore_pressure_window_s, self.shaking_end_s)
            .time_reaching_s(f)
            .is_some()
    }

    /// Writes `layers.csv` and `profiles.csv` and returns the summary values; `step` is the
    /// fluid step the run ended at.
    pub fn finish(
        &mut self,
        out: &Path,
        files: &mut Vec<String>,
        step: u64,
    ) -> Result<quicksand_soil::layers::ShakingSummary, RunError> {
        let raw = self.job.recorder();
        // A run the stop criterion ended draws its last default profile at its last record.
        if self.stop_met && self.default_profiles {
            if let (Some(first), Some(last)) = (raw.samples().first(), raw.samples().last()) {
                let duration = self.profile_times_s.get(1).copied().unwrap_or(0.0);
                let end = last.time_s - first.time_s;
                self.profile_times_s.truncate(2);
                if end - duration > 0.05 * duration {
                    self.profile_times_s.push(end);
                }
            }
        }
        let err = |source| RunError::Soil {
            origin: out.display().to_string(),
            context: String::new(),
            source: Box::new(source),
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
        let mut summary = match rec.summary(Some(&self.spectral)) {
            Ok(s) => s,
            Err(e) => {
                tracing::warn!("no surface-to-base spectral ratio: {e}");
                rec.summary(None).map_err(err)?
            }
        };
        let history = raw.dissipation_history(self.pore_pressure_window_s, self.shaking_end_s);
        summary.dissipation = history.summary();
        summary.stop = self.stop_fraction.map(|f| {
            let t = history.time_reaching_s(f).map(|t| t - self.shaking_end_s);
            DissipationStop {
                dissipated_fraction: f,
                reached: t.is_some(),
                time_after_shaking_s: t,
                step,
            }
        });
        if let Some(first) = rec.samples().first() {
            let times: Vec<f64> = self
                .profile_times_s
                .iter()
                .map(|t| first.time_s + t)
                .collect();
            for p in quicksand_output::plots::write_shaking_plots(rec, &times, out)? {
                if let Some(name) = p.file_name() {
                    files.push(name.to_string_lossy().into_owned());
                }
            }
        }
        for l in &summary.layers {
            tracing::info!(
                "layer at z = {:.4e} m: sigma'_v0 {:.3e} Pa (geostatic; Love-Weber {:.3e} Pa), \
                 peak r_u {}, r_u = 0.9 at {}, peak 1 - sigma'_v/sigma'_v0 (Love-Weber) {}, \
                 coordination {:.2} -> min {:.2}",
                l.z_mid_m,
                l.sigma_v0_geostatic_pa,
                l.sigma_v0_love_weber_pa,
                l.peak_pore_pressure_ratio
                    .map_or("-".into(), |r| format!("{r:.2}")),
                l.time_to_pore_pressure_ratio_0_9_s
                    .map_or("never".into(), |t| format!("{t:.4} s")),
                l.peak_stress_reduction_ratio_love_weber
                    .map_or("-".into(), |r| format!("{r:.2}")),
                l.initial_coordination,
                l.min_coordination
            );
        }
        let pct = |t: Option<f64>| t.map_or("not yet".into(), |t| format!("{t:.4} s"));
        match &summary.dissipation {
            Some(d) => tracing::info!(
                "reconsolidation: depth-mean excess pore pressure {:.3e} Pa at its peak ({:.4} s \
                 after the shaking), {:.3e} Pa at {:.4} s: {:.1} % dissipated; 50 % {}, 90 % {} \
                 after the shaking",
                d.peak_excess_pore_pressure_pa,
                d.peak_time_s - d.shaking_end_s,
                d.excess_pore_pressure_pa,
                d.time_s - d.shaking_end_s,
                100.0 * d.dissipated_fraction,
                pct(d.time_to_50_percent_s),
                pct(d.time_to_90_percent_s)
            ),
            None => tracing::info!("reconsolidation: no excess pore pressure after the shaking"),
        }
        tracing::info!(
            "settlement {:.4e} m of the initial height {:.4e} m: volumetric strain {:.3} %; \
             per layer (fixed slabs, from the porosity; bottom first) {}",
            summary.final_settlement_m,
            summary.initial_height_m,
            100.0 * summary.final_volumetric_strain,
            summary
                .layers
                .iter()
                .map(|l| format!("{:.3} %", 100.0 * l.final_volumetric_strain))
                .collect::<Vec<_>>()
                .join(", ")
        );
        if let Some(stop) = &summary.stop {
            match stop.time_after_shaking_s {
                Some(t) => tracing::info!(
                    "stop criterion: {:.0} % dissipated {t:.4} s after the shaking; the run ended \
                     at step {}",
                    100.0 * stop.dissipated_fraction,
                    stop.step
                ),
                None => tracing::warn!(
                    "stop criterion: {:.0} % dissipation not reached by run.steps (step {}); \
                     raise run.steps",
                    100.0 * stop.dissipated_fraction,
                    stop.step
                ),
            }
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
