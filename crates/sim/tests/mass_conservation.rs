//! Long-run health of the coupled model (issue 7, item 6): in a closed box of fluid with grains
//! that move, bounce off the walls and each other and come to rest on the base, nothing leaks
//! fluid mass to 1e-10 relative. With `CoverMass::Conserve` the total fluid mass itself is
//! constant; with the default `CoverMass::KeepDensity` it is the total mass plus what covering
//! took out and refilling put in (`Lattice::covering_mass`), and the box's mean density stays
//! at its reference within the mass of one cell: the grains' volume does not change, so
//! neither may the pore fluid's pressure, whatever their cell counts do. The quick test runs
//! 4,000 fluid steps; the full 100,000-step run is `#[ignore]`d:
//! `cargo test --release -p quicksand-sim --test mass_conservation -- --ignored`.

use quicksand_dem::{
    ContactLaw, DVec3, DemConfig, Material, PairContactLaw, ParticleSpec, System, Wall,
};
use quicksand_lbm::{Collision, CoverMass, Dims, FaceBoundary, LatticeConfig, LatticeD3Q15};
use quicksand_sim::{CoupledModel, CoupledSettings};
use quicksand_units::LatticeUnits;

const N: usize = 24;
const DX: f64 = 1e-4;
/// Relative mass drift allowed (issue 7).
const TOL: f64 = 1e-10;

fn model(cover_mass: CoverMass) -> CoupledModel {
    let tau: f64 = 0.6;
    let u = LatticeUnits {
        dx_m: DX,
        dt_s: (tau - 0.5) / 3.0 * DX * DX / 1e-6,
        density_kg_m3: 1000.0,
    };
    let lattice = LatticeD3Q15::new(&LatticeConfig {
        dims: Dims {
            nx: N,
            ny: N,
            nz: N,
        },
        faces: [FaceBoundary::NoSlip; 6],
        collision: Collision::default(),
        tau,
    })
    .unwrap();
    let lu = |v: [f64; 3]| DVec3::from_array(v) * (DX / u.dt_s);
    let at = |x: f64, y: f64, z: f64| DVec3::new(x, y, z) * DX;
    let grains: Vec<ParticleSpec> = [
        (at(6.3, 7.1, 12.2), [0.03, -0.02, 0.01]),
        (at(17.4, 16.2, 9.3), [-0.02, 0.03, -0.015]),
        (at(12.1, 17.6, 18.4), [0.01, -0.03, -0.02]),
    ]
    .iter()
    .map(|&(p, v)| {
        let mut s = ParticleSpec::at_rest(3.5 * DX, 0, p);
        s.velocity_m_s = lu(v);
        s
    })
    .collect();
    let l = N as f64 * DX;
    let walls = vec![
        Wall::fixed(DVec3::ZERO, DVec3::X, 0),
        Wall::fixed(DVec3::new(l, 0.0, 0.0), -DVec3::X, 0),
        Wall::fixed(DVec3::ZERO, DVec3::Y, 0),
        Wall::fixed(DVec3::new(0.0, l, 0.0), -DVec3::Y, 0),
        Wall::fixed(DVec3::ZERO, DVec3::Z, 0),
        Wall::fixed(DVec3::new(0.0, 0.0, l), -DVec3::Z, 0),
    ];
    let mut cfg = DemConfig::new(l, l, 1e-5, 0.1 * DX);
    // Reduced gravity: the grains settle within the coupling's speed limit.
    cfg.gravity_m_s2 = DVec3::new(0.0, 0.0, -0.5);
    let sys = System::new(
        cfg,
        vec![Material {
            density_kg_m3: 2650.0,
            youngs_modulus_pa: 1e6,
            poisson_ratio: 0.3,
        }],
        &[PairContactLaw {
            material_a: 0,
            material_b: 0,
            law: ContactLaw::hertz_mindlin(0.8, 0.3),
        }],
        &grains,
        walls,
    )
    .unwrap();
    let settings = CoupledSettings {
        cover_mass,
        ..CoupledSettings::default()
    };
    CoupledModel::new(lattice, u, DVec3::ZERO, sys, settings).unwrap()
}

/// What a run shows: the largest relative mass drift (the mass the last pair's corrections
/// injected counts as returned, as it is at the next coupled step; with `KeepDensity` the
/// covering account is added back), the largest departure of the mean fluid density from its
/// reference, in units of one cell's mass spread over the fluid (1 / N_f), and how many cells
/// changed hands, to show that the grains really moved across the lattice.
struct Run {
    drift: f64,
    density_cells: f64,
    moved: f64,
}

fn run(steps: usize, cover_mass: CoverMass) -> Run {
    let mut m = model(cover_mass);
    let m0 = m.lattice().total_mass();
    let n0 = m.lattice().fluid_cells() as f64;
    let start = m.lattice().owners().to_vec();
    let mut out = Run {
        drift: 0.0,
        density_cells: 0.0,
        moved: 0.0,
    };
    for _ in 0..steps / 2 {
        m.step().unwrap();
        let lat = m.lattice();
        let mass = lat.total_mass() - lat.injected_mass();
        let nf = lat.fluid_cells() as f64;
        out.drift = out
            .drift
            .max(((mass + lat.covering_mass()) / m0 - 1.0).abs());
        out.density_cells = out.density_cells.max((mass / nf - m0 / n0).abs() * nf);
        let changed = lat
            .owners()
            .iter()
            .zip(&start)
            .filter(|(a, b)| a != b)
            .count();
        out.moved = out.moved.max(changed as f64);
    }
    out
}

fn check(r: &Run, cover_mass: CoverMass) {
    assert!(
        r.moved > 200.0,
        "the grains should cross many nodes, {}",
        r.moved
    );
    assert!(r.drift < TOL, "relative mass drift {:e}", r.drift);
    if cover_mass == CoverMass::KeepDensity {
        assert!(
            r.density_cells < 1.0,
            "mean density moved by {} cells' mass",
            r.density_cells
        );
    }
}

#[test]
fn closed_box_with_moving_grains_conserves_fluid_mass() {
    for cover_mass in [CoverMass::Conserve, CoverMass::KeepDensity] {
        let r = run(4_000, cover_mass);
        println!(
            "{cover_mass:?}: relative mass drift {:e} over 4,000 steps, mean density moved by \
             {:.3} cells' mass, up to {} cells changed owner",
            r.drift, r.density_cells, r.moved
        );
        check(&r, cover_mass);
    }
}

#[test]
#[ignore = "long: 100,000 fluid steps, twice (about two minutes)"]
fn closed_box_with_moving_grains_conserves_fluid_mass_100k_steps() {
    for cover_mass in [CoverMass::Conserve, CoverMass::KeepDensity] {
        let r = run(100_000, cover_mass);
        println!(
            "{cover_mass:?}: relative mass drift {:e} over 100,000 steps, mean density moved \
             by {:.3} cells' mass, up to {} cells changed owner",
            r.drift, r.density_cells, r.moved
        );
        check(&r, cover_mass);
    }
}
