//! The total-stress closure of the saturated column (issue 21, item 1; module documentation of
//! `quicksand_validation::closure`): |r_u - (1 - sigma'_v / sigma'_v0)| <= 0.05 in every
//! layer, at rest and during shaking, sigma'_v0 the computed buoyant overburden.
//!
//! - `column_closure_at_rest` (quick): a 150-grain column of the default deposit at the end of
//!   its rest after saturation;
//! - `column_closure_strong` and `column_closure_weak` (long, `#[ignore]`d): the default column
//!   (`examples/strong_shaking_short.toml`, `examples/weak_shaking_short.toml`) at rest and
//!   during 5 cycles at 0.3 g and 3 cycles at 0.025 g, with the shipped pore fluid (80 m/s).
//!   Both pass there (largest misclosures 0.018-0.047 strong, under 0.003 weak); at 30 m/s,
//!   before the covering rule kept the fluid's density, both were known failures (docs/validation.md,
//!   "Total-stress closure": the grains' vertical inertia, 0.04-0.06 of sigma'_v0 at the
//!   peaks, and the top layer's open fluid balance, -0.193 strong, -0.054 weak).

use quicksand_validation::closure::{column_closure, Closure, CLOSURE_TOLERANCE};
use quicksand_validation::soil::{
    default_scenario_at, QUICK_SOUND_SPEED_M_S, SHIPPED_SOUND_SPEED_M_S,
};

/// The embedded default column at sound speed `sound_speed_m_s` (m/s) with `replacements` (each
/// pattern must occur).
fn column(sound_speed_m_s: f64, replacements: &[(&str, &str)]) -> String {
    let mut s = default_scenario_at(sound_speed_m_s);
    for (from, to) in replacements {
        assert!(s.contains(from), "{from}");
        s = s.replace(from, to);
    }
    s
}

/// |x| <= the closure tolerance (false for NaN).
fn within_tolerance(x: f64) -> bool {
    x.abs() <= CLOSURE_TOLERANCE
}

/// x > 0 (false for NaN).
fn positive(x: f64) -> bool {
    x > 0.0
}

/// Prints every layer's closure and returns the records outside the tolerance.
fn report(name: &str, c: &Closure) -> Vec<String> {
    let mut failures = Vec::new();
    for (k, (rest, (t, l))) in c.worst().iter().enumerate() {
        if !positive(c.sigma_v0_pa[k]) {
            println!("{name} layer {k}: no grains above its mid-height, no r_u");
            continue;
        }
        let r = &c.at_rest[k];
        let shaking = if c.shaking.is_empty() {
            String::new()
        } else {
            format!(
                "; shaking worst {:+.4} at t = {t:.4} s: r_u {:.3} (lattice {:.3}, a_c {:.3}), \
                 1 - sigma'_v/sigma'_v0 {:.3}, I / sigma'_v0 {:+.3}, (W' - W'_0) / sigma'_v0 \
                 {:+.3}",
                l.misclosure(),
                l.pore_pressure_ratio,
                l.lattice_pore_pressure_ratio,
                l.contact_area_ratio,
                l.stress_reduction_ratio,
                l.inertia_ratio,
                l.weight_change_ratio,
            )
        };
        println!(
            "{name} layer {k}: sigma'_v0 {:.1} Pa; at rest r_u {:+.4} (lattice {:+.4}, a_c {:.3}), \
             1 - sigma'_v/sigma'_v0 {:+.4}, |misclosure| {rest:.4}{shaking}",
            c.sigma_v0_pa[k],
            r.pore_pressure_ratio,
            r.lattice_pore_pressure_ratio,
            r.contact_area_ratio,
            r.stress_reduction_ratio,
        );
        if !within_tolerance(*rest) {
            failures.push(format!("{name} layer {k} at rest: {rest:.4}"));
        }
        if !c.shaking.is_empty() && !within_tolerance(l.misclosure()) {
            failures.push(format!(
                "{name} layer {k} at t = {t:.4} s: {:+.4}",
                l.misclosure()
            ));
        }
    }
    failures
}

/// At rest after saturation (the first record, 5 ms after the grains were placed in the
/// fluid) in a 150-grain column of the default deposit (layers of about 1.2 mm up to the mean
/// surface, a 7 mm lattice; the top layer, whose mid-height no grain reaches, has no r_u): the
/// skeleton's pore pressure is at the drained surface's (zero excess) and the Love-Weber
/// sigma'_zz carries the geostatic stress, together within 0.05 of sigma'_v0; each layer's
/// contact-area ratio lies between 0.02 and 0.3 (about 0.1 expected for touching grains at
/// 6 cells per diameter, docs/soil.md, section 4).
#[test]
fn column_closure_at_rest() {
    let text = column(
        QUICK_SOUND_SPEED_M_S,
        &[
            ("grains = 400", "grains = 150"),
            ("cells = [36, 36, 84]", "cells = [36, 36, 42]"),
            ("layer_thickness_m = 2.5e-3", "layer_thickness_m = 1.2e-3"),
        ],
    );
    let dir = tempfile::tempdir().unwrap();
    let c = column_closure(&text, dir.path(), true).unwrap();
    assert!(c.shaking.is_empty());
    let loaded: Vec<_> = c
        .at_rest
        .iter()
        .zip(&c.sigma_v0_pa)
        .filter(|(_, &s0)| s0 > 0.0)
        .collect();
    assert!(loaded.len() >= 3, "{:?}", c.sigma_v0_pa);
    for (l, _) in loaded {
        assert!((0.02..0.3).contains(&l.contact_area_ratio), "{l:?}");
    }
    let failures = report("at rest", &c);
    assert!(failures.is_empty(), "{failures:?}");
}

/// The default column under the strong shaking of `examples/strong_shaking_short.toml`.
#[test]
#[ignore = "long: about 3-8 minutes"]
fn column_closure_strong() {
    let dir = tempfile::tempdir().unwrap();
    let c = column_closure(&column(SHIPPED_SOUND_SPEED_M_S, &[]), dir.path(), false).unwrap();
    assert!(!c.shaking.is_empty());
    let failures = report("strong", &c);
    assert!(failures.is_empty(), "{failures:?}");
}

/// The default column under the weak shaking of `examples/weak_shaking_short.toml`.
#[test]
#[ignore = "long: about 5 minutes; a known failure, docs/validation.md"]
fn column_closure_weak() {
    let dir = tempfile::tempdir().unwrap();
    let text = column(
        SHIPPED_SOUND_SPEED_M_S,
        &[(
            r#"excitation = { kind = "sine", amplitude_g = 0.3, frequency_hz = 2.0, cycles = 5 }"#,
            r#"excitation = { kind = "sine", amplitude_g = 0.025, frequency_hz = 2.0, cycles = 3 }"#,
        )],
    );
    let c = column_closure(&text, dir.path(), false).unwrap();
    assert!(!c.shaking.is_empty());
    let failures = report("weak", &c);
    assert!(failures.is_empty(), "{failures:?}");
}
