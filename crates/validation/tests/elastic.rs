//! At low amplitude the saturated deposit responds as an elastic layer on a rigid base (issue 5,
//! item 6, first bullet; the seed paper's weak case). Under a weak broadband base pulse the
//! surface-to-base spectral ratio peaks within 20 % of Vs / (4 H). That is the fundamental shear
//! frequency of a uniform layer of thickness H on a rigid base (e.g. Kramer 1996, section 7.2),
//! with Vs = sqrt(G0 / rho_sat). G0 is the deposit's small-strain shear modulus, measured by a
//! small pseudo-static cyclic shear of the same prepared deposit
//! (`quicksand_soil::shear_probe`). The 20 % is the issue's tolerance.
//!
//! The column is the embedded default (docs/soil.md, section 6): 400 loose grains in a 50-g
//! model. The pulse is a Ricker wavelet of 0.002 g (prototype) peaking at the predicted
//! frequency. The column's free vibration follows it, 0.05 s in all (model time, a spectral
//! resolution of 20 Hz).
//!
//! G0 is the plateau of the probe's secant modulus. It stops changing below a strain of about
//! 1e-6: 2.05e5 Pa at 3.7e-7 and 2.07e5 Pa at 3.7e-8, against 1.73e5 Pa at the pulse's
//! pseudo-static strain of 4.4e-5. The probe pushes at 1 % of the pulse's peak acceleration.
//! Measured on this column: G0 = 2.05e5 Pa, Vs / (4 H) = 246 Hz, spectral peak 260 Hz (+5.5 %;
//! 280 Hz, +14 %, before the deposit's contacts were re-seated, docs/soil.md section 5).
//! The stiffness grows with depth (Hertzian contacts, G ~ sigma'^(1/3)). Rayleigh's estimate
//! from the measured deflection, which accounts for that, agrees with Vs / (4 H) within 1 %.

use quicksand_run::coupled::run_coupled;
use quicksand_scenario::{Scenario, DEFAULT_SCENARIO};
use quicksand_soil::deposit::{prepare, SettleCriteria};
use quicksand_soil::layers::{spectral_ratio, SpectralOptions, SpectralSmoothing};
use quicksand_soil::shear_probe::pseudo_static_shear;

/// The issue's tolerance on the spectral peak against Vs / (4 H).
const TOL: f64 = 0.2;
/// Base pulse amplitude (prototype g).
const AMPLITUDE_G: f64 = 0.002;
/// Probe acceleration over the pulse's peak (model) acceleration: a strain of ~4e-7, on the
/// modulus plateau.
const PROBE_FRACTION: f64 = 0.01;
/// The centrifuge g-level of the default column.
const G_LEVEL: f64 = 50.0;
/// Model time recorded from the start of the pulse (s).
const RECORD_S: f64 = 0.05;

#[test]
fn a_weak_pulse_resonates_at_the_quarter_wave_frequency_of_the_measured_shear_modulus() {
    let base = Scenario::parse(DEFAULT_SCENARIO, "default.toml").unwrap();

    // The small-strain modulus of the deposit the run prepares (same spec and seed).
    let spec = base.deposit_spec("default.toml").unwrap();
    let prepared = prepare(&spec).unwrap();
    let stats = prepared.stats;
    let criteria = SettleCriteria {
        kinetic_energy_ratio: 1e-14,
        unbalanced_force_ratio: 1e-6,
        max_time_s: 1.0,
        check_interval_s: 0.002,
    };
    let a_pulse = AMPLITUDE_G * G_LEVEL * quicksand_soil::STANDARD_GRAVITY_M_S2;
    let probe = pseudo_static_shear(
        &prepared.system,
        stats.base_level_m,
        stats.surface_height_m,
        PROBE_FRACTION * a_pulse,
        4,
        &criteria,
        stats.d50_m,
    )
    .unwrap();
    let n = stats.porosity;
    let rho_sat = (1.0 - n) * spec.grain_density_kg_m3 + n * base.fluid.density_kg_m3;
    let f_quarter = probe.quarter_wave_frequency_hz(rho_sat);
    let f_rayleigh = probe.rayleigh_frequency_hz(rho_sat);
    eprintln!(
        "G0 = {:.4e} Pa at strain {:.2e}, H = {:.4e} m, rho_sat = {rho_sat:.0} kg/m^3: \
         Vs/(4H) = {f_quarter:.1} Hz (Rayleigh {f_rayleigh:.1} Hz)",
        probe.shear_modulus_pa, probe.shear_strain, probe.thickness_m
    );
    assert!(
        probe.shear_strain < 1e-6,
        "not on the plateau: {}",
        probe.shear_strain
    );

    // The pulse, peaking at the predicted frequency (prototype = model / N), then free vibration.
    // The shear resonance does not depend on the pore fluid's compressibility (the fluid moves
    // with the grains in a shear wave), so the quick fluid of the liquefaction cases serves.
    let speed = quicksand_validation::soil::QUICK_SOUND_SPEED_M_S;
    let steps =
        ((0.005 + RECORD_S) / quicksand_validation::soil::default_column_dt_s(speed)).ceil() as u64;
    let text = quicksand_validation::soil::default_column(
        speed,
        steps,
        &format!(
            r#"{{ kind = "ricker", amplitude_g = {AMPLITUDE_G}, peak_frequency_hz = {} }}"#,
            f_quarter / G_LEVEL
        ),
    );
    assert!(text.contains("ricker") && text.contains(&format!("steps = {steps}")));
    let s = Scenario::parse(&text, "elastic.toml").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let report = run_coupled(&s, "elastic.toml", dir.path(), dir.path(), &mut |_, _| {}).unwrap();
    let shaking = report.shaking.expect("a shaking run reports its summary");
    // The fundamental: the peak of the lightly smoothed ratio of the top layer's to the base's
    // laboratory acceleration where the pulse carries at least half its peak spectral
    // amplitude (0.55 to 1.55 times its peak frequency), so that the second mode (above twice
    // the fundamental) and the ratio of small numbers at the band's edges are left out.
    let (times, surface, base_acc) = top_layer_and_base(dir.path());
    let options = SpectralOptions {
        min_frequency_hz: 0.3 * f_quarter,
        max_frequency_hz: 3.0 * f_quarter,
        base_threshold: 0.5,
        smoothing: SpectralSmoothing::MovingAverage { half_width_bins: 1 },
    };
    let sr = spectral_ratio(&times, &surface, &base_acc, &options).unwrap();
    eprintln!(
        "spectral ratio peak {:.2} at {:.1} Hz (resolution {:.0} Hz): {:?}",
        sr.peak_ratio,
        sr.peak_frequency_hz,
        1.0 / RECORD_S,
        sr.frequencies_hz
            .iter()
            .zip(&sr.ratio)
            .map(|(f, r)| format!("{f:.0}:{r:.2}"))
            .collect::<Vec<_>>()
    );
    let err = (sr.peak_frequency_hz - f_quarter).abs() / f_quarter;
    assert!(
        err <= TOL,
        "spectral peak {:.1} Hz vs Vs/(4H) = {f_quarter:.1} Hz: {:.1} % off",
        sr.peak_frequency_hz,
        100.0 * err
    );
    // A resonance, not a flat ratio of noise: an elastic layer amplifies its base motion there.
    assert!(sr.peak_ratio > 2.0, "peak ratio {}", sr.peak_ratio);
    // And the response stays that of the weak case: r_u below 0.3 (the issue's), contacts
    // intact.
    for l in &shaking.layers {
        assert!(l.peak_pore_pressure_ratio.is_some_and(|r| r < 0.3), "{l:?}");
    }
    assert!(shaking.min_coordination > 0.95 * shaking.initial_coordination);
}

/// (times, top layer's laboratory acceleration, base acceleration) from `layers.csv` (raw).
fn top_layer_and_base(dir: &std::path::Path) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let text = std::fs::read_to_string(dir.join("layers.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (t, k, a, b) = (
        col("time_s"),
        col("layer"),
        col("acceleration_x_lab_m_s2"),
        col("base_acceleration_m_s2"),
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    let top = rows.iter().map(|r| r[k]).fold(0.0, f64::max);
    let rows: Vec<&Vec<f64>> = rows.iter().filter(|r| r[k] == top).collect();
    (
        rows.iter().map(|r| r[t]).collect(),
        rows.iter().map(|r| r[a]).collect(),
        rows.iter().map(|r| r[b]).collect(),
    )
}
