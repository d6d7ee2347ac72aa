//! The soil sections of the scenario file: `[deposit]` (prepare the grains before the run),
//! `[shaking]` (base shaking of the saturated column) and `[centrifuge]` (an N-g model whose
//! shaking is given in prototype units), and turning them into the soil crate's types.
//!
//! A shaking run is a coupled run (`[grains]`, `[coupling]`) whose grains come from
//! `[deposit]` (prepared at the start and written as `deposit.csv` into the output folder) or
//! from `grains.file` (a deposit prepared by an earlier run, reused). Its phases are: rest for
//! `shaking.rest_s` after saturation, the excitation, and dissipation for the rest of
//! `run.steps`, or until `shaking.stop_at_dissipated_fraction` of the excess pore pressure has
//! drained.
//!
//! Plain data; the soil crate's types are made from them in [`crate::assemble::soil`].

use quicksand_soil::excitation::SineComponent;
use quicksand_soil::gradation::Gradation;
use serde::{Deserialize, Serialize};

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
    /// End the run once this fraction of the excess pore pressure has dissipated after the
    /// shaking (-, in (0, 1); e.g. 0.9, Terzaghi's U = 90 %), with `run.steps` as the upper
    /// bound: the fraction is 1 - u / u_peak of the filtered depth-mean excess pore pressure
    /// against its peak after the shaking, evaluated at every layer record
    /// (`quicksand_soil::layers::LayerRecorder::dissipation_history`). Default: none, the run
    /// lasts `run.steps`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop_at_dissipated_fraction: Option<f64>,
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
