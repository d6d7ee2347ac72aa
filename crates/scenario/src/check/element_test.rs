//! `quicksand check` of an element-test scenario (a document with `[element_test]`): the walk
//! against [`element_test_schema`], then the rules that span keys: the drainage mode, the
//! ranges of the test's spec, the cell against the grain sizes, and the deposition; and the
//! cost estimate (`crate::cost::estimate_element_test_cost`).

use toml_edit::ImDocument;

use super::keys::Walker;
use super::locate::locate;
use super::{CheckReport, Finding, Quantity};
use crate::assemble::element_test::TIME_STEP_FRACTION;
use crate::cost::{estimate_element_test_cost, DepositionPlan, ElementTestLoad, ThroughputChoice};
use crate::schema::element_test_schema;
use crate::sections::element_test::{
    CyclicSimpleShearSection, ElementTestScenario, ElementTestSection,
};

/// The smallest lateral cell over the largest grain diameter (-): the DEM's periodic box
/// needs at least two neighbour cells of 2 r_max + skin, and a cell narrower than about five
/// grains shears as a few columns rather than as a packing.
pub const MIN_CELL_DIAMETERS: f64 = 5.0;

/// Fills `report` for the element-test document `doc`.
pub(super) fn check_element_test(
    doc: &ImDocument<&str>,
    text: &str,
    origin: &str,
    report: &mut CheckReport,
    throughput: ThroughputChoice,
) {
    let mut w = Walker {
        text,
        origin,
        problems: Vec::new(),
        unknown_sections: Vec::new(),
    };
    let schema = element_test_schema();
    w.table(doc.as_table(), &schema, "", None, None);
    for (name, finding) in std::mem::take(&mut w.unknown_sections) {
        w.problems.push(Finding {
            message: format!(
                "an element-test scenario has only [element_test], [grains] and [deposit]; \
                 [{name}] does not belong here"
            ),
            ..finding
        });
    }
    if !w.problems.is_empty() {
        report.problems = w.problems;
        return;
    }
    let scenario = match ElementTestScenario::parse(text, origin) {
        Ok(s) => s,
        Err(e) => {
            report.problems.push(Finding {
                file: origin.to_string(),
                line: None,
                column: None,
                key: String::new(),
                value: None,
                message: e.to_string(),
            });
            return;
        }
    };
    let problem = |key: &str, value: Option<String>, message: String| {
        let (line, column) = locate(doc, text, key);
        Finding {
            file: origin.to_string(),
            line,
            column,
            key: key.to_string(),
            value,
            message,
        }
    };
    let ElementTestSection::CyclicSimpleShear(t) = &scenario.element_test;
    if t.cell_length_m.iter().any(|l| !(*l > 0.0 && l.is_finite())) {
        report.problems.push(problem(
            "element_test.cell_length_m",
            Some(format!("{:?}", t.cell_length_m)),
            "two lengths [L_x, L_y], each finite and > 0".into(),
        ));
    }
    if let Err(e) = scenario.cyclic_simple_shear_spec(origin) {
        let message = match &e {
            crate::ScenarioError::Model { source, .. } => source.to_string(),
            other => other.to_string(),
        };
        report.problems.push(problem("element_test", None, message));
    }
    if let Some(g) = &scenario.grains.file {
        report.problems.push(problem(
            "grains.file",
            Some(format!("\"{g}\"")),
            "an element test prepares its grains from [deposit]; remove grains.file".into(),
        ));
    }
    match scenario.deposit.gradation.sampler() {
        Ok(s) => {
            let (_, d_max) = s.diameter_range_m();
            let least = t.cell_length_m[0].min(t.cell_length_m[1]);
            if least < MIN_CELL_DIAMETERS * d_max {
                report.problems.push(problem(
                    "element_test.cell_length_m",
                    Some(format!("{:?}", t.cell_length_m)),
                    format!(
                        "the cell must be at least {MIN_CELL_DIAMETERS} largest grain diameters \
                         wide ({:.3e} m)",
                        MIN_CELL_DIAMETERS * d_max
                    ),
                ));
            }
        }
        Err(e) => report
            .problems
            .push(problem("deposit.gradation", None, format!("{e}"))),
    }
    let mut plan = None;
    if report.problems.is_empty() {
        match scenario.deposit_spec(origin) {
            Ok(spec) => plan = DepositionPlan::of(&spec),
            Err(e) => report
                .problems
                .push(problem("deposit", None, e.to_string())),
        }
    }
    if let (true, Some(plan)) = (report.problems.is_empty(), plan) {
        let load = element_test_load(&scenario, &plan);
        report.quantities = vec![
            Quantity {
                name: "cyclic shear stress amplitude tau_cyc".into(),
                si: Some(t.csr * t.sigma_v0_pa),
                si_unit: "Pa",
                lattice: None,
                lattice_unit: "",
            },
            Quantity {
                name: "cell plan area".into(),
                si: Some(t.cell_length_m[0] * t.cell_length_m[1]),
                si_unit: "m^2",
                lattice: None,
                lattice_unit: "",
            },
            Quantity {
                name: "grains (the rough base's included)".into(),
                si: Some(load.grains),
                si_unit: "-",
                lattice: None,
                lattice_unit: "",
            },
            Quantity {
                name: "DEM time step of the test".into(),
                si: Some(load.time_step_s),
                si_unit: "s",
                lattice: None,
                lattice_unit: "",
            },
            Quantity {
                name: "DEM steps per loading cycle".into(),
                si: Some((t.period_s / load.time_step_s).round()),
                si_unit: "-",
                lattice: None,
                lattice_unit: "",
            },
        ];
        if t.drainage == "undrained" {
            let g = &scenario.grains;
            let moduli = (
                g.youngs_modulus_pa / (2.0 * (1.0 + g.poisson_ratio)),
                g.poisson_ratio.max(0.0),
            );
            undrained_quantities(t, &plan, moduli, report, &problem);
        }
        let mut cost = estimate_element_test_cost(&load, throughput);
        if t.drainage == "undrained" {
            let updates = report
                .quantities
                .iter()
                .find(|q| {
                    q.name
                        .starts_with("undrained: lattice cell updates per cycle")
                })
                .and_then(|q| q.si)
                .unwrap_or(f64::NAN);
            cost.notes.push(format!(
                "undrained: the DEM only; the lattice adds about {updates:.3e} cell updates per \
                 cycle, some minutes of one core per cycle (docs/soil.md, \"The undrained test \
                 with the resolved fluid\")"
            ));
        }
        report.cost = Some(cost);
        report.element_test = Some(scenario);
    }
}

/// Porosity of the check's estimate of the constrained modulus (-): the loose deposits of the
/// examples (0.425-0.44).
pub const UNDRAINED_CHECK_POROSITY: f64 = 0.44;
/// Coordination number of the check's estimate of the constrained modulus (-): about that of a
/// loose frictional packing at a few kPa.
pub const UNDRAINED_CHECK_COORDINATION: f64 = 5.0;

/// The undrained test's quantities: the fluid's bulk modulus, an estimate of the specimen's
/// constrained modulus M, K_f / (n M) and Skempton's B = 1 / (1 + n M / K_f), the lattice and
/// its steps. M is Walton's (1987) effective-medium estimate in the smooth limit,
/// K + 4/5 K, at the mean stress (1 + 2 K0) sigma'_v0 / 3 with K0 = 0.5, porosity
/// [`UNDRAINED_CHECK_POROSITY`] and coordination [`UNDRAINED_CHECK_COORDINATION`]: DEM packings
/// follow the affine bulk modulus and fall well below the affine (rough) shear modulus (Makse
/// et al. 1999), and on the default sand at 2 kPa it gives 0.62 MPa against the 0.57 MPa the
/// run's vertical probe measures. B below 0.95 is a warning (the run measures M and reports
/// B in `summary.json`); a smallest grain under two cells of radius is a problem.
fn undrained_quantities(
    t: &CyclicSimpleShearSection,
    plan: &DepositionPlan,
    grain_moduli: (f64, f64),
    report: &mut CheckReport,
    problem: &dyn Fn(&str, Option<String>, String) -> Finding,
) {
    let k_f = t.fluid_density_kg_m3 * t.fluid_sound_speed_m_s.powi(2);
    let d = &plan.diameters_m;
    let d_min = d.iter().copied().fold(f64::INFINITY, f64::min);
    let d50 = {
        let mut s = d.clone();
        s.sort_by(f64::total_cmp);
        s.get(s.len() / 2).copied().unwrap_or(f64::NAN)
    };
    let volume: f64 = d
        .iter()
        .map(|d| std::f64::consts::PI / 6.0 * d.powi(3))
        .sum();
    let area = t.cell_length_m[0] * t.cell_length_m[1];
    let height = volume / (1.0 - UNDRAINED_CHECK_POROSITY) / area;
    let nx = (t.cell_length_m[0] / d50 * t.fluid_cells_per_d50)
        .round()
        .max(1.0);
    let dx = t.cell_length_m[0] / nx;
    let ny = (t.cell_length_m[1] / dx).round();
    let nz = (height / dx).ceil() + 1.0;
    let dt = dx / (3f64.sqrt() * t.fluid_sound_speed_m_s);
    let mean_stress = (1.0 + 2.0 * 0.5) / 3.0 * t.sigma_v0_pa;
    let (g_s, nu) = grain_moduli;
    let modulus = quicksand_soil::effective_medium::walton_moduli(
        UNDRAINED_CHECK_COORDINATION,
        UNDRAINED_CHECK_POROSITY,
        g_s,
        nu,
        mean_stress,
    )
    .ok()
    .map(|m| m.smooth_constrained_modulus_pa());
    let ratio = modulus.map(|m| k_f / (UNDRAINED_CHECK_POROSITY * m));
    let b = ratio.map(|r| 1.0 / (1.0 + 1.0 / r));
    let q = |name: &str, si: Option<f64>, si_unit: &'static str| Quantity {
        name: name.into(),
        si,
        si_unit,
        lattice: None,
        lattice_unit: "",
    };
    report.quantities.extend([
        q(
            "undrained: fluid bulk modulus K_f = rho_f c_s^2",
            Some(k_f),
            "Pa",
        ),
        q(
            "undrained: constrained modulus M, estimate (Walton smooth limit)",
            modulus,
            "Pa",
        ),
        q("undrained: K_f / (n M), estimate", ratio, "-"),
        q(
            "undrained: Skempton's B = 1 / (1 + n M / K_f), estimate",
            b,
            "-",
        ),
        q("undrained: lattice spacing", Some(dx), "m"),
        q(
            "undrained: lattice cells, estimate",
            Some(nx * ny * nz),
            "-",
        ),
        q(
            "undrained: lattice time step dx / (sqrt(3) c_s)",
            Some(dt),
            "s",
        ),
        q(
            "undrained: lattice steps per loading cycle",
            Some((t.period_s / dt).round()),
            "-",
        ),
        q(
            "undrained: lattice cell updates per cycle, estimate",
            Some(nx * ny * nz * t.period_s / dt),
            "-",
        ),
        q(
            "undrained: loading period / acoustic transit time H / c_s",
            Some(t.period_s * t.fluid_sound_speed_m_s / height),
            "-",
        ),
    ]);
    if let Some(b) = b.filter(|&b| b < quicksand_soil::element_test::MIN_SKEMPTON_B) {
        report.warnings.push(problem(
            "element_test.fluid_sound_speed_m_s",
            Some(format!("{}", t.fluid_sound_speed_m_s)),
            format!(
                "Skempton's B is estimated at {b:.3} (K_f / (n M) = {:.1}), below the 0.95 of a \
                 saturated laboratory specimen: raise the sound speed to about {:.0} m/s",
                ratio.unwrap_or(f64::NAN),
                t.fluid_sound_speed_m_s * (19.0 / ratio.unwrap_or(f64::NAN)).sqrt().max(1.0)
            ),
        ));
    }
    if 0.5 * d_min / dx < 2.0 {
        report.problems.push(problem(
            "element_test.fluid_cells_per_d50",
            Some(format!("{}", t.fluid_cells_per_d50)),
            format!(
                "the smallest grain ({d_min:.3e} m) has a radius of {:.2} lattice cells; the \
                 coupling needs at least 2: use at least {:.1} cells per d50",
                0.5 * d_min / dx,
                4.0 * d50 / d_min
            ),
        ));
    }
}

/// The grains and steps of the element test `scenario` whose deposit is `plan`: the DEM
/// steps of the deposition and of the test are fractions of the Rayleigh time of the
/// smallest grain drawn (the grain system's critical step, `quicksand_dem`).
fn element_test_load(scenario: &ElementTestScenario, plan: &DepositionPlan) -> ElementTestLoad {
    let ElementTestSection::CyclicSimpleShear(t) = &scenario.element_test;
    let (material, _) = scenario.material_and_law();
    let d_min = plan
        .diameters_m
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let critical = material.rayleigh_time_s(0.5 * d_min);
    ElementTestLoad {
        grains: plan.grains(),
        deposition_grain_steps: plan.grain_steps(critical),
        time_step_s: TIME_STEP_FRACTION * critical,
        period_s: t.period_s,
        max_cycles: t.max_cycles,
        samples_per_cycle: t.samples_per_cycle,
    }
}
