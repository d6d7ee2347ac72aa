//! A coupled run (fluid and moving grains, momentum exchange or partially saturated cells)
//! stopped as by SIGINT and resumed from its checkpoint writes the same files, byte for byte, as
//! the run that never stopped (timings in summary.json aside).

use std::collections::BTreeMap;
use std::path::Path;

use quicksand_output::checkpoint::{CHECKPOINT_FILE, PREVIOUS_FILE};
use quicksand_run::coupled::run_coupled;
use quicksand_scenario::Scenario;

mod common;

const SCENARIO: &str = r#"
[run]
steps = 40
csv_every_steps = 6
vtk_every_steps = 8
checkpoint_every_steps = 10
[domain]
cells = [16, 16, 14]
z_min = { kind = "no_slip" }
z_max = { kind = "no_slip" }
[fluid]
density_kg_m3 = 1000.0
kinematic_viscosity_m2_s = 1.0e-6
dx_m = 1.0e-4
dt_s = 1.0e-5
max_velocity_m_s = 1.0e-2
[grains]
density_kg_m3 = 2650.0
youngs_modulus_pa = 1.0e7
[[grain]]
center_m = [8.0e-4, 7.5e-4, 6.0e-4]
radius_m = 2.6e-4
velocity_m_s = [2.0e-2, -1.0e-2, -5.0e-3]
[[grain]]
center_m = [3.0e-4, 12.0e-4, 9.0e-4]
radius_m = 2.2e-4
fixed = true
velocity_m_s = [0.0, 1.0e-2, 0.0]
"#;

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
