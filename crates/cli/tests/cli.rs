//! The command line as a user meets it: outputs, JSON keys, and clean errors.

use std::process::Command;

fn quicksand() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_quicksand"));
    c.env("RUST_BACKTRACE", "1");
    c
}

const SMALL: &str = r#"
[run]
steps = 40
csv_every_steps = 10
vtk_every_steps = 20

[domain]
cells = [8, 6, 4]
y_min = { kind = "no_slip" }
y_max = { kind = "moving_wall", velocity_m_s = [0.001, 0.0, 0.0] }

[fluid]
density_kg_m3 = 1000.0
kinematic_viscosity_m2_s = 1.0e-6
dx_m = 1.0e-4
tau = 0.8
max_velocity_m_s = 0.001
body_force_n_m3 = [1.0, 0.0, 0.0]

[[obstacle]]
shape = "box"
min_m = [0.0, 0.0, 0.0]
max_m = [1.0e-4, 1.0e-4, 1.0e-4]
"#;

#[test]
fn run_writes_every_promised_file() {
    let dir = tempfile::tempdir().unwrap();
    let sc = dir.path().join("s.toml");
    std::fs::write(&sc, SMALL).unwrap();
    let out = dir.path().join("out");
    let o = quicksand()
        .args(["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("sound speed c_s") && err.contains("Mach number"),
        "{err}"
    );
    for f in [
        "scenario.toml",
        "derived.json",
        "fluid_summary.csv",
        "fluid_000020.vti",
        "fluid_000040.vti",
        "fluid.pvd",
        "summary.json",
        "run.log",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let csv = std::fs::read_to_string(out.join("fluid_summary.csv")).unwrap();
    assert!(csv.starts_with("step,time_s,superficial_velocity_x_m_s"));
    assert_eq!(csv.lines().count(), 1 + 5);
    // A second run into the same folder is refused without --force.
    let o = quicksand()
        .args(["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
}

#[test]
fn bad_scenarios_give_one_clear_error_and_no_panic() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (SMALL.replace("tau = 0.8", "tau = 0.5"), "fluid.tau"),
        (SMALL.replace("dx_m", "dx_mm"), "dx_mm"),
        (SMALL.replace("tau = 0.8", "tau = \"fast\""), "tau"),
        (
            SMALL.replace("max_velocity_m_s = 0.001", "max_velocity_m_s = 5.0"),
            "Mach number",
        ),
    ];
    for (k, (text, needle)) in cases.iter().enumerate() {
        let sc = dir.path().join(format!("bad{k}.toml"));
        std::fs::write(&sc, text).unwrap();
        let out = dir.path().join(format!("out{k}"));
        let o = quicksand()
            .args(["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "case {k} should fail");
        assert!(err.starts_with("error: "), "{err}");
        assert!(err.contains(needle), "case {k}: {err}");
        assert!(
            !err.contains("panicked") && !err.contains("stack backtrace"),
            "{err}"
        );
        assert!(!out.exists(), "nothing is written for an invalid scenario");
    }
    let o = quicksand()
        .args(["run", "/no/such/file.toml"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("/no/such/file.toml"),
        "{err}"
    );
}

#[test]
fn validate_json_has_the_documented_keys() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("v.json");
    let o = quicksand()
        .args(["validate", "couette_trt", "--json", json.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success());
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let rec = &v.as_array().unwrap()[0];
    for k in [
        "case",
        "quantity",
        "value",
        "reference",
        "rel_error",
        "tolerance",
        "passed",
    ] {
        assert!(rec.get(k).is_some(), "missing key {k}");
    }
    let list = quicksand().args(["validate", "--list"]).output().unwrap();
    assert!(String::from_utf8_lossy(&list.stdout).contains("poiseuille_trt"));
    let bad = quicksand()
        .args(["validate", "no_such_case"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
}

#[test]
fn bench_lbm_json_has_the_documented_keys() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("b.json");
    let o = quicksand()
        .args([
            "bench",
            "lbm",
            "--n",
            "16",
            "--steps",
            "2",
            "--reps",
            "1",
            "--threads",
            "1",
            "--json",
            json.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["kind"], "lbm");
    assert_eq!(v["lattice"], "D3Q15");
    assert_eq!(v["precision"], "f64");
    assert_eq!(v["threads"], 1);
    assert_eq!(v["cells"], 4096);
    assert!(v["steps"].as_u64().unwrap() >= 2);
    assert!(v["mlups"].as_f64().unwrap() > 0.0);
}

fn write(dir: &std::path::Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn no_panic(err: &str) {
    assert!(
        !err.contains("panicked")
            && !err.contains("stack backtrace")
            && !err.contains("internal error"),
        "{err}"
    );
}

#[test]
fn check_exit_status_is_0_runnable_1_strict_warnings_2_invalid() {
    let dir = tempfile::tempdir().unwrap();
    let good = write(dir.path(), "good.toml", SMALL);
    let o = quicksand()
        .args(["check", "--no-calibrate", good.to_str().unwrap()])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for row in [
        "lattice spacing dx",
        "time step dt",
        "relaxation time tau",
        "sound speed c_s",
        "fluid bulk modulus",
        "Mach number",
        "cells",
        "peak memory",
        "cell updates",
    ] {
        assert!(out.contains(row), "missing {row}: {out}");
    }
    // Pressure faces of equal pressure and no force: nothing drives the flow, a warning.
    let still = SMALL
        .replace("body_force_n_m3 = [1.0, 0.0, 0.0]", "")
        .replace(
            "{ kind = \"moving_wall\", velocity_m_s = [0.001, 0.0, 0.0] }",
            "{ kind = \"no_slip\" }",
        );
    let warn = write(dir.path(), "warn.toml", &still);
    let args = |strict: bool| {
        let mut a = vec!["check", "--no-calibrate", warn.to_str().unwrap()];
        if strict {
            a.push("--strict");
        }
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let o = quicksand().args(args(false)).output().unwrap();
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stderr).contains("warning: "));
    let o = quicksand().args(args(true)).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    let bad = SMALL
        .replace("tau = 0.8", "tau = 0.4")
        .replace("density_kg_m3", "density_kg_m");
    let badp = write(dir.path(), "bad.toml", &bad);
    let json = dir.path().join("report.json");
    let o = quicksand()
        .args([
            "check",
            badp.to_str().unwrap(),
            "--json",
            json.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    no_panic(&err);
    assert!(
        err.contains("fluid.tau = 0.4") && err.contains("> 0.5"),
        "{err}"
    );
    assert!(err.contains("did you mean `fluid.density_kg_m3`"), "{err}");
    assert!(err.contains("bad.toml:"), "{err}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(v["problems"].as_array().unwrap().len() >= 3, "{v}");
    for k in ["file", "line", "column", "key", "value", "message"] {
        assert!(v["problems"][0].get(k).is_some(), "missing {k}");
    }
}

#[test]
fn check_estimates_wall_time_from_a_cached_bench_or_a_calibration() {
    let dir = tempfile::tempdir().unwrap();
    let good = write(dir.path(), "good.toml", SMALL);
    let cache = dir.path().join("bench.json");
    // No cache: a calibration of about a second.
    let o = quicksand()
        .env("QUICKSAND_BENCH_JSON", &cache)
        .args(["check", good.to_str().unwrap()])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success());
    assert!(
        out.contains("calibrated here") && out.contains("expected wall time"),
        "{out}"
    );
    // `bench lbm --save` writes the cache that check then uses.
    let o = quicksand()
        .env("QUICKSAND_BENCH_JSON", &cache)
        .args([
            "bench", "lbm", "--n", "16", "--steps", "2", "--reps", "1", "--save",
        ])
        .output()
        .unwrap();
    assert!(o.status.success() && cache.is_file());
    let o = quicksand()
        .env("QUICKSAND_BENCH_JSON", &cache)
        .args(["check", good.to_str().unwrap()])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("cached `quicksand bench lbm` result"), "{out}");
}

#[test]
fn every_kind_of_bad_input_is_an_error_on_stderr_never_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let cases: Vec<(String, &str)> = vec![
        (SMALL.replace("dx_m", "dx_mm"), "did you mean `fluid.dx_m`"),
        (
            SMALL.replace("tau = 0.8", "tau = \"fast\""),
            "expected number",
        ),
        (SMALL.replace("steps = 40", "steps = -4"), "run.steps = -4"),
        (
            SMALL.replace("density_kg_m3 = 1000.0", "density_kg_m3 = -1.0"),
            "fluid.density_kg_m3 = -1.0",
        ),
        (SMALL.replace("[run]", "[runn]"), "did you mean `run`"),
        (
            SMALL.replace("shape = \"box\"", "shape = \"cube\""),
            "obstacle[0].shape",
        ),
        (
            SMALL.replace("cells = [8, 6, 4]", "cells = [8, 6]"),
            "array of 3 integers",
        ),
        (SMALL.replace("[fluid]", "[fluid"), "not valid TOML"),
        (String::from("\u{0}\u{1}garbage = = ["), "not valid TOML"),
        (
            SMALL.replace("cells = [8, 6, 4]", "cells = [100000, 100000, 100000]"),
            "2^32 cells",
        ),
    ];
    for (k, (text, needle)) in cases.iter().enumerate() {
        let sc = write(dir.path(), &format!("bad{k}.toml"), text);
        let out = dir.path().join(format!("out{k}"));
        for cmd in ["check", "run"] {
            let mut c = quicksand();
            c.args([cmd, sc.to_str().unwrap()]);
            if cmd == "run" {
                c.args(["--out", out.to_str().unwrap()]);
            } else {
                c.arg("--no-calibrate");
            }
            let o = c.output().unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "case {k} {cmd}: {err}");
            assert!(err.starts_with("error: "), "case {k} {cmd}: {err}");
            assert!(err.contains(needle), "case {k} {cmd}: {err}");
            no_panic(&err);
            assert!(
                !out.exists(),
                "case {k}: nothing is written for an invalid scenario"
            );
        }
    }
    for args in [
        vec!["check", "/no/such/file.toml"],
        vec!["run", "/no/such/file.toml"],
        vec!["check", dir.path().to_str().unwrap()],
    ] {
        let o = quicksand().args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.starts_with("error: cannot read scenario"), "{err}");
        no_panic(&err);
    }
    // An output path that is a file, with --force.
    let good = write(dir.path(), "good.toml", SMALL);
    let file = write(dir.path(), "a_file", "");
    let o = quicksand()
        .args([
            "run",
            good.to_str().unwrap(),
            "--out",
            file.to_str().unwrap(),
            "--force",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("not a folder"), "{err}");
    no_panic(&err);
}

#[test]
fn run_logs_to_run_log_and_quiet_and_verbose_work() {
    let dir = tempfile::tempdir().unwrap();
    let sc = write(dir.path(), "s.toml", SMALL);
    let out = dir.path().join("out");
    // Not a terminal: plain progress lines (every call with --progress-every-s 0).
    let o = quicksand()
        .args([
            "run",
            sc.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--progress-every-s",
            "0",
            "-v",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("step 20/40") || err.contains("step 10/40") || err.contains("/40 ("),
        "{err}"
    );
    assert!(err.contains("debug: "), "-v shows debug lines: {err}");
    let log = std::fs::read_to_string(out.join("run.log")).unwrap();
    assert!(
        log.contains("running") && log.contains("done: 40 steps"),
        "{log}"
    );
    assert!(log.contains("sound speed c_s"), "{log}");
    let quiet = dir.path().join("quiet");
    let o = quicksand()
        .args([
            "run",
            sc.to_str().unwrap(),
            "--out",
            quiet.to_str().unwrap(),
            "--quiet",
        ])
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let log = std::fs::read_to_string(quiet.join("run.log")).unwrap();
    assert!(
        log.contains("done: 40 steps"),
        "the log file is complete under --quiet: {log}"
    );
}

/// Long enough (about 2 s) that a signal sent once the first checkpoint exists arrives
/// well before the end.
const LONG: &str = r#"
[run]
steps = 60000
csv_every_steps = 1000
checkpoint_every_steps = 2000

[domain]
cells = [8, 6, 4]
y_min = { kind = "no_slip" }
y_max = { kind = "moving_wall", velocity_m_s = [0.001, 0.0, 0.0] }

[fluid]
density_kg_m3 = 1000.0
kinematic_viscosity_m2_s = 1.0e-6
dx_m = 1.0e-4
tau = 0.8
max_velocity_m_s = 0.001
body_force_n_m3 = [1.0, 0.0, 0.0]
"#;

/// Every file of a run folder but the log, with the timings of summary.json blanked.
fn run_files(dir: &std::path::Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().into_string().unwrap();
        let mut bytes = std::fs::read(e.path()).unwrap();
        if name == "summary.json" {
            let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
            v["wall_s"] = 0.into();
            v["mlups"] = 0.into();
            bytes = serde_json::to_vec(&v).unwrap();
        }
        if name != "run.log" {
            out.insert(name, bytes);
        }
    }
    out
}

#[test]
fn a_signalled_run_stops_with_a_checkpoint_and_resumes_to_identical_files() {
    let dir = tempfile::tempdir().unwrap();
    let sc = write(dir.path(), "long.toml", LONG);
    let straight = dir.path().join("straight");
    let o = quicksand()
        .args([
            "run",
            sc.to_str().unwrap(),
            "--out",
            straight.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for (signal, name) in [(libc::SIGINT, "int"), (libc::SIGTERM, "term")] {
        let out = dir.path().join(name);
        let child = quicksand()
            .args(["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()])
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let t0 = std::time::Instant::now();
        while !out.join("checkpoint.qsc").exists() && t0.elapsed().as_secs() < 60 {
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        // SAFETY: kill has no memory-safety preconditions; the pid is our own child's.
        assert_eq!(unsafe { libc::kill(child.id() as i32, signal) }, 0);
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(130), "{name}: {err}");
        assert!(err.contains("--resume"), "{err}");
        let o = quicksand()
            .args(["-q", "run", "--resume", out.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(
            run_files(&out) == run_files(&straight),
            "{name}: files differ"
        );
        let log = std::fs::read_to_string(out.join("run.log")).unwrap();
        assert!(
            log.contains("interrupted") && log.contains("resuming"),
            "{log}"
        );
    }
    // Resuming a folder that is not a run.
    let o = quicksand()
        .args([
            "run",
            "--resume",
            dir.path().join("nothing").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!o.status.success());
    no_panic(&String::from_utf8_lossy(&o.stderr));
}

#[test]
fn check_of_the_default_shows_whether_it_can_liquefy() {
    let dir = tempfile::tempdir().unwrap();
    let o = quicksand()
        .env("QUICKSAND_BENCH_JSON", dir.path().join("none.json"))
        .args(["check"])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{out}");
    for row in [
        "K_f / (n M)",
        "skeleton constrained modulus M",
        "drainage time / loading period",
        "acoustic period of the column",
        "DEM",
        "centrifuge g-level N",
        "prototype thickness N H",
    ] {
        assert!(out.contains(row), "missing {row}: {out}");
    }
}

const CHUTE: &str = "LAMMPS data file

2 atoms

2 atom types

0 40 xlo xhi
0 20 ylo yhi
0 10 zlo zhi

Atoms

1 2 1 1 10.0 10.0 0.5 0 0 0
2 1 1 1 10.0 10.0 1.55 0 0 0
";

#[test]
fn bench_dem_runs_the_lammps_chute_from_its_data_file_and_refuses_bad_ones() {
    let dir = tempfile::tempdir().unwrap();
    let data = write(dir.path(), "data.chute", CHUTE);
    let json = dir.path().join("b.json");
    let o = quicksand()
        .args([
            "bench",
            "dem",
            "--threads",
            "1",
            "--steps",
            "20",
            "--lammps-chute",
        ])
        .arg(&data)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["kind"], "dem");
    assert_eq!(v["case"], "lammps_chute");
    assert_eq!(v["particles"], 2);
    assert_eq!(v["steps"], 20);
    assert_eq!(v["contacts_per_particle"], 0.0);
    assert_eq!(v["list_entries_per_particle"], 0.5);

    let bad = write(dir.path(), "bad.chute", &CHUTE.replace("Atoms", "Bonds"));
    let o = quicksand()
        .args(["bench", "dem", "--lammps-chute"])
        .arg(&bad)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("bad.chute") && err.contains("line 11"),
        "{err}"
    );
    assert!(!err.contains("stack backtrace"), "{err}");

    let o = quicksand()
        .args(["bench", "dem", "--law", "hertz-mindlin", "--lammps-chute"])
        .arg(&data)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--law must be linear"));
}

#[test]
fn bench_coupled_writes_its_rates_and_where_the_coupled_time_went() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("c.json");
    let o = quicksand()
        .args(["bench", "coupled", "--particles", "100", "--steps", "4"])
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("MLUPS coupled") && out.contains("% fluid steps"),
        "{out}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["kind"], "coupled");
    assert_eq!(v["particles"], 100);
    assert_eq!(v["steps"], 4);
    let f = |k: &str| v[k].as_f64().unwrap();
    assert!((f("ratio") - f("mlups") / f("fluid_only_mlups")).abs() < 1e-12);
    // The parts cover the timed coupled steps (not the warm-up step before them): together at
    // most the timed run's wall time, and most of it.
    let cells: f64 = (0..3).map(|a| v["cells"][a].as_f64().unwrap()).product();
    let coupled_s = cells * f("steps") / (f("mlups") * 1e6);
    let parts = &v["coupled_parts_s"];
    let part = |k: &str| parts[k].as_f64().unwrap();
    let sum = part("fluid_s") + part("coupling_s") + part("grains_s");
    assert!(["fluid_s", "coupling_s", "grains_s"]
        .iter()
        .all(|k| part(k) > 0.0));
    assert!(
        sum <= coupled_s * (1.0 + 1e-9) && sum > 0.5 * coupled_s,
        "parts {sum} s of a {coupled_s} s run"
    );
}

#[test]
fn bench_coupled_column_times_the_shaken_default_column_against_the_empty_box() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("c.json");
    let o = quicksand()
        .args([
            "bench",
            "coupled",
            "--case",
            "column",
            "--steps",
            "4",
            "--box-cells",
            "16",
        ])
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("coupled column") && out.contains("empty 16^3 box"),
        "{out}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["kind"], "coupled_column");
    assert_eq!(v["steps"], 4);
    let f = |k: &str| v[k].as_f64().unwrap();
    assert!((f("ratio") - f("mlups") / f("empty_box_mlups")).abs() < 1e-12);
    // The default column: its deposit at about 6 cells per grain diameter, fluid around it.
    assert!((4.5..7.0).contains(&f("smallest_diameter_cells")), "{v}");
    assert!(f("fluid_cells") > 0.0 && f("grains") > 100.0, "{v}");
    // The model's parts happen inside the timed steps, with the shaking job's own work beside.
    let parts = &v["parts_s"];
    let sum: f64 = ["fluid_s", "coupling_s", "grains_s"]
        .iter()
        .map(|k| parts[k].as_f64().unwrap())
        .sum();
    assert!(sum > 0.0 && sum <= f("timed_s") * (1.0 + 1e-9), "{v}");
}

#[test]
fn check_estimates_the_slabs_of_a_run_on_several_ranks() {
    let root = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/lid_driven_box.toml"
    );
    let o = quicksand()
        .args(["check", "--no-calibrate", "--ranks", "3", root])
        .output()
        .unwrap();
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    // 32 planes: the edge ranks step one halo side, the middle one two.
    let ranks: Vec<&str> = text
        .lines()
        .filter(|l| l.trim_start().starts_with("rank "))
        .collect();
    assert_eq!(ranks.len(), 3, "{text}");
    assert!(
        ranks[1].contains("+4 halo planes") && ranks[0].contains("+2 halo planes"),
        "{text}"
    );
    assert!(text.contains("halo traffic per step pair"), "{text}");
    // The soil job (the embedded default) runs on ranks, its deposit prepared by rank 0; an
    // element test does not.
    let o = quicksand()
        .args(["check", "--no-calibrate", "--ranks", "2"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("prepared by rank 0") && text.contains("+3 halo planes"),
        "{text}"
    );
    let element = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/cyclic_simple_shear.toml"
    );
    let o = quicksand()
        .args(["check", "--no-calibrate", "--ranks", "2", element])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&o.stdout).contains("runs on one rank only"));
    // Grains re-mapped every step pair: three halo planes per side, the grains replicated.
    let grains = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/settling_grain.toml"
    );
    let o = quicksand()
        .args(["check", "--no-calibrate", "--ranks", "3", grains])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("+6 halo planes") && text.contains("grains (replicated)"),
        "{text}"
    );
}
