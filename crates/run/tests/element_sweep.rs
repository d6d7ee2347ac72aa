//! A sweep of two tiny constant-volume cyclic simple shear tests (the element test of
//! `[element_test]`) end to end: both run folders with the element test's files,
//! `sweep_results.csv` with the cycles to liquefaction, the CSR-N_L fit when both liquefy at
//! distinct N_L, and a sweep stopped during an element test resumed as a whole: the finished
//! run skipped, the stopped one started again from its beginning (it has no checkpoints).

use std::path::Path;

use quicksand_run::sweep::results::{CURVE_PLOT_FILE, RESULTS_FILE, SUMMARY_FILE};
use quicksand_run::sweep::{SweepOutcome, FINISHED_MARK};
use quicksand_run::RunError;
use quicksand_scenario::check::sweep::check_sweep_text;
use quicksand_scenario::cost::ThroughputChoice;

mod common;

/// 300 grains of the default sand in a 6 mm cell, sheared at two large CSRs for at most
/// 6 cycles of 20 records each, until both criteria are reached (at CSR 0.2 the strain one
/// comes first, and would stop the test before r_u reaches 0.95).
const SWEEP: &str = r#"
[sweep.values]
"element_test.csr" = [0.12, 0.2]

[element_test]
kind = "cyclic_simple_shear"
cell_length_m = [6.0e-3, 6.0e-3]
csr = 0.2
sigma_v0_pa = 2000.0
period_s = 0.1
max_cycles = 6.0
samples_per_cycle = 20
stop_after_both = true

[grains]
density_kg_m3 = 2650.0
youngs_modulus_pa = 5.0e7
gravity_m_s2 = [0.0, 0.0, -490.3325]

[deposit]
grains = 300
gradation = { kind = "uniform", min_diameter_m = 0.9e-3, max_diameter_m = 1.1e-3 }
"#;

const FOLDERS: [&str; 2] = ["run_000_csr=0.12", "run_001_csr=0.2"];

/// Runs `SWEEP` into `out` (`common::sweep`), after checking that both runs are element tests;
/// `stop` is raised once run `stop_in.0` has done `stop_in.1` records.
fn sweep(
    out: &Path,
    resume: bool,
    stop_in: Option<(usize, u64)>,
) -> (Result<SweepOutcome, RunError>, Vec<String>) {
    let report = check_sweep_text(SWEEP, "sweep.toml", ThroughputChoice::Skip);
    assert!(report.runnable(), "{:?}", report.problems);
    assert_eq!(report.element_test_runs, 2);
    common::sweep(SWEEP, out, resume, stop_in)
}

/// The rows of a CSV file without quoted fields, by column name.
fn rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text
        .lines()
        .map(|l| l.split(',').map(String::from).collect());
    let header: Vec<String> = lines.next().unwrap();
    (header, lines.collect())
}

#[test]
fn a_sweep_of_two_element_tests_writes_their_folders_and_the_csr_n_fit() {
    let dir = tempfile::tempdir().unwrap();
    let (r, said) = sweep(dir.path(), false, None);
    let outcome = r.unwrap();
    assert_eq!(said, ["started 0", "finished 0", "started 1", "finished 1"]);
    for f in FOLDERS {
        for name in ["scenario.toml", "element_test.csv", "summary.json"] {
            assert!(dir.path().join(f).join(name).is_file(), "{f}/{name}");
        }
    }
    let (header, rows) = rows(&dir.path().join(RESULTS_FILE));
    assert_eq!(rows.len(), 2);
    let col = |name: &str| {
        header
            .iter()
            .position(|c| c == name)
            .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
    };
    assert_eq!(&header[..3], ["index", "folder", "element_test.csr"]);
    let csr = col("csr");
    let csrs: Vec<f64> = rows.iter().map(|r| r[csr].parse().unwrap()).collect();
    assert_eq!(csrs, [0.12, 0.2]);
    // A few hundred grains of the loose default sand liquefy within the budget at both CSRs,
    // by both criteria (an empty cell is a criterion not reached).
    let cycles = |name: &str| -> Vec<f64> {
        let c = col(name);
        rows.iter()
            .map(|r| r[c].parse().unwrap_or(f64::NAN))
            .collect()
    };
    let n = cycles("n_cycles_liquefaction_ru");
    let n_strain = cycles("n_cycles_liquefaction_strain");
    for x in n.iter().chain(&n_strain) {
        assert!(x.is_finite() && *x > 0.0 && *x <= 6.0, "{n:?} {n_strain:?}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join(SUMMARY_FILE)).unwrap())
            .unwrap();
    assert_eq!(summary["runs"], 2);
    assert_eq!(summary["csr_column"], "csr");
    let ru = summary["curves"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["criterion"] == "r_u")
        .expect("an r_u curve");
    if n[0] != n[1] {
        // Two points at two CSRs: the power law through them.
        let fit = &ru["fit"];
        let (a, b) = (fit["a"].as_f64().unwrap(), fit["b"].as_f64().unwrap());
        assert_eq!(fit["points"], 2);
        for (c, nl) in csrs.iter().zip(&n) {
            assert!((a * nl.powf(-b) / c - 1.0).abs() < 1e-6, "{a} {b} {c} {nl}");
        }
        assert!(dir.path().join(CURVE_PLOT_FILE).is_file());
        assert!(outcome.files.iter().any(|f| f == CURVE_PLOT_FILE));
    } else {
        assert!(ru["fit"].is_null());
    }
}

#[test]
fn a_sweep_stopped_in_an_element_test_starts_that_run_again_on_resume() {
    let dir = tempfile::tempdir().unwrap();
    let (r, said) = sweep(dir.path(), false, Some((1, 3)));
    let e = r.unwrap_err();
    assert!(matches!(e, RunError::SweepStopped { .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains(FOLDERS[1]) && msg.contains(&format!("--resume {}", dir.path().display())),
        "{msg}"
    );
    assert_eq!(said, ["started 0", "finished 0", "started 1"]);
    // The stopped run is not marked finished: its records so far stay, its summary does not.
    let stopped = dir.path().join(FOLDERS[1]);
    assert!(stopped.join("element_test.csv").is_file());
    assert!(!stopped.join(FINISHED_MARK).exists());
    assert!(!dir.path().join(RESULTS_FILE).exists());
    let (r, said) = sweep(dir.path(), true, None);
    let outcome = r.unwrap();
    assert_eq!(said, ["skipped 0", "started 1", "finished 1"]);
    assert_eq!((outcome.runs, outcome.skipped), (2, 1));
    assert!(stopped.join(FINISHED_MARK).is_file());
    let (_, rows) = rows(&dir.path().join(RESULTS_FILE));
    assert_eq!(rows.len(), 2);
}
