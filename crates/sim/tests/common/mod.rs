//! The coupled model of the snapshot and slab tests: a periodic 20 x 20 x 26 lattice, two
//! grains of radius 4 cells, one free and sinking, one prescribed to move obliquely.
#![allow(dead_code)]

use quicksand_dem::{
    ContactLaw, DVec3, DemConfig, Material, Motion, PairContactLaw, ParticleSpec, System,
};
use quicksand_lbm::{BodySurface, Collision, Dims, FaceBoundary, LatticeConfig, LatticeD3Q15};
use quicksand_sim::{CoupledModel, CoupledSettings, CouplingMethod};
use quicksand_units::LatticeUnits;

pub const N: usize = 20;
pub const NZ: usize = 26;
pub const DX: f64 = 1e-4;

pub fn units() -> LatticeUnits {
    let tau: f64 = 0.8;
    LatticeUnits {
        dx_m: DX,
        dt_s: (tau - 0.5) / 3.0 * DX * DX / 1e-6,
        density_kg_m3: 1000.0,
    }
}

pub fn lattice() -> LatticeD3Q15 {
    let mut lat = LatticeD3Q15::new(&LatticeConfig {
        dims: Dims {
            nx: N,
            ny: N,
            nz: NZ,
        },
        faces: [FaceBoundary::Periodic; 6],
        collision: Collision::default(),
        tau: 0.8,
    })
    .unwrap();
    lat.fill_equilibrium(|c| (1.0, [0.005 + 1e-5 * (c % 7) as f64, 0.0, 0.001]));
    lat
}

/// The two-grain model with the coupling `method` and the grain surface rule `surface`.
pub fn model_surface(method: CouplingMethod, surface: BodySurface) -> CoupledModel {
    let u = units();
    let at = |x: f64, y: f64, z: f64| DVec3::new(x + 0.5, y + 0.5, z + 0.5) * DX;
    let mut a = ParticleSpec::at_rest(4.0 * DX, 0, at(5.0, 6.0, 13.0));
    a.velocity_m_s = DVec3::new(0.0, 0.02, -0.01) * (DX / u.dt_s);
    let v = DVec3::new(0.03, 0.0, 0.01) * (DX / u.dt_s);
    let mut b = ParticleSpec::at_rest(4.0 * DX, 0, at(14.0, 13.0, 6.0));
    b.motion = Motion::Prescribed {
        velocity_m_s: v,
        angular_velocity_rad_s: DVec3::new(0.0, 0.0, 0.002 / u.dt_s),
    };
    let mut cfg = DemConfig::new(N as f64 * DX, N as f64 * DX, 5e-6, 0.1 * DX);
    cfg.length_z_m = Some(NZ as f64 * DX);
    // Reduced gravity keeps the settling speed within the coupling's limit.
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
    let settings = CoupledSettings {
        method,
        surface,
        ..CoupledSettings::default()
    };
    CoupledModel::new(lattice(), u, DVec3::ZERO, sys, settings).unwrap()
}
