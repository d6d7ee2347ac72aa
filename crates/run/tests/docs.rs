//! The reference pages in docs/ are checked against the code: the scenario reference is
//! generated from the schema, and the outputs reference must name exactly what a real run
//! writes. `QUICKSAND_BLESS=1 cargo test -p quicksand-io --test docs` rewrites
//! docs/scenario.md from the schema.

use std::collections::BTreeSet;
use std::path::PathBuf;

use quicksand_run::fluid::{run_fluid, SUMMARY_COLUMNS};
use quicksand_scenario::Scenario;

fn docs() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs")
}

#[test]
fn scenario_reference_is_generated_from_the_schema() {
    let path = docs().join("scenario.md");
    let want = quicksand_scenario::schema::reference_markdown();
    if std::env::var_os("QUICKSAND_BLESS").is_some() {
        std::fs::write(&path, &want).unwrap();
    }
    let have = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        have == want,
        "docs/scenario.md differs from the schema: run `quicksand check --reference > \
         docs/scenario.md` or `QUICKSAND_BLESS=1 cargo test -p quicksand-io --test docs`"
    );
}

/// The backticked first cells of the table under the heading that starts with `heading`.
fn names_under(doc: &str, heading: &str) -> BTreeSet<String> {
    let mut on = false;
    let mut out = BTreeSet::new();
    for line in doc.lines() {
        if let Some(h) = line.strip_prefix("## ") {
            on = h.starts_with(heading);
            continue;
        }
        if let Some(rest) = line.strip_prefix("| `").filter(|_| on) {
            out.insert(rest.split('`').next().unwrap().to_string());
        }
    }
    out
}

fn json_paths(v: &serde_json::Value, prefix: &str, out: &mut BTreeSet<String>) {
    if let serde_json::Value::Object(m) = v {
        for (k, v) in m {
            let p = format!("{prefix}{k}");
            if v.is_object() {
                json_paths(v, &format!("{p}."), out);
            } else {
                out.insert(p);
            }
        }
    }
}

const SHORT: &str = r#"
[run]
steps = 20
csv_every_steps = 10
vtk_every_steps = 10
checkpoint_every_steps = 10
[domain]
cells = [6, 5, 4]
y_min = { kind = "no_slip" }
y_max = { kind = "no_slip" }
[fluid]
density_kg_m3 = 1000.0
kinematic_viscosity_m2_s = 1.0e-6
dx_m = 1.0e-4
tau = 0.8
max_velocity_m_s = 1.0e-3
body_force_n_m3 = [1.0, 0.0, 0.0]
[[obstacle]]
shape = "sphere"
center_m = [3e-4, 2.5e-4, 2e-4]
radius_m = 1e-4
"#;

#[test]
fn outputs_reference_names_exactly_what_a_run_writes() {
    let doc = std::fs::read_to_string(docs().join("outputs.md")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let s = Scenario::parse(SHORT, "short.toml").unwrap();
    let report = run_fluid(&s, "short.toml", dir.path(), &mut |_, _| {}).unwrap();

    // Files: what the library wrote, plus the CLI's run.log; NNNNNN stands for the step.
    let mut files: BTreeSet<String> = report
        .files
        .iter()
        .map(|f| {
            if f.starts_with("fluid_") && f.ends_with(".vti") {
                "fluid_NNNNNN.vti".to_string()
            } else {
                f.clone()
            }
        })
        .collect();
    files.insert("run.log".into());
    assert_eq!(names_under(&doc, "Files"), files);

    let csv = std::fs::read_to_string(dir.path().join("fluid_summary.csv")).unwrap();
    let header: BTreeSet<String> = csv
        .lines()
        .next()
        .unwrap()
        .split(',')
        .map(String::from)
        .collect();
    assert_eq!(
        header,
        SUMMARY_COLUMNS.iter().map(|c| c.to_string()).collect()
    );
    assert_eq!(names_under(&doc, "`fluid_summary.csv`"), header);

    let vti = std::fs::read_to_string(dir.path().join("fluid_000020.vti")).unwrap();
    let fields: BTreeSet<String> = vti
        .split("Name=\"")
        .skip(1)
        .map(|s| s.split('"').next().unwrap().to_string())
        .collect();
    assert_eq!(names_under(&doc, "VTK fields"), fields);

    for file in ["summary.json", "derived.json"] {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.path().join(file)).unwrap()).unwrap();
        let mut keys = BTreeSet::new();
        json_paths(&v, "", &mut keys);
        assert_eq!(names_under(&doc, &format!("`{file}`")), keys, "{file}");
    }
}

const SHORT_COUPLED: &str = r#"
[run]
steps = 8
csv_every_steps = 4
vtk_every_steps = 4
[domain]
cells = [16, 16, 12]
z_min = { kind = "no_slip" }
z_max = { kind = "no_slip" }
[fluid]
density_kg_m3 = 1000.0
kinematic_viscosity_m2_s = 1e-6
dx_m = 1e-4
dt_s = 1e-5
max_velocity_m_s = 1e-3
[grains]
density_kg_m3 = 2650.0
youngs_modulus_pa = 1e7
[[grain]]
center_m = [8e-4, 8e-4, 6e-4]
radius_m = 2.5e-4
[[probe]]
kind = "pressure_slab"
z_min_m = 0.0
z_max_m = 3e-4
"#;

#[test]
fn outputs_reference_names_exactly_what_a_coupled_run_writes() {
    use quicksand_run::coupled::{run_coupled, COUPLED_COLUMNS, GRAIN_COLUMNS};
    let doc = std::fs::read_to_string(docs().join("outputs.md")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let s = Scenario::parse(SHORT_COUPLED, "short.toml").unwrap();
    let report = run_coupled(&s, "short.toml", dir.path(), dir.path(), &mut |_, _| {}).unwrap();
    let mut files: BTreeSet<String> = report
        .files
        .iter()
        .map(|f| {
            if f.starts_with("fluid_") && f.ends_with(".vti") {
                "fluid_NNNNNN.vti".to_string()
            } else if f.starts_with("grains_") && f.ends_with(".vtu") {
                "grains_NNNNNN.vtu".to_string()
            } else {
                f.clone()
            }
        })
        .collect();
    files.insert("run.log".into());
    assert_eq!(names_under(&doc, "Coupled runs: files"), files);
    let header = |file: &str| -> BTreeSet<String> {
        std::fs::read_to_string(dir.path().join(file))
            .unwrap()
            .lines()
            .next()
            .unwrap()
            .split(',')
            .map(|c| c.replace("probe0", "probeK"))
            .collect()
    };
    let summary = header("coupled_summary.csv");
    assert_eq!(summary.len(), COUPLED_COLUMNS.len() + 1);
    assert_eq!(names_under(&doc, "`coupled_summary.csv`"), summary);
    let grains = header("grains.csv");
    assert_eq!(grains.len(), GRAIN_COLUMNS.len());
    assert_eq!(names_under(&doc, "`grains.csv`"), grains);
}

#[test]
fn outputs_reference_lists_every_layer_history_column() {
    let doc = std::fs::read_to_string(docs().join("outputs.md")).unwrap();
    let columns: BTreeSet<String> = quicksand_soil::layers::HISTORY_COLUMNS
        .iter()
        .map(|c| c.to_string())
        .collect();
    assert_eq!(names_under(&doc, "`layers.csv`"), columns);
}
