//! A sweep of two tiny fluid runs: its folders, index and combined results; a stopped sweep
//! resumed skips the finished run, resumes the interrupted one from its checkpoint and ends
//! with the files of the sweep that never stopped; a folder of another sweep is refused; and
//! docs/outputs.md names the sweep's files and summary keys.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use quicksand_run::sweep::results::CURVE_PLOT_FILE;
use quicksand_run::sweep::{INDEX_FILE, SWEEP_FILE};
use quicksand_run::RunError;

mod common;
use common::sweep;

const SWEEP: &str = r#"
[sweep.values]
"fluid.body_force_n_m3" = [[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]

[run]
steps = 40
csv_every_steps = 5
vtk_every_steps = 0
checkpoint_every_steps = 10
[domain]
cells = [6, 6, 4]
y_min = { kind = "no_slip" }
y_max = { kind = "no_slip" }
[fluid]
density_kg_m3 = 1000.0
kinematic_viscosity_m2_s = 1.0e-6
dx_m = 1.0e-4
tau = 0.8
max_velocity_m_s = 1.0e-3
"#;

const FOLDERS: [&str; 2] = [
    "run_000_body_force_n_m3=1.0+0.0+0.0",
    "run_001_body_force_n_m3=2.0+0.0+0.0",
];

/// The fields of a CSV line, a quoted field (with its quotes) as one.
fn fields(line: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut quoted = false;
    for c in line.chars() {
        match c {
            '"' => {
                quoted = !quoted;
                out.last_mut().unwrap().push(c);
            }
            ',' if !quoted => out.push(String::new()),
            c => out.last_mut().unwrap().push(c),
        }
    }
    out
}

/// Every file under `dir` by relative path; timings blanked in the JSON summaries and the
/// columns taken from them in sweep_results.csv.
fn contents(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().into_string().unwrap();
        if e.path().is_dir() {
            for (k, v) in contents(&e.path()) {
                out.insert(format!("{name}/{k}"), v);
            }
            continue;
        }
        let mut bytes = std::fs::read(e.path()).unwrap();
        if name == "summary.json" {
            let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
            v["wall_s"] = 0.into();
            v["mlups"] = 0.into();
            bytes = serde_json::to_vec_pretty(&v).unwrap();
        }
        if name == "sweep_results.csv" {
            let text = String::from_utf8(bytes).unwrap();
            let rows: Vec<Vec<String>> = text.lines().map(fields).collect();
            let timing: Vec<usize> = (0..rows[0].len())
                .filter(|&i| matches!(rows[0][i].as_str(), "wall_s" | "mlups"))
                .collect();
            assert_eq!(timing.len(), 2);
            let kept: Vec<String> = rows
                .iter()
                .map(|r| {
                    r.iter()
                        .enumerate()
                        .filter(|(i, _)| !timing.contains(i))
                        .map(|(_, c)| c.as_str())
                        .collect::<Vec<_>>()
                        .join(",")
                })
                .collect();
            bytes = kept.join("\n").into_bytes();
        }
        if !name.starts_with("checkpoint") {
            out.insert(name, bytes);
        }
    }
    out
}

#[test]
fn a_sweep_of_two_runs_writes_its_folders_index_and_results() {
    let dir = tempfile::tempdir().unwrap();
    let (r, said) = sweep(SWEEP, dir.path(), false, None);
    let outcome = r.unwrap();
    assert_eq!(said, ["started 0", "finished 0", "started 1", "finished 1"]);
    assert_eq!((outcome.runs, outcome.skipped), (2, 0));
    for f in FOLDERS {
        for name in ["scenario.toml", "summary.json", "fluid_summary.csv"] {
            assert!(dir.path().join(f).join(name).is_file(), "{f}/{name}");
        }
    }
    assert_eq!(
        std::fs::read_to_string(dir.path().join(SWEEP_FILE)).unwrap(),
        SWEEP
    );
    assert_eq!(
        std::fs::read_to_string(dir.path().join(INDEX_FILE)).unwrap(),
        format!(
            "index,folder,fluid.body_force_n_m3\n0,{},\"[1.0, 0.0, 0.0]\"\n1,{},\"[2.0, 0.0, 0.0]\"\n",
            FOLDERS[0], FOLDERS[1]
        )
    );
    // Each run's scenario is the sweep's document with its value, written in full.
    let s1 = std::fs::read_to_string(dir.path().join(FOLDERS[1]).join("scenario.toml")).unwrap();
    let s1: toml::Table = toml::from_str(&s1).unwrap();
    assert_eq!(s1["fluid"]["body_force_n_m3"][0].as_float(), Some(2.0));
    assert!(!s1.contains_key("sweep"));
    let csv = std::fs::read_to_string(dir.path().join("sweep_results.csv")).unwrap();
    let rows: Vec<Vec<String>> = csv.lines().map(fields).collect();
    assert_eq!(rows.len(), 3);
    let col = |name: &str| rows[0].iter().position(|c| *c == name).unwrap();
    assert_eq!(&rows[0][..3], ["index", "folder", "fluid.body_force_n_m3"]);
    assert_eq!(rows[2][2], "\"[2.0, 0.0, 0.0]\"");
    let ux = col("final_state.superficial_velocity_m_s[0]");
    let (u0, u1): (f64, f64) = (rows[1][ux].parse().unwrap(), rows[2][ux].parse().unwrap());
    // Stokes flow: twice the force, twice the flow.
    assert!(u0 > 0.0 && (u1 / u0 - 2.0).abs() < 1e-6, "{u0} {u1}");
    assert_eq!(
        outcome.files,
        [
            SWEEP_FILE,
            INDEX_FILE,
            "sweep_results.csv",
            "sweep_summary.json"
        ]
    );
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("sweep_summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(summary["runs"], 2);
    assert!(summary["curves"].as_array().unwrap().is_empty());
    // docs/outputs.md names exactly these files and keys.
    let doc = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/outputs.md"),
    )
    .unwrap();
    let mut files: BTreeSet<String> = outcome.files.iter().cloned().collect();
    files.extend(
        [CURVE_PLOT_FILE, "run.log", "run_NNN_KEY=VALUE"]
            .iter()
            .map(|f| f.to_string()),
    );
    assert_eq!(names_under(&doc, "Sweeps: files"), files);
    let keys: BTreeSet<String> = summary.as_object().unwrap().keys().cloned().collect();
    assert_eq!(names_under(&doc, "`sweep_summary.json`"), keys);
}

/// The backticked first cells of the table under the heading that starts with `heading`.
fn names_under(doc: &str, heading: &str) -> BTreeSet<String> {
    let mut on = false;
    let mut out = BTreeSet::new();
    for line in doc.lines() {
        if let Some(h) = line.strip_prefix("## ") {
            on = h.starts_with(heading);
            continue;
        }
        if let Some(rest) = line.strip_prefix("| `").filter(|_| on) {
            out.insert(rest.split('`').next().unwrap().to_string());
        }
    }
    out
}

#[test]
fn a_stopped_sweep_resumes_as_a_whole_to_the_files_of_one_that_never_stopped() {
    let straight = tempfile::tempdir().unwrap();
    sweep(SWEEP, straight.path(), false, None).0.unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (r, said) = sweep(SWEEP, dir.path(), false, Some((1, 20)));
    let e = r.unwrap_err();
    // The flag raised after step 20 stops the run after the next one.
    assert!(matches!(e, RunError::Interrupted { step: 21, .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains(&format!("in {} after step 21", FOLDERS[1]))
            && msg.contains(&format!("--resume {}", dir.path().display())),
        "{msg}"
    );
    assert_eq!(said, ["started 0", "finished 0", "started 1"]);
    let (r, said) = sweep(SWEEP, dir.path(), true, None);
    r.unwrap();
    assert_eq!(said, ["skipped 0", "resumed 1", "finished 1"]);
    let (got, expected) = (contents(dir.path()), contents(straight.path()));
    assert_eq!(
        got.keys().collect::<Vec<_>>(),
        expected.keys().collect::<Vec<_>>()
    );
    for (name, bytes) in &expected {
        assert!(got[name] == *bytes, "{name} differs");
    }
    // Resumed once more, everything is finished: nothing runs again.
    let (r, said) = sweep(SWEEP, dir.path(), true, None);
    assert_eq!(r.unwrap().skipped, 2);
    assert_eq!(said, ["skipped 0", "skipped 1"]);
}

#[test]
fn a_folder_of_another_sweep_is_not_resumed_but_can_be_run_anew() {
    let dir = tempfile::tempdir().unwrap();
    sweep(SWEEP, dir.path(), false, None).0.unwrap();
    let other = SWEEP.replace("[2.0, 0.0, 0.0]]", "[3.0, 0.0, 0.0]]");
    let e = sweep(&other, dir.path(), true, None).0.unwrap_err();
    assert!(matches!(e, RunError::SweepMismatch { .. }), "{e}");
    assert!(e.to_string().contains("gives other runs than"), "{e}");
    // Not resumed (`--force`), the other sweep runs every run anew in the same folder.
    let (r, said) = sweep(&other, dir.path(), false, None);
    r.unwrap();
    assert_eq!(said, ["started 0", "finished 0", "started 1", "finished 1"]);
}
