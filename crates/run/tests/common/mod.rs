//! Helpers shared by the resume and sweep tests (each test file uses a part).
#![allow(dead_code)]

use std::cell::Cell;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use quicksand_run::coupled::run_coupled_with;
use quicksand_run::sweep::{run_sweep, SweepEvent, SweepOutcome};
use quicksand_run::RunControl;
use quicksand_run::RunError;
use quicksand_scenario::check::sweep::check_sweep_text;
use quicksand_scenario::cost::ThroughputChoice;
use quicksand_scenario::Scenario;

/// Where a run is stopped, as by SIGINT.
#[derive(Debug, Clone, Copy)]
pub enum Stop {
    /// At the first chance: after the first settling interval of a deposition, or after the
    /// first coupled step.
    Now,
    /// Once this many fluid steps are done.
    AtStep(u64),
}

/// Runs `s` into a fresh folder, stopped (as by SIGINT) once `stop_at` fluid steps are done,
/// then resumes it there to the end; returns the folder.
pub fn stopped_and_resumed(s: &Scenario, origin: &str, stop_at: u64) -> tempfile::TempDir {
    stopped_and_resumed_at(s, origin, &[Stop::AtStep(stop_at)])
}

/// Runs `s` into a fresh folder stopped at the first of `stops`, resumes it and stops it at
/// the next, and so on, then resumes it to the end; returns the folder and the interruption
/// messages.
pub fn stopped_and_resumed_at(s: &Scenario, origin: &str, stops: &[Stop]) -> tempfile::TempDir {
    stopped_and_resumed_with(s, origin, stops).0
}

/// [`stopped_and_resumed_at`], also returning the interruption messages.
pub fn stopped_and_resumed_with(
    s: &Scenario,
    origin: &str,
    stops: &[Stop],
) -> (tempfile::TempDir, Vec<String>) {
    let dir = tempfile::tempdir().unwrap();
    let mut said = Vec::new();
    for (k, &at) in stops.iter().enumerate() {
        let stop = AtomicBool::new(matches!(at, Stop::Now));
        let mut progress = |done: u64, _| {
            if matches!(at, Stop::AtStep(n) if done >= n) {
                stop.store(true, Ordering::Relaxed);
            }
        };
        let control = RunControl {
            resume: k > 0,
            stop: Some(&stop),
            settling: None,
        };
        let e = run_coupled_with(s, origin, dir.path(), dir.path(), &mut progress, control)
            .unwrap_err();
        assert!(matches!(e, RunError::Interrupted { .. }), "{e}");
        said.push(e.to_string());
    }
    let control = RunControl {
        resume: true,
        stop: None,
        settling: None,
    };
    run_coupled_with(s, origin, dir.path(), dir.path(), &mut |_, _| {}, control).unwrap();
    (dir, said)
}

/// Every file of the folder, run.log aside; in summary.json the timings (`wall_s`, `mlups`,
/// `time_breakdown_s`) are blanked.
pub fn folder_contents(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().into_string().unwrap();
        if name == "run.log" {
            continue;
        }
        let mut bytes = std::fs::read(e.path()).unwrap();
        if name == "summary.json" {
            let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
            for key in ["wall_s", "mlups", "time_breakdown_s"] {
                if v.get(key).is_some() {
                    v[key] = 0.into();
                }
            }
            bytes = serde_json::to_vec_pretty(&v).unwrap();
        }
        out.insert(name, bytes);
    }
    out
}

/// Every file of a shaking run's folder; the timings blanked (`wall_s`, `mlups` and
/// `time_breakdown_s` in summary.json, the deposition's `wall_s` in deposit.json and
/// derived.json), the folder's own path in scenario.toml replaced by `<out>`.
pub fn shaking_folder_contents(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().into_string().unwrap();
        let mut bytes = std::fs::read(e.path()).unwrap();
        let json = |b: &[u8]| serde_json::from_slice::<serde_json::Value>(b).unwrap();
        match name.as_str() {
            "summary.json" => {
                let mut v = json(&bytes);
                v["wall_s"] = 0.into();
                v["mlups"] = 0.into();
                v["time_breakdown_s"] = 0.into();
                bytes = serde_json::to_vec_pretty(&v).unwrap();
            }
            "deposit.json" => {
                let mut v = json(&bytes);
                v["wall_s"] = 0.into();
                bytes = serde_json::to_vec_pretty(&v).unwrap();
            }
            "derived.json" => {
                let mut v = json(&bytes);
                v["soil"]["deposition"]["wall_s"] = 0.into();
                bytes = serde_json::to_vec_pretty(&v).unwrap();
            }
            "scenario.toml" => {
                let root = std::fs::canonicalize(dir).unwrap().display().to_string();
                let text = String::from_utf8(bytes).unwrap().replace(&root, "<out>");
                bytes = text.into_bytes();
            }
            _ => {}
        }
        out.insert(name, bytes);
    }
    out
}

/// Requires the same file names and, checkpoints aside, the same bytes.
pub fn assert_same_files(
    got: &BTreeMap<String, Vec<u8>>,
    expected: &BTreeMap<String, Vec<u8>>,
    label: &str,
) {
    assert_eq!(
        got.keys().collect::<Vec<_>>(),
        expected.keys().collect::<Vec<_>>(),
        "{label}"
    );
    for (name, bytes) in expected {
        if !name.starts_with("checkpoint") {
            assert!(got[name] == *bytes, "{label}: {name} differs");
        }
    }
}

/// Runs the sweep `text` into `out`; `stop` is raised once run `stop_in.0` has reported
/// `stop_in.1` steps (or records) of progress.
/// Returns the outcome and the events as words.
pub fn sweep(
    text: &str,
    out: &Path,
    resume: bool,
    stop_in: Option<(usize, u64)>,
) -> (Result<SweepOutcome, RunError>, Vec<String>) {
    let report = check_sweep_text(text, "sweep.toml", ThroughputChoice::Skip);
    let keys = report.keys.clone();
    let runs = report.into_runnable().unwrap();
    let stop = AtomicBool::new(false);
    let current = Cell::new(usize::MAX);
    let mut said = Vec::new();
    let mut events = |e: SweepEvent<'_>| match e {
        SweepEvent::Skipped { run } => said.push(format!("skipped {}", run.index)),
        SweepEvent::Starting { run, resumed } => {
            current.set(run.index);
            said.push(format!(
                "{} {}",
                if resumed { "resumed" } else { "started" },
                run.index
            ));
        }
        SweepEvent::Finished { run, .. } => said.push(format!("finished {}", run.index)),
    };
    let mut progress = |done: u64, _| {
        if stop_in.is_some_and(|(run, at)| run == current.get() && done >= at) {
            stop.store(true, Ordering::Relaxed);
        }
    };
    let control = RunControl {
        resume,
        stop: Some(&stop),
        settling: None,
    };
    let r = run_sweep(
        text,
        "sweep.toml",
        &runs,
        &keys,
        Path::new("."),
        out,
        &mut progress,
        control,
        &mut events,
    );
    (r, said)
}
