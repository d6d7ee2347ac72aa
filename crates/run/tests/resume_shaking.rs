//! A shaking run (deposit preparation, rest, shaking, dissipation) stopped as by SIGINT in each
//! phase and resumed from its checkpoint writes the same files, byte for byte, as the run that
//! never stopped (timings aside). The stops fall during the deposition, across the
//! deposition-to-saturation change, before, across and after the rest-to-shaking and
//! shaking-to-dissipation phase changes; a deposition-only run (`run.stop_after =
//! "deposition"`) resumed from its checkpoint prepares the same deposit.

use std::collections::BTreeMap;
use std::path::Path;

use quicksand_run::coupled::run_coupled;
use quicksand_run::deposition::run_deposition;
use quicksand_run::RunControl;
use quicksand_run::RunError;
use quicksand_scenario::Scenario;

mod common;
use common::Stop;

/// 40 grains in a 4 mm x 4 mm column at 6 cells per diameter in a 50-g model: rest 42 fluid
/// steps, one cycle of a 50 Hz prototype (2,500 Hz model) sine, 126 steps, then dissipation.
const SCENARIO: &str = concat!(
    "[run]\nsteps = 260\ncsv_every_steps = 30\nvtk_every_steps = 100\ncheckpoint_every_steps = 50\n",
    include_str!("fixtures/small_shaking_column.toml")
);

fn contents(dir: &Path) -> BTreeMap<String, Vec<u8>> {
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

#[test]
fn a_stopped_and_resumed_shaking_run_writes_the_same_files() {
    let s = Scenario::parse(SCENARIO, "s.toml").unwrap();
    let straight = tempfile::tempdir().unwrap();
    let report = run_coupled(
        &s,
        "s.toml",
        straight.path(),
        straight.path(),
        &mut |_, _| {},
    )
    .unwrap();
    let shaking = report.shaking.expect("a shaking run reports its summary");
    assert!(shaking.layers.len() >= 2);
    let expected = contents(straight.path());
    for name in ["deposit.csv", "layers.csv", "profiles.csv", "derived.json"] {
        assert!(expected.contains_key(name), "{name} missing");
    }
    for stop_at in [20u64, 60, 200] {
        let dir = common::stopped_and_resumed(&s, "s.toml", stop_at);
        let got = contents(dir.path());
        common::assert_same_files(&got, &expected, &format!("stopped at {stop_at}"));
    }
}

/// The straight run's files.
fn straight(s: &Scenario) -> BTreeMap<String, Vec<u8>> {
    let dir = tempfile::tempdir().unwrap();
    run_coupled(&s.clone(), "s.toml", dir.path(), dir.path(), &mut |_, _| {}).unwrap();
    contents(dir.path())
}

#[test]
fn a_run_stopped_during_its_deposition_resumes_to_the_same_files() {
    let s = Scenario::parse(SCENARIO, "s.toml").unwrap();
    let expected = straight(&s);
    // Twice in the deposition (each resumed part settles one interval and stops), then in the
    // coupled part at step 60.
    let (dir, said) =
        common::stopped_and_resumed_with(&s, "s.toml", &[Stop::Now, Stop::Now, Stop::AtStep(60)]);
    assert!(said[0].contains("during deposition"), "{}", said[0]);
    assert!(said[1].contains("during deposition"), "{}", said[1]);
    assert!(said[2].contains("after step 62"), "{}", said[2]);
    common::assert_same_files(&contents(dir.path()), &expected, "stopped in deposition");
}

#[test]
fn a_run_stopped_after_writing_its_deposit_but_before_removing_the_deposition_checkpoint_resumes() {
    let s = Scenario::parse(SCENARIO, "s.toml").unwrap();
    let finished = tempfile::tempdir().unwrap();
    run_coupled(
        &s,
        "s.toml",
        finished.path(),
        finished.path(),
        &mut |_, _| {},
    )
    .unwrap();
    let expected = contents(finished.path());
    // A deposition checkpoint, then deposit.json and deposit.csv as a finished deposition
    // writes them: the state of a run killed just before it removes its checkpoint.
    let dir = tempfile::tempdir().unwrap();
    let stop = std::sync::atomic::AtomicBool::new(true);
    let control = RunControl {
        resume: false,
        stop: Some(&stop),
        settling: None,
    };
    let e = quicksand_run::coupled::run_coupled_with(
        &s,
        "s.toml",
        dir.path(),
        dir.path(),
        &mut |_, _| {},
        control,
    )
    .unwrap_err();
    assert!(matches!(e, RunError::Interrupted { step: 0, .. }), "{e}");
    for name in ["deposit.json", "deposit.csv"] {
        std::fs::copy(finished.path().join(name), dir.path().join(name)).unwrap();
    }
    let control = RunControl {
        resume: true,
        stop: None,
        settling: None,
    };
    quicksand_run::coupled::run_coupled_with(
        &s,
        "s.toml",
        dir.path(),
        dir.path(),
        &mut |_, _| {},
        control,
    )
    .unwrap();
    common::assert_same_files(
        &contents(dir.path()),
        &expected,
        "deposition checkpoint left",
    );
}

#[test]
fn a_deposition_only_run_resumed_prepares_the_deposit_of_the_shaking_run() {
    let s = Scenario::parse(SCENARIO, "s.toml").unwrap();
    let expected = straight(&s);
    let mut only = s.clone();
    only.run.stop_after = "deposition".into();
    let dir = tempfile::tempdir().unwrap();
    for resume in [false, true] {
        let stop = std::sync::atomic::AtomicBool::new(true);
        let control = RunControl {
            resume,
            stop: Some(&stop),
            settling: None,
        };
        let e = run_deposition(&only, "s.toml", dir.path(), control).unwrap_err();
        assert!(e.to_string().contains("during deposition"), "{e}");
    }
    let control = RunControl {
        resume: true,
        stop: None,
        settling: None,
    };
    let run = run_deposition(&only, "s.toml", dir.path(), control).unwrap();
    let got = contents(dir.path());
    assert!(
        got["deposit.csv"] == expected["deposit.csv"],
        "deposit.csv differs"
    );
    assert!(
        got["deposit.json"] == expected["deposit.json"],
        "deposit.json differs"
    );
    assert!(
        !got.contains_key("checkpoint.qsc"),
        "the deposition checkpoint is left"
    );
    let mut names: Vec<&str> = run.files.iter().map(|f| f.as_str()).collect();
    names.sort();
    let mut present: Vec<&str> = got
        .keys()
        .map(|k| k.as_str())
        .filter(|k| *k != "summary.json")
        .collect();
    present.push("summary.json");
    present.sort();
    assert_eq!(names, present, "summary.json lists the files written");
    assert!(
        run.grains > 40,
        "the deposit has its 40 grains and a rough base"
    );
}
