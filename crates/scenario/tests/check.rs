//! `quicksand check` in the library: every problem at once, located and explained; the schema
//! agrees with the reader; derived quantities and cost for a valid scenario.

use quicksand_scenario::check::{check_text, nearest, CheckReport};
use quicksand_scenario::cost::ThroughputChoice;
use quicksand_scenario::schema::key_rows;
use quicksand_scenario::{Scenario, DEFAULT_SCENARIO, FLUID_EXAMPLE};

fn check(text: &str) -> CheckReport {
    check_text(text, "s.toml", ThroughputChoice::Skip)
}

fn keys(r: &CheckReport) -> Vec<&str> {
    r.problems.iter().map(|p| p.key.as_str()).collect()
}

#[test]
fn the_default_shaking_scenario_is_runnable_without_warnings() {
    let r = check(DEFAULT_SCENARIO);
    assert!(r.runnable(), "{:?}", r.problems);
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
}

#[test]
fn a_shaking_run_too_short_for_its_shaking_or_with_the_wrong_gravity_is_refused() {
    let r = check(&DEFAULT_SCENARIO.replace("steps = 133336", "steps = 1000"));
    assert!(keys(&r).contains(&"run.steps"), "{:?}", r.problems);
    let r = check(&DEFAULT_SCENARIO.replace("-490.3325", "-9.81"));
    assert!(
        keys(&r).contains(&"grains.gravity_m_s2"),
        "{:?}",
        r.problems
    );
    let r = check(&DEFAULT_SCENARIO.replace("cells = [36, 36, 84]", "cells = [36, 36, 50]"));
    assert!(keys(&r).contains(&"domain.cells"), "{:?}", r.problems);
    let r = check(&DEFAULT_SCENARIO.replace("sound_speed_m_s = 80.0", "sound_speed_m_s = 5.0"));
    assert!(r.runnable(), "{:?}", r.problems);
    assert!(
        r.warnings.iter().any(|w| w.message.contains("K_f / (n M)")),
        "{:?}",
        r.warnings
    );
}

/// Terzaghi's time to 90 % (or the stop fraction) is reported as T_v H^2 / c_v;
/// `shaking.stop_at_dissipated_fraction` must lie in (0, 1), and a run.steps that ends before
/// Terzaghi's time to it is warned about, naming the steps that reach it.
#[test]
fn the_stop_fraction_is_checked_against_terzaghis_time() {
    let terzaghi = |r: &CheckReport, what: &str| {
        r.quantities
            .iter()
            .find(|q| q.name.starts_with(what))
            .and_then(|q| q.si)
            .unwrap_or_else(|| panic!("{what} is reported: {:?}", r.quantities))
    };
    let r = check(DEFAULT_SCENARIO);
    let t90 = terzaghi(&r, "Terzaghi time to U = 90 %");
    let drainage = terzaghi(&r, "drainage time H^2 / c_v");
    assert!((t90 / drainage - 0.848).abs() < 1e-3, "{t90} {drainage}");
    let with = |fraction: &str, steps: &str| {
        DEFAULT_SCENARIO
            .replace("steps = 133336", &format!("steps = {steps}"))
            .replace(
                "layer_thickness_m = 2.5e-3",
                &format!("layer_thickness_m = 2.5e-3\nstop_at_dissipated_fraction = {fraction}"),
            )
    };
    for bad in ["1.0", "0.0", "1.5", "-0.2"] {
        let r = check(&with(bad, "600000"));
        assert!(
            keys(&r).contains(&"shaking.stop_at_dissipated_fraction"),
            "{bad}: {:?}",
            r.problems
        );
    }
    let r = check(&with("0.9", "600000"));
    assert!(
        r.runnable() && r.warnings.is_empty(),
        "{:?} {:?}",
        r.problems,
        r.warnings
    );
    // The default's 0.105 s of dissipation is shorter than Terzaghi's t_90 of about 0.147 s.
    let r = check(&with("0.9", "133336"));
    assert!(r.runnable(), "{:?}", r.problems);
    let w: Vec<_> = r.warnings.iter().filter(|w| w.key == "run.steps").collect();
    assert_eq!(w.len(), 1, "{:?}", r.warnings);
    assert!(
        w[0].message.contains("give run.steps >="),
        "{}",
        w[0].message
    );
    // A lower fraction is reached sooner: 50 % at T_v = 0.197.
    let r = check(&with("0.5", "133336"));
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    let t50 = terzaghi(&r, "Terzaghi time to U = 50 %");
    assert!((t50 / drainage - 0.1967).abs() < 1e-3, "{t50}");
}

/// Skempton's B = 1 / (1 + n M / K_f) is reported; a fluid too compliant for a saturated
/// sample (B < 0.95) is warned about on `fluid.sound_speed_m_s`, with the sound speed that
/// gives 0.95, and the default's 80 m/s is not.
#[test]
fn skempton_b_is_reported_and_a_compliant_fluid_is_warned_about() {
    let b = |r: &CheckReport| {
        r.quantities
            .iter()
            .find(|q| q.name.starts_with("Skempton's B"))
            .and_then(|q| q.si)
            .expect("Skempton's B is reported")
    };
    let r = check(DEFAULT_SCENARIO);
    assert!((0.95..1.0).contains(&b(&r)), "{}", b(&r));
    let text = DEFAULT_SCENARIO
        .replace("sound_speed_m_s = 80.0", "sound_speed_m_s = 30.0")
        .replace("steps = 133336", "steps = 50000");
    let r = check(&text);
    assert!(r.runnable(), "{:?}", r.problems);
    assert!(b(&r) < 0.95, "{}", b(&r));
    let w: Vec<_> = r
        .warnings
        .iter()
        .filter(|w| w.message.contains("Skempton's B"))
        .collect();
    assert_eq!(w.len(), 1, "{:?}", r.warnings);
    assert_eq!(w[0].key, "fluid.sound_speed_m_s");
    assert!(
        w[0].message.contains("m/s gives B = 0.95"),
        "{}",
        w[0].message
    );
}

/// The smallest grain's cells per diameter is reported; partially saturated cells below 12
/// cells per diameter, and momentum exchange below the 5 cells per diameter the drag was
/// measured at, are warned about (docs/coupling.md, "Grain surfaces").
#[test]
fn grain_resolution_is_reported_and_coarse_grids_are_warned_about() {
    let row = |r: &CheckReport| {
        r.quantities
            .iter()
            .find(|q| q.name == "cells per diameter, smallest grain")
            .and_then(|q| q.lattice)
    };
    let r = check(DEFAULT_SCENARIO);
    let d = row(&r).expect("cells per diameter row");
    assert!((5.0..6.0).contains(&d), "{d}");
    let psm = DEFAULT_SCENARIO.replace(
        "[grains]",
        "[coupling]\nmethod = \"partially_saturated_cells\"\n\n[grains]",
    );
    let r = check(&psm);
    assert!(
        r.warnings.iter().any(|w| w.key == "coupling.method"),
        "{:?}",
        r.warnings
    );
    let coarse = DEFAULT_SCENARIO.replace("dx_m = 1.6666666666666667e-4", "dx_m = 2.0e-4");
    let r = check(&coarse);
    assert!(
        r.warnings.iter().any(|w| w.key == "fluid.dx_m"),
        "{:?}",
        r.warnings
    );
}

#[test]
fn the_fluid_example_is_runnable_without_warnings() {
    let r = check(FLUID_EXAMPLE);
    assert!(r.runnable(), "{:?}", r.problems);
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    let names: Vec<&str> = r.quantities.iter().map(|q| q.name.as_str()).collect();
    for n in [
        "lattice spacing dx",
        "time step dt",
        "relaxation time tau",
        "sound speed c_s = C/sqrt(3)",
        "fluid bulk modulus K_f = rho c_s^2",
        "Mach number u_max / c_s",
        "kinematic viscosity nu",
        "cells",
        "fluid cells",
    ] {
        assert!(names.contains(&n), "missing {n} in {names:?}");
    }
    let c = r.cost.unwrap();
    assert_eq!(c.cell_updates, 32.0 * 32.0 * 32.0 * 6000.0);
    assert!(c.memory_bytes.unwrap() > 32 * 32 * 32 * 120);
    assert_eq!(c.vtk_files, 3);
}

#[test]
fn every_problem_is_reported_at_once_with_line_value_and_range() {
    let bad = FLUID_EXAMPLE
        .replace("steps = 6000", "steps = 0")
        .replace("density_kg_m3 = 1000.0", "density_kg_m3 = -1000.0")
        .replace("kinematic_viscosity_m2_s", "kinematic_viscosity")
        .replace("tau = 0.8", "tau = \"fast\"")
        .replace("radius_m = 0.6e-3", "radius_m = -0.6e-3");
    let r = check(&bad);
    assert!(!r.runnable());
    let k = keys(&r);
    for key in [
        "run.steps",
        "fluid.density_kg_m3",
        "fluid.kinematic_viscosity",
        "fluid.kinematic_viscosity_m2_s",
        "fluid.tau",
        "obstacle[0].radius_m",
    ] {
        assert!(k.contains(&key), "{key} not in {k:?}");
    }
    let steps = &r.problems[k.iter().position(|&x| x == "run.steps").unwrap()];
    let line = bad
        .lines()
        .position(|l| l.starts_with("steps = 0"))
        .unwrap()
        + 1;
    assert_eq!(steps.line, Some(line));
    assert_eq!(steps.value.as_deref(), Some("0"));
    assert!(steps.message.contains(">= 1"), "{}", steps.message);
    let unknown = r
        .problems
        .iter()
        .find(|p| p.key == "fluid.kinematic_viscosity")
        .unwrap();
    assert!(
        unknown
            .message
            .contains("did you mean `fluid.kinematic_viscosity_m2_s`"),
        "{unknown}"
    );
    let tau = r.problems.iter().find(|p| p.key == "fluid.tau").unwrap();
    assert!(
        tau.message.contains("expected number, found a string"),
        "{tau}"
    );
    let text = tau.to_string();
    assert!(text.starts_with("s.toml:"), "{text}");
}

#[test]
fn typos_suggest_the_nearest_key_and_variant() {
    assert_eq!(nearest("dx_mm", &["dx_m", "tau"]), Some("dx_m"));
    assert_eq!(
        nearest("density", &["density_kg_m3"]),
        Some("density_kg_m3")
    );
    assert_eq!(nearest("zzz", &["dx_m", "tau"]), None);
    let r = check(&FLUID_EXAMPLE.replace("[domain]", "[domian]"));
    assert!(
        r.problems
            .iter()
            .any(|p| p.message.contains("did you mean `domain`")),
        "{:?}",
        r.problems
    );
    let r = check(&FLUID_EXAMPLE.replace("kind = \"trt\"", "kind = \"trtt\""));
    let p = &r.problems[0];
    assert_eq!(p.key, "fluid.collision.kind");
    assert!(p.message.contains("did you mean \"trt\""), "{p}");
    let r = check(&FLUID_EXAMPLE.replace("[run]", "[run]\ntau = 0.7"));
    assert!(
        r.problems
            .iter()
            .any(|p| p.key == "run.tau" && p.message.contains("fluid.tau")),
        "{:?}",
        r.problems
    );
}

#[test]
fn syntax_errors_give_their_line() {
    let r = check("[run]\nsteps = = 3\n");
    assert_eq!(r.problems.len(), 1);
    assert_eq!(r.problems[0].line, Some(2));
    assert!(r.problems[0].message.contains("not valid TOML"));
}

#[test]
fn groups_types_and_cross_key_rules() {
    let both = FLUID_EXAMPLE.replace("tau = 0.8", "tau = 0.8\ndt_s = 1e-4");
    let r = check(&both);
    assert!(
        r.problems[0].message.contains("exactly one of"),
        "{:?}",
        r.problems
    );
    let none = FLUID_EXAMPLE.replace("dx_m = 5.0e-5", "");
    assert!(check(&none).problems[0]
        .message
        .contains("missing the resolution"));
    let float_steps = FLUID_EXAMPLE.replace("steps = 6000", "steps = 6e3");
    assert!(check(&float_steps).problems[0]
        .message
        .contains("whole number"));
    let unpaired = FLUID_EXAMPLE.replace(
        "cells = [32, 32, 32]",
        "cells = [32, 32, 32]\nx_min = { kind = \"no_slip\" }",
    );
    let r = check(&unpaired);
    assert_eq!(keys(&r), ["domain.x_max"], "{:?}", r.problems);
    let normal = FLUID_EXAMPLE.replace(
        "cells = [32, 32, 32]",
        "cells = [32, 32, 32]\nz_min = { kind = \"no_slip\" }\nz_max = { kind = \"moving_wall\", velocity_m_s = [0.0, 0.0, 1e-3] }",
    );
    assert_eq!(keys(&check(&normal)), ["domain.z_max.velocity_m_s"]);
    let mach = FLUID_EXAMPLE.replace("max_velocity_m_s = 1.0e-2", "max_velocity_m_s = 1.0");
    let r = check(&mach);
    assert!(
        r.problems[0].message.contains("Mach number"),
        "{:?}",
        r.problems
    );
    assert!(r.problems[0].line.is_some());
}

#[test]
fn doubtful_choices_are_warned() {
    let coarse = FLUID_EXAMPLE.replace("radius_m = 0.6e-3", "radius_m = 0.1e-3");
    let r = check(&coarse);
    assert!(r.runnable());
    assert!(
        r.warnings.iter().any(|w| w.key == "obstacle[0].radius_m"),
        "{:?}",
        r.warnings
    );
    let outside = FLUID_EXAMPLE.replace(
        "center_m = [0.8e-3, 0.8e-3, 0.8e-3]",
        "center_m = [1.0, 1.0, 1.0]",
    );
    assert!(check(&outside)
        .warnings
        .iter()
        .any(|w| w.message.contains("no effect")));
    let still = FLUID_EXAMPLE.replace("body_force_n_m3 = [50.0, 0.0, 0.0]", "");
    assert!(check(&still)
        .warnings
        .iter()
        .any(|w| w.message.contains("nothing drives")));
}

#[test]
fn schema_and_reader_agree_in_both_directions() {
    // Every key the schema lists is accepted by the reader ...
    let full = r#"
[run]
steps = 10
csv_every_steps = 5
vtk_every_steps = 5
guard_every_steps = 5
checkpoint_every_steps = 0
checkpoint_every_minutes = 30.0
stop_after = "end"
[domain]
cells = [4, 4, 4]
x_min = { kind = "pressure", excess_pressure_pa = 0.0 }
x_max = { kind = "pressure", excess_pressure_pa = 0.0 }
y_min = { kind = "no_slip" }
y_max = { kind = "moving_wall", velocity_m_s = [1e-4, 0.0, 0.0] }
z_min = { kind = "periodic" }
z_max = { kind = "periodic" }
[fluid]
density_kg_m3 = 1000.0
kinematic_viscosity_m2_s = 1e-6
cells_per_length = { length_m = 1e-3, cells = 10.0 }
sound_speed_m_s = 0.5
max_velocity_m_s = 1e-3
collision = { kind = "trt", magic = 0.25 }
body_force_n_m3 = [1.0, 0.0, 0.0]
[[obstacle]]
shape = "sphere"
center_m = [2e-4, 2e-4, 2e-4]
radius_m = 1e-4
[[obstacle]]
shape = "box"
min_m = [0.0, 0.0, 0.0]
max_m = [1e-4, 1e-4, 1e-4]
[grains]
file = "grains.csv"
density_kg_m3 = 2650.0
youngs_modulus_pa = 1e7
poisson_ratio = 0.3
restitution = 0.6
friction = 0.4
gravity_m_s2 = [0.0, 0.0, -9.81]
time_step_s = 1e-6
[[grain]]
center_m = [2e-4, 2e-4, 2e-4]
radius_m = 2e-4
density_kg_m3 = 2000.0
fixed = true
velocity_m_s = [0.0, 0.0, 0.0]
angular_velocity_rad_s = [0.0, 0.0, 1.0]
[coupling]
method = "momentum_exchange"
surface = "interpolated"
buoyancy = true
cover_impulse = false
lubrication = { cutoff_cells = 0.667, min_gap_cells = 0.05 }
[[probe]]
kind = "pressure_slab"
z_min_m = 0.0
z_max_m = 1e-4
"#;
    // The grain file the scenario names, written where the check will look for it.
    let dir = tempfile::tempdir().unwrap();
    let grain_file = dir.path().join("grains.csv");
    // Header only: the box has room for the one [[grain]] (two would overlap).
    std::fs::write(&grain_file, "x,y,z,radius\n").unwrap();
    let full_text = full.replace(
        "file = \"grains.csv\"",
        &format!("file = {:?}", grain_file.display().to_string()),
    );
    let full = full_text.as_str();
    // The alternatives of the exactly-one-of groups, and the other collision operator.
    let docs = [
        full.to_string(),
        full.replace(
            "cells_per_length = { length_m = 1e-3, cells = 10.0 }",
            "dx_m = 1e-4",
        )
        .replace("sound_speed_m_s = 0.5", "tau = 0.8")
        .replace("{ kind = \"trt\", magic = 0.25 }", "{ kind = \"bgk\" }"),
        full.replace("sound_speed_m_s = 0.5", "dt_s = 1e-4"),
    ];
    // The soil sections, on the default shaking scenario (they need a consistent column), with
    // every optional key and each variant; the record variant reads a motion file.
    let at2 = dir.path().join("motion.at2");
    std::fs::write(
        &at2,
        "PEER NGA STRONG MOTION DATABASE RECORD\nTEST\nACCELERATION TIME SERIES IN UNITS OF G\n\
         NPTS=    4, DT=   .0050 SEC\n0.0 0.01 -0.01 0.0\n",
    )
    .unwrap();
    let soil = DEFAULT_SCENARIO
        .replace(
            "friction = 0.5                     # loose",
            "friction = 0.5\nseed = 3\nsettling = \"submerged\"\nrough_base = true\n\
             level_height_m = 1.0\nmax_void_ratio = 0.9\nmin_void_ratio = 0.6\n# loose",
        )
        .replace(
            "cycles = 5 }",
            "cycles = 5, ramp_up_cycles = 1, ramp_down_cycles = 1 }\nrecord_every_steps = 10\n\
             profile_times_s = [0.0, 0.05]\npore_pressure_window_s = 0.001\n\
             stop_at_dissipated_fraction = 0.9",
        );
    let sine = "{ kind = \"sine\", amplitude_g = 0.3, frequency_hz = 2.0, cycles = 5, ramp_up_cycles = 1, ramp_down_cycles = 1 }";
    assert!(soil.contains(sine) && soil.contains("seed = 3"));
    let docs = [
        docs.to_vec(),
        vec![
            soil.clone(),
            soil.replace(
                "{ kind = \"uniform\", min_diameter_m = 0.9e-3, max_diameter_m = 1.1e-3 }",
                "{ kind = \"sieve\", basis = \"mass\", points = [{ diameter_m = 0.9e-3, percent_passing = 0.0 }, { diameter_m = 1.1e-3, percent_passing = 100.0 }] }",
            )
            .replace(
                sine,
                "{ kind = \"sines\", components = [{ amplitude_g = 0.3, frequency_hz = 2.0, phase_rad = 0.0 }], duration_s = 0.5, ramp_up_s = 0.1, ramp_down_s = 0.1 }",
            ),
            soil.replace(
                sine,
                "{ kind = \"ricker\", amplitude_g = 0.002, peak_frequency_hz = 5.0 }",
            ),
            soil.replace(
                sine,
                &format!(
                    "{{ kind = \"record\", file = {:?}, format = \"at2\", scale = 1.0, baseline_correction = true }}",
                    at2.display().to_string()
                ),
            ),
        ],
    ]
    .concat();
    for d in &docs {
        Scenario::parse(d, "full").unwrap();
        let r = check(d);
        assert!(r.problems.is_empty(), "{:?}", r.problems);
    }
    let rows = key_rows();
    let in_docs = |path: &str| {
        let leaf = path.rsplit(['.', ']']).next().unwrap();
        docs.iter().any(|d| {
            d.contains(&format!("{leaf} "))
                || d.contains(&format!("[{leaf}]"))
                || d.contains(&format!("[[{leaf}]]"))
        })
    };
    for r in &rows {
        assert!(
            in_docs(&r.path),
            "schema key {} missing from the full scenarios",
            r.path
        );
    }
    // ... and every key the reader writes is in the schema.
    let s = Scenario::parse(full, "full").unwrap();
    let written: toml::Table = toml::from_str(&toml::to_string(&s).unwrap()).unwrap();
    let mut paths = Vec::new();
    collect(&toml::Value::Table(written), "", &mut paths);
    let known: Vec<String> = rows.iter().map(|r| r.path.clone()).collect();
    for p in paths {
        assert!(
            known.contains(&p),
            "the reader writes {p}, which the schema does not list"
        );
    }
}

fn collect(v: &toml::Value, prefix: &str, out: &mut Vec<String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let p = format!("{prefix}{k}");
                let tag = matches!(k.as_str(), "kind" | "shape");
                if !tag {
                    out.push(p.clone());
                }
                collect(v, &format!("{p}."), out);
            }
        }
        toml::Value::Array(a) if a.iter().all(|x| x.is_table()) && !a.is_empty() => {
            let base = prefix.trim_end_matches('.');
            for x in a {
                collect(x, &format!("{base}[]."), out);
            }
        }
        _ => {}
    }
}

const COUPLED: &str = r#"
[run]
steps = 100
[domain]
cells = [16, 16, 16]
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
center_m = [8e-4, 8e-4, 8e-4]
radius_m = 4e-4
"#;

#[test]
fn coupled_scenarios_get_grain_quantities_and_grain_problems() {
    let r = check(COUPLED);
    assert!(r.problems.is_empty(), "{:?}", r.problems);
    let names: Vec<&str> = r.quantities.iter().map(|q| q.name.as_str()).collect();
    assert!(
        names.contains(&"DEM sub-steps per coupled step (2 dt)"),
        "{names:?}"
    );
    let small = check(&COUPLED.replace("radius_m = 4e-4", "radius_m = 1.5e-4"));
    assert!(
        small
            .problems
            .iter()
            .any(|p| p.message.contains("2 lattice spacings")),
        "{:?}",
        small.problems
    );
    let outside = check(&COUPLED.replace(
        "center_m = [8e-4, 8e-4, 8e-4]",
        "center_m = [8e-4, 8e-4, 9e-3]",
    ));
    assert!(
        outside
            .problems
            .iter()
            .any(|p| p.message.contains("inside the box")),
        "{:?}",
        outside.problems
    );
    let missing =
        check(&COUPLED.replace("[grains]\n", "[grains]\nfile = \"no_such_grains.csv\"\n"));
    assert!(
        missing.problems.iter().any(|p| p.key == "grains.file"),
        "{:?}",
        missing.problems
    );
}

#[test]
fn grains_placed_into_each_other_or_through_a_wall_are_refused() {
    let base = r#"
[run]
steps = 10
[domain]
cells = [20, 20, 20]
z_min = { kind = "no_slip" }
z_max = { kind = "no_slip" }
[fluid]
density_kg_m3 = 1000.0
kinematic_viscosity_m2_s = 1.0e-6
dx_m = 1.0e-4
tau = 0.8
max_velocity_m_s = 1.0e-3
[grains]
density_kg_m3 = 2650.0
youngs_modulus_pa = 1.0e7
[[grain]]
center_m = [1.0e-3, 1.0e-3, 1.0e-3]
radius_m = 3.0e-4
[[grain]]
center_m = [SECOND]
radius_m = 3.0e-4
"#;
    // Touching with a 0.5 % overlap (a settled contact), across the periodic x seam: fine.
    let ok = base
        .replace("[1.0e-3, 1.0e-3, 1.0e-3]", "[0.2e-3, 1.0e-3, 1.0e-3]")
        .replace("SECOND", "1.603e-3, 1.0e-3, 1.0e-3");
    let r = check(&ok);
    assert!(r.runnable(), "{:?}", r.problems);
    // 20 % overlap across the seam, and a grain 0.1 mm through the base wall: refused, both
    // named.
    let bad = base
        .replace("[1.0e-3, 1.0e-3, 1.0e-3]", "[0.2e-3, 1.0e-3, 1.0e-3]")
        .replace("SECOND", "1.72e-3, 1.0e-3, 1.0e-3")
        + "[[grain]]\ncenter_m = [1.0e-3, 1.5e-3, 0.2e-3]\nradius_m = 3.0e-4\n";
    let r = check(&bad);
    let p = r
        .problems
        .iter()
        .find(|p| p.key == "grains")
        .expect("an overlap problem");
    let v = p.value.clone().unwrap();
    assert!(v.contains("grains 0 and 1 overlap"), "{v}");
    assert!(
        v.contains("grain 2 reaches") && v.contains("z_min wall"),
        "{v}"
    );
}

#[test]
fn the_wall_time_estimate_counts_grains_and_deposition_and_a_deposition_only_run_no_fluid() {
    let r = check_text(
        DEFAULT_SCENARIO,
        "default.toml",
        ThroughputChoice::CachedOrCalibrate,
    );
    let c = r.cost.expect("a runnable scenario has a cost");
    let (w, p) = (c.wall_s.unwrap(), c.wall_parts.unwrap());
    assert!(p.fluid_s > 0.0 && p.grain_surfaces_s > 0.0 && p.dem_s > 0.0);
    assert!(p.deposition_s > 0.0, "the default prepares its deposit");
    let sum = p.fluid_s + p.grain_surfaces_s + p.dem_s + p.deposition_s;
    assert!((w - sum).abs() <= 1e-12 * w, "{w} vs {sum}");
    // 400 grains x 2 sub-steps x 25,000 coupled steps, plus the base grains and the deposition.
    assert!(c.grain_steps > 2.0e7, "{}", c.grain_steps);

    // The interpolated grain surface costs its measured factor more per surface cell.
    let interpolated = DEFAULT_SCENARIO.replace(
        "[grains]",
        "[coupling]\nsurface = \"interpolated\"\n\n[grains]",
    );
    let ri = check_text(
        &interpolated,
        "interpolated.toml",
        ThroughputChoice::CachedOrCalibrate,
    );
    let ci = ri.cost.unwrap();
    let pi = ci.wall_parts.unwrap();
    // Against the DEM part, which shares the calibrated cell rate within one estimate.
    let factor = (pi.grain_surfaces_s / pi.dem_s) / (p.grain_surfaces_s / p.dem_s);
    assert!(
        (factor - quicksand_scenario::cost::INTERPOLATED_SURFACE_COST_FACTOR).abs() < 1e-9,
        "{factor}"
    );
    assert!(ci
        .notes
        .iter()
        .any(|n| n.contains("interpolated grain surface")));

    let only = DEFAULT_SCENARIO.replace("[run]\n", "[run]\nstop_after = \"deposition\"\n");
    let r = check_text(&only, "only.toml", ThroughputChoice::CachedOrCalibrate);
    assert!(r.runnable(), "{:?}", r.problems);
    let c = r.cost.unwrap();
    let p = c.wall_parts.unwrap();
    assert_eq!(c.steps, 0);
    assert_eq!(c.vtk_files, 0);
    assert!(p.fluid_s == 0.0 && p.grain_surfaces_s == 0.0 && p.dem_s == 0.0);
    assert!(p.deposition_s > 0.0);

    let stray = FLUID_EXAMPLE.replace("[run]\n", "[run]\nstop_after = \"deposition\"\n");
    assert!(keys(&check(&stray)).contains(&"run.stop_after"));
}
