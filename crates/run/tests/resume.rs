//! A fluid run stopped (as by SIGINT) or killed and then resumed writes the same files, byte
//! for byte, as the run that never stopped (timings in summary.json and run.log aside).

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use quicksand_output::checkpoint::{CheckpointError, CHECKPOINT_FILE, PREVIOUS_FILE};
use quicksand_output::OutputError;
use quicksand_run::fluid::{run_fluid, run_fluid_with};
use quicksand_run::RunControl;
use quicksand_run::RunError;
use quicksand_scenario::Scenario;

const SCENARIO: &str = r#"
[run]
steps = 40
csv_every_steps = 3
vtk_every_steps = 8
checkpoint_every_steps = 10
[domain]
cells = [8, 6, 5]
y_min = { kind = "no_slip" }
y_max = { kind = "moving_wall", velocity_m_s = [1.0e-4, 0.0, 0.0] }
[fluid]
density_kg_m3 = 1000.0
kinematic_viscosity_m2_s = 1.0e-6
dx_m = 1.0e-4
tau = 0.8
max_velocity_m_s = 1.0e-3
body_force_n_m3 = [2.0, 0.0, 0.5]
[[obstacle]]
shape = "sphere"
center_m = [4e-4, 3e-4, 2.5e-4]
radius_m = 1.2e-4
"#;

/// Every file of the folder; in summary.json the timings are blanked.
fn contents(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().into_string().unwrap();
        let mut bytes = std::fs::read(e.path()).unwrap();
        if name == "summary.json" {
            let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
            v["wall_s"] = 0.into();
            v["mlups"] = 0.into();
            bytes = serde_json::to_vec_pretty(&v).unwrap();
        }
        out.insert(name, bytes);
    }
    out
}

fn scenario() -> Scenario {
    Scenario::parse(SCENARIO, "resume.toml").unwrap()
}

fn straight() -> BTreeMap<String, Vec<u8>> {
    let dir = tempfile::tempdir().unwrap();
    run_fluid(&scenario(), "resume.toml", dir.path(), &mut |_, _| {}).unwrap();
    contents(dir.path())
}

/// Runs until the stop flag is raised after step `stop_at`; returns the folder.
fn interrupted(stop_at: u64) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let stop = AtomicBool::new(false);
    let control = RunControl {
        resume: false,
        stop: Some(&stop),
        settling: None,
    };
    let e = run_fluid_with(
        &scenario(),
        "resume.toml",
        dir.path(),
        &mut |done, _| {
            if done == stop_at {
                stop.store(true, Ordering::Relaxed);
            }
        },
        control,
    )
    .unwrap_err();
    match e {
        RunError::Interrupted { step, .. } => assert_eq!(step, stop_at + 1),
        e => panic!("unexpected {e}"),
    }
    dir
}

fn resume(dir: &Path) {
    let control = RunControl {
        resume: true,
        stop: None,
        settling: None,
    };
    run_fluid_with(&scenario(), "resume.toml", dir, &mut |_, _| {}, control).unwrap();
}

#[test]
fn stopped_and_resumed_run_writes_identical_files() {
    let reference = straight();
    assert!(reference.contains_key(CHECKPOINT_FILE) && reference.contains_key(PREVIOUS_FILE));
    assert!(reference.contains_key("fluid_000016.vti"));
    for stop_at in [4, 16, 22] {
        let dir = interrupted(stop_at);
        resume(dir.path());
        let got = contents(dir.path());
        assert_eq!(
            got.keys().collect::<Vec<_>>(),
            reference.keys().collect::<Vec<_>>()
        );
        for (name, bytes) in &reference {
            assert!(
                got[name] == *bytes,
                "{name} differs after a stop at {stop_at}"
            );
        }
    }
}

#[test]
fn killed_run_resumes_from_the_last_checkpoint_with_identical_files() {
    let reference = straight();
    // Stopped after step 27: the newest checkpoint is at 27, the previous at 20. A kill while
    // the checkpoint at 27 was being written leaves only the one at 20, with records, field
    // files and a series written past it.
    let dir = interrupted(26);
    std::fs::remove_file(dir.path().join(CHECKPOINT_FILE)).unwrap();
    let csv = std::fs::read_to_string(dir.path().join("fluid_summary.csv")).unwrap();
    assert!(csv.lines().any(|l| l.starts_with("27,")));
    // A record cut in the middle by the kill.
    std::fs::write(
        dir.path().join("fluid_summary.csv"),
        format!("{csv}28,1.2e-"),
    )
    .unwrap();
    resume(dir.path());
    let got = contents(dir.path());
    assert_eq!(got, reference);
}

#[test]
fn resuming_with_another_scenario_is_refused_and_changes_nothing() {
    let dir = interrupted(12);
    let before = contents(dir.path());
    let other = Scenario::parse(&SCENARIO.replace("steps = 40", "steps = 41"), "o.toml").unwrap();
    let control = RunControl {
        resume: true,
        stop: None,
        settling: None,
    };
    let e = run_fluid_with(&other, "o.toml", dir.path(), &mut |_, _| {}, control).unwrap_err();
    assert!(
        matches!(
            e,
            RunError::Checkpoint(CheckpointError::ScenarioMismatch { .. })
        ),
        "{e}"
    );
    assert!(e.to_string().contains(CHECKPOINT_FILE), "{e}");
    assert_eq!(contents(dir.path()), before);
    // A folder without checkpoints.
    let empty = tempfile::tempdir().unwrap();
    let e =
        run_fluid_with(&scenario(), "r.toml", empty.path(), &mut |_, _| {}, control).unwrap_err();
    assert!(e.to_string().contains(CHECKPOINT_FILE), "{e}");
}

#[test]
fn wall_clock_checkpoints_are_written_and_change_no_result() {
    let expected = straight();
    let dir = tempfile::tempdir().unwrap();
    let mut s = scenario();
    s.run.checkpoint_every_steps = 0;
    // A tiny interval: a checkpoint after about every step.
    s.run.checkpoint_every_minutes = 1e-9;
    run_fluid(&s, "r.toml", dir.path(), &mut |_, _| {}).unwrap();
    let got = contents(dir.path());
    assert!(got.contains_key(CHECKPOINT_FILE) && got.contains_key(PREVIOUS_FILE));
    for (name, bytes) in &expected {
        if name.starts_with("checkpoint") || name == "scenario.toml" || name == "summary.json" {
            continue;
        }
        assert!(got[name] == *bytes, "{name} differs");
    }
}

#[test]
fn a_write_failing_mid_run_stops_it_naming_the_path_and_the_last_checkpoint_resumes_it() {
    let expected = straight();
    let dir = tempfile::tempdir().unwrap();
    // The VTK file of step 24 cannot be written, as on a full disk: a folder stands where its
    // temporary file goes (permissions would not stop root).
    let blocked = dir.path().join("fluid_000024.vti.tmp");
    std::fs::create_dir(&blocked).unwrap();
    let e = run_fluid(&scenario(), "resume.toml", dir.path(), &mut |_, _| {}).unwrap_err();
    assert!(
        matches!(&e, RunError::Output(OutputError::File { path, .. }) if path.ends_with("fluid_000024.vti")),
        "{e}"
    );
    assert!(e.to_string().contains("fluid_000024.vti"), "{e}");
    // The checkpoint of step 20 is intact and continues the run to the same files.
    let ck = dir.path().join(CHECKPOINT_FILE);
    quicksand_output::checkpoint::read_checkpoint(&ck, None).unwrap();
    std::fs::remove_dir(&blocked).unwrap();
    resume(dir.path());
    assert_eq!(contents(dir.path()), expected);
}
