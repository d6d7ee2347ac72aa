//! Checkpoint files: exact restart through a file for the fluid alone, the grains alone and the
//! coupled model; rotation of the last good file; refusal, with the path named, of truncated,
//! corrupted, other-version and other-scenario files; nothing overwritten on failure.

use std::path::Path;

use quicksand_dem::{
    ContactLaw, DVec3, DemConfig, Material, Motion, PairContactLaw, ParticleSpec, RollingModel,
    System, Wall, WallMotion,
};
use quicksand_lbm::{Collision, Dims, FaceBoundary, LatticeConfig, LatticeD3Q15};
use quicksand_output::checkpoint::{
    check_scenario, decode_checkpoint, encode_checkpoint, read_checkpoint, read_latest,
    write_checkpoint, Checkpoint, CheckpointError, State, CHECKPOINT_FILE, PREVIOUS_FILE,
    TEMPORARY_FILE,
};
use quicksand_sim::{CoupledModel, CoupledSettings, FluidModel};
use quicksand_units::LatticeUnits;

const SCENARIO: &str = "[domain]\ncells = [12, 10, 8]\n\n[run]\nsteps = 40\n";
const DX: f64 = 1e-4;

fn units() -> LatticeUnits {
    LatticeUnits {
        dx_m: DX,
        dt_s: 0.1 * DX * DX / 1e-6,
        density_kg_m3: 1000.0,
    }
}

fn fluid() -> FluidModel {
    let mut lat = LatticeD3Q15::new(&LatticeConfig {
        dims: Dims {
            nx: 12,
            ny: 10,
            nz: 8,
        },
        faces: [
            FaceBoundary::Periodic,
            FaceBoundary::Periodic,
            FaceBoundary::NoSlip,
            FaceBoundary::NoSlip,
            FaceBoundary::Pressure { density_lu: 1.001 },
            FaceBoundary::Pressure { density_lu: 0.999 },
        ],
        collision: Collision::default(),
        tau: 0.8,
    })
    .unwrap();
    lat.set_solid(5, 4, 3, true).unwrap();
    let mut m = FluidModel::new(lat, units(), 5, 0.3);
    m.set_body_force_n_m3([20.0, 0.0, 0.0]);
    m
}

fn grains() -> System {
    let specs: Vec<ParticleSpec> = (0..60)
        .map(|i| {
            let mut s = ParticleSpec::at_rest(
                4.5e-4,
                0,
                DVec3::new(
                    (i % 5) as f64 * 1.1e-3 + 6e-4,
                    (i / 5 % 4) as f64 * 1.1e-3 + 6e-4,
                    5e-4 + (i / 20) as f64 * 9.5e-4,
                ),
            );
            s.velocity_m_s = DVec3::new(
                0.1 * ((i * 7 % 5) as f64 - 2.0),
                0.05,
                -0.1 - 0.3 * (i / 20) as f64,
            );
            s
        })
        .collect();
    let law = ContactLaw {
        rolling: RollingModel::ElasticPlastic {
            rolling_friction: 0.1,
            damping_ratio: 0.3,
        },
        ..ContactLaw::hertz_mindlin(0.5, 0.5)
    };
    System::new(
        DemConfig::new(5.5e-3, 4.4e-3, 2e-6, 1e-4),
        vec![Material {
            density_kg_m3: 2650.0,
            youngs_modulus_pa: 1e7,
            poisson_ratio: 0.3,
        }],
        &[PairContactLaw {
            material_a: 0,
            material_b: 0,
            law,
        }],
        &specs,
        vec![Wall {
            point_m: DVec3::ZERO,
            normal: DVec3::Z,
            material: 0,
            motion: WallMotion::Harmonic {
                amplitude_m: DVec3::new(5e-5, 0.0, 0.0),
                frequency_hz: 80.0,
                phase_rad: 0.3,
            },
        }],
    )
    .unwrap()
}

fn coupled() -> CoupledModel {
    let (n, nz) = (20usize, 26usize);
    let u = LatticeUnits {
        dx_m: DX,
        dt_s: 0.1 * DX * DX / 1e-6,
        density_kg_m3: 1000.0,
    };
    let mut lat = LatticeD3Q15::new(&LatticeConfig {
        dims: Dims { nx: n, ny: n, nz },
        faces: [FaceBoundary::Periodic; 6],
        collision: Collision::default(),
        tau: 0.8,
    })
    .unwrap();
    lat.fill_equilibrium(|_| (1.0, [0.004, 0.001, 0.0]));
    let at = |x: f64, y: f64, z: f64| DVec3::new(x + 0.5, y + 0.5, z + 0.5) * DX;
    let a = ParticleSpec::at_rest(4.0 * DX, 0, at(5.0, 6.0, 13.0));
    let mut b = ParticleSpec::at_rest(4.0 * DX, 0, at(14.0, 13.0, 5.0));
    b.motion = Motion::Prescribed {
        velocity_m_s: DVec3::new(0.03, 0.0, 0.01) * (DX / u.dt_s),
        angular_velocity_rad_s: DVec3::ZERO,
    };
    let mut cfg = DemConfig::new(n as f64 * DX, n as f64 * DX, 5e-6, 0.1 * DX);
    cfg.length_z_m = Some(nz as f64 * DX);
    cfg.gravity_m_s2 = DVec3::new(0.0, 0.0, -0.05);
    let sys = System::new(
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
        &[a, b],
        Vec::new(),
    )
    .unwrap();
    CoupledModel::new(lat, u, DVec3::ZERO, sys, CoupledSettings::default()).unwrap()
}

/// Every float as its bit pattern (via the shortest round-trip text of `Debug`).
fn exact(s: &State) -> String {
    format!("{s:?}")
}

fn through_file(dir: &Path, state: State) -> State {
    write_checkpoint(dir, &Checkpoint::new(SCENARIO, state)).unwrap();
    read_latest(dir, Some(SCENARIO)).unwrap().checkpoint.state
}

#[test]
fn fluid_restart_through_a_file_is_bitwise_exact() {
    let dir = tempfile::tempdir().unwrap();
    let mut straight = fluid();
    for _ in 0..40 {
        straight.step().unwrap();
    }
    let mut first = fluid();
    for _ in 0..17 {
        first.step().unwrap();
    }
    let state = through_file(dir.path(), State::Fluid(Box::new(first.snapshot())));
    let mut second = fluid();
    second
        .restore(
            &Checkpoint::new(SCENARIO, state)
                .into_fluid(dir.path())
                .unwrap(),
        )
        .unwrap();
    for _ in 17..40 {
        second.step().unwrap();
    }
    assert_eq!(
        exact(&State::Fluid(Box::new(second.snapshot()))),
        exact(&State::Fluid(Box::new(straight.snapshot())))
    );
}

#[test]
fn grains_restart_through_a_file_is_bitwise_exact() {
    let dir = tempfile::tempdir().unwrap();
    let mut straight = grains();
    let mut history_seen = 0;
    for _ in 0..9 {
        straight.run(100);
        let s = straight.snapshot();
        history_seen += s
            .list
            .tangential_m
            .iter()
            .filter(|t| t.length() > 0.0)
            .count();
        history_seen += s
            .wall_tangential_m
            .iter()
            .filter(|t| t.length() > 0.0)
            .count();
    }
    assert!(history_seen > 0, "contacts carry history during the run");
    let mut first = grains();
    first.run(333);
    let State::Grains(snap) = through_file(dir.path(), State::Grains(Box::new(first.snapshot())))
    else {
        panic!("grain state expected");
    };
    let mut second = grains();
    second.restore(&snap).unwrap();
    second.run(900 - 333);
    let reference = straight.snapshot();
    assert_eq!(
        exact(&State::Grains(Box::new(second.snapshot()))),
        exact(&State::Grains(Box::new(reference)))
    );
}

#[test]
fn coupled_restart_through_a_file_is_bitwise_exact() {
    let dir = tempfile::tempdir().unwrap();
    let mut straight = coupled();
    for _ in 0..24 {
        straight.step().unwrap();
    }
    let mut first = coupled();
    for _ in 0..11 {
        first.step().unwrap();
    }
    let State::Coupled(snap) = through_file(dir.path(), State::Coupled(Box::new(first.snapshot())))
    else {
        panic!("coupled state expected");
    };
    let mut second = coupled();
    second.restore(&snap).unwrap();
    for _ in 11..24 {
        second.step().unwrap();
    }
    assert_eq!(
        exact(&State::Coupled(Box::new(second.snapshot()))),
        exact(&State::Coupled(Box::new(straight.snapshot())))
    );
    let (a, b) = (second.hydro_loads(), straight.hydro_loads());
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
}

fn small_checkpoint(steps: u64) -> Checkpoint {
    let mut m = fluid();
    for _ in 0..steps {
        m.step().unwrap();
    }
    Checkpoint::new(SCENARIO, State::Fluid(Box::new(m.snapshot())))
}

#[test]
fn the_previous_checkpoint_is_kept_and_used_when_the_newest_is_damaged() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (small_checkpoint(2), small_checkpoint(4));
    write_checkpoint(dir.path(), &a).unwrap();
    assert!(!dir.path().join(PREVIOUS_FILE).exists());
    write_checkpoint(dir.path(), &b).unwrap();
    assert!(!dir.path().join(TEMPORARY_FILE).exists());
    let newest = dir.path().join(CHECKPOINT_FILE);
    assert_eq!(read_checkpoint(&newest, None).unwrap(), b);
    let prev = dir.path().join(PREVIOUS_FILE);
    assert_eq!(read_checkpoint(&prev, None).unwrap(), a);
    // A crash that left the newest half written: the previous one is used, and said so.
    let bytes = std::fs::read(&newest).unwrap();
    std::fs::write(&newest, &bytes[..bytes.len() / 2]).unwrap();
    let latest = read_latest(dir.path(), Some(SCENARIO)).unwrap();
    assert_eq!(latest.path, prev);
    assert_eq!(latest.checkpoint, a);
    assert!(matches!(
        latest.skipped,
        Some(CheckpointError::Truncated { .. })
    ));
    // Missing newest (crash between the two renames): the previous one too.
    std::fs::remove_file(&newest).unwrap();
    assert_eq!(read_latest(dir.path(), None).unwrap().path, prev);
}

#[test]
fn damaged_or_foreign_files_are_refused_with_the_path_named() {
    let dir = tempfile::tempdir().unwrap();
    let good = encode_checkpoint(&small_checkpoint(3));
    let path = dir.path().join("x.qsc");
    let named = |e: &CheckpointError| {
        let msg = e.to_string();
        assert!(msg.contains(path.to_str().unwrap()), "{msg}");
        msg
    };
    // Truncated anywhere.
    for cut in [0, 5, 11, 40, good.len() / 3, good.len() - 1] {
        std::fs::write(&path, &good[..cut]).unwrap();
        let e = read_checkpoint(&path, None).unwrap_err();
        named(&e);
        assert!(
            matches!(
                e,
                CheckpointError::Truncated { .. }
                    | CheckpointError::NotACheckpoint { .. }
                    | CheckpointError::Corrupt { .. }
            ),
            "cut at {cut}: {e}"
        );
    }
    // One flipped bit in the payload.
    let mut bad = good.clone();
    let k = bad.len() / 2;
    bad[k] ^= 0x10;
    std::fs::write(&path, &bad).unwrap();
    let e = read_checkpoint(&path, None).unwrap_err();
    assert!(named(&e).contains("checksum"), "{e}");
    // A flipped bit in a length field is caught before anything is allocated.
    let mut bad = good.clone();
    let k = bad.len() - 100;
    bad[k] ^= 0x10;
    std::fs::write(&path, &bad).unwrap();
    let e = read_checkpoint(&path, None).unwrap_err();
    named(&e);
    assert!(matches!(
        e,
        CheckpointError::Corrupt { .. } | CheckpointError::Truncated { .. }
    ));
    // Another format version.
    let mut bad = good.clone();
    bad[8] = 9;
    std::fs::write(&path, &bad).unwrap();
    let e = read_checkpoint(&path, None).unwrap_err();
    named(&e);
    assert!(matches!(
        e,
        CheckpointError::UnsupportedFormat { found: 9, .. }
    ));
    // Not a checkpoint.
    std::fs::write(&path, b"[domain]\ncells = [1, 2, 3]\n").unwrap();
    let e = read_checkpoint(&path, None).unwrap_err();
    assert!(matches!(e, CheckpointError::NotACheckpoint { .. }));
    // Another scenario.
    std::fs::write(&path, &good).unwrap();
    let other = SCENARIO.replace("steps = 40", "steps = 41");
    let e = read_checkpoint(&path, Some(&other)).unwrap_err();
    match &e {
        CheckpointError::ScenarioMismatch { line, .. } => assert_eq!(*line, 5),
        e => panic!("unexpected {e}"),
    }
    assert!(named(&e).contains("steps = 41"));
    assert!(check_scenario(&path, SCENARIO, SCENARIO).is_ok());
    // The wrong kind of state.
    let e = read_checkpoint(&path, None)
        .unwrap()
        .into_coupled(&path)
        .unwrap_err();
    assert!(matches!(
        e,
        CheckpointError::WrongKind { found: "fluid", .. }
    ));
    // Refusals read only: the file is as it was.
    assert_eq!(std::fs::read(&path).unwrap(), good);
}

#[test]
fn a_failed_write_leaves_the_last_checkpoint_intact() {
    let dir = tempfile::tempdir().unwrap();
    let a = small_checkpoint(2);
    write_checkpoint(dir.path(), &a).unwrap();
    let before = std::fs::read(dir.path().join(CHECKPOINT_FILE)).unwrap();
    // The temporary file cannot be created (a folder is in the way; permissions would not
    // stop root).
    std::fs::create_dir(dir.path().join(TEMPORARY_FILE)).unwrap();
    let e = write_checkpoint(dir.path(), &small_checkpoint(4)).unwrap_err();
    assert!(e.to_string().contains(TEMPORARY_FILE), "{e}");
    assert_eq!(
        std::fs::read(dir.path().join(CHECKPOINT_FILE)).unwrap(),
        before
    );
    assert!(!dir.path().join(PREVIOUS_FILE).exists());
    // A folder that does not exist.
    let missing = dir.path().join("no/such/folder");
    let e = write_checkpoint(&missing, &a).unwrap_err();
    assert!(e.to_string().contains("no/such/folder"), "{e}");
}

#[test]
fn a_length_field_past_the_end_allocates_nothing() {
    let good = encode_checkpoint(&small_checkpoint(1));
    // The scenario length sits after magic, version, quicksand version and kind.
    let vlen = u16::from_le_bytes([good[12], good[13]]) as usize;
    let at = 14 + vlen + 1;
    let mut bad = good.clone();
    bad[at..at + 8].copy_from_slice(&u64::MAX.to_le_bytes());
    let e = decode_checkpoint(&bad, Path::new("mem.qsc")).unwrap_err();
    assert!(e.to_string().contains("mem.qsc"), "{e}");
}
