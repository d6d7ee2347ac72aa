//! The element-test document: `[element_test]` with the grain material of `[grains]` and the
//! preparation of `[deposit]`. A scenario with an `[element_test]` section is a DEM-only
//! laboratory test of the prepared sand (no `[run]`, `[domain]` or `[fluid]`); its model is
//! built in [`crate::assemble::element_test`], its rules are in `check/rules/element_test.rs`.
//!
//! Plain data.

use serde::{Deserialize, Serialize};

use crate::sections::grains::GrainsSection;
use crate::sections::soil::DepositSection;

/// A whole element-test scenario.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElementTestScenario {
    /// The test.
    pub element_test: ElementTestSection,
    /// Grain material and contact law (its gravity acts during the deposition only).
    pub grains: GrainsSection,
    /// How the specimen's grains are prepared.
    pub deposit: DepositSection,
}

/// `[element_test]`: which test, and its settings.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ElementTestSection {
    /// Cyclic simple shear under stress control (`quicksand_soil::element_test`).
    CyclicSimpleShear(CyclicSimpleShearSection),
}

/// The keys of `kind = "cyclic_simple_shear"`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CyclicSimpleShearSection {
    /// `"constant_volume"` (Dyvik et al. 1987, DEM only) or `"undrained"` (the resolved pore
    /// fluid in a closed box, the total vertical stress held). Default `"constant_volume"`.
    #[serde(default = "default_drainage")]
    pub drainage: String,
    /// Lateral size of the periodic cell [L_x, L_y] (m), each > 0.
    pub cell_length_m: [f64; 2],
    /// Cyclic stress ratio tau_cyc / sigma'_v0 (-), in (0, 1).
    pub csr: f64,
    /// Vertical effective consolidation stress sigma'_v0 (Pa), > 0.
    pub sigma_v0_pa: f64,
    /// Loading period (s), > 0.
    pub period_s: f64,
    /// Most cycles, > 0.
    pub max_cycles: f64,
    /// r_u of initial liquefaction (-), in (0, 1]. Default 0.95.
    #[serde(default = "default_ru_limit")]
    pub pore_pressure_ratio_limit: f64,
    /// Double-amplitude shear strain of liquefaction (-), in (0, 0.5]. Default 0.075.
    #[serde(default = "default_strain_limit")]
    pub double_amplitude_strain_limit: f64,
    /// Shear until both criteria are reached, not the first. Default false.
    #[serde(default)]
    pub stop_after_both: bool,
    /// Records per cycle, even and >= 8. Default 100.
    #[serde(default = "default_samples")]
    pub samples_per_cycle: usize,
    /// Vertical strain rate of the consolidation servo at a stress error equal to the target
    /// (1/s), > 0. Default 2.
    #[serde(default = "default_rate")]
    pub consolidation_strain_rate_per_s: f64,
    /// Relative tolerance of the consolidation stress (-), in (0, 0.2]. Default 0.005.
    #[serde(default = "default_stress_tolerance")]
    pub stress_tolerance: f64,
    /// Thickness of each glued boundary layer in median diameters (-), in [0.5, 3]. Default 1.
    #[serde(default = "default_one")]
    pub platen_layer_d50: f64,
    /// Servo time constant in shear-wave transit times of the specimen (-), in [1, 100].
    /// Default 2.
    #[serde(default = "default_servo")]
    pub servo_wave_times: f64,
    /// Cundall local damping while shearing (-), in [0, 1). Default 0.1.
    #[serde(default = "default_damping")]
    pub local_damping: f64,
    /// Undrained: the lattice sound speed c_s (m/s), > 0; K_f = rho_f c_s^2. Default 80.
    #[serde(default = "default_sound_speed")]
    pub fluid_sound_speed_m_s: f64,
    /// Undrained: the fluid's kinematic viscosity (m^2/s), > 0. Default 1.44e-3.
    #[serde(default = "default_viscosity")]
    pub fluid_kinematic_viscosity_m2_s: f64,
    /// Undrained: the fluid's density (kg/m^3), > 0. Default 1,000.
    #[serde(default = "default_fluid_density")]
    pub fluid_density_kg_m3: f64,
    /// Undrained: lattice cells per median grain diameter (-), in [3, 20]. Default 5.
    #[serde(default = "default_cells_per_d50")]
    pub fluid_cells_per_d50: f64,
}

fn default_drainage() -> String {
    "constant_volume".into()
}
fn default_ru_limit() -> f64 {
    0.95
}
fn default_strain_limit() -> f64 {
    0.075
}
fn default_samples() -> usize {
    100
}
fn default_rate() -> f64 {
    2.0
}
fn default_stress_tolerance() -> f64 {
    0.005
}
fn default_one() -> f64 {
    1.0
}
fn default_servo() -> f64 {
    2.0
}
fn default_damping() -> f64 {
    0.1
}
fn default_sound_speed() -> f64 {
    quicksand_soil::element_test::UndrainedFluid::default().sound_speed_m_s
}
fn default_viscosity() -> f64 {
    quicksand_soil::element_test::UndrainedFluid::default().kinematic_viscosity_m2_s
}
fn default_fluid_density() -> f64 {
    quicksand_soil::element_test::UndrainedFluid::default().density_kg_m3
}
fn default_cells_per_d50() -> f64 {
    quicksand_soil::element_test::UndrainedFluid::default().cells_per_d50
}

impl ElementTestScenario {
    /// Parses TOML text; `origin` names the file in messages.
    pub fn parse(text: &str, origin: &str) -> Result<Self, crate::ScenarioError> {
        toml::from_str(text).map_err(|source| crate::ScenarioError::Parse {
            path: origin.to_string(),
            source: Box::new(source),
        })
    }
}
