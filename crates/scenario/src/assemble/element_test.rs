//! The soil crate's element-test types made from an [`ElementTestScenario`]: the deposit the
//! specimen is prepared from, the grain material and contact law of the test, and the test's
//! spec.

use quicksand_dem::{ContactLaw, Material};
use quicksand_soil::deposit::DepositSpec;
use quicksand_soil::element_test::{CellSpec, CyclicSimpleShearSpec, Drainage, UndrainedFluid};

use super::soil::deposit_spec;
use crate::sections::element_test::{ElementTestScenario, ElementTestSection};
use crate::ScenarioError;

/// Density of the pore fluid of a submerged deposition in an element test (kg/m^3): water.
pub const ELEMENT_TEST_FLUID_DENSITY_KG_M3: f64 = 1000.0;

/// DEM time step of the test over the critical step (-): the deposition's default.
pub const TIME_STEP_FRACTION: f64 = 0.15;

/// Check interval of the consolidation and of the settled states (s), over the loading
/// period: fine enough to stop the servo close to its target.
const CHECK_INTERVAL_PERIODS: f64 = 0.02;

impl ElementTestScenario {
    /// The deposit preparation spec: `[deposit]` with `[grains]`' material and gravity in the
    /// cell of `element_test.cell_length_m`, submerged in water when `deposit.settling` says.
    pub fn deposit_spec(&self, origin: &str) -> Result<DepositSpec, ScenarioError> {
        let ElementTestSection::CyclicSimpleShear(t) = &self.element_test;
        deposit_spec(
            &self.deposit,
            &self.grains,
            t.cell_length_m,
            ELEMENT_TEST_FLUID_DENSITY_KG_M3,
            origin,
        )
    }

    /// The grain material and the contact law of the test: Hertz-Mindlin with `[grains]`'
    /// restitution and friction (the deposition's friction only prepares the packing).
    pub fn material_and_law(&self) -> (Material, ContactLaw) {
        let g = &self.grains;
        (
            Material {
                density_kg_m3: g.density_kg_m3,
                youngs_modulus_pa: g.youngs_modulus_pa,
                poisson_ratio: g.poisson_ratio,
            },
            ContactLaw::hertz_mindlin(g.restitution, g.friction),
        )
    }

    /// The cyclic simple shear spec, its ranges checked.
    pub fn cyclic_simple_shear_spec(
        &self,
        origin: &str,
    ) -> Result<CyclicSimpleShearSpec, ScenarioError> {
        let ElementTestSection::CyclicSimpleShear(t) = &self.element_test;
        let mut cell = CellSpec::new(
            t.sigma_v0_pa,
            t.consolidation_strain_rate_per_s,
            CHECK_INTERVAL_PERIODS * t.period_s,
        );
        cell.stress_tolerance = t.stress_tolerance;
        cell.platen_layer_d50 = t.platen_layer_d50;
        let mut s = CyclicSimpleShearSpec::new(cell, t.csr, t.period_s, t.max_cycles);
        s.pore_pressure_ratio_limit = t.pore_pressure_ratio_limit;
        s.double_amplitude_strain_limit = t.double_amplitude_strain_limit;
        s.stop_after_both = t.stop_after_both;
        s.samples_per_cycle = t.samples_per_cycle;
        s.servo_wave_times = t.servo_wave_times;
        s.local_damping = t.local_damping;
        s.drainage = match t.drainage.as_str() {
            "constant_volume" => Drainage::ConstantVolume,
            "undrained" => Drainage::Undrained,
            other => {
                return Err(ScenarioError::Scenario {
                    path: origin.to_string(),
                    message: format!(
                        "element_test.drainage = \"{other}\": use \"constant_volume\" or \
                         \"undrained\""
                    ),
                })
            }
        };
        s.fluid = UndrainedFluid {
            density_kg_m3: t.fluid_density_kg_m3,
            kinematic_viscosity_m2_s: t.fluid_kinematic_viscosity_m2_s,
            sound_speed_m_s: t.fluid_sound_speed_m_s,
            cells_per_d50: t.fluid_cells_per_d50,
        };
        s.validate()
            .map_err(ScenarioError::model(origin, "element_test: "))?;
        Ok(s)
    }
}
