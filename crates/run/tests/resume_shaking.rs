//! A shaking run (deposit preparation, rest, shaking, dissipation) stopped as by SIGINT in each
//! phase and resumed from its checkpoint writes the same files, byte for byte, as the run that
//! never stopped (timings aside). The stops fall during the deposition, across the
//! deposition-to-saturation change, before, across and after the rest-to-shaking and
//! shaking-to-dissipation phase changes; a deposition-only run (`run.stop_after =
//! "deposition"`) resumed from its checkpoint prepares the same deposit.

use std::collections::BTreeMap;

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
    let expected = common::shaking_folder_contents(straight.path());
    for name in ["deposit.csv", "layers.csv", "profiles.csv", "derived.json"] {
        assert!(expected.contains_key(name), "{name} missing");
    }
    for stop_at in [20u64, 60, 200] {
        let dir = common::stopped_and_resumed(&s, "s.toml", stop_at);
        let got = common::shaking_folder_contents(dir.path());
        common::assert_same_files(&got, &expected, &format!("stopped at {stop_at}"));
    }
}

/// The straight run's files.
fn straight(s: &Scenario) -> BTreeMap<String, Vec<u8>> {
    let dir = tempfile::tempdir().unwrap();
    run_coupled(&s.clone(), "s.toml", dir.path(), dir.path(), &mut |_, _| {}).unwrap();
    common::shaking_folder_contents(dir.path())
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
    common::assert_same_files(
        &common::shaking_folder_contents(dir.path()),
        &expected,
        "stopped in deposition",
    );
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
    let expected = common::shaking_folder_contents(finished.path());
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
        &common::shaking_folder_contents(dir.path()),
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
    let got = common::shaking_folder_contents(dir.path());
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

/// The small column with `shaking.stop_at_dissipated_fraction = 0.3` and `run.steps` = 3,000
/// as the bound: its depth-mean excess pore pressure peaks at about 18 Pa some 0.6 ms after the
/// shaking and falls by 30 % within about 1,000 steps.
fn stopping(steps: u64) -> Scenario {
    let text = concat!(
        "[run]\nsteps = 3000\ncsv_every_steps = 30\nvtk_every_steps = 0\ncheckpoint_every_steps = 100\n",
        include_str!("fixtures/small_shaking_column.toml")
    );
    let mut s = Scenario::parse(text, "s.toml").unwrap();
    s.run.steps = steps;
    s.shaking.as_mut().unwrap().stop_at_dissipated_fraction = Some(0.3);
    s
}

#[test]
fn the_dissipation_criterion_ends_the_run_at_the_first_record_that_meets_it() {
    let s = stopping(3000);
    let dir = tempfile::tempdir().unwrap();
    let report = run_coupled(&s, "s.toml", dir.path(), dir.path(), &mut |_, _| {}).unwrap();
    let sh = report.shaking.unwrap();
    let stop = sh.stop.expect("the criterion is reported");
    let d = sh.dissipation.expect("the excess pore pressure dissipates");
    assert!(stop.reached, "{stop:?}");
    assert!(stop.step < 3000 && stop.step > 168, "{stop:?}");
    assert!(
        d.dissipated_fraction >= 0.3 && d.dissipated_fraction < 0.4,
        "{d:?}"
    );
    assert!(d.peak_excess_pore_pressure_pa > 5.0, "{d:?}");
    let t = stop.time_after_shaking_s.unwrap();
    assert!(
        (d.time_s - d.shaking_end_s - t).abs() < 1e-12,
        "{d:?} {stop:?}"
    );
    // The run ended at the record that met it: layers.csv ends there.
    let csv = std::fs::read_to_string(dir.path().join("layers.csv")).unwrap();
    let last_t: f64 = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let dt = report.final_state.time_s / stop.step as f64;
    assert!(
        (last_t / dt - stop.step as f64).abs() < 1e-6,
        "{last_t} {dt}"
    );
    assert!(sh.final_volumetric_strain > 0.0);
    assert!(
        (sh.final_volumetric_strain * sh.initial_height_m - sh.final_settlement_m).abs() < 1e-15
    );

    // Not before: bounded at the previous record (10 steps earlier), the same run ends at its
    // bound, the criterion not yet met.
    let before = stopping(stop.step - 10);
    let dir = tempfile::tempdir().unwrap();
    let report = run_coupled(&before, "s.toml", dir.path(), dir.path(), &mut |_, _| {}).unwrap();
    let sh = report.shaking.unwrap();
    let early = sh.stop.unwrap();
    assert!(
        !early.reached && early.time_after_shaking_s.is_none(),
        "{early:?}"
    );
    assert_eq!(early.step, stop.step - 10);
    assert!(sh.dissipation.unwrap().dissipated_fraction < 0.3);
}

#[test]
fn a_run_the_criterion_ends_resumes_to_the_same_files() {
    let s = stopping(3000);
    let straight = tempfile::tempdir().unwrap();
    let report = run_coupled(
        &s,
        "s.toml",
        straight.path(),
        straight.path(),
        &mut |_, _| {},
    )
    .unwrap();
    let at = report.shaking.unwrap().stop.unwrap().step;
    let expected = common::shaking_folder_contents(straight.path());
    // Stopped in the dissipation, before the criterion is met.
    let dir = common::stopped_and_resumed(&s, "s.toml", at - 200);
    common::assert_same_files(
        &common::shaking_folder_contents(dir.path()),
        &expected,
        "stopped before the criterion",
    );
    // Resumed from a checkpoint at the step the criterion ended it: nothing more to run.
    let mut at_end = s.clone();
    at_end.run.checkpoint_every_steps = at;
    let dir = tempfile::tempdir().unwrap();
    run_coupled(&at_end, "s.toml", dir.path(), dir.path(), &mut |_, _| {}).unwrap();
    let finished = common::shaking_folder_contents(dir.path());
    assert!(finished.contains_key("checkpoint.qsc"));
    let control = RunControl {
        resume: true,
        stop: None,
        settling: None,
    };
    let again = quicksand_run::coupled::run_coupled_with(
        &at_end,
        "s.toml",
        dir.path(),
        dir.path(),
        &mut |_, _| {},
        control,
    )
    .unwrap();
    assert_eq!(again.shaking.unwrap().stop.unwrap().step, at);
    common::assert_same_files(
        &common::shaking_folder_contents(dir.path()),
        &finished,
        "resumed at the end",
    );
}
