//! The scenario reader, `quicksand check` and the grain CSV reader (`grains.file`) return
//! errors, never panic, on arbitrary or mutated input.

use proptest::prelude::*;
use quicksand_scenario::check::check_text;
use quicksand_scenario::cost::ThroughputChoice;
use quicksand_scenario::grain_file::parse_grains;
use quicksand_scenario::{Scenario, FLUID_EXAMPLE};

fn check(text: &str) {
    if let Ok(s) = Scenario::parse(text, "fuzz.toml") {
        let _ = s.derive("fuzz.toml");
    }
    let _ = check_text(text, "fuzz.toml", ThroughputChoice::Skip);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn arbitrary_text_never_panics(text in ".{0,400}") {
        check(&text);
    }

    #[test]
    fn mutated_default_never_panics(pos in 0usize..4000, len in 0usize..12, insert in ".{0,8}") {
        let base = FLUID_EXAMPLE;
        let pos = pos.min(base.len());
        let end = (pos + len).min(base.len());
        if base.is_char_boundary(pos) && base.is_char_boundary(end) {
            let mutated = format!("{}{}{}", &base[..pos], insert, &base[end..]);
            check(&mutated);
        }
    }

    #[test]
    fn arbitrary_grain_csv_never_panics(text in "\\PC{0,300}") {
        let _ = parse_grains(&text, "fuzz.csv");
    }

    #[test]
    fn mutated_grain_csv_never_panics(pos in 0usize..200, len in 0usize..8, insert in "[0-9a-z,.eE+\\-\n ]{0,8}") {
        let base = "x,y,z,radius,density,fixed,vx,vy,vz,wx,wy,wz\n\
                    1e-4,2e-4,3e-4,5e-5,2650,0,0,0,0,0,0,0\n\
                    4e-4,2e-4,3e-4,6e-5,2650,1,1e-3,0,0,0,0,1\n";
        let pos = pos.min(base.len());
        let end = (pos + len).min(base.len());
        assert!(parse_grains(base, "fuzz.csv").is_ok());
        let mutated = format!("{}{}{}", &base[..pos], insert, &base[end..]);
        let _ = parse_grains(&mutated, "fuzz.csv");
    }

    #[test]
    fn numeric_values_never_panic(v in prop_oneof![
        Just(f64::NAN), Just(f64::INFINITY), Just(-0.0), Just(1e308), Just(-1e308),
        any::<f64>(), -10.0f64..10.0
    ], key in prop::sample::select(vec![
        "density_kg_m3", "kinematic_viscosity_m2_s", "dx_m", "tau", "max_velocity_m_s", "radius_m"
    ])) {
        let line_start = FLUID_EXAMPLE.find(&format!("{key} =")).unwrap();
        let line_end = line_start + FLUID_EXAMPLE[line_start..].find('\n').unwrap();
        let replaced = format!(
            "{}{key} = {v:?}{}",
            &FLUID_EXAMPLE[..line_start],
            &FLUID_EXAMPLE[line_end..]
        );
        check(&replaced.replace("NaN", "nan"));
    }
}
