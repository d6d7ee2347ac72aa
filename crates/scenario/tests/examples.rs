//! Every scenario under `examples/` and `scenarios/` passes `quicksand check` without a problem
//! or warning, so the examples the user guide points to cannot rot; a sweep (`examples/sweep_*.toml`) is
//! checked as one, every run of it.

use quicksand_scenario::check::check_file;
use quicksand_scenario::check::sweep::check_sweep_file;
use quicksand_scenario::cost::ThroughputChoice;
use quicksand_scenario::sweep::is_sweep;

#[test]
fn every_example_scenario_is_valid() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let dir = root.join("examples");
    let mut n = 0;
    let entries = std::fs::read_dir(&dir)
        .unwrap()
        .chain(std::fs::read_dir(root.join("scenarios")).unwrap());
    for entry in entries {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            if is_sweep(&std::fs::read_to_string(&path).unwrap()) {
                let r = check_sweep_file(&path, ThroughputChoice::Skip).unwrap();
                assert!(r.runnable(), "{}: {:?}", path.display(), r.problems);
                assert!(r.runs.len() >= 2, "{}", path.display());
                assert!(
                    r.warnings.is_empty(),
                    "{}: {:?}",
                    path.display(),
                    r.warnings
                );
                n += 1;
                continue;
            }
            let r = check_file(&path, ThroughputChoice::Skip).unwrap();
            assert!(r.runnable(), "{}: {:?}", path.display(), r.problems);
            assert!(
                r.warnings.is_empty(),
                "{}: {:?}",
                path.display(),
                r.warnings
            );
            n += 1;
        }
    }
    assert!(
        n >= 4,
        "expected the example scenarios in {}",
        dir.display()
    );
}
