//! The physics the seed paper's two cases must show (issue 5, item 6), on the embedded default
//! column (400 loose grains, porosity ~0.44, in a 6 mm x 6 mm periodic column on a rough base,
//! a 50-g centrifuge model; docs/soil.md, section 6), shaken by 5 cycles (one ramp cycle each
//! way) of a 2 Hz prototype sine (100 Hz in the model).
//!
//! - strong shaking (0.3 g): r_u >= 0.9 over the upper third of the deposit, the vertical
//!   effective stress there below 10 % of its initial value, its mean coordination down by more
//!   than half, the surface acceleration degraded after liquefaction (its amplification of the
//!   base input lower in the last full cycle than in any cycle up to the top layer's
//!   liquefaction), and (long case) after the shaking the excess pore pressure falls in every
//!   layer, in the topmost before the one below it, while the surface settles;
//! - weak shaking (0.025 g): peak r_u below 0.3 at every depth and the coordination within 10 %
//!   of its initial value. At the issue's example amplitude, 0.05 g, this loose deposit (a
//!   contractive one, chosen so that the strong case liquefies) already builds r_u = 0.20-0.38,
//!   deepest to shallowest, over five cycles: "weak" is half that here (docs/soil.md, section 6).
//!
//! The thresholds are the issue's (they paraphrase the seed paper's findings and the usual
//! liquefaction criterion r_u >= 0.9); pore pressures and effective stresses are the ones
//! filtered over the column's acoustic period (docs/soil.md, section 5), as in the run's summary.
//! The quick cases run the column's fluid at 30 m/s (`QUICK_SOUND_SPEED_M_S`, Skempton's B 0.76)
//! instead of the shipped 80 m/s (B 0.96), 2.7 times fewer fluid steps: in the sound-speed
//! study of docs/soil.md, section 10, peak r_u agreed within 2 % between the two and the time to
//! r_u = 0.9 within 16 %, far inside these thresholds. They take about two minutes each in an
//! optimised build on two cores. The long cases run the shipped fluid.

use std::collections::BTreeMap;
use std::path::Path;

use quicksand_run::coupled::run_coupled;
use quicksand_scenario::Scenario;
use quicksand_validation::soil::{
    default_column_dt_s, QUICK_SOUND_SPEED_M_S, SHIPPED_SOUND_SPEED_M_S,
};

/// The embedded default scenario (docs/soil.md, section 6) at sound speed `sound_speed_m_s`
/// (m/s) with the base amplitude, the number of cycles and the dissipation time (s, model time)
/// replaced.
fn scenario(sound_speed_m_s: f64, amplitude_g: f64, cycles: u32, dissipation_s: f64) -> String {
    let dt = default_column_dt_s(sound_speed_m_s);
    let steps = ((0.005 + 0.01 * cycles as f64 + dissipation_s) / dt).ceil() as u64 + 2;
    let out = quicksand_validation::soil::default_column(
        sound_speed_m_s,
        steps,
        &format!(
            r#"{{ kind = "sine", amplitude_g = {amplitude_g}, frequency_hz = 2.0, cycles = {cycles} }}"#
        ),
    );
    assert!(
        out.contains(&format!("cycles = {cycles}")) && out.contains(&format!("steps = {steps}"))
    );
    out
}

/// One layer's smoothed history: (time, r_u, sigma'_v, coordination, lab acceleration, base
/// acceleration, settlement).
type Row = (f64, f64, f64, f64, f64, f64, f64);

fn histories(dir: &Path) -> BTreeMap<usize, Vec<Row>> {
    let text = std::fs::read_to_string(dir.join("layers_smoothed.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (t, k, ru, sv, z, a, ab, s) = (
        col("time_s"),
        col("layer"),
        col("pore_pressure_ratio"),
        col("vertical_effective_stress_pa"),
        col("coordination"),
        col("acceleration_x_lab_m_s2"),
        col("base_acceleration_m_s2"),
        col("surface_settlement_m"),
    );
    let mut out: BTreeMap<usize, Vec<Row>> = BTreeMap::new();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let num = |i: usize| f[i].parse::<f64>().unwrap_or(f64::NAN);
        out.entry(f[k].parse().unwrap()).or_default().push((
            num(t),
            num(ru),
            num(sv),
            num(z),
            num(a),
            num(ab),
            num(s),
        ));
    }
    out
}

struct Case {
    layers: BTreeMap<usize, Vec<Row>>,
    summary: quicksand_soil::layers::ShakingSummary,
    upper_third: Vec<usize>,
    shaking_start_s: f64,
    shaking_end_s: f64,
    cycles: u32,
}

fn run(sound_speed_m_s: f64, amplitude_g: f64, cycles: u32, dissipation_s: f64) -> Case {
    run_text(
        &scenario(sound_speed_m_s, amplitude_g, cycles, dissipation_s),
        cycles,
    )
}

/// Runs the scenario `text` (a sine of `cycles` cycles) in a temporary folder.
fn run_text(text: &str, cycles: u32) -> Case {
    let dir = tempfile::tempdir().unwrap();
    let s = Scenario::parse(text, "column.toml").unwrap();
    let report = run_coupled(&s, "column.toml", dir.path(), dir.path(), &mut |_, _| {}).unwrap();
    let summary = report.shaking.unwrap();
    let layers = histories(dir.path());
    assert_eq!(layers.len(), summary.layers.len());
    let derived: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("derived.json")).unwrap()).unwrap();
    let soil = &derived["soil"];
    let base = soil["layers"]["z_base_m"].as_f64().unwrap();
    let thickness = soil["layers"]["thickness_m"].as_f64().unwrap();
    let count = soil["layers"]["count"].as_u64().unwrap() as usize;
    let top = base + thickness * count as f64;
    // Layers whose mid-height lies in the upper third of the deposit.
    let upper_third: Vec<usize> = summary
        .layers
        .iter()
        .enumerate()
        .filter(|(_, l)| l.z_mid_m > top - (top - base) / 3.0)
        .map(|(k, _)| k)
        .collect();
    assert!(!upper_third.is_empty() && count >= 3, "{count} layers");
    let dt = derived["derived"]["units"]["dt_s"].as_f64().unwrap();
    let sched = &soil["schedule"];
    let start = sched["rest_steps"].as_f64().unwrap() * dt;
    Case {
        layers,
        summary,
        upper_third,
        shaking_start_s: start,
        shaking_end_s: start + sched["shaking_steps"].as_f64().unwrap() * dt,
        cycles,
    }
}

/// The top layer's records.
fn top(c: &Case) -> &[Row] {
    &c.layers[c.layers.keys().last().unwrap()]
}

/// The record nearest to time `t_s`.
fn at(h: &[Row], t_s: f64) -> Row {
    *h.iter()
        .min_by(|a, b| (a.0 - t_s).abs().total_cmp(&(b.0 - t_s).abs()))
        .unwrap()
}

#[test]
fn strong_shaking_liquefies_the_upper_third_and_degrades_the_surface_motion() {
    check_strong(&run(QUICK_SOUND_SPEED_M_S, 0.3, 5, 0.0));
}

/// The checks of the strong case: r_u and coordination in every layer of the upper third,
/// sigma'_v of the upper third as one region, and the surface motion degraded after
/// liquefaction.
///
/// The issue asks that "the vertical effective stress there" (over the upper third) fall below
/// 10 %: the region's Love-Weber stress. The layers clip their branch vectors to their slabs
/// and have equal thickness, so the region's stress is the mean of its layers' stresses. Each
/// layer's own minimum is printed beside it; in the larger columns the topmost layer alone (the
/// top 2.5 grain diameters, next to the drained surface) stays at 12 % (docs/soil.md, section
/// 6).
fn check_strong(c: &Case) {
    for &k in &c.upper_third {
        let h = &c.layers[&k];
        let (sv0, z0) = (h[0].2, h[0].3);
        let peak_ru = h.iter().map(|r| r.1).fold(f64::NEG_INFINITY, f64::max);
        let min_sv = h.iter().map(|r| r.2).fold(f64::INFINITY, f64::min);
        let min_z = h.iter().map(|r| r.3).fold(f64::INFINITY, f64::min);
        println!(
            "layer {k}: peak r_u {peak_ru:.3}, min sigma'_v / sigma'_v0 {:.3}, min Z / Z0 {:.3}",
            min_sv / sv0,
            min_z / z0
        );
        assert!(peak_ru >= 0.9, "layer {k}: peak r_u {peak_ru}");
        assert!(
            min_z < 0.5 * z0,
            "layer {k}: min coordination {min_z} of {z0}"
        );
    }
    let records = c.layers[&c.upper_third[0]].len();
    let region: Vec<f64> = (0..records)
        .map(|i| {
            c.upper_third.iter().map(|k| c.layers[k][i].2).sum::<f64>() / c.upper_third.len() as f64
        })
        .collect();
    let min_region = region.iter().copied().fold(f64::INFINITY, f64::min);
    println!(
        "upper third (layers {:?}): min sigma'_v / sigma'_v0 {:.3}",
        c.upper_third,
        min_region / region[0]
    );
    assert!(
        min_region < 0.1 * region[0],
        "upper third: min sigma'_v {min_region} of {}",
        region[0]
    );
    // Surface amplification of the base input (peak over peak) per cycle.
    let top = top(c);
    let period = (c.shaking_end_s - c.shaking_start_s) / c.cycles as f64;
    let amplification = |cycle: u32| {
        let lo = c.shaking_start_s + cycle as f64 * period;
        let seg = top.iter().filter(|r| r.0 >= lo && r.0 < lo + period);
        let (s, b) = seg.fold((0.0f64, 0.0f64), |(s, b), r| {
            (s.max(r.4.abs()), b.max(r.5.abs()))
        });
        s / b
    };
    let amp: Vec<f64> = (0..c.cycles).map(amplification).collect();
    let liquefied = top
        .iter()
        .find(|r| r.1 >= 0.9)
        .map(|r| ((r.0 - c.shaking_start_s) / period).floor() as u32)
        .unwrap();
    println!("surface amplification per cycle {amp:.3?}, top layer liquefied in cycle {liquefied}");
    // The last cycle at full amplitude (the one before the ramp-down) against the cycles before
    // the top layer liquefied.
    let last_full = c.cycles - 2;
    assert!(liquefied < last_full, "liquefied only in cycle {liquefied}");
    let before = amp[..liquefied as usize + 1]
        .iter()
        .fold(0.0f64, |a, &b| a.max(b));
    assert!(
        amp[last_full as usize] < before,
        "surface motion not degraded: {amp:?}"
    );
}

/// Long (about 4-5 minutes on two cores): `cargo test --release -p quicksand-validation --test
/// liquefaction -- --ignored`. In the 0.105 s after the shaking (the default run) the excess pore pressure falls in
/// every layer (r_u by more than 0.05) and the surface settles further. The fall is slow: a
/// liquefied deposit reconsolidates by sedimentation, with a solidification front rising from
/// the base (Florin and Ivanov 1961; Scott 1986, Geotechnique 36:179), so the lowest layer
/// loses its excess pressure early, not at the rate H^2 / c_v of the intact skeleton. At the
/// top, the drainage starts at the drained surface and works downward: the topmost layer loses
/// a tenth of its excess pore pressure (r_u over its value at the end of the shaking) before the
/// layer below it does.
#[test]
#[ignore]
fn after_strong_shaking_the_pore_pressure_dissipates_and_the_surface_settles() {
    let c = run(SHIPPED_SOUND_SPEED_M_S, 0.3, 5, 0.105);
    let mut tenth_lost_s = Vec::new();
    for (k, h) in &c.layers {
        let (shaken, end) = (at(h, c.shaking_end_s), *h.last().unwrap());
        let tenth = h
            .iter()
            .find(|r| r.0 > c.shaking_end_s && r.1 < 0.9 * shaken.1)
            .map_or(f64::INFINITY, |r| r.0 - c.shaking_end_s);
        println!(
            "layer {k}: r_u {:.3} at the end of the shaking, {:.3} at the end; a tenth lost {:.4} s after the shaking",
            shaken.1, end.1, tenth
        );
        assert!(
            end.1 < shaken.1 - 0.05,
            "layer {k}: r_u {} -> {}",
            shaken.1,
            end.1
        );
        tenth_lost_s.push(tenth);
    }
    let n = tenth_lost_s.len();
    assert!(
        tenth_lost_s[n - 1] < tenth_lost_s[n - 2],
        "the topmost layer drains after the one below it: {tenth_lost_s:?}"
    );
    let top = top(&c);
    let (shaken, end) = (at(top, c.shaking_end_s), *top.last().unwrap());
    println!("settlement {:.3e} -> {:.3e} m", shaken.6, end.6);
    assert!(end.6 > shaken.6 && shaken.6 > 0.0, "no settlement");
}

#[test]
fn weak_shaking_leaves_the_deposit_intact() {
    check_weak(&run(QUICK_SOUND_SPEED_M_S, 0.025, 5, 0.0));
}

/// The checks of the weak case: peak r_u below 0.3 at every depth, coordination within 10 %.
fn check_weak(c: &Case) {
    for (k, h) in &c.layers {
        let peak_ru = h.iter().map(|r| r.1).fold(f64::NEG_INFINITY, f64::max);
        println!("layer {k}: peak r_u {peak_ru:.3}");
        assert!(peak_ru < 0.3, "layer {k}: peak r_u {peak_ru}");
    }
    let (z0, z_min) = (c.summary.initial_coordination, c.summary.min_coordination);
    println!("deposit coordination {z0:.3} -> min {z_min:.3}");
    assert!(z_min > 0.9 * z0, "coordination {z_min} of {z0}");
}

/// One of the larger columns of `scenarios/` (1,043 grains, six layers, 8 cycles, 0.1 s of
/// drainage), read from the repository.
fn full_scenario(name: &str) -> Case {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(
        text.contains("cycles = 8"),
        "{name}: expected an 8-cycle sine"
    );
    run_text(&text, 8)
}

/// Long (about 11-15 minutes on two cores): `cargo test --release -p quicksand-validation --test
/// liquefaction -- --ignored full_scenario`. The strong case's checks on `scenarios/strong.toml`.
/// The upper third's sigma'_v falls to 6.6 % of its initial value; of its two layers, the
/// topmost (the top 2.5 mm, its mid-height 1.2 grain diameters below the surface) reaches
/// r_u = 0.94 and 12 % on its own, the one below 5 % (docs/soil.md, section 6).
#[test]
#[ignore = "long: the full strong scenario"]
fn full_scenario_strong() {
    check_strong(&full_scenario("strong.toml"));
}

/// Long (about 8 minutes on two cores): `cargo test --release -p quicksand-validation --test
/// liquefaction -- --ignored full_scenario`. The weak case's checks on `scenarios/weak.toml`.
#[test]
#[ignore = "long: the full weak scenario"]
fn full_scenario_weak() {
    check_weak(&full_scenario("weak.toml"));
}
