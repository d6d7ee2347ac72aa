//! The constant-volume cyclic simple shear test (Dyvik, Berre, Lacasse & Raadim 1987,
//! Geotechnique 37:3): the equivalent-undrained test of liquefaction resistance on a DEM cell.
//!
//! In an undrained simple shear test on saturated sand the pore water, far stiffer than the
//! skeleton, keeps the specimen's volume constant; the vertical total stress stays put and the
//! vertical effective stress falls by the excess pore pressure. Dyvik et al. showed that
//! holding the height of a dry (or drained) specimen constant, its lateral strain being held
//! by the rings of the device, gives the same effective stress path: the change of the
//! vertical stress measured on the platen is the excess pore pressure of the undrained test,
//! u = sigma'_v0 - sigma'_v, and r_u = u / sigma'_v0 = 1 - sigma'_v / sigma'_v0.
//!
//! The test here, on a [`ShearCell`] (rough glued layers, laterally periodic so that the
//! lateral strain is zero, gravity off):
//!
//! 1. **Height locked** after consolidation: the platen's grains have no vertical velocity.
//! 2. **Stiffness probe**: a platen displacement of `probe_strain` H along x, settled, then back
//!    and settled (under the consolidation's local damping): the secant shear modulus G_p of the
//!    probe. It scales the servo and gives the wave transit time t_w = H / sqrt(G_p / rho_b),
//!    rho_b the specimen's grain mass per volume.
//! 3. **Stress-controlled cyclic shear**: the target tau_t(t) = CSR sigma'_v0 sin(2 pi t / T),
//!    sigma'_v0 the platen stress at the start. The platen's horizontal velocity follows a
//!    proportional servo on the shear stress measured on the platen (the free grains' force
//!    on its grains over the plan area): v = H (tau_t - tau) / (G_s t_s), recomputed every
//!    fifth of the servo time constant t_s = `servo_wave_times` t_w (the target taken at the
//!    end of each update interval). G_s = G_p sqrt(max(sigma'_v / sigma'_v0, 0.01)) follows
//!    the skeleton's stiffness as it loses effective stress (small-strain moduli of granular
//!    media grow as p'^(1/2) for sands; Hardin & Richart 1963, J. Soil Mech. Found. Div. 89:33),
//!    so that the loop's time constant stays about t_s while the specimen softens and the
//!    platen can follow the large strains of liquefaction. t_s is a multiple (default 2) of
//!    t_w: the servo must not act faster than the specimen transmits the platen's motion. The
//!    test refuses a period shorter than [`MIN_PERIOD_SERVO_TIMES`] t_s (quasi-static loading,
//!    small servo lag).
//! 4. **Stop** at r_u >= `pore_pressure_ratio_limit` (initial liquefaction; 0.95 in the
//!    issue), or at a double-amplitude shear strain >= `double_amplitude_strain_limit` (7.5 %
//!    here; 5 % is the other usual choice, Ishihara 1993, Geotechnique 43:351), the first
//!    reached (or both, with `stop_after_both`), or after `max_cycles` cycles.
//!
//! The double-amplitude strain at a time is the range of gamma over the preceding cycle. The
//! strain gamma is the platen's displacement over H. p' and q are those of the Love-Weber
//! contact stress of the slab between the glued layers: p' = tr(sigma') / 3,
//! q = sqrt(3 J2), J2 = s:s / 2 with s the deviator (symmetric part).

use quicksand_dem::measure::contact_stress_pa;
use quicksand_dem::{Motion, System};
use serde::{Deserialize, Serialize};

use glam::DVec3;

use super::cell::{boundary_forces, set_platen_velocity, CellSpec, ShearCell};
use super::liquefaction::{self, CyclicSimpleShearSummary};
use super::undrained::{UndrainedFluid, UndrainedNumbers, WetCell};
use crate::deposit::settle_ratios;
use crate::error::{check_ranges, RangeCheck};
use crate::SoilError;

/// Shortest period in servo time constants (-): the proportional servo lags its target by
/// about 2 pi t_s / T in phase, 0.13 rad at this bound.
pub const MIN_PERIOD_SERVO_TIMES: f64 = 50.0;

/// How the pore fluid's role is played.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Drainage {
    /// Dyvik et al. (1987): height held constant, the vertical stress change read as the
    /// excess pore pressure; DEM only.
    #[default]
    ConstantVolume,
    /// The cell saturated with the resolved pore fluid in a closed box, the total vertical
    /// stress held by a servo and the pore pressure read from the lattice
    /// ([`super::undrained`]).
    Undrained,
}

impl Drainage {
    /// The name of the mode as the scenario and the summary spell it.
    pub fn name(self) -> &'static str {
        match self {
            Drainage::ConstantVolume => "constant_volume",
            Drainage::Undrained => "undrained",
        }
    }
}

/// Everything the test needs besides the cell.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CyclicSimpleShearSpec {
    /// Consolidation and platens.
    pub cell: CellSpec,
    /// Drainage mode.
    pub drainage: Drainage,
    /// The pore fluid of [`Drainage::Undrained`] (unused at constant volume).
    #[serde(default)]
    pub fluid: UndrainedFluid,
    /// Cyclic stress ratio CSR = tau_cyc / sigma'_v0 (-), in (0, 1).
    pub csr: f64,
    /// Loading period T (s), > 0.
    pub period_s: f64,
    /// Most cycles (-), > 0.
    pub max_cycles: f64,
    /// r_u of initial liquefaction (-), in (0, 1]. Default 0.95.
    pub pore_pressure_ratio_limit: f64,
    /// Double-amplitude shear strain of liquefaction (-), in (0, 0.5]. Default 0.075.
    pub double_amplitude_strain_limit: f64,
    /// Shear on until both criteria are reached (or `max_cycles`), not the first. Default
    /// false.
    pub stop_after_both: bool,
    /// Records per cycle, even and >= 8. Default 100.
    pub samples_per_cycle: usize,
    /// Servo time constant over the specimen's shear-wave transit time, t_s / t_w (-), in
    /// [1, 100]. Default 2. The period must be at least [`MIN_PERIOD_SERVO_TIMES`] t_s.
    pub servo_wave_times: f64,
    /// Shear strain of the stiffness probe (-), in (0, 1e-3]. Default 1e-4.
    pub probe_strain: f64,
    /// Cundall local damping while shearing (-), in [0, 1). Default 0.1: enough to quiet the
    /// waves the platen starts, small against the frictional (hysteretic) dissipation.
    pub local_damping: f64,
}

impl CyclicSimpleShearSpec {
    /// The documented defaults around a cell, a CSR, a period and a cycle budget.
    pub fn new(cell: CellSpec, csr: f64, period_s: f64, max_cycles: f64) -> Self {
        Self {
            cell,
            drainage: Drainage::ConstantVolume,
            fluid: UndrainedFluid::default(),
            csr,
            period_s,
            max_cycles,
            pore_pressure_ratio_limit: 0.95,
            double_amplitude_strain_limit: 0.075,
            stop_after_both: false,
            samples_per_cycle: 100,
            servo_wave_times: 2.0,
            probe_strain: 1e-4,
            local_damping: 0.1,
        }
    }

    /// Checks the documented ranges (the cell's included).
    pub fn validate(&self) -> Result<(), SoilError> {
        self.cell.validate()?;
        let positive = |v: f64| v > 0.0 && v.is_finite();
        let checks: [RangeCheck; 8] = [
            (
                "csr",
                self.csr,
                self.csr > 0.0 && self.csr < 1.0,
                "must lie in (0, 1)",
            ),
            (
                "period_s",
                self.period_s,
                positive(self.period_s),
                "must be finite and > 0",
            ),
            (
                "max_cycles",
                self.max_cycles,
                positive(self.max_cycles),
                "must be finite and > 0",
            ),
            (
                "pore_pressure_ratio_limit",
                self.pore_pressure_ratio_limit,
                self.pore_pressure_ratio_limit > 0.0 && self.pore_pressure_ratio_limit <= 1.0,
                "must lie in (0, 1]",
            ),
            (
                "double_amplitude_strain_limit",
                self.double_amplitude_strain_limit,
                self.double_amplitude_strain_limit > 0.0
                    && self.double_amplitude_strain_limit <= 0.5,
                "must lie in (0, 0.5]",
            ),
            (
                "servo_wave_times",
                self.servo_wave_times,
                (1.0..=100.0).contains(&self.servo_wave_times),
                "must lie in [1, 100]",
            ),
            (
                "probe_strain",
                self.probe_strain,
                self.probe_strain > 0.0 && self.probe_strain <= 1e-3,
                "must lie in (0, 1e-3]",
            ),
            (
                "local_damping",
                self.local_damping,
                (0.0..1.0).contains(&self.local_damping),
                "must lie in [0, 1)",
            ),
        ];
        check_ranges(&checks)?;
        if self.drainage == Drainage::Undrained {
            self.fluid.validate()?;
        }
        if self.samples_per_cycle < 8 || self.samples_per_cycle % 2 != 0 {
            return Err(SoilError::InvalidParameter {
                name: "samples_per_cycle",
                value: self.samples_per_cycle as f64,
                reason: "must be even and >= 8",
            });
        }
        Ok(())
    }
}

/// One record of the shearing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ShearSample {
    /// Time since the shearing began (s).
    pub time_s: f64,
    /// Cycles since the shearing began, t / T (-).
    pub cycles: f64,
    /// Target shear stress tau_t (Pa).
    pub target_shear_stress_pa: f64,
    /// Shear stress tau measured on the platen (Pa).
    pub shear_stress_pa: f64,
    /// Shear strain gamma, platen displacement over H (-).
    pub shear_strain: f64,
    /// Double-amplitude shear strain over the preceding cycle (-).
    pub double_amplitude_strain: f64,
    /// Vertical effective stress sigma'_v on the platen (Pa).
    pub vertical_stress_pa: f64,
    /// r_u (-): 1 - sigma'_v / sigma'_v0 at constant volume; (1 - a_c) u / sigma'_v0 undrained
    /// ([`super::undrained`]).
    pub pore_pressure_ratio: f64,
    /// Excess pore pressure u (Pa): the lattice's mean over the specimen's fluid (undrained),
    /// sigma'_v0 - sigma'_v (constant volume).
    pub pore_pressure_pa: f64,
    /// Total vertical stress on the platen less its value at the start (Pa): sigma'_v +
    /// (1 - a_c) u - sigma'_v0 undrained (held at 0 by the servo), sigma'_v - sigma'_v0 at
    /// constant volume.
    pub total_vertical_stress_change_pa: f64,
    /// Mean effective stress p' of the specimen's contact stress (Pa).
    pub mean_stress_pa: f64,
    /// Deviatoric stress q = sqrt(3 J2) of the specimen's contact stress (Pa).
    pub deviatoric_stress_pa: f64,
}

/// Why the shearing stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// r_u reached its limit.
    PorePressureRatio,
    /// The double-amplitude strain reached its limit.
    DoubleAmplitudeStrain,
    /// Both (with `stop_after_both`).
    Both,
    /// `max_cycles` passed first.
    MaxCycles,
}

/// What the test measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CyclicSimpleShear {
    /// The records.
    pub samples: Vec<ShearSample>,
    /// Why it stopped.
    pub stop_reason: StopReason,
    /// The summary, N_L by both criteria.
    pub summary: CyclicSimpleShearSummary,
}

/// The running test, one record interval at a time (for a run loop that reports progress).
#[derive(Debug)]
pub struct CyclicSimpleShearTest {
    cell: ShearCell,
    spec: CyclicSimpleShearSpec,
    d50_m: f64,
    sigma_v0_pa: f64,
    tau_cyc_pa: f64,
    probe_modulus_pa: f64,
    wave_time_s: f64,
    steps_per_sample: u64,
    steps_per_servo: u64,
    /// Steps since the shearing began.
    step: u64,
    /// Platen displacement along x (m).
    displacement_m: f64,
    samples: Vec<ShearSample>,
    stop: Option<StopReason>,
    /// The saturated cell of [`Drainage::Undrained`], which owns the grains while shearing.
    wet: Option<WetCell>,
}

impl CyclicSimpleShearTest {
    /// Consolidates the grains of `sys` (base at `base_level_m`, median diameter `d50_m`),
    /// glues the layers and probes the stiffness: ready to shear.
    pub fn begin(
        sys: System,
        base_level_m: f64,
        d50_m: f64,
        spec: &CyclicSimpleShearSpec,
    ) -> Result<Self, SoilError> {
        spec.validate()?;
        let cell = ShearCell::consolidate(sys, base_level_m, d50_m, &spec.cell)?;
        Self::on_cell(cell, d50_m, spec)
    }

    /// As [`Self::begin`] on a consolidated cell.
    pub fn on_cell(
        cell: ShearCell,
        d50_m: f64,
        spec: &CyclicSimpleShearSpec,
    ) -> Result<Self, SoilError> {
        spec.validate()?;
        let mut cell = cell;
        let h = cell.height_m();
        let dt = cell.sys.config().time_step_s;
        let probe_steps = ((spec.period_s / 8.0 / dt).round() as u64).max(1);
        let settle = |cell: &mut ShearCell| -> Result<(), SoilError> {
            let every = ((spec.cell.check_interval_s / dt).round() as usize).max(1);
            let t0 = cell.sys.time_s();
            loop {
                cell.sys.run(every);
                cell.sys.ensure_forces();
                let (_, ub) = settle_ratios(&cell.sys, d50_m);
                let elapsed = cell.sys.time_s() - t0;
                if ub <= spec.cell.unbalanced_force_ratio {
                    return Ok(());
                }
                if elapsed >= spec.cell.max_time_s || !ub.is_finite() {
                    return Err(SoilError::NotSettled {
                        time_s: elapsed,
                        kinetic_ratio: 0.0,
                        kinetic_threshold: 0.0,
                        unbalanced_ratio: ub,
                        unbalanced_threshold: spec.cell.unbalanced_force_ratio,
                    });
                }
            }
        };
        let area = cell.area_m2();
        let tau = |cell: &mut ShearCell| -cell.boundary_forces().platen_n.x / area;
        settle(&mut cell)?;
        let tau0 = tau(&mut cell);
        let v = spec.probe_strain * h / (probe_steps as f64 * dt);
        cell.set_platen_velocity(v);
        cell.sys.run(probe_steps as usize);
        cell.set_platen_velocity(0.0);
        settle(&mut cell)?;
        let tau1 = tau(&mut cell);
        cell.set_platen_velocity(-v);
        cell.sys.run(probe_steps as usize);
        cell.set_platen_velocity(0.0);
        settle(&mut cell)?;
        let probe_modulus_pa = (tau1 - tau0) / spec.probe_strain;
        if !(probe_modulus_pa > 0.0 && probe_modulus_pa.is_finite()) {
            return Err(SoilError::InvalidRequest(format!(
                "the shear cell's stiffness probe gave a modulus of {probe_modulus_pa} Pa: the \
                 specimen carries no shear"
            )));
        }
        let p = cell.sys.particles();
        let mass: f64 = (0..p.len())
            .filter(|&i| matches!(p.motion[i], Motion::Free))
            .map(|i| p.mass_kg[i])
            .sum();
        let density = mass / (area * h);
        let wave_time_s = h / (probe_modulus_pa / density).sqrt();
        let servo_time = spec.servo_wave_times * wave_time_s;
        if spec.period_s < MIN_PERIOD_SERVO_TIMES * servo_time {
            return Err(SoilError::InvalidRequest(format!(
                "cycle period {} s too short for a quasi-static test: it must be at least \
                 {MIN_PERIOD_SERVO_TIMES} servo time constants ({servo_time:.3e} s, {} times the \
                 specimen's shear-wave transit time {wave_time_s:.3e} s at the probe modulus \
                 {probe_modulus_pa:.3e} Pa); use a period of at least {:.3e} s",
                spec.period_s,
                spec.servo_wave_times,
                MIN_PERIOD_SERVO_TIMES * servo_time
            )));
        }
        cell.sys.set_local_damping(spec.local_damping)?;
        let wet = match spec.drainage {
            Drainage::ConstantVolume => None,
            Drainage::Undrained => {
                let mut dry = cell.clone();
                dry.sys.set_local_damping(spec.cell.local_damping)?;
                let s0 = dry.boundary_forces().platen_n.z / area;
                let v = spec.probe_strain * h / (probe_steps as f64 * dt);
                set_platen_velocity(&mut dry.sys, DVec3::new(0.0, 0.0, -v));
                dry.sys.run(probe_steps as usize);
                set_platen_velocity(&mut dry.sys, DVec3::ZERO);
                settle(&mut dry)?;
                let s1 = dry.boundary_forces().platen_n.z / area;
                let constrained = (s1 - s0) / spec.probe_strain;
                if !(constrained > 0.0 && constrained.is_finite()) {
                    return Err(SoilError::InvalidRequest(format!(
                        "the shear cell's vertical probe gave a constrained modulus of \
                         {constrained} Pa"
                    )));
                }
                let mut wet =
                    WetCell::saturate(&cell, d50_m, &spec.fluid, constrained, spec.period_s)?;
                let servo_steps =
                    ((spec.servo_wave_times * wave_time_s / wet.interval_s).round() as u64).max(1);
                let (b, du, ds) = wet.measure_b(
                    h,
                    area,
                    cell.base_z_m,
                    cell.platen_z_m,
                    spec.probe_strain,
                    servo_steps,
                    2 * servo_steps,
                )?;
                wet.numbers.measured_skempton_b = b;
                wet.numbers.measured_pore_pressure_change_pa = du;
                wet.numbers.measured_effective_stress_change_pa = ds;
                Some(wet)
            }
        };
        let sigma_v0_pa = cell.boundary_forces().platen_n.z / area;
        if !(sigma_v0_pa > 0.0) {
            return Err(SoilError::InvalidRequest(format!(
                "the consolidated specimen carries {sigma_v0_pa} Pa on its platen"
            )));
        }
        let dt = wet.as_ref().map_or(dt, |w| w.interval_s);
        let steps_per_sample =
            ((spec.period_s / spec.samples_per_cycle as f64 / dt).round() as u64).max(1);
        let steps_per_servo = ((0.2 * servo_time / dt).round() as u64).clamp(1, steps_per_sample);
        let mut test = Self {
            cell,
            spec: *spec,
            d50_m,
            sigma_v0_pa,
            tau_cyc_pa: spec.csr * sigma_v0_pa,
            probe_modulus_pa,
            wave_time_s,
            steps_per_sample,
            steps_per_servo,
            step: 0,
            displacement_m: 0.0,
            samples: Vec::new(),
            stop: None,
            wet,
        };
        let first = test.sample()?;
        test.samples.push(first);
        Ok(test)
    }

    /// The cell: its geometry and consolidation numbers. Its grain system is the live one at
    /// constant volume and the state at saturation undrained; [`Self::system`] is the live one.
    pub fn cell(&self) -> &ShearCell {
        &self.cell
    }

    /// The grains as they are now.
    pub fn system(&self) -> &System {
        match &self.wet {
            Some(w) => w.model.grains(),
            None => &self.cell.sys,
        }
    }

    /// The saturated cell's numbers (Skempton's B, lattice, cost), `None` at constant volume.
    pub fn undrained_numbers(&self) -> Option<UndrainedNumbers> {
        self.wet.as_ref().map(|w| w.numbers)
    }

    /// sigma'_v0, the platen stress when the shearing began (Pa).
    pub fn sigma_v0_pa(&self) -> f64 {
        self.sigma_v0_pa
    }

    /// The secant shear modulus of the stiffness probe (Pa).
    pub fn probe_modulus_pa(&self) -> f64 {
        self.probe_modulus_pa
    }

    /// The specimen's shear-wave transit time H / sqrt(G_p / rho_b) (s).
    pub fn wave_time_s(&self) -> f64 {
        self.wave_time_s
    }

    /// Median diameter the test was given (m).
    pub fn d50_m(&self) -> f64 {
        self.d50_m
    }

    /// The records so far.
    pub fn samples(&self) -> &[ShearSample] {
        &self.samples
    }

    /// Why the test stopped, once it has.
    pub fn stopped(&self) -> Option<StopReason> {
        self.stop
    }

    /// Shears for one record interval and returns the new record; an error if the grain
    /// system's state stops being finite. Does nothing more once stopped.
    pub fn advance(&mut self) -> Result<ShearSample, SoilError> {
        if let (Some(_), Some(&last)) = (self.stop, self.samples.last()) {
            return Ok(last);
        }
        let dt = self.step_s();
        let h = self.cell.height_m();
        let area = self.cell.area_m2();
        let servo_time = self.spec.servo_wave_times * self.wave_time_s;
        let omega = 2.0 * std::f64::consts::PI / self.spec.period_s;
        let mut done = 0;
        while done < self.steps_per_sample {
            let n = self.steps_per_servo.min(self.steps_per_sample - done);
            let (base_z, top_z) = (self.cell.base_z_m, self.cell.platen_z_m);
            let f = match &mut self.wet {
                Some(w) => boundary_forces(w.sys_mut()).platen_n,
                None => self.cell.boundary_forces().platen_n,
            };
            let tau = -f.x / area;
            let ratio = (f.z / area / self.sigma_v0_pa).max(0.01);
            let t_end = (self.step + n) as f64 * dt;
            let target = self.tau_cyc_pa * (omega * t_end).sin();
            let modulus = self.probe_modulus_pa * ratio.sqrt();
            let v = h * (target - tau) / (modulus * servo_time);
            let vz = match &self.wet {
                Some(w) => {
                    let s = w.pore_state(base_z, top_z)?;
                    let total = f.z / area + (1.0 - s.contact_area_ratio) * s.pore_pressure_pa;
                    -h * (self.sigma_v0_pa - total) / (w.undrained_modulus_pa * servo_time)
                }
                None => 0.0,
            };
            if !(v.is_finite() && vz.is_finite()) {
                return Err(SoilError::InvalidRequest(format!(
                    "the shear cell's state is not finite at {} s of shearing",
                    self.step as f64 * dt
                )));
            }
            match &mut self.wet {
                Some(w) => {
                    let velocity = DVec3::new(v, 0.0, vz);
                    set_platen_velocity(w.sys_mut(), velocity);
                    w.run(n, velocity)?;
                    self.cell.platen_z_m += vz * n as f64 * dt;
                }
                None => {
                    self.cell.set_platen_velocity(v);
                    self.cell.sys.run(n as usize);
                }
            }
            self.displacement_m += v * n as f64 * dt;
            self.step += n;
            done += n;
        }
        let s = self.sample()?;
        if !(s.shear_stress_pa.is_finite() && s.vertical_stress_pa.is_finite()) {
            return Err(SoilError::InvalidRequest(format!(
                "the shear cell's stresses are not finite at {} s of shearing",
                s.time_s
            )));
        }
        self.samples.push(s);
        let ru = s.pore_pressure_ratio >= self.spec.pore_pressure_ratio_limit;
        let da = s.double_amplitude_strain >= self.spec.double_amplitude_strain_limit;
        let reached_ru = ru
            || self
                .samples
                .iter()
                .any(|x| x.pore_pressure_ratio >= self.spec.pore_pressure_ratio_limit);
        let reached_da = da
            || self
                .samples
                .iter()
                .any(|x| x.double_amplitude_strain >= self.spec.double_amplitude_strain_limit);
        self.stop = if self.spec.stop_after_both {
            (reached_ru && reached_da).then_some(StopReason::Both)
        } else if ru {
            Some(StopReason::PorePressureRatio)
        } else if da {
            Some(StopReason::DoubleAmplitudeStrain)
        } else {
            None
        };
        if self.stop.is_none() && s.cycles >= self.spec.max_cycles - 1e-9 {
            self.stop = Some(StopReason::MaxCycles);
        }
        Ok(s)
    }

    /// Runs to the stop and returns the results.
    pub fn run_to_end(mut self) -> Result<CyclicSimpleShear, SoilError> {
        while self.stop.is_none() {
            self.advance()?;
        }
        Ok(self.finish())
    }

    /// The results so far (the stop reason `MaxCycles` if not stopped).
    pub fn finish(self) -> CyclicSimpleShear {
        let summary = self.summary();
        CyclicSimpleShear {
            stop_reason: self.stop.unwrap_or(StopReason::MaxCycles),
            samples: self.samples,
            summary,
        }
    }

    /// Seconds per step of the test's loop: the DEM step at constant volume, a coupled step
    /// (two lattice steps) undrained.
    fn step_s(&self) -> f64 {
        match &self.wet {
            Some(w) => w.interval_s,
            None => self.cell.sys.config().time_step_s,
        }
    }

    /// The summary of the records so far.
    pub fn summary(&self) -> CyclicSimpleShearSummary {
        let mut s = liquefaction::summarise(
            &self.samples,
            &self.spec,
            self.sigma_v0_pa,
            self.cell.consolidated_stress_pa,
            self.cell.porosity,
            self.probe_modulus_pa,
            self.cell.free_grains,
            self.cell.height_m(),
            self.stop,
        );
        s.drainage = self.spec.drainage.name();
        s.undrained = self.undrained_numbers();
        s
    }

    /// The current state as a record.
    fn sample(&mut self) -> Result<ShearSample, SoilError> {
        let dt = self.step_s();
        let area = self.cell.area_m2();
        let (f, pore) = match &mut self.wet {
            Some(w) => (
                boundary_forces(w.sys_mut()).platen_n,
                Some(w.pore_state(self.cell.base_z_m, self.cell.platen_z_m)?),
            ),
            None => (self.cell.boundary_forces().platen_n, None),
        };
        let t = self.step as f64 * dt;
        let cycles = t / self.spec.period_s;
        let gamma = self.displacement_m / self.cell.height_m();
        let window = self.spec.samples_per_cycle;
        let (lo, hi) = self
            .samples
            .iter()
            .rev()
            .take(window)
            .fold((gamma, gamma), |(lo, hi), s| {
                (lo.min(s.shear_strain), hi.max(s.shear_strain))
            });
        let sigma_v = f.z / area;
        let (p, q) = match self.cell.specimen_slab() {
            Ok(slab) => invariants(&contact_stress_pa(self.system(), &slab)),
            Err(_) => (f64::NAN, f64::NAN),
        };
        let (u, ru, total) = match pore {
            Some(s) => {
                let carried = (1.0 - s.contact_area_ratio) * s.pore_pressure_pa;
                (
                    s.pore_pressure_pa,
                    carried / self.sigma_v0_pa,
                    sigma_v + carried - self.sigma_v0_pa,
                )
            }
            None => (
                self.sigma_v0_pa - sigma_v,
                1.0 - sigma_v / self.sigma_v0_pa,
                sigma_v - self.sigma_v0_pa,
            ),
        };
        Ok(ShearSample {
            time_s: t,
            cycles,
            target_shear_stress_pa: self.tau_cyc_pa * (2.0 * std::f64::consts::PI * cycles).sin(),
            shear_stress_pa: -f.x / area,
            shear_strain: gamma,
            double_amplitude_strain: hi - lo,
            vertical_stress_pa: sigma_v,
            pore_pressure_ratio: ru,
            pore_pressure_pa: u,
            total_vertical_stress_change_pa: total,
            mean_stress_pa: p,
            deviatoric_stress_pa: q,
        })
    }
}

/// Runs the whole test of the module documentation on the grains of `sys` (see
/// [`CyclicSimpleShearTest::begin`]).
pub fn cyclic_simple_shear(
    sys: System,
    base_level_m: f64,
    d50_m: f64,
    spec: &CyclicSimpleShearSpec,
) -> Result<CyclicSimpleShear, SoilError> {
    CyclicSimpleShearTest::begin(sys, base_level_m, d50_m, spec)?.run_to_end()
}

/// (p', q) of a stress tensor (Pa): the mean stress and sqrt(3 J2) of its symmetric part.
pub fn invariants(s: &[[f64; 3]; 3]) -> (f64, f64) {
    let p = (s[0][0] + s[1][1] + s[2][2]) / 3.0;
    let mut j2 = 0.0;
    for (a, row) in s.iter().enumerate() {
        for (b, &sab) in row.iter().enumerate() {
            let sym = 0.5 * (sab + s[b][a]) - if a == b { p } else { 0.0 };
            j2 += 0.5 * sym * sym;
        }
    }
    (p, (3.0 * j2).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invariants_of_simple_states() {
        let iso = [[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]];
        assert_eq!(invariants(&iso), (2.0, 0.0));
        // Triaxial: sigma_1 = 3, sigma_3 = 1, q = sigma_1 - sigma_3.
        let tri = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 3.0]];
        let (p, q) = invariants(&tri);
        assert!((p - 5.0 / 3.0).abs() < 1e-12 && (q - 2.0).abs() < 1e-12);
        // Pure shear tau: q = sqrt(3) tau.
        let sh = [[0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
        assert!((invariants(&sh).1 - 3f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn bad_specs_give_typed_errors() {
        let cell = CellSpec::new(1e3, 1.0, 0.001);
        let mut s = CyclicSimpleShearSpec::new(cell, 0.2, 0.02, 10.0);
        assert!(s.validate().is_ok());
        s.csr = 1.5;
        assert!(matches!(
            s.validate(),
            Err(SoilError::InvalidParameter { name: "csr", .. })
        ));
        let mut s = CyclicSimpleShearSpec::new(cell, 0.2, 0.02, 10.0);
        s.samples_per_cycle = 9;
        assert!(matches!(
            s.validate(),
            Err(SoilError::InvalidParameter {
                name: "samples_per_cycle",
                ..
            })
        ));
    }
}

#[cfg(test)]
mod run_tests {
    use super::*;
    use crate::deposit::{prepare, test_spec};

    fn run() -> CyclicSimpleShear {
        let prep = prepare(&test_spec(0.5, 300, 2)).unwrap();
        let st = prep.stats;
        let cell = CellSpec::new(200.0, 2.0, 0.002);
        let mut spec = CyclicSimpleShearSpec::new(cell, 0.25, 0.3, 10.0);
        spec.samples_per_cycle = 40;
        cyclic_simple_shear(prep.system, st.base_level_m, st.d50_m, &spec).unwrap()
    }

    /// A loose cell of linear-contact grains under a large CSR liquefies in its first cycle,
    /// with both N_L in the records, and the same inputs give the same records bit for bit.
    #[test]
    fn a_loose_cell_liquefies_under_a_large_csr_and_repeats_exactly() {
        let a = run();
        let s = &a.summary;
        assert!(s.max_pore_pressure_ratio > 0.9, "{s:?}");
        assert!(s.n_cycles_liquefaction_strain.is_some(), "{s:?}");
        assert!(s.cycles_run < 2.0, "{s:?}");
        assert!((s.sigma_v0_pa / 200.0 - 1.0).abs() < 0.05, "{s:?}");
        // Constant volume: the contraction tendency shows as a falling vertical stress.
        let first = a.samples.first().unwrap().vertical_stress_pa;
        let last = a.samples.last().unwrap().vertical_stress_pa;
        assert!(last < 0.2 * first, "{first} -> {last}");
        let b = run();
        assert_eq!(a, b);
    }

    /// A period shorter than the servo allows is refused with the shortest allowed one.
    #[test]
    fn a_too_short_period_is_refused() {
        let prep = prepare(&test_spec(0.5, 300, 2)).unwrap();
        let st = prep.stats;
        let cell = CellSpec::new(200.0, 2.0, 0.002);
        let spec = CyclicSimpleShearSpec::new(cell, 0.25, 0.01, 10.0);
        let e = CyclicSimpleShearTest::begin(prep.system, st.base_level_m, st.d50_m, &spec)
            .unwrap_err();
        assert!(
            matches!(&e, SoilError::InvalidRequest(m) if m.contains("use a period of at least")),
            "{e}"
        );
    }
}
