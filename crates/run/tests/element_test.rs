//! An element-test scenario run end to end: the files it writes, the summary keys a sweep
//! reads, and the refused resume.

use quicksand_run::element_test::run_element_test;
use quicksand_run::{RunControl, RunError};
use quicksand_scenario::check::check_text;
use quicksand_scenario::cost::ThroughputChoice;

const SCENARIO: &str = r#"
[element_test]
kind = "cyclic_simple_shear"
cell_length_m = [6.0e-3, 6.0e-3]
csr = 0.25
sigma_v0_pa = 2000.0
period_s = 0.1
max_cycles = 3.0
samples_per_cycle = 20

[grains]
density_kg_m3 = 2650.0
youngs_modulus_pa = 5.0e7
gravity_m_s2 = [0.0, 0.0, -490.3325]

[deposit]
grains = 300
gradation = { kind = "uniform", min_diameter_m = 0.9e-3, max_diameter_m = 1.1e-3 }
"#;

#[test]
fn an_element_test_writes_its_files_and_refuses_to_resume() {
    let r = check_text(SCENARIO, "css.toml", ThroughputChoice::Skip);
    assert!(r.runnable(), "{:?}", r.problems);
    let et = r.element_test.unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut calls = 0;
    let mut progress = |_: u64, _: u64| calls += 1;
    let report = run_element_test(
        &et,
        "css.toml",
        dir.path(),
        &mut progress,
        RunControl::default(),
    )
    .unwrap();
    assert!(calls > 0);
    for f in [
        "scenario.toml",
        "deposit.csv",
        "element_test.csv",
        "summary.json",
        "stress_path.png",
        "shear_stress_strain.png",
        "pore_pressure_ratio.png",
    ] {
        assert!(dir.path().join(f).is_file(), "{f} missing");
        assert!(report.files.iter().any(|p| p.to_str() == Some(f)), "{f}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    for key in [
        "csr",
        "sigma_v0_pa",
        "porosity",
        "n_cycles_liquefaction_ru",
        "n_cycles_liquefaction_strain",
    ] {
        assert!(json.get(key).is_some(), "summary.json lacks {key}");
    }
    assert_eq!(json["csr"], 0.25);
    let csv = std::fs::read_to_string(dir.path().join("element_test.csv")).unwrap();
    assert!(csv.starts_with("time_s,cycles,target_shear_stress_pa,shear_stress_pa,"));
    assert_eq!(csv.lines().count(), report.records + 1);
    let again = run_element_test(
        &et,
        "css.toml",
        dir.path(),
        &mut |_, _| {},
        RunControl {
            resume: true,
            ..RunControl::default()
        },
    );
    assert!(matches!(again, Err(RunError::NotResumable { .. })));
}
