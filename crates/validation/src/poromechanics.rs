//! The saturated skeleton against poroelasticity (`quicksand_soil::poromechanics`; issue 21,
//! item 1): Skempton's B in undrained one-dimensional loading.
//!
//! The specimen is the default column's deposit (400 grains of 0.9-1.1 mm, deposited
//! submerged with friction 0.5, porosity about 0.44) with its Hertz-Mindlin grains, rebuilt
//! without gravity and consolidated one-dimensionally under a smooth platen to
//! sigma'_v0 = 2 kPa (about the default column's mid-depth stress), saturated with the default
//! column's pore fluid (rho_f = 1,000 kg/m^3, nu = 1.44e-3 m^2/s, c_s = 30 m/s, so
//! K_f = 0.9 MPa; 6 cells per d50).
//!
//! Records of `skempton_b`:
//! - **B** = du / (du + dsigma') of a platen step of strain 1e-4 in the closed box, against
//!   1 / (1 + n M / K_f) with M the drained modulus of the same step on the same grains
//!   without fluid and n the box's fluid fraction; tolerance 5 % (the issue's; laboratory
//!   practice reads B to about 0.01-0.02 at B = 0.95).
//! - **The skeleton's share**: dsigma' of the undrained step against the drained dsigma',
//!   tolerance 5 %: the skeleton strains by the platen's stroke in both, and the pore fluid
//!   loads it only through pressure gradients, which vanish at rest in a closed box.

use quicksand_dem::{ContactLaw, Material};
use quicksand_scenario::{Scenario, DEFAULT_SCENARIO};
use quicksand_soil::deposit::prepare;
use quicksand_soil::element_test::{element_system, CellSpec, Consolidated};
use quicksand_soil::poromechanics::{
    drained_loading, skempton_b, undrained_loading, PlatenStep, PoreFluidSpec,
};

use crate::report::{Case, CaseResult};

/// The poromechanics cases, in the order `quicksand validate --list` prints them.
pub fn cases() -> Vec<Case> {
    vec![Case {
        name: "skempton_b",
        description: "Skempton's B of the saturated default deposit in a closed box under a \
                      platen step, against 1 / (1 + n M / K_f) with the drained M",
        run: skempton_b_case,
        long: false,
    }]
}

/// sigma'_v0 of the consolidated specimen (Pa).
pub const SIGMA_V0_PA: f64 = 2000.0;

/// The default deposit, rebuilt without gravity and consolidated to [`SIGMA_V0_PA`] under a
/// smooth platen.
pub fn consolidated_default(
    grains: usize,
    seed: u64,
) -> Result<Consolidated, Box<dyn std::error::Error>> {
    let scenario = Scenario::parse(DEFAULT_SCENARIO, "default.toml")?;
    let mut spec = scenario.deposit_spec("default.toml")?;
    spec.grain_count = grains;
    spec.seed = seed;
    let g = scenario
        .grains
        .as_ref()
        .ok_or("the default scenario has no [grains]")?;
    let prepared = prepare(&spec)?;
    let stats = prepared.stats;
    let material = Material {
        density_kg_m3: g.density_kg_m3,
        youngs_modulus_pa: g.youngs_modulus_pa,
        poisson_ratio: g.poisson_ratio,
    };
    let law = ContactLaw::hertz_mindlin(g.restitution, g.friction);
    let sys = element_system(&prepared.deposit, material, law, 0.15)?;
    let mut cell = CellSpec::new(SIGMA_V0_PA, 2.0, 0.002);
    cell.stress_tolerance = 0.005;
    Ok(Consolidated::under_platen(
        sys,
        stats.base_level_m,
        stats.d50_m,
        &cell,
    )?)
}

/// The platen step of `skempton_b`: strain 1e-4 over 1 ms (about four transits of the box by
/// the undrained compression wave), 0.5 ms rest, 2 ms hold.
pub const B_STEP: PlatenStep = PlatenStep {
    strain: 1e-4,
    rest_s: 0.5e-3,
    ramp_s: 1.0e-3,
    hold_s: 2.0e-3,
};

fn skempton_b_case() -> Vec<CaseResult> {
    let case = "skempton_b";
    let run = || -> Result<Vec<CaseResult>, Box<dyn std::error::Error>> {
        let cell = consolidated_default(400, 1)?;
        let fluid = PoreFluidSpec::default_column();
        let drained = drained_loading(&cell, &B_STEP)?;
        let undrained = undrained_loading(&cell, &fluid, &B_STEP, 0.0)?;
        let n = undrained.fluid_fraction;
        let m = drained.effective_stress_change_pa * undrained.height_m / undrained.stroke_m;
        let expected = skempton_b(n, m, undrained.bulk_modulus_pa);
        Ok(vec![
            CaseResult::new(
                case,
                &format!(
                    "B (du {:.1} Pa; n {:.3}, M {:.3} MPa, K_f {:.2} MPa)",
                    undrained.pore_pressure_change_pa,
                    n,
                    m / 1e6,
                    undrained.bulk_modulus_pa / 1e6
                ),
                undrained.b,
                expected,
                0.05,
            ),
            CaseResult::new(
                case,
                "skeleton's stress change, undrained vs drained (Pa)",
                undrained.effective_stress_change_pa,
                drained.effective_stress_change_pa,
                0.05,
            ),
        ])
    };
    run().unwrap_or_else(|e| {
        vec![CaseResult::with_error(
            case,
            &format!("failed to run: {e}"),
            f64::NAN,
            0.0,
            f64::INFINITY,
            0.0,
        )]
    })
}
