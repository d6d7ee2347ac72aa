//! The saturated skeleton against poroelasticity (`quicksand_soil::poromechanics`; issue 21,
//! item 1): Skempton's B in undrained one-dimensional loading, and Terzaghi's one-dimensional
//! consolidation with c_v from a permeameter on the same grains.
//!
//! The specimen is the default column's deposit (400 grains of 0.9-1.1 mm, deposited
//! submerged with friction 0.5, porosity about 0.44; on its rough base for `skempton_b`, on a
//! smooth wall for the consolidation) with its Hertz-Mindlin grains, rebuilt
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
//!   loads it only through pressure gradients, which vanish at rest in a closed box. (On the
//!   smooth-wall deposit the drained step's stress change came out 36 % below the undrained
//!   one and B 5 % off; not explained yet, docs/validation.md.)
//!
//! Records of `terzaghi_consolidation` (long, about 80 s; the pore fluid ten times less viscous
//! than the default column's, so that the specimen consolidates in a tenth of the time:
//! permeability and Terzaghi's solution do not depend on the viscosity once c_v is formed with
//! it). The theory is Terzaghi's step solution superposed over the load history the platen's
//! servo applied (it reaches the surcharge within about a millisecond, T_v = 0.03):
//! - **t_50**: the time at which the average degree of consolidation U = 1 - mean(u) / u_0
//!   (u the layer mean excess pore pressure, u_0 = B dsigma Biot's initial value) reaches 0.5,
//!   against T_50 H^2 / c_v with c_v = k / (mu (1/M + n/K_f)): k from the permeameter
//!   (`darcy_permeability`) on the same grains, M the drained modulus of the same surcharge
//!   without fluid (`drained_surcharge`), n the lattice's fluid fraction below the platen;
//!   tolerance 15 % (the issue's; laboratory c_v from log-time and root-time fits differ by
//!   about as much, Craig's Soil Mechanics 8th ed. section 7.7);
//! - **isochrones** at T_v = 0.05, 0.2 and 0.5: the largest |u - Terzaghi| / u_0 over the
//!   layers, absolute tolerance 0.1 (the issue's).
//!
//! A known failure (docs/validation.md): the specimen drains about 1.5 times faster than the
//! c_v built from the permeameter and the drained modulus predicts. Measured (docs/soil.md,
//! section 9), the specimen's permeability is not uniform. The loose layer under the platen
//! has 6-8 times the bulk k, and the grains without contacts float in the consolidation (the
//! permeameter fixes them). Biot's equation with the free-grain permeameter's k(z) reproduces
//! the layers within 0.065 of u_0; Terzaghi's uniform series cannot.

use quicksand_dem::{ContactLaw, Material};
use quicksand_scenario::{Scenario, DEFAULT_SCENARIO};
use quicksand_soil::deposit::{prepare, Base};
use quicksand_soil::element_test::{element_system, CellSpec, Consolidated};
use quicksand_soil::poromechanics::{
    consolidation_coefficient_m2_s, consolidation_test, darcy_permeability, drained_loading,
    drained_surcharge, skempton_b, terzaghi_degree, terzaghi_superposed, terzaghi_superposed_mean,
    undrained_loading, Consolidation, ConsolidationSpec, DarcySpec, PlatenStep, PoreFluidSpec,
};

use crate::report::{Case, CaseResult};

/// The poromechanics cases, in the order `quicksand validate --list` prints them.
pub fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "skempton_b",
            description: "Skempton's B of the saturated default deposit in a closed box under a \
                          platen step, against 1 / (1 + n M / K_f) with the drained M",
            run: skempton_b_case,
            long: false,
        },
        Case {
            name: "terzaghi_consolidation",
            description: "step surcharge on the saturated default deposit, drained top: t_50 \
                          and isochrones against Terzaghi with c_v from a permeameter and the \
                          drained M (pore fluid 10x less viscous)",
            run: terzaghi_quick,
            long: true,
        },
    ]
}

/// sigma'_v0 of the consolidated specimen (Pa).
pub const SIGMA_V0_PA: f64 = 2000.0;

/// The default deposit (on its rough base, or on a smooth wall with `smooth_base`), rebuilt
/// without gravity and consolidated to [`SIGMA_V0_PA`] under a smooth platen.
pub fn consolidated_default(
    grains: usize,
    seed: u64,
    smooth_base: bool,
) -> Result<Consolidated, Box<dyn std::error::Error>> {
    let scenario = Scenario::parse(DEFAULT_SCENARIO, "default.toml")?;
    let mut spec = scenario.deposit_spec("default.toml")?;
    spec.grain_count = grains;
    spec.seed = seed;
    // A smooth base for the consolidation: the specimen's impervious bottom is then the
    // lattice wall at z = 0 and every grain above it is free, so the drainage length is the
    // platen's height (a rough base's fixed grains would store pore fluid without straining).
    if smooth_base {
        spec.base = Base::Wall;
    }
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
        let cell = consolidated_default(400, 1, false)?;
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

/// The surcharge of the consolidation cases (Pa): a quarter of sigma'_v0, a virgin loading
/// step whose strain (about 1e-3) keeps the platen's stroke below a tenth of a cell.
pub const SURCHARGE_PA: f64 = 500.0;

fn terzaghi_quick() -> Vec<CaseResult> {
    let mut fluid = PoreFluidSpec::default_column();
    fluid.kinematic_viscosity_m2_s /= 10.0;
    terzaghi_case("terzaghi_consolidation", &fluid)
}

/// What the consolidation case measured (for the docs and the records).
#[derive(Debug, Clone)]
pub struct TerzaghiResult {
    /// Permeability from the permeameter (m^2).
    pub permeability_m2: f64,
    /// Drained secant modulus of the surcharge (Pa).
    pub constrained_modulus_pa: f64,
    /// Fluid fraction below the platen (-).
    pub porosity: f64,
    /// c_v (m^2/s).
    pub cv_m2_s: f64,
    /// Drainage length (m).
    pub height_m: f64,
    /// Biot's initial excess pressure B dsigma (Pa).
    pub u0_pa: f64,
    /// The platen stress before loading (Pa).
    pub reference_stress_pa: f64,
    /// The test.
    pub test: Consolidation,
}

/// Runs the permeameter, the drained surcharge and the consolidation test on the default
/// deposit with `fluid`.
pub fn terzaghi_run(fluid: &PoreFluidSpec) -> Result<TerzaghiResult, Box<dyn std::error::Error>> {
    let cell = consolidated_default(400, 1, true)?;
    let darcy = darcy_permeability(
        &cell,
        fluid,
        &DarcySpec {
            excess_pressure_pa: 20.0,
            water_cells: 6,
            layers: 16,
            steady_tolerance: 1e-4,
            check_interval_s: 2e-4,
            max_time_s: 0.05,
        },
    )?;
    let k_f = fluid.bulk_modulus_pa();
    // The drained modulus: a servo of time constant 1 ms set with the oedometer's order of M
    // (0.4 MPa), held for 20 time constants.
    let (settlement, reached) = drained_surcharge(&cell, SURCHARGE_PA, 1e-3, 0.4e6, 20e-3)?;
    let h = cell.platen_z_m;
    let m = reached * h / settlement;
    // The run lasts past T_v = 0.6 with c_v estimated at n = 0.5 (the comparison uses the
    // lattice's own fluid fraction, which the test reports).
    let cv_estimate = consolidation_coefficient_m2_s(
        darcy.permeability_m2,
        fluid.dynamic_viscosity_pa_s(),
        m,
        0.5,
        k_f,
    );
    let test = consolidation_test(
        &cell,
        fluid,
        &ConsolidationSpec {
            surcharge_pa: SURCHARGE_PA,
            rest_s: 0.5e-3,
            duration_s: 0.6 * h * h / cv_estimate,
            servo_time_s: 0.5e-3,
            servo_modulus_pa: 2.0 * m,
            record_every_s: 0.005 * h * h / cv_estimate,
            layers: 8,
            water_cells: 6,
        },
    )?;
    let porosity = test.fluid_fraction;
    let cv_m2_s = consolidation_coefficient_m2_s(
        darcy.permeability_m2,
        fluid.dynamic_viscosity_pa_s(),
        m,
        porosity,
        k_f,
    );
    Ok(TerzaghiResult {
        permeability_m2: darcy.permeability_m2,
        constrained_modulus_pa: m,
        porosity,
        cv_m2_s,
        height_m: test.height_m,
        u0_pa: skempton_b(porosity, m, k_f) * SURCHARGE_PA,
        reference_stress_pa: test.reference_stress_pa,
        test,
    })
}

/// Linear interpolation of the records' layer pressures at time `t` (s).
fn profile_at(test: &Consolidation, t: f64) -> Option<Vec<f64>> {
    let r = &test.records;
    let j = r.iter().position(|x| x.time_s >= t)?;
    if j == 0 {
        return Some(r[0].pore_pressure_pa.clone());
    }
    let (a, b) = (&r[j - 1], &r[j]);
    let w = (t - a.time_s) / (b.time_s - a.time_s);
    Some(
        a.pore_pressure_pa
            .iter()
            .zip(&b.pore_pressure_pa)
            .map(|(p, q)| p + w * (q - p))
            .collect(),
    )
}

fn terzaghi_case(case: &str, fluid: &PoreFluidSpec) -> Vec<CaseResult> {
    let run = || -> Result<Vec<CaseResult>, Box<dyn std::error::Error>> {
        let r = terzaghi_run(fluid)?;
        let h = r.height_m;
        let t_v = |t: f64| t * r.cv_m2_s / (h * h);
        let b = r.u0_pa / SURCHARGE_PA;
        // The load history the servo applied, as steps at the records' mid-times.
        let recs = &r.test.records;
        let mut steps = Vec::with_capacity(recs.len());
        let (mut last_t, mut last_load) = (0.0, 0.0);
        for rec in recs {
            let load = rec.platen_stress_pa - r.reference_stress_pa;
            steps.push((t_v(0.5 * (last_t + rec.time_s)), load - last_load));
            (last_t, last_load) = (rec.time_s, load);
        }
        let measured_degree = |rec: &quicksand_soil::poromechanics::ConsolidationRecord| {
            let n = rec.pore_pressure_pa.len() as f64;
            1.0 - rec.pore_pressure_pa.iter().sum::<f64>() / n / r.u0_pa
        };
        let theory_degree = |t: f64| 1.0 - terzaghi_superposed_mean(&steps, b, t_v(t)) / r.u0_pa;
        let crossing = |u: &dyn Fn(usize) -> f64| -> Option<f64> {
            // The last upward crossing: the first milliseconds ring with the loading wave.
            let k = (1..recs.len())
                .rev()
                .find(|&k| u(k - 1) < 0.5 && u(k) >= 0.5)?;
            let (ua, ub) = (u(k - 1), u(k));
            let (ta, tb) = (recs[k - 1].time_s, recs[k].time_s);
            Some(ta + (0.5 - ua) / (ub - ua) * (tb - ta))
        };
        let t50 = crossing(&|k| measured_degree(&recs[k])).ok_or("U never reached 0.5")?;
        let t50_theory =
            crossing(&|k| theory_degree(recs[k].time_s)).ok_or("Terzaghi's U never reached 0.5")?;
        let mut out = vec![CaseResult::new(
            case,
            &format!(
                "t_50 (s; k {:.3e} m^2, M {:.3} MPa, n {:.3}, c_v {:.3e} m^2/s, H {:.2} mm)",
                r.permeability_m2,
                r.constrained_modulus_pa / 1e6,
                r.porosity,
                r.cv_m2_s,
                h * 1e3
            ),
            t50,
            t50_theory,
            0.15,
        )];
        for tv in [0.05, 0.2, 0.5] {
            let t = tv * h * h / r.cv_m2_s;
            let p = profile_at(&r.test, t).ok_or("the run ended too early")?;
            let mut worst = 0.0f64;
            for (z, u) in r.test.layer_mid_m.iter().zip(&p) {
                let theory = terzaghi_superposed(&steps, b, (h - z) / h, tv);
                worst = worst.max((u - theory).abs() / r.u0_pa);
            }
            out.push(CaseResult::with_error(
                case,
                &format!(
                    "isochrone at T_v = {tv}: largest |u - Terzaghi| / u_0 (U {:.3})",
                    terzaghi_degree(tv)
                ),
                worst,
                0.0,
                worst,
                0.1,
            ));
        }
        Ok(out)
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
