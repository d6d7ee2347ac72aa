//! Scenarios of the soil tests (`tests/liquefaction.rs`, `tests/elastic.rs`, `tests/closure.rs`),
//! built from the embedded default column (docs/soil.md, section 6).

use quicksand_scenario::DEFAULT_SCENARIO;

/// The base excitation line of the embedded default scenario.
const DEFAULT_EXCITATION: &str =
    r#"excitation = { kind = "sine", amplitude_g = 0.3, frequency_hz = 2.0, cycles = 5 }"#;

/// The embedded default's sound speed line (its value is [`SHIPPED_SOUND_SPEED_M_S`]).
const DEFAULT_SOUND_SPEED: &str = "sound_speed_m_s = 80.0";

/// The embedded default's lattice spacing (m): 6 cells per 1 mm grain.
const DEFAULT_DX_M: f64 = 1.0e-3 / 6.0;

/// Sound speed of the shipped default column (m/s), where Skempton's B is 0.96 and r_u has
/// converged (docs/soil.md, section 10).
pub const SHIPPED_SOUND_SPEED_M_S: f64 = 80.0;

/// Sound speed of the quick (CI) versions of the default column's coupled cases (m/s): the
/// column before the sound-speed study of docs/soil.md, section 10 (B = 0.76; 2.7 times fewer
/// fluid steps for the same model time than the shipped 80 m/s). The study found its peak r_u
/// within 2 % of the runs at 60 and 120 m/s in every layer and its time to r_u = 0.9 up to 16 %
/// later; the quick cases' thresholds (r_u >= 0.9, the coordination, the surface motion, the
/// weak case's peak r_u < 0.3) are far from that difference, and the long cases run the shipped
/// fluid.
pub const QUICK_SOUND_SPEED_M_S: f64 = 30.0;

/// The default column's fluid time step at sound speed `sound_speed_m_s` (s):
/// dt = dx / (sqrt(3) c_s), the D3Q15 lattice's c_s = (dx/dt) / sqrt(3).
pub fn default_column_dt_s(sound_speed_m_s: f64) -> f64 {
    DEFAULT_DX_M / (3f64.sqrt() * sound_speed_m_s)
}

/// The embedded default scenario with its fluid's sound speed set to `sound_speed_m_s` (m/s);
/// the rest unchanged.
pub fn default_scenario_at(sound_speed_m_s: f64) -> String {
    assert!(DEFAULT_SCENARIO.contains(DEFAULT_SOUND_SPEED));
    DEFAULT_SCENARIO.replace(
        DEFAULT_SOUND_SPEED,
        &format!("sound_speed_m_s = {sound_speed_m_s:?}"),
    )
}

/// The embedded default column at sound speed `sound_speed_m_s` (m/s) run for `steps` fluid
/// steps, with one CSV record at the end, no VTK series, and `[shaking] excitation =
/// <excitation>` (an inline TOML table).
pub fn default_column(sound_speed_m_s: f64, steps: u64, excitation: &str) -> String {
    assert!(DEFAULT_SCENARIO.contains(DEFAULT_EXCITATION));
    let mut out = String::new();
    for line in default_scenario_at(sound_speed_m_s).lines() {
        let replaced = if line.starts_with("steps = ") {
            format!("steps = {steps}")
        } else if line.starts_with("csv_every_steps = ") {
            format!("csv_every_steps = {steps}")
        } else if line.starts_with("vtk_every_steps = ") {
            "vtk_every_steps = 0".to_string()
        } else if line == DEFAULT_EXCITATION {
            format!("excitation = {excitation}")
        } else {
            line.to_string()
        };
        out.push_str(&replaced);
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The time step is the one `quicksand check` derives (3.2075e-6 s at 30 m/s), and the
    /// replacements take.
    #[test]
    fn the_default_column_is_rebuilt_at_any_sound_speed() {
        assert!((default_column_dt_s(30.0) / 3.2075e-6 - 1.0).abs() < 1e-4);
        let t = default_column(
            QUICK_SOUND_SPEED_M_S,
            123,
            "{ kind = \"sine\", amplitude_g = 0.1, frequency_hz = 2.0, cycles = 1 }",
        );
        assert!(t.contains("steps = 123\n") && t.contains("csv_every_steps = 123\n"));
        assert!(t.contains("sound_speed_m_s = 30.0") && t.contains("amplitude_g = 0.1"));
        assert!(t.contains("vtk_every_steps = 0\n"));
    }
}
