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
use crate::sections::element_test::{ElementTestScenario, ElementTestSection};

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
    if t.drainage == "undrained_fluid" {
        report.problems.push(problem(
            "element_test.drainage",
            Some("\"undrained_fluid\"".into()),
            "the undrained test with the resolved pore fluid is not built yet (issue 22); use \
             \"constant_volume\", its DEM-only equivalent (Dyvik et al. 1987)"
                .into(),
        ));
    }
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
        report.cost = Some(estimate_element_test_cost(&load, throughput));
        report.element_test = Some(scenario);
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
