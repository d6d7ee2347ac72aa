//! The coupled run (two moving grains, momentum exchange) on 2 and 3 in-process ranks writes
//! the files of the run on one rank, byte for byte (timings in summary.json aside), and a run
//! stopped on 3 ranks resumes on 2 and on 1 with the same files; a soil scenario is refused
//! (issue 23, docs/parallel.md).

mod common;

use std::sync::atomic::{AtomicBool, Ordering};

use quicksand_parallel::{Comm, LocalRanks};
use quicksand_run::coupled::run_coupled;
use quicksand_run::coupled_ranks::run_coupled_on_ranks;
use quicksand_run::{RunControl, RunError};
use quicksand_scenario::Scenario;

const SCENARIO: &str = include_str!("fixtures/coupled_two_grains.toml");

fn scenario() -> Scenario {
    Scenario::parse(SCENARIO, "c.toml").unwrap()
}

fn on_ranks(
    ranks: usize,
    dir: &std::path::Path,
    resume: bool,
    stop_after: Option<u64>,
) -> Vec<Result<bool, RunError>> {
    let s = scenario();
    let stop = AtomicBool::new(false);
    LocalRanks::run(ranks, |comm| {
        let control = RunControl {
            resume,
            stop: Some(&stop),
            settling: None,
        };
        let mut progress = |done: u64, _: u64| {
            if Some(done) == stop_after {
                stop.store(true, Ordering::Relaxed);
            }
        };
        run_coupled_on_ranks(comm, &s, "c.toml", dir, dir, &mut progress, control)
            .map(|r| r.is_some() == (comm.rank() == 0))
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
        for r in on_ranks(ranks, dir.path(), false, None) {
            assert!(r.unwrap(), "only rank 0 reports");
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
        for r in on_ranks(3, dir.path(), false, Some(14)) {
            match r {
                Err(RunError::Interrupted { step, .. }) => assert_eq!(step, 16),
                other => panic!("expected the interruption, got {other:?}"),
            }
        }
        for r in on_ranks(resume_on, dir.path(), true, None) {
            r.unwrap();
        }
        assert_same(
            &common::folder_contents(dir.path()),
            &reference,
            &format!("stopped on 3 ranks, resumed on {resume_on}"),
        );
    }
}

#[test]
fn a_soil_scenario_is_refused_on_several_ranks() {
    let s = Scenario::parse(quicksand_scenario::DEFAULT_SCENARIO, "d.toml").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let errors = LocalRanks::run(2, |comm| {
        run_coupled_on_ranks(
            comm,
            &s,
            "d.toml",
            dir.path(),
            dir.path(),
            &mut |_, _| {},
            RunControl::default(),
        )
        .unwrap_err()
        .to_string()
    });
    for e in errors {
        assert!(e.contains("not run on several ranks yet"), "{e}");
    }
}
