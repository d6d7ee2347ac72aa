//! Scenarios of the soil tests (`tests/liquefaction.rs`, `tests/elastic.rs`), built from the
//! embedded default column (docs/soil.md, section 6).

use quicksand_scenario::DEFAULT_SCENARIO;

/// The base excitation line of the embedded default scenario.
const DEFAULT_EXCITATION: &str =
    r#"excitation = { kind = "sine", amplitude_g = 0.3, frequency_hz = 2.0, cycles = 5 }"#;

/// The embedded default column run for `steps` fluid steps, with one CSV record at the end, no
/// VTK series, and `[shaking] excitation = <excitation>` (an inline TOML table).
pub fn default_column(steps: u64, excitation: &str) -> String {
    assert!(DEFAULT_SCENARIO.contains(DEFAULT_EXCITATION));
    DEFAULT_SCENARIO
        .replace("steps = 50000", &format!("steps = {steps}"))
        .replace(
            "csv_every_steps = 1000",
            &format!("csv_every_steps = {steps}"),
        )
        .replace("vtk_every_steps = 10000", "vtk_every_steps = 0")
        .replace(DEFAULT_EXCITATION, &format!("excitation = {excitation}"))
}
