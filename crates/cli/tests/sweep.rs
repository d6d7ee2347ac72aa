//! Sweeps on the command line: `check` prints each run's cost and the total and refuses a bad
//! swept key with one located message; `run` writes the runs' folders and the combined files,
//! `--resume` skips the finished runs, and errors are one clear line with a non-zero status.

use std::path::Path;
use std::process::{Command, Output};

const SWEEP: &str = r#"
[sweep]
mode = "zip"
[sweep.values]
"domain.y_max.velocity_m_s" = [[0.001, 0.0, 0.0], [0.0005, 0.0, 0.0]]
"run.steps" = [20, 30]

[run]
steps = 20
csv_every_steps = 10
vtk_every_steps = 0

[domain]
cells = [6, 6, 4]
y_min = { kind = "no_slip" }
y_max = { kind = "moving_wall", velocity_m_s = [0.001, 0.0, 0.0] }

[fluid]
density_kg_m3 = 1000.0
kinematic_viscosity_m2_s = 1.0e-6
dx_m = 1.0e-4
tau = 0.8
max_velocity_m_s = 0.001
"#;

fn quicksand(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_quicksand"))
        .env("RUST_BACKTRACE", "1")
        .args(args)
        .output()
        .unwrap()
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn no_panic(err: &str) {
    assert!(
        !err.contains("panicked")
            && !err.contains("stack backtrace")
            && !err.contains("internal error"),
        "{err}"
    );
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn check_prints_each_runs_cost_and_refuses_a_bad_swept_key() {
    let dir = tempfile::tempdir().unwrap();
    let good = write(dir.path(), "sweep.toml", SWEEP);
    let json = dir.path().join("c.json").display().to_string();
    let o = quicksand(&["check", &good, "--no-calibrate", "--json", &json]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.contains("sweep of 2 runs (zip over domain.y_max.velocity_m_s, run.steps)"));
    assert!(
        out.contains("run_000_velocity_m_s=0.001+0.0+0.0_steps=20"),
        "{out}"
    );
    assert!(
        out.contains("run_001_velocity_m_s=0.0005+0.0+0.0_steps=30"),
        "{out}"
    );
    assert!(out.contains("  total "), "{out}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["runs"].as_array().unwrap().len(), 2);
    assert_eq!(v["total_cell_updates"], 144.0 * 50.0);

    let bad = write(
        dir.path(),
        "bad.toml",
        &SWEEP.replace("\"run.steps\"", "\"run.step\""),
    );
    let o = quicksand(&["check", &bad, "--no-calibrate"]);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(out.is_empty(), "{out}");
    no_panic(&err);
    let first = err.lines().next().unwrap();
    assert!(
        first.starts_with(&format!("error: {bad}:6:1: sweep.values.run.step: "))
            && first.contains("did you mean `run.steps`?"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 2, "the problem and the verdict: {err}");

    // A value out of its key's range, in one run: located at the swept key, naming the run.
    let bad = write(
        dir.path(),
        "bad2.toml",
        &SWEEP.replace("[20, 30]", "[20, 0]"),
    );
    let o = quicksand(&["check", &bad, "--no-calibrate"]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(
            ":6:1: run.steps = 0: in run_001_velocity_m_s=0.0005+0.0+0.0_steps=0: must be"
        ),
        "{err}"
    );
}

#[test]
fn run_writes_every_run_and_the_combined_files_and_resume_skips_finished_runs() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = write(dir.path(), "sweep.toml", SWEEP);
    let out = dir.path().join("out");
    let out_s = out.display().to_string();
    let o = quicksand(&["run", &sweep, "--out", &out_s]);
    let (_, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("running the sweep") && err.contains("2 runs (zip"),
        "{err}"
    );
    for f in [
        "sweep.toml",
        "sweep.csv",
        "sweep_results.csv",
        "sweep_summary.json",
        "run.log",
        "run_000_velocity_m_s=0.001+0.0+0.0_steps=20/summary.json",
        "run_001_velocity_m_s=0.0005+0.0+0.0_steps=30/fluid_summary.csv",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let results = std::fs::read_to_string(out.join("sweep_results.csv")).unwrap();
    assert_eq!(results.lines().count(), 3);
    assert!(results
        .lines()
        .nth(2)
        .unwrap()
        .starts_with("1,run_001_velocity_m_s=0.0005+0.0+0.0_steps=30,\"[0.0005, 0.0, 0.0]\",30,"));

    // Resumed: both runs are finished and skipped; the combined files are written again.
    let o = quicksand(&["run", "--resume", &out_s]);
    let (_, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert_eq!(err.matches("finished before, skipped").count(), 2, "{err}");

    // Another sweep is not resumed in this folder, and a new run into it needs --force.
    let other = write(
        dir.path(),
        "other.toml",
        &SWEEP.replace("[20, 30]", "[20, 40]"),
    );
    for args in [
        vec!["run", &other, "--resume", &out_s],
        vec!["run", &other, "--out", &out_s],
    ] {
        let o = quicksand(&args);
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        let errors: Vec<&str> = err.lines().filter(|l| l.starts_with("error: ")).collect();
        assert_eq!(errors.len(), 1, "{err}");
        assert!(
            err.contains("gives other runs") || err.contains("--force"),
            "{err}"
        );
        no_panic(&err);
    }
}

#[test]
fn an_invalid_sweep_is_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let bad = write(
        dir.path(),
        "bad.toml",
        &SWEEP.replace("mode = \"zip\"", "mode = \"zipped\""),
    );
    let out = dir.path().join("out");
    let o = quicksand(&["run", &bad, "--out", &out.display().to_string()]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.starts_with("error: ") && err.contains("sweep.mode"),
        "{err}"
    );
    no_panic(&err);
    assert!(!out.exists());
}

#[test]
fn check_of_an_element_test_sweep_checks_each_run_as_one_and_bounds_its_cost() {
    let example = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/sweep_cyclic_simple_shear.toml")
        .display()
        .to_string();
    let o = quicksand(&["check", &example, "--no-calibrate"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        out.contains("sweep of 6 runs (grid over element_test.csr, deposit.seed)"),
        "{out}"
    );
    assert!(out.contains("run_005_csr=0.15_seed=2"), "{out}");
    assert!(
        out.contains("6 of the runs are element tests") && out.contains("upper bounds"),
        "{out}"
    );
    // Every run's DEM grain-steps (the column before the wall time) are in the total.
    let grain_steps = |l: &str| -> f64 {
        let t: Vec<&str> = l.split_whitespace().collect();
        t[t.len() - 2].parse().unwrap()
    };
    let runs: f64 = out
        .lines()
        .filter(|l| l.trim_start().starts_with("run_"))
        .map(grain_steps)
        .sum();
    let total = out
        .lines()
        .find(|l| l.trim_start().starts_with("total"))
        .map(grain_steps)
        .expect("a total row");
    assert!(runs > 0.0 && (total / runs - 1.0).abs() < 1e-3, "{out}");
    // A key of an ordinary scenario is not a key of an element test: one located line.
    let dir = tempfile::tempdir().unwrap();
    let text_in = std::fs::read_to_string(&example).unwrap().replace(
        "\"deposit.seed\" = [1, 2]",
        "\"shaking.excitation.amplitude_g\" = [0.1]",
    );
    let bad = write(dir.path(), "bad.toml", &text_in);
    let o = quicksand(&["check", &bad, "--no-calibrate"]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    no_panic(&err);
    let first = err.lines().next().unwrap();
    assert!(
        first.contains("sweep.values.shaking.excitation.amplitude_g: ")
            && first.contains("no `shaking` at the top level"),
        "{err}"
    );
}
