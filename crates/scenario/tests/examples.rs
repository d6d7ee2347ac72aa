//! Every scenario under `examples/` passes `quicksand check` without a problem or warning, so
//! the examples the user guide points to cannot rot.

use quicksand_scenario::check::check_file;
use quicksand_scenario::cost::ThroughputChoice;

#[test]
fn every_example_scenario_is_valid() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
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
        n >= 2,
        "expected the example scenarios in {}",
        dir.display()
    );
}
