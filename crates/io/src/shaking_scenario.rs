//! The soil sections of the scenario file: `[deposit]` (prepare the grains before the run),
//! `[shaking]` (base shaking of the saturated column) and `[centrifuge]` (an N-g model whose
//! shaking is given in prototype units), and turning them into the soil crate's types.
//!
//! A shaking run is a coupled run (`[grains]`, `[coupling]`) whose grains come from
//! `[deposit]` (prepared at the start and written as `deposit.csv` into the output folder) or
//! from `grains.file` (a deposit prepared by an earlier run, reused). Its phases are: rest for
//! `shaking.rest_s` after saturation, the excitation, and dissipation for the rest of
//! `run.steps`.

use std::path::Path;

use quicksand_soil::deposit::{
    normal_stiffness_for_overlap, Base, Deposit, DepositGrain, DepositSpec, HertzMaterial, Settling,
};
use quicksand_soil::excitation::{
    read_acceleration_csv, read_at2, AccelerationRecord, Excitation, SineComponent,
};
use quicksand_soil::gradation::Gradation;
use quicksand_soil::scaling::Centrifuge;
use serde::{Deserialize, Serialize};

use crate::grain_file::GrainRecord;
use crate::scenario::Scenario;
use crate::IoError;

/// `[deposit]`: how the grains are prepared before the run.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DepositSection {
    /// Number of free grains (>= 1).
    pub grains: usize,
    /// Grain sizes: `{ kind = "uniform", min_diameter_m, max_diameter_m }` or
    /// `{ kind = "sieve", points = [{ diameter_m, percent_passing }, ..], basis = "mass" }`.
    pub gradation: Gradation,
    /// Seed of the random sizes and positions. Default 1.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Coulomb friction during deposition (-), >= 0: 0 gives the densest packing (porosity
    /// about 0.36), 0.5 a loose one (about 0.43; docs/soil.md). Default 0.5: a loose,
    /// contractive deposit, the kind that liquefies.
    #[serde(default = "default_deposition_friction")]
    pub friction: f64,
    /// `"submerged"` (buoyant weight, the default: sand pluviated into water) or `"dry"`.
    #[serde(default = "default_settling")]
    pub settling: String,
    /// A rough base of fixed grains of the deposit's D50 on the wall z = 0. Default true: a
    /// smooth base lets the whole deposit slide on it under shaking.
    #[serde(default = "default_true")]
    pub rough_base: bool,
    /// Remove the free grains whose centre lies above this height (m). Default: no levelling.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub level_height_m: Option<f64>,
    /// Maximum void ratio of the sand (-), for the relative density. Default unknown.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_void_ratio: Option<f64>,
    /// Minimum void ratio of the sand (-), for the relative density. Default unknown.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_void_ratio: Option<f64>,
}

fn default_seed() -> u64 {
    1
}
fn default_deposition_friction() -> f64 {
    0.5
}
fn default_settling() -> String {
    "submerged".into()
}
fn default_true() -> bool {
    true
}

/// `[shaking]`: the base shaking and what is measured.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShakingSection {
    /// The base acceleration along x.
    pub excitation: ExcitationSpec,
    /// Rest after saturation, before the shaking (s), >= 0, so that the acoustic transients of
    /// the saturation die out and the excess pore pressure returns to zero.
    pub rest_s: f64,
    /// Thickness of the measurement layers (m), > 0; a few grain diameters (the count is
    /// rounded so that the layers fill the deposit).
    pub layer_thickness_m: f64,
    /// Fluid steps between layer records (>= 1). Default 20.
    #[serde(default = "default_record_every")]
    pub record_every_steps: u64,
    /// Times after the start of the shaking (s) of the depth profiles (`profiles.csv`,
    /// `profiles.png`). Default: start, end of shaking and end of the run.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub profile_times_s: Vec<f64>,
    /// Window of the pore-pressure filter (s), > 0. Default: one period of the column's first
    /// acoustic mode (`quicksand_soil::column::ColumnNumbers::acoustic_period_s`), where the
    /// compressible lattice fluid rings.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pore_pressure_window_s: Option<f64>,
}

fn default_record_every() -> u64 {
    20
}

/// The base acceleration history.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ExcitationSpec {
    /// A sine of whole or fractional cycles with linear ramps.
    Sine {
        /// Amplitude (g), finite.
        amplitude_g: f64,
        /// Frequency (Hz), > 0.
        frequency_hz: f64,
        /// Cycles, > 0.
        cycles: f64,
        /// Cycles of linear ramp-up. Default 1: avoids the velocity jump of an abrupt start.
        #[serde(default = "default_one")]
        ramp_up_cycles: f64,
        /// Cycles of linear ramp-down. Default 1.
        #[serde(default = "default_one")]
        ramp_down_cycles: f64,
    },
    /// A sum of sines under a trapezoidal envelope.
    Sines {
        /// The components.
        components: Vec<SineComponent>,
        /// Duration (s), > 0.
        duration_s: f64,
        /// Ramp-up (s), >= 0. Default 0.
        #[serde(default)]
        ramp_up_s: f64,
        /// Ramp-down (s), >= 0. Default 0.
        #[serde(default)]
        ramp_down_s: f64,
    },
    /// A Ricker wavelet (a broadband pulse for the elastic site response), see
    /// `AccelerationRecord::ricker`.
    Ricker {
        /// Peak acceleration (g), finite.
        amplitude_g: f64,
        /// Peak frequency (Hz), > 0.
        peak_frequency_hz: f64,
    },
    /// A recorded acceleration history: a PEER NGA `.AT2` file or a two-column CSV
    /// (`time_s,acceleration_m_s2` or `time_s,acceleration_g`).
    Record {
        /// The file, relative to the scenario's folder.
        file: String,
        /// `"at2"` or `"csv"`.
        format: String,
        /// Factor on the accelerations (-), finite. Default 1.
        #[serde(default = "default_one")]
        scale: f64,
        /// Remove the mean and the linear drift of the velocity (Boore 2001). Default true.
        #[serde(default = "default_true")]
        baseline_correction: bool,
    },
}

fn default_one() -> f64 {
    1.0
}

/// `[centrifuge]`: an N-g model.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CentrifugeSection {
    /// g-level N (-), >= 1. The excitation is then given in prototype units (frequency / N,
    /// acceleration / N of the model's) and converted; `grains.gravity_m_s2` must be the
    /// model's, N x 9.80665 m/s^2 downward; results are reported in both units.
    pub g_level: f64,
}

impl Scenario {
    fn soil_err(&self, origin: &str, key: &str, message: impl std::fmt::Display) -> IoError {
        IoError::Scenario {
            path: origin.to_string(),
            message: format!("{key}: {message}"),
        }
    }

    /// The centrifuge scaling, if any.
    pub fn centrifuge_scaling(&self, origin: &str) -> Result<Option<Centrifuge>, IoError> {
        self.centrifuge
            .map(|c| Centrifuge::new(c.g_level).map_err(|e| self.soil_err(origin, "centrifuge", e)))
            .transpose()
    }

    /// The excitation in model units (files read relative to `base_dir`).
    pub fn excitation(&self, origin: &str, base_dir: &Path) -> Result<Excitation, IoError> {
        let Some(sh) = &self.shaking else {
            return Err(self.soil_err(origin, "shaking", "no [shaking] section"));
        };
        let key = "shaking.excitation";
        let e = match &sh.excitation {
            ExcitationSpec::Sine {
                amplitude_g,
                frequency_hz,
                cycles,
                ramp_up_cycles,
                ramp_down_cycles,
            } => Excitation::sine(
                *amplitude_g,
                *frequency_hz,
                *cycles,
                *ramp_up_cycles,
                *ramp_down_cycles,
            )
            .map_err(|e| self.soil_err(origin, key, e))?,
            ExcitationSpec::Sines {
                components,
                duration_s,
                ramp_up_s,
                ramp_down_s,
            } => {
                let e = Excitation::Sines {
                    components: components.clone(),
                    duration_s: *duration_s,
                    ramp_up_s: *ramp_up_s,
                    ramp_down_s: *ramp_down_s,
                };
                e.validate().map_err(|e| self.soil_err(origin, key, e))?;
                e
            }
            ExcitationSpec::Ricker {
                amplitude_g,
                peak_frequency_hz,
            } => Excitation::Record(
                AccelerationRecord::ricker(
                    amplitude_g * quicksand_soil::STANDARD_GRAVITY_M_S2,
                    *peak_frequency_hz,
                )
                .map_err(|e| self.soil_err(origin, key, e))?,
            ),
            ExcitationSpec::Record {
                file,
                format,
                scale,
                baseline_correction,
            } => {
                let path = base_dir.join(file);
                let f = std::fs::File::open(&path).map_err(|e| IoError::Scenario {
                    path: path.display().to_string(),
                    message: format!("cannot read the motion file named by {key}.file: {e}"),
                })?;
                let r = std::io::BufReader::new(f);
                let parsed = match format.as_str() {
                    "at2" => read_at2(r),
                    "csv" => read_acceleration_csv(r),
                    other => {
                        return Err(IoError::Value {
                            path: origin.to_string(),
                            key: format!("{key}.format"),
                            value: format!("\"{other}\""),
                            allowed: "\"at2\", \"csv\"".into(),
                        })
                    }
                };
                let mut rec = parsed.map_err(|e| IoError::Scenario {
                    path: path.display().to_string(),
                    message: e.to_string(),
                })?;
                if !scale.is_finite() {
                    return Err(IoError::Value {
                        path: origin.to_string(),
                        key: format!("{key}.scale"),
                        value: scale.to_string(),
                        allowed: "a finite number".into(),
                    });
                }
                rec = rec.scaled(*scale);
                if *baseline_correction {
                    rec = rec
                        .baseline_corrected()
                        .map_err(|e| self.soil_err(origin, key, e))?;
                }
                Excitation::Record(rec)
            }
        };
        match self.centrifuge_scaling(origin)? {
            Some(c) => e
                .to_model_scale(c.g_level)
                .map_err(|e| self.soil_err(origin, key, e)),
            None => Ok(e),
        }
    }

    /// The deposit preparation spec of `[deposit]`, with the grain material of `[grains]`
    /// (Hertz-Mindlin, so that the deposit's overlaps are those of the run), its gravity and
    /// the fluid's density.
    pub fn deposit_spec(&self, origin: &str) -> Result<DepositSpec, IoError> {
        let (Some(d), Some(g)) = (&self.deposit, &self.grains) else {
            return Err(self.soil_err(
                origin,
                "deposit",
                "a [deposit] needs a [grains] section for the grain material",
            ));
        };
        let [nx, ny, _] = self.domain.cells;
        let dx = self.derive(origin)?.0.units.dx_m;
        let gravity = glam_len(g.gravity_m_s2);
        // The linear stiffness is unused with a Hertz material; it must still be valid.
        let k = normal_stiffness_for_overlap(1e-3, 1.0, 1e-2)
            .map_err(|e| self.soil_err(origin, "deposit", e))?;
        let mut s = DepositSpec::new(
            nx as f64 * dx,
            ny as f64 * dx,
            d.gradation.clone(),
            d.grains,
            k,
        );
        s.seed = d.seed;
        s.grain_density_kg_m3 = g.density_kg_m3;
        s.hertz = Some(HertzMaterial {
            youngs_modulus_pa: g.youngs_modulus_pa,
            poisson_ratio: g.poisson_ratio,
        });
        s.restitution = g.restitution;
        s.deposition_friction = d.friction;
        s.gravity_m_s2 = gravity;
        s.settling = match d.settling.as_str() {
            "submerged" => Settling::Submerged {
                fluid_density_kg_m3: self.fluid.density_kg_m3,
            },
            "dry" => Settling::Dry,
            other => {
                return Err(IoError::Value {
                    path: origin.to_string(),
                    key: "deposit.settling".into(),
                    value: format!("\"{other}\""),
                    allowed: "\"submerged\", \"dry\"".into(),
                })
            }
        };
        if d.rough_base {
            let sampler = d
                .gradation
                .sampler()
                .map_err(|e| self.soil_err(origin, "deposit.gradation", e))?;
            let (lo, hi) = sampler.diameter_range_m();
            s.base = Base::Rough {
                diameter_m: 0.5 * (lo + hi),
                attempts: 2000,
            };
        }
        s.max_void_ratio = d.max_void_ratio;
        s.min_void_ratio = d.min_void_ratio;
        Ok(s)
    }
}

/// Porosity and coordination a `[deposit]` settles to, interpolated linearly in the deposition
/// friction between the two deposits measured in docs/soil.md (section 1: 600 grains,
/// d = 1 mm +- 10 %, submerged: n = 0.363, Z = 6.27 at friction 0; n = 0.434, Z = 4.70 at 0.5)
/// and constant above 0.5. For `quicksand check`, before the deposit exists; the run measures
/// the prepared deposit instead.
pub fn expected_porosity_and_coordination(deposition_friction: f64) -> (f64, f64) {
    let w = (deposition_friction / 0.5).clamp(0.0, 1.0);
    (0.363 + w * (0.434 - 0.363), 6.27 + w * (4.70 - 6.27))
}

impl Scenario {
    /// The deposit a shaking run starts from: measured from `grains.file` (read relative to
    /// `base_dir`), or, for a `[deposit]` still to be prepared, estimated from its gradation
    /// and deposition friction (mean grain volume, [`expected_porosity_and_coordination`]).
    pub fn expected_deposit_stats(
        &self,
        origin: &str,
        base_dir: &Path,
        dx_m: f64,
    ) -> Result<quicksand_soil::deposit::DepositStats, IoError> {
        let [nx, ny, _] = self.domain.cells;
        let (lx, ly) = (nx as f64 * dx_m, ny as f64 * dx_m);
        let err = |e: quicksand_soil::SoilError| self.soil_err(origin, "deposit", e);
        let Some(d) = &self.deposit else {
            let records = self.grain_records(base_dir)?;
            return deposit_from_records(&records, lx, ly)
                .stats(None)
                .map_err(err);
        };
        let sampler = d.gradation.sampler().map_err(err)?;
        let mut rng = quicksand_dem::rng::SplitMix64::new(d.seed);
        let diam = sampler.sample_diameters_m(d.grains.max(1), &mut rng);
        let volume: f64 = diam
            .iter()
            .map(|d| std::f64::consts::PI / 6.0 * d * d * d)
            .sum();
        let d50 =
            quicksand_soil::gradation::mass_percentile_diameter_m(&diam, 50.0).unwrap_or(diam[0]);
        let (n, z) = expected_porosity_and_coordination(d.friction);
        let (lo, hi) = sampler.diameter_range_m();
        let base = if d.rough_base { 0.5 * (lo + hi) } else { 0.0 };
        let surface = base + volume / (lx * ly * (1.0 - n));
        Ok(quicksand_soil::deposit::DepositStats {
            free_grains: d.grains,
            fixed_grains: 0,
            median_diameter_m: d50,
            d50_m: d50,
            base_level_m: base,
            surface_height_m: surface,
            top_m: surface + 0.5 * hi,
            bulk_slab_m: (base, surface),
            porosity: n,
            void_ratio: n / (1.0 - n),
            relative_density: None,
            coordination: z,
        })
    }
}

fn glam_len(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// A deposit from grain records (the box is the domain's).
pub fn deposit_from_records(records: &[GrainRecord], length_x_m: f64, length_y_m: f64) -> Deposit {
    let grains: Vec<DepositGrain> = records
        .iter()
        .map(|r| DepositGrain {
            position_m: quicksand_dem::DVec3::from_array(r.position_m),
            radius_m: r.radius_m,
            density_kg_m3: r.density_kg_m3,
            fixed: r.fixed,
            velocity_m_s: quicksand_dem::DVec3::from_array(r.velocity_m_s),
            angular_velocity_rad_s: quicksand_dem::DVec3::from_array(r.angular_velocity_rad_s),
        })
        .collect();
    let base_level_m = grains
        .iter()
        .filter(|g| g.fixed)
        .map(|g| g.position_m.z + g.radius_m)
        .fold(0.0, f64::max);
    Deposit {
        length_x_m,
        length_y_m,
        base_level_m,
        grains,
    }
}
