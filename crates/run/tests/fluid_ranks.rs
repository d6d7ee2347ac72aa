//! The fluid run on 2-4 ranks (in-process, the message pattern of an MPI run) writes the same
//! files, byte for byte, as the run on one rank (timings in summary.json aside), and a run
//! stopped on one number of ranks resumes on another with the same files.

mod common;

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use quicksand_parallel::{Comm, LocalRanks};
use quicksand_run::fluid::run_fluid;
use quicksand_run::fluid_ranks::run_fluid_on_ranks;
use quicksand_run::{RunControl, RunError};
use quicksand_scenario::Scenario;

/// 8 x 6 x 24 cells with z walls (the fixture's header says what else it holds).
const SCENARIO: &str = include_str!("fixtures/fluid_slabs.toml");

fn scenario(text: &str) -> Scenario {
    Scenario::parse(text, "ranks.toml").unwrap()
}

fn on_ranks(
    text: &str,
    ranks: usize,
    dir: &Path,
    resume: bool,
    stop_after: Option<u64>,
) -> Vec<Result<bool, RunError>> {
    let s = scenario(text);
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
        run_fluid_on_ranks(comm, &s, "ranks.toml", dir, &mut progress, control)
            .map(|r| r.is_some() == (comm.rank() == 0))
    })
}

fn assert_same(got: &BTreeMap<String, Vec<u8>>, reference: &BTreeMap<String, Vec<u8>>, what: &str) {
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
fn a_run_on_several_ranks_writes_the_files_of_the_run_on_one() {
    let periodic = SCENARIO
        .replace("z_min = { kind = \"no_slip\" }\n", "")
        .replace(
            "z_max = { kind = \"pressure\", excess_pressure_pa = 0.0 }\n",
            "",
        );
    assert_ne!(periodic, SCENARIO);
    for text in [SCENARIO.to_string(), periodic] {
        let one = tempfile::tempdir().unwrap();
        run_fluid(&scenario(&text), "ranks.toml", one.path(), &mut |_, _| {}).unwrap();
        let reference = common::folder_contents(one.path());
        assert!(
            reference.contains_key("fluid_000013.vti") && reference.contains_key("checkpoint.qsc")
        );
        for ranks in 2..=4 {
            let dir = tempfile::tempdir().unwrap();
            for r in on_ranks(&text, ranks, dir.path(), false, None) {
                assert!(r.unwrap(), "only rank 0 reports");
            }
            assert_same(
                &common::folder_contents(dir.path()),
                &reference,
                &format!("{ranks} ranks"),
            );
        }
    }
}

#[test]
fn a_run_stopped_on_three_ranks_resumes_on_two_and_on_one() {
    let one = tempfile::tempdir().unwrap();
    run_fluid(
        &scenario(SCENARIO),
        "ranks.toml",
        one.path(),
        &mut |_, _| {},
    )
    .unwrap();
    let reference = common::folder_contents(one.path());
    for resume_on in [2, 1] {
        let dir = tempfile::tempdir().unwrap();
        for r in on_ranks(SCENARIO, 3, dir.path(), false, Some(16)) {
            match r {
                Err(RunError::Interrupted { step, .. }) => assert_eq!(step, 17),
                other => panic!("expected the interruption, got {other:?}"),
            }
        }
        for r in on_ranks(SCENARIO, resume_on, dir.path(), true, None) {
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
fn a_lattice_too_thin_for_the_ranks_stops_every_rank_with_one_message() {
    let dir = tempfile::tempdir().unwrap();
    let errors = on_ranks(SCENARIO, 13, dir.path(), false, None);
    for e in errors {
        let e = e.unwrap_err().to_string();
        assert!(e.contains("13 ranks cannot split 24 z-planes"), "{e}");
    }
}

#[test]
fn a_failure_on_one_rank_stops_the_others_with_its_message() {
    let results = LocalRanks::run(3, |comm| {
        let r: Result<(), RunError> = if comm.rank() == 1 {
            Err(RunError::OnRank {
                rank: 9,
                message: "disk full".to_string(),
            })
        } else {
            Ok(())
        };
        quicksand_run::fluid_ranks::agree(comm, r)
            .unwrap_err()
            .to_string()
    });
    assert_eq!(
        results,
        [
            "rank 1: rank 9: disk full",
            "rank 9: disk full",
            "rank 1: rank 9: disk full"
        ]
    );
}
