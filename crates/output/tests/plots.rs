//! The PNG plots of a shaking run, from a synthetic recorder: every file is written, decodes as
//! a PNG of the documented size and is not blank; degenerate records give an error or a valid
//! figure, never a panic.

use std::f64::consts::PI;
use std::path::Path;

use quicksand_dem::{
    ContactLaw, DVec3, DemConfig, Material, Motion, PairContactLaw, ParticleSpec, System,
};
use quicksand_output::plots::{
    acceleration_height_px, write_shaking_plots, HEIGHT_PX, PLOT_FILES, WIDTH_PX,
};
use quicksand_output::OutputError;
use quicksand_soil::layers::{BaseState, Frame, LayerRecorder, LayerState, Layers};

const LAYERS: usize = 4;
const THICKNESS_M: f64 = 2e-3;

/// `layers` free grains, one per 2 mm layer, in a 4 mm periodic box.
fn system(layers: usize) -> System {
    let specs: Vec<ParticleSpec> = (0..layers)
        .map(|k| {
            ParticleSpec::at_rest(
                4e-4,
                0,
                DVec3::new(2e-3, 2e-3, (k as f64 + 0.5) * THICKNESS_M),
            )
        })
        .collect();
    let mut cfg = DemConfig::new(4e-3, 4e-3, 1e-6, 1e-4);
    cfg.time_step_safety = 1.0;
    System::new(
        cfg,
        vec![Material {
            density_kg_m3: 2650.0,
            youngs_modulus_pa: 1e7,
            poisson_ratio: 0.3,
        }],
        &[PairContactLaw {
            material_a: 0,
            material_b: 0,
            law: ContactLaw::hertz_mindlin(0.5, 0.5),
        }],
        &specs,
        Vec::new(),
    )
    .unwrap()
}

/// A layer state whose buoyant overburden is `overburden_pa`.
fn state(
    z_mid_m: f64,
    u_pa: f64,
    sigma_pa: f64,
    overburden_pa: f64,
    tau_pa: f64,
    coordination: f64,
) -> LayerState {
    LayerState {
        z_mid_m,
        pore_pressure_pa: u_pa,
        fluid_cells: 100,
        vertical_effective_stress_pa: sigma_pa,
        horizontal_effective_stress_pa: 0.5 * sigma_pa,
        shear_stress_xz_pa: tau_pa,
        porosity: 0.4,
        coordination,
        mechanical_coordination: coordination,
        grains: 1,
        buoyant_overburden_pa: overburden_pa,
        contact_area_ratio: 0.0,
    }
}

/// `records` records of 2 Hz shaking over `n` layers, r_u building up to 1 in the upper
/// layers; with `dry_top`, the top layer has sigma'_v0 = 0 (r_u `None`).
fn recorder(records: usize, n: usize, dry_top: bool) -> LayerRecorder {
    let layers = Layers::new(0.0, n as f64 * THICKNESS_M, THICKNESS_M).unwrap();
    let mut rec = LayerRecorder::new(layers, Frame::Laboratory);
    let mut sys = system(n);
    let (f_hz, a_m_s2) = (2.0, 2.0);
    let w = 2.0 * PI * f_hz;
    for i in 0..records {
        let t = i as f64 * 0.01;
        let progress = (t / 1.0).min(1.0);
        {
            let p = sys.particles_mut();
            for j in 0..p.len() {
                if matches!(p.motion[j], Motion::Free) {
                    // Amplified upwards, softening as r_u builds up.
                    let amp = 1.0 + 0.3 * p.position_m[j].z / THICKNESS_M * (1.0 + progress);
                    p.velocity_m_s[j].x = -amp * a_m_s2 / w * (w * t).cos();
                    p.position_m[j].x = 2e-3 - amp * 1e-5 * (w * t - 0.4 * progress).sin();
                }
            }
        }
        sys.invalidate();
        let states = (0..n)
            .map(|k| {
                let depth = (n - k) as f64 - 0.5;
                let sigma0 = if dry_top && k == n - 1 {
                    0.0
                } else {
                    1000.0 * depth
                };
                let ru = (progress * (0.7 + 0.6 * k as f64 / n as f64)).min(1.0);
                let sigma = sigma0 * (1.0 - ru);
                let tau = 0.2 * sigma0 * (1.0 - 0.8 * progress) * (w * t).sin();
                state(
                    (k as f64 + 0.5) * THICKNESS_M,
                    ru * 1000.0 * depth,
                    if i == 0 { sigma0 } else { sigma },
                    sigma0,
                    tau,
                    4.5 - 3.0 * progress,
                )
            })
            .collect();
        let base = BaseState::from_tuple((
            a_m_s2 * (w * t).sin(),
            -a_m_s2 / w * (w * t).cos(),
            -1e-5 * (w * t).sin(),
        ));
        rec.record(t, &sys, states, base).unwrap();
    }
    rec
}

/// Width, height and the number of distinct colours of an 8-bit RGB PNG file.
fn decode(path: &Path) -> (u32, u32, usize) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    let mut colours: Vec<[u8; 3]> = buf[..info.buffer_size()]
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    colours.sort_unstable();
    colours.dedup();
    (info.width, info.height, colours.len())
}

fn check_all(dir: &Path, written: &[std::path::PathBuf], layers: usize) {
    assert_eq!(written.len(), PLOT_FILES.len());
    for (path, name) in written.iter().zip(PLOT_FILES) {
        assert_eq!(path, &dir.join(name));
        let (w, h, colours) = decode(path);
        let expected_h = if name == "acceleration.png" {
            acceleration_height_px(layers)
        } else {
            HEIGHT_PX
        };
        assert_eq!((w, h), (WIDTH_PX, expected_h), "{name}");
        // Text, axes and several line colours: far more than white and black.
        assert!(colours > 8, "{name}: {colours} colours");
    }
    let leftovers: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n.to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

/// Copies the figures into the folder `QUICKSAND_KEEP_PLOTS` names, if set, to look at them.
fn keep(written: &[std::path::PathBuf], prefix: &str) {
    if let Some(folder) = std::env::var_os("QUICKSAND_KEEP_PLOTS") {
        for p in written {
            let name = format!("{prefix}{}", p.file_name().unwrap().to_string_lossy());
            std::fs::copy(p, Path::new(&folder).join(name)).unwrap();
        }
    }
}

#[test]
fn six_valid_non_blank_pngs() {
    let rec = recorder(200, LAYERS, false);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("plots");
    let written = write_shaking_plots(&rec, &[0.0, 0.5, 1.0, 1.99], &out).unwrap();
    check_all(&out, &written, LAYERS);
    keep(&written, "");
    // Rewriting replaces the files in place.
    let again = write_shaking_plots(&rec, &[], &out).unwrap();
    check_all(&out, &again, LAYERS);
    // Many layers: a colour ramp, a taller acceleration figure.
    let many = recorder(120, 12, false);
    let out = dir.path().join("many");
    let written = write_shaking_plots(&many, &[0.3, 1.1], &out).unwrap();
    assert_eq!(acceleration_height_px(12), 1140);
    check_all(&out, &written, 12);
    keep(&written, "many-");
    // More layers than panels: 24 of them are shown.
    let lots = recorder(30, 60, false);
    let out = dir.path().join("lots");
    let written = write_shaking_plots(&lots, &[0.1], &out).unwrap();
    assert_eq!(acceleration_height_px(60), 100 + 80 * 25);
    check_all(&out, &written, 60);
    keep(&written, "lots-");
}

#[test]
fn no_records_is_an_error() {
    let layers = Layers::new(0.0, 8e-3, 2e-3).unwrap();
    let rec = LayerRecorder::new(layers, Frame::Laboratory);
    let dir = tempfile::tempdir().unwrap();
    let e = write_shaking_plots(&rec, &[0.0], dir.path()).unwrap_err();
    assert!(matches!(e, OutputError::Plot { .. }), "{e}");
    assert!(e.to_string().contains("no records"), "{e}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn degenerate_records_still_give_valid_figures() {
    let dir = tempfile::tempdir().unwrap();
    // One record: no accelerations, one point per line.
    let one = recorder(1, LAYERS, false);
    let written = write_shaking_plots(&one, &[5.0], &dir.path().join("one")).unwrap();
    check_all(&dir.path().join("one"), &written, LAYERS);
    keep(&written, "one-");
    // Two records with a layer of undefined r_u and odd profile times.
    let two = recorder(2, LAYERS, true);
    let written = write_shaking_plots(
        &two,
        &[f64::NAN, f64::INFINITY, -1.0],
        &dir.path().join("two"),
    )
    .unwrap();
    check_all(&dir.path().join("two"), &written, LAYERS);
    keep(&written, "two-");
    // Undefined r_u (sigma'_v0 = 0) and constant series below a top layer of absurd values.
    let dry = {
        let layers = Layers::new(0.0, 8e-3, 2e-3).unwrap();
        let mut rec = LayerRecorder::new(layers, Frame::Base);
        let sys = system(LAYERS);
        for i in 0..5 {
            // Then absurd values in the top layer: huge, infinite, NaN.
            let wild = [0.0, 1e305, f64::INFINITY, f64::NAN, -f64::MAX][i];
            let states = (0..LAYERS)
                .map(|k| {
                    let v = if k == LAYERS - 1 { wild } else { 0.0 };
                    state((k as f64 + 0.5) * THICKNESS_M, v, v, v, v, 4.0 + v)
                })
                .collect();
            rec.record(i as f64, &sys, states, BaseState::default())
                .unwrap();
        }
        rec
    };
    let written = write_shaking_plots(&dry, &[2.0], &dir.path().join("dry")).unwrap();
    check_all(&dir.path().join("dry"), &written, LAYERS);
    keep(&written, "dry-");
}

#[test]
fn unwritable_folder_names_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let blocker = dir.path().join("file");
    std::fs::write(&blocker, b"x").unwrap();
    let e =
        write_shaking_plots(&recorder(3, LAYERS, false), &[], &blocker.join("sub")).unwrap_err();
    assert!(e.to_string().contains("file"), "{e}");
}

#[test]
fn the_outputs_reference_names_every_plot() {
    let doc = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/outputs.md"),
    )
    .unwrap();
    let mut on = false;
    let mut named = Vec::new();
    for line in doc.lines() {
        if let Some(h) = line.strip_prefix("## ") {
            on = h.starts_with("Shaking runs: PNG plots");
            continue;
        }
        if let Some(rest) = line.strip_prefix("| `").filter(|_| on) {
            named.push(rest.split('`').next().unwrap().to_string());
        }
    }
    assert_eq!(named, PLOT_FILES);
}
