//! `quicksand check` of a sweep: every run checked as a scenario, problems located at the
//! swept key's line and named by run, bad swept keys refused with the nearest path, and the
//! cost of the whole sweep the sum of its runs'.

use quicksand_scenario::check::check_text;
use quicksand_scenario::check::sweep::{check_sweep_text, SweepReport};
use quicksand_scenario::cost::ThroughputChoice;
use quicksand_scenario::FLUID_EXAMPLE;

fn check(sweep: &str) -> SweepReport {
    check_sweep_text(
        &format!("{FLUID_EXAMPLE}\n{sweep}"),
        "s.toml",
        ThroughputChoice::Skip,
    )
}

/// The 1-based line of the first line of `sweep` containing `needle`, in the checked text.
fn line_of(sweep: &str, needle: &str) -> usize {
    let before = FLUID_EXAMPLE.lines().count() + 1;
    before + 1 + sweep.lines().position(|l| l.contains(needle)).unwrap()
}

#[test]
fn a_valid_sweep_checks_every_run_and_sums_their_cost() {
    let sweep = "[sweep.values]\n\"run.steps\" = [100, 300]\n\"fluid.tau\" = [0.8, 1.0]\n";
    let r = check(sweep);
    assert!(r.runnable(), "{:?}", r.problems);
    // Warnings are merged across runs and name the runs they concern.
    assert!(
        r.warnings.iter().any(|w| w.key == "fluid.max_velocity_m_s"
            && w.message
                .starts_with("in run_001_steps=100_tau=1.0, run_003_steps=300_tau=1.0: Mach")),
        "{:?}",
        r.warnings
    );
    assert_eq!(r.keys, ["run.steps", "fluid.tau"]);
    assert_eq!(r.runs.len(), 4);
    let updates: Vec<f64> = r
        .runs
        .iter()
        .map(|x| x.report.cost.as_ref().unwrap().cell_updates)
        .collect();
    assert_eq!(updates[2], 3.0 * updates[0]);
    assert_eq!(r.total_cell_updates, updates.iter().sum::<f64>());
    // Without a throughput there is no wall time, for the runs or the total.
    assert!(r.total_wall_s.is_none());
    let runs = r.into_runnable().unwrap();
    let last = runs[3].1.scenario().expect("an ordinary scenario");
    assert_eq!(last.run.steps, 300);
    assert_eq!(last.fluid.tau, Some(1.0));
    assert_eq!(runs[3].0.folder, "run_003_steps=300_tau=1.0");
}

#[test]
fn a_bad_value_is_reported_at_its_swept_line_with_its_runs() {
    let sweep = "[sweep.values]\n\"fluid.tau\" = [0.8, 0.5]\n\"run.steps\" = [100, 200]\n";
    let r = check(sweep);
    assert!(!r.runnable());
    assert_eq!(r.problems.len(), 1, "{:?}", r.problems);
    let p = &r.problems[0];
    let text = p.to_string();
    assert_eq!(p.line, Some(line_of(sweep, "fluid.tau")), "{text}");
    assert_eq!(p.key, "fluid.tau");
    assert_eq!(p.value.as_deref(), Some("0.5"));
    assert!(
        text.contains("in run_002_tau=0.5_steps=100, run_003_tau=0.5_steps=200: must be > 0.5"),
        "{text}"
    );
    // A problem of the document itself, in every run, is reported once at its own line and
    // names no run.
    let base = FLUID_EXAMPLE.replace("density_kg_m3 = 1000.0", "density_kg_m3 = -1.0");
    let r = check_sweep_text(
        &format!("{base}\n{sweep}"),
        "s.toml",
        ThroughputChoice::Skip,
    );
    let density: Vec<_> = r
        .problems
        .iter()
        .filter(|p| p.key == "fluid.density_kg_m3")
        .collect();
    assert_eq!(density.len(), 1, "{:?}", r.problems);
    let line = base
        .lines()
        .position(|l| l.contains("density_kg_m3 = -1.0"))
        .unwrap()
        + 1;
    assert_eq!(density[0].line, Some(line));
    assert!(!density[0].message.starts_with("in run_"), "{}", density[0]);
}

#[test]
fn bad_swept_keys_are_refused_with_the_nearest_path() {
    let sweep = "[sweep.values]\n\"fluid.kinematic_viscosity\" = [1e-6]\nseed = [1, 2]\n\
                 \"domain.x_min.excess_pressure\" = [1.0]\n\"fluid.tau.x\" = [1]\n";
    let r = check(sweep);
    assert!(!r.runnable() && r.runs.is_empty());
    let text: Vec<String> = r.problems.iter().map(|p| p.to_string()).collect();
    assert_eq!(text.len(), 4, "{text:?}");
    let l = line_of(sweep, "kinematic_viscosity\"");
    assert!(
        text[0].starts_with(&format!(
            "s.toml:{l}:1: sweep.values.fluid.kinematic_viscosity:"
        )) && text[0].contains("did you mean `fluid.kinematic_viscosity_m2_s`?"),
        "{text:?}"
    );
    assert!(text[1].contains("did you mean `deposit.seed`?"), "{text:?}");
    assert!(
        text[2].contains("did you mean `domain.x_min.excess_pressure_pa`?"),
        "{text:?}"
    );
    assert!(
        text[3].contains("`fluid.tau` is a key of its own"),
        "{text:?}"
    );
}

#[test]
fn a_sweep_is_not_checked_as_one_scenario_and_a_scenario_not_as_a_sweep() {
    let text = format!("{FLUID_EXAMPLE}\n[sweep.values]\n\"fluid.tau\" = [0.8]\n");
    let r = check_text(&text, "s.toml", ThroughputChoice::Skip);
    assert!(!r.runnable());
    assert!(
        r.problems[0].key == "sweep" && r.problems[0].message.contains("check_sweep_text"),
        "{:?}",
        r.problems
    );
    let r = check_sweep_text(FLUID_EXAMPLE, "s.toml", ThroughputChoice::Skip);
    assert!(!r.runnable() && r.problems[0].message.contains("no [sweep] section"));
}

#[test]
fn too_large_a_grid_is_refused() {
    let list = format!(
        "[{}]",
        (1..=101)
            .map(|i| i.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let sweep =
        format!("[sweep.values]\n\"run.steps\" = {list}\n\"run.csv_every_steps\" = {list}\n");
    let r = check(&sweep);
    assert!(
        r.problems.iter().any(|p| p.message.contains("10201 runs")),
        "{:?}",
        r.problems
    );
}

/// The element-test example, read from the repository.
fn element_test_example() -> String {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/cyclic_simple_shear.toml"
    );
    std::fs::read_to_string(path).expect("examples/cyclic_simple_shear.toml")
}

#[test]
fn an_element_test_sweep_checks_every_run_as_an_element_test() {
    let text = format!(
        "{}\n[sweep.values]\n\"element_test.csr\" = [0.12, 0.2]\n\"deposit.seed\" = [1, 2]\n",
        element_test_example()
    );
    let r = check_sweep_text(&text, "s.toml", ThroughputChoice::Skip);
    assert!(r.runnable(), "{:?}", r.problems);
    assert_eq!(r.keys, ["element_test.csr", "deposit.seed"]);
    assert_eq!(r.runs.len(), 4);
    assert_eq!(r.element_test_runs, 4);
    // Each run has its element-test cost, and the total is their sum (no wall time without a
    // throughput).
    assert!(r.total_wall_s.is_none());
    let sum: f64 = r
        .runs
        .iter()
        .map(|x| x.report.cost.as_ref().expect("a cost").grain_steps)
        .sum();
    assert!(sum > 0.0 && r.total_grain_steps == sum, "{sum}");
    let runs = r.into_runnable().unwrap();
    let last = runs[3].1.element_test().expect("an element test");
    let quicksand_scenario::sections::element_test::ElementTestSection::CyclicSimpleShear(t) =
        &last.element_test;
    assert_eq!(t.csr, 0.2);
    assert_eq!(last.deposit.seed, 2);
    assert_eq!(runs[3].0.folder, "run_003_csr=0.2_seed=2");
}

#[test]
fn an_element_test_sweep_refuses_keys_of_ordinary_scenarios_and_bad_values() {
    let text = format!(
        "{}\n[sweep.values]\n\"shaking.motion.amplitude_g\" = [0.1]\n",
        element_test_example()
    );
    let r = check_sweep_text(&text, "s.toml", ThroughputChoice::Skip);
    assert!(!r.runnable());
    assert!(
        r.problems
            .iter()
            .any(|p| p.key == "sweep.values.shaking.motion.amplitude_g"
                && p.message.contains("no `shaking` at the top level")),
        "{:?}",
        r.problems
    );
    let text = format!(
        "{}\n[sweep.values]\n\"element_test.csr\" = [0.12, -0.1]\n",
        element_test_example()
    );
    let r = check_sweep_text(&text, "s.toml", ThroughputChoice::Skip);
    assert!(!r.runnable());
    assert!(
        r.problems
            .iter()
            .any(|p| p.key == "element_test.csr" && p.message.starts_with("in run_001_csr=-0.1")),
        "{:?}",
        r.problems
    );
}
