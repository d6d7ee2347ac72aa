//! A coupled run (fluid and moving grains, momentum exchange or partially saturated cells)
//! stopped as by SIGINT and resumed from its checkpoint writes the same files, byte for byte, as
//! the run that never stopped (timings in summary.json aside).

use std::collections::BTreeMap;
use std::path::Path;

use quicksand_output::checkpoint::{CHECKPOINT_FILE, PREVIOUS_FILE};
use quicksand_run::coupled::run_coupled;
use quicksand_scenario::Scenario;

mod common;

const SCENARIO: &str = include_str!("fixtures/coupled_two_grains.toml");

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
            v["time_breakdown_s"] = 0.into();
            bytes = serde_json::to_vec_pretty(&v).unwrap();
        }
        out.insert(name, bytes);
    }
    out
}

#[test]
fn a_stopped_and_resumed_coupled_run_writes_the_same_files() {
    stopped_and_resumed_matches(SCENARIO);
}

#[test]
fn a_stopped_and_resumed_run_with_partially_saturated_cells_writes_the_same_files() {
    let psm = format!("{SCENARIO}[coupling]\nmethod = \"partially_saturated_cells\"\n");
    stopped_and_resumed_matches(&psm);
}

fn stopped_and_resumed_matches(text: &str) {
    let s = Scenario::parse(text, "c.toml").unwrap();
    let straight = tempfile::tempdir().unwrap();
    run_coupled(
        &s,
        "c.toml",
        straight.path(),
        straight.path(),
        &mut |_, _| {},
    )
    .unwrap();
    let expected = contents(straight.path());
    assert!(expected.contains_key(CHECKPOINT_FILE) && expected.contains_key(PREVIOUS_FILE));
    for stop_at in [4u64, 12, 22] {
        let dir = common::stopped_and_resumed(&s, "c.toml", stop_at);
        let got = contents(dir.path());
        common::assert_same_files(&got, &expected, &format!("stopped at {stop_at}"));
    }
}
