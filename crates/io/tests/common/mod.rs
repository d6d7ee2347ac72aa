//! Helpers shared by the coupled and shaking resume tests.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};

use quicksand_io::run::RunControl;
use quicksand_io::run_coupled::run_coupled_with;
use quicksand_io::scenario::Scenario;
use quicksand_io::IoError;

/// Runs `s` into a fresh folder, stopped (as by SIGINT) once `stop_at` fluid steps are done,
/// then resumes it there to the end; returns the folder.
pub fn stopped_and_resumed(s: &Scenario, origin: &str, stop_at: u64) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let stop = AtomicBool::new(false);
    let mut progress = |done: u64, _| {
        if done >= stop_at {
            stop.store(true, Ordering::Relaxed);
        }
    };
    let control = RunControl {
        resume: false,
        stop: Some(&stop),
    };
    let e =
        run_coupled_with(s, origin, dir.path(), dir.path(), &mut progress, control).unwrap_err();
    assert!(matches!(e, IoError::Interrupted { .. }), "{e}");
    let control = RunControl {
        resume: true,
        stop: None,
    };
    run_coupled_with(s, origin, dir.path(), dir.path(), &mut |_, _| {}, control).unwrap();
    dir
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
