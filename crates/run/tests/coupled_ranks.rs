//! The coupled run (two moving grains, momentum exchange) on 2 and 3 in-process ranks writes
//! the files of the run on one rank, byte for byte (timings in summary.json aside), and a run
//! stopped on 3 ranks resumes on 2 and on 1 with the same files; so does the soil job (deposit,
//! shaking, layer records and the dissipation stop), stopped on 2 ranks and resumed on 3 and 1
//! (issue 23, docs/parallel.md).

mod common;

use std::sync::atomic::{AtomicBool, Ordering};

use quicksand_parallel::LocalRanks;
use quicksand_run::coupled::{run_coupled, CoupledReport};
use quicksand_run::coupled_ranks::run_coupled_on_ranks;
use quicksand_run::{RunControl, RunError};
use quicksand_scenario::Scenario;

const SCENARIO: &str = include_str!("fixtures/coupled_two_grains.toml");

fn scenario() -> Scenario {
    Scenario::parse(SCENARIO, "c.toml").unwrap()
}

/// Runs `s` (named `origin`) on `ranks` in-process ranks into `dir`, stopped (as by SIGINT) once
/// `stop_after` fluid steps are done; each rank's result, in rank order.
fn on_ranks(
    s: &Scenario,
    origin: &str,
    ranks: usize,
    dir: &std::path::Path,
    resume: bool,
    stop_after: Option<u64>,
) -> Vec<Result<Option<CoupledReport>, RunError>> {
    let stop = AtomicBool::new(false);
    LocalRanks::run(ranks, |comm| {
        let control = RunControl {
            resume,
            stop: Some(&stop),
            settling: None,
        };
        let mut progress = |done: u64, _: u64| {
            if stop_after.is_some_and(|n| done >= n) {
                stop.store(true, Ordering::Relaxed);
            }
        };
        run_coupled_on_ranks(comm, s, origin, dir, dir, &mut progress, control)
    })
}

fn assert_same(
    got: &std::collections::BTreeMap<String, Vec<u8>>,
    reference: &std::collections::BTreeMap<String, Vec<u8>>,
    what: &str,
) {
    assert_eq!(
        got.keys().collect::<Vec<_>>(),
        reference.keys().collect::<Vec<_>>(),
        "{what}"
    );
    for (name, bytes) in reference {
        assert!(got[name] == *bytes, "{name} differs: {what}");
    }
}

#[test]
fn a_coupled_run_on_two_and_three_ranks_writes_the_files_of_the_run_on_one() {
    let one = tempfile::tempdir().unwrap();
    run_coupled(
        &scenario(),
        "c.toml",
        one.path(),
        one.path(),
        &mut |_, _| {},
    )
    .unwrap();
    let reference = common::folder_contents(one.path());
    assert!(reference.contains_key("checkpoint.qsc") && reference.contains_key("grains.csv"));
    for ranks in [2, 3] {
        let dir = tempfile::tempdir().unwrap();
        for (rank, r) in on_ranks(&scenario(), "c.toml", ranks, dir.path(), false, None)
            .into_iter()
            .enumerate()
        {
            assert_eq!(r.unwrap().is_some(), rank == 0, "only rank 0 reports");
        }
        assert_same(
            &common::folder_contents(dir.path()),
            &reference,
            &format!("{ranks} ranks"),
        );
    }
}

#[test]
fn a_coupled_run_stopped_on_three_ranks_resumes_on_two_and_on_one() {
    let one = tempfile::tempdir().unwrap();
    run_coupled(
        &scenario(),
        "c.toml",
        one.path(),
        one.path(),
        &mut |_, _| {},
    )
    .unwrap();
    let reference = common::folder_contents(one.path());
    for resume_on in [2, 1] {
        let dir = tempfile::tempdir().unwrap();
        for r in on_ranks(&scenario(), "c.toml", 3, dir.path(), false, Some(14)) {
            match r {
                Err(RunError::Interrupted { step, .. }) => assert_eq!(step, 16),
                other => panic!("expected the interruption, got {other:?}"),
            }
        }
        for r in on_ranks(&scenario(), "c.toml", resume_on, dir.path(), true, None) {
            r.unwrap();
        }
        assert_same(
            &common::folder_contents(dir.path()),
            &reference,
            &format!("stopped on 3 ranks, resumed on {resume_on}"),
        );
    }
}

/// The small shaking column of the resume tests (deposit, rest, one cycle of shaking,
/// dissipation) ended by `shaking.stop_at_dissipated_fraction = 0.3` (about 1,000 steps).
fn shaking_column() -> Scenario {
    let text = concat!(
        "[run]\nsteps = 3000\ncsv_every_steps = 30\nvtk_every_steps = 500\ncheckpoint_every_steps = 100\n",
        include_str!("fixtures/small_shaking_column.toml")
    );
    let mut s = Scenario::parse(text, "s.toml").unwrap();
    s.shaking.as_mut().unwrap().stop_at_dissipated_fraction = Some(0.3);
    s
}

#[test]
fn a_shaking_run_on_two_and_three_ranks_writes_the_files_of_the_run_on_one_and_stops_alike() {
    let s = shaking_column();
    let one = tempfile::tempdir().unwrap();
    let report = run_coupled(&s, "s.toml", one.path(), one.path(), &mut |_, _| {}).unwrap();
    let stop = report.shaking.unwrap().stop.unwrap();
    assert!(stop.reached && stop.step < 3000, "{stop:?}");
    let reference = common::shaking_folder_contents(one.path());
    for name in [
        "deposit.csv",
        "layers.csv",
        "layers_smoothed.csv",
        "profiles.csv",
    ] {
        assert!(reference.contains_key(name), "{name} missing");
    }
    for ranks in [2, 3] {
        let dir = tempfile::tempdir().unwrap();
        let reports = on_ranks(&s, "s.toml", ranks, dir.path(), false, None);
        for (rank, r) in reports.into_iter().enumerate() {
            let r = r.unwrap();
            assert_eq!(r.is_some(), rank == 0, "only rank 0 reports");
            if let Some(r) = r {
                assert_eq!(r.shaking.unwrap().stop.unwrap().step, stop.step);
            }
        }
        common::assert_same_files(
            &common::shaking_folder_contents(dir.path()),
            &reference,
            &format!("{ranks} ranks"),
        );
    }
}

#[test]
fn a_shaking_run_stopped_on_two_ranks_resumes_on_three_and_on_one() {
    let s = shaking_column();
    let one = tempfile::tempdir().unwrap();
    run_coupled(&s, "s.toml", one.path(), one.path(), &mut |_, _| {}).unwrap();
    let reference = common::shaking_folder_contents(one.path());
    for resume_on in [3, 1] {
        let dir = tempfile::tempdir().unwrap();
        // In the shaking (the rest is 42 steps, the shaking 126).
        for r in on_ranks(&s, "s.toml", 2, dir.path(), false, Some(120)) {
            match r {
                Err(RunError::Interrupted { step, .. }) => assert_eq!(step, 122),
                other => panic!("expected the interruption, got {other:?}"),
            }
        }
        match resume_on {
            1 => {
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
            }
            n => {
                for r in on_ranks(&s, "s.toml", n, dir.path(), true, None) {
                    r.unwrap();
                }
            }
        }
        common::assert_same_files(
            &common::shaking_folder_contents(dir.path()),
            &reference,
            &format!("stopped on 2 ranks, resumed on {resume_on}"),
        );
    }
}
