//! `quicksand check` of element-test scenarios: the example is runnable and assembles into the
//! soil crate's spec; the undrained mode reports Skempton's B; out-of-range values, foreign sections and unknown
//! keys are refused with located messages.

use quicksand_scenario::check::check_text;
use quicksand_scenario::cost::ThroughputChoice;

const EXAMPLE: &str = include_str!("../../../examples/cyclic_simple_shear.toml");

fn problems(text: &str) -> Vec<String> {
    check_text(text, "t.toml", ThroughputChoice::Skip)
        .problems
        .iter()
        .map(|p| p.to_string())
        .collect()
}

#[test]
fn the_example_assembles_into_the_test_spec() {
    let r = check_text(EXAMPLE, "t.toml", ThroughputChoice::Skip);
    assert!(r.runnable(), "{:?}", r.problems);
    let et = r.element_test.expect("an element-test scenario");
    let spec = et.cyclic_simple_shear_spec("t.toml").unwrap();
    assert_eq!(spec.csr, 0.12);
    assert_eq!(spec.cell.sigma_v0_pa, 2000.0);
    assert_eq!(spec.pore_pressure_ratio_limit, 0.95);
    assert!(spec.stop_after_both);
    let deposit = et.deposit_spec("t.toml").unwrap();
    assert_eq!(deposit.grain_count, 1000);
    assert_eq!(deposit.length_x_m, 8.0e-3);
    assert!(r.scenario.is_none());
}

/// The example's cost: no lattice, the grains with their rough base, and the shearing of
/// `max_cycles` cycles on top of the preparation and the consolidation, so that twenty cycles
/// more cost twenty cycles' grain-steps more.
#[test]
fn the_example_has_an_element_test_cost_bounded_by_its_cycles() {
    let r = check_text(EXAMPLE, "t.toml", ThroughputChoice::Skip);
    let c = r.cost.expect("a cost estimate");
    let e = c.element_test.expect("the element test's parts");
    assert_eq!((c.steps, c.cell_updates), (0, 0.0));
    assert!(c.wall_s.is_none(), "no throughput asked for");
    // 1,000 grains and a rough base of about 0.7 L^2 / d^2 = 44 grains.
    assert_eq!(e.grains, 1044.0);
    assert_eq!(e.max_cycles, 30.0);
    let steps_per_cycle = e.grain_steps_per_cycle / e.grains;
    assert!(
        (steps_per_cycle * e.time_step_s / 0.15 - 1.0).abs() < 1e-12,
        "{e:?}"
    );
    let longer = EXAMPLE.replace("max_cycles = 30.0", "max_cycles = 50.0");
    let d = check_text(&longer, "t.toml", ThroughputChoice::Skip)
        .cost
        .expect("a cost estimate");
    let extra = d.grain_steps - c.grain_steps;
    assert!(
        (extra / (20.0 * e.grain_steps_per_cycle) - 1.0).abs() < 1e-9,
        "{extra}"
    );
}

/// The undrained mode assembles with its fluid and `check` reports Skempton's B: above 0.95 at
/// the default sound speed, a warning below it, and a problem where the lattice would not
/// resolve the smallest grain.
#[test]
fn the_undrained_mode_reports_skempton_b_and_refuses_an_unresolved_grain() {
    let text = EXAMPLE.replace("drainage = \"constant_volume\"", "drainage = \"undrained\"");
    let r = check_text(&text, "t.toml", ThroughputChoice::Skip);
    assert!(r.runnable(), "{:?}", r.problems);
    let spec = r
        .element_test
        .as_ref()
        .unwrap()
        .cyclic_simple_shear_spec("t.toml")
        .unwrap();
    assert_eq!(
        spec.drainage,
        quicksand_soil::element_test::Drainage::Undrained
    );
    let b = |r: &quicksand_scenario::check::CheckReport| {
        r.quantities
            .iter()
            .find(|q| q.name.contains("Skempton's B"))
            .and_then(|q| q.si)
            .expect("B among the quantities")
    };
    let stiff = b(&r);
    assert!((0.95..1.0).contains(&stiff), "{stiff}");
    assert!(r
        .warnings
        .iter()
        .all(|w| !w.to_string().contains("Skempton")));
    let soft = text.replace("[grains]", "fluid_sound_speed_m_s = 30.0\n\n[grains]");
    let r = check_text(&soft, "t.toml", ThroughputChoice::Skip);
    assert!(r.runnable(), "{:?}", r.problems);
    assert!(b(&r) < stiff);
    assert!(
        r.warnings
            .iter()
            .any(|w| w.to_string().contains("Skempton")),
        "{:?}",
        r.warnings
    );
    let coarse = text.replace("[grains]", "fluid_cells_per_d50 = 3.0\n\n[grains]");
    let p = problems(&coarse);
    assert!(p.iter().any(|m| m.contains("fluid_cells_per_d50")), "{p:?}");
}

#[test]
fn bad_values_foreign_sections_and_unknown_keys_are_refused() {
    let p = problems(&EXAMPLE.replace("csr = 0.12", "csr = 1.5"));
    assert!(p.iter().any(|m| m.contains("`csr`")), "{p:?}");
    let p = problems(&EXAMPLE.replace("csr = 0.12", "csr = -0.1"));
    assert!(p.iter().any(|m| m.contains("element_test.csr")), "{p:?}");
    let p = problems(&EXAMPLE.replace("samples_per_cycle = 100", "samples_per_cycle = 101"));
    assert!(p.iter().any(|m| m.contains("samples_per_cycle")), "{p:?}");
    let p = problems(&EXAMPLE.replace(
        "cell_length_m = [8.0e-3, 8.0e-3]",
        "cell_length_m = [3.0e-3, 8.0e-3]",
    ));
    assert!(
        p.iter().any(|m| m.contains("largest grain diameters")),
        "{p:?}"
    );
    let p = problems(&format!("{EXAMPLE}\n[fluid]\ndensity_kg_m3 = 1000.0\n"));
    assert!(p.iter().any(|m| m.contains("[fluid]")), "{p:?}");
    let p = problems(&EXAMPLE.replace("max_cycles = 30.0", "max_cycle = 30.0"));
    assert!(p.iter().any(|m| m.contains("max_cycles")), "{p:?}");
}
