//! A sphere settling under gravity in a closed box of viscous fluid, against the experiments of
//! ten Cate, Nieuwstad, Derksen and Van den Akker (2002, Phys. Fluids 14:4012, "Particle imaging
//! velocimetry experiments and lattice-Boltzmann simulations on a single sphere settling under
//! gravity").
//!
//! The set-up is theirs: a nylon sphere (diameter 15 mm, 1120 kg/m^3) released from rest with
//! its lowest point 120 mm above the bottom of a closed box 100 x 100 x 160 mm (no-slip walls on
//! all six faces) filled with silicone oil. Their fluids E1-E4 ([`TEN_CATE_FLUIDS`]) give
//! settling Reynolds numbers of 1.5, 4.1, 11.6 and 31.9. The measured quantity is the largest
//! settling speed u_max, reached after the acceleration and before the bottom wall slows the
//! sphere (their Table 2).
//!
//! **The box correction.** Schiller-Naumann (reference README, "Settling sphere") gives the
//! terminal velocity of a sphere in unbounded fluid, u_SN. The box, 6.7 diameters wide, slows
//! the sphere: the experiment's u_max / u_SN ([`Settling::box_factor`]) is 0.881 (E1), 0.900
//! (E2) and 0.930 (E3), the walls mattering less as inertia screens them at Oseen distances
//! nu / U = d / Re. No closed form gives that factor at Re = 1-10 in a square box: Stokes wall
//! factors (Haberman and Sayre 1958, for a sphere on the axis of a cylinder) give about 0.69 at
//! d / D = 0.15, and the Reynolds-number-dependent fits (e.g. Di Felice 1996) are for
//! cylinders. The case therefore compares the simulated u_max with the speed measured in the
//! same box, which is Schiller-Naumann times the box correction the experiment measured, and
//! reports u_SN and that factor beside it. Tolerance 5 % (issue 4).
//!
//! **Numerics.** Momentum exchange with the moving-wall correction, TRT at Lambda = 3/16,
//! 16 lattice spacings per diameter (dx = 100 mm / 107, so that the box's width is whole cells:
//! d = 16.05 spacings), gravity on the sphere only (buoyant weight, `../shared/reference/
//! scaling.md`). The time step follows from a lattice settling speed of [`U_LATTICE`] at
//! u_SN (Mach 0.07), which fixes tau per fluid: 1.71 (E1), 0.94 (E2), 0.66 (E3). The run stops
//! when the sphere has slowed to 98 % of its fastest speed near the bottom, or its lowest point
//! is a quarter of a diameter above the bottom.
//!
//! **Results** (2026-12-17, u_max against the experiment): E1 0.03487 m/s (-3.1 %, Re 1.36),
//! E2 0.05774 (+1.0 %, Re 3.94), E3 0.08827 (+1.2 %, Re 11.3); 80-100 s each in release mode
//! on two cores (1.4-2.8 s of settling, 3,100-3,500 fluid steps on 107 x 107 x 171 cells).
//!
//! The values of Table 2 (u_max, m/s: 0.035986, 0.05718, 0.087269, 0.12224) are as quoted in
//! waLBerla's settling-sphere benchmark (`apps/benchmarks/FluidParticleCoupling/
//! SettlingSphereInBox.cpp`), which uses them for the same comparison.

use glam::DVec3;
use quicksand_dem::Motion;
use quicksand_lbm::{Collision, Dims, FaceBoundary};
use quicksand_sim::CouplingMethod;

use super::setup::Setup;
use crate::report::CaseResult;
use crate::ValidationError;

/// Tolerance on u_max against the experiment (issue 4).
const TOL: f64 = 0.05;
/// Sphere diameter (m), ten Cate et al. (2002).
pub const SPHERE_DIAMETER_M: f64 = 15e-3;
/// Sphere density (kg/m^3).
pub const SPHERE_DENSITY_KG_M3: f64 = 1120.0;
/// Inner size of the box (m): width, depth, height.
pub const BOX_M: [f64; 3] = [0.100, 0.100, 0.160];
/// Height of the sphere's lowest point above the bottom at release (m).
pub const RELEASE_GAP_M: f64 = 0.120;
/// Gravitational acceleration (m/s^2).
const G_M_S2: f64 = 9.81;
/// Lattice spacings across the box's width: d = 16.05 spacings.
const CELLS_ACROSS: usize = 107;
/// Settling speed in lattice units at the Schiller-Naumann velocity; sets dt.
pub const U_LATTICE: f64 = 0.04;

/// One of ten Cate et al.'s fluids with the largest settling speed measured in it.
#[derive(Debug, Clone, Copy)]
pub struct TenCateFluid {
    /// Their label.
    pub name: &'static str,
    /// Density (kg/m^3).
    pub density_kg_m3: f64,
    /// Dynamic viscosity (Pa s).
    pub viscosity_pa_s: f64,
    /// Measured largest settling speed u_max (m/s), their Table 2.
    pub u_max_m_s: f64,
}

/// The four fluids E1-E4 of ten Cate et al. (2002).
pub const TEN_CATE_FLUIDS: [TenCateFluid; 4] = [
    TenCateFluid {
        name: "E1",
        density_kg_m3: 970.0,
        viscosity_pa_s: 0.373,
        u_max_m_s: 0.035986,
    },
    TenCateFluid {
        name: "E2",
        density_kg_m3: 965.0,
        viscosity_pa_s: 0.212,
        u_max_m_s: 0.05718,
    },
    TenCateFluid {
        name: "E3",
        density_kg_m3: 962.0,
        viscosity_pa_s: 0.113,
        u_max_m_s: 0.087269,
    },
    TenCateFluid {
        name: "E4",
        density_kg_m3: 960.0,
        viscosity_pa_s: 0.058,
        u_max_m_s: 0.12224,
    },
];

/// Schiller-Naumann terminal velocity (m/s) of a sphere of diameter `d_m` and density `rho_p`
/// in unbounded fluid (`rho_f`, kinematic viscosity `nu`) under gravity `g`: the Reynolds number
/// solves Re (1 + 0.15 Re^0.687) = Ar / 18 with Ar = (rho_p / rho_f - 1) g d^3 / nu^2, found by
/// bisection in 0 < Re <= 1000 (the correlation's range).
pub fn schiller_naumann_velocity_m_s(d_m: f64, rho_p: f64, rho_f: f64, nu: f64, g: f64) -> f64 {
    let ar = (rho_p / rho_f - 1.0) * g * d_m.powi(3) / (nu * nu);
    let f = |re: f64| re * (1.0 + 0.15 * re.powf(0.687)) - ar / 18.0;
    let (mut lo, mut hi) = (0.0, 1000.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi) * nu / d_m
}

/// What one settling run measured.
#[derive(Debug, Clone)]
pub struct Settling {
    /// Largest settling speed (m/s).
    pub u_max_m_s: f64,
    /// Schiller-Naumann terminal velocity in unbounded fluid (m/s).
    pub u_sn_m_s: f64,
    /// The experiment's box correction u_max / u_SN.
    pub box_factor: f64,
    /// Reynolds number u_max d / nu of the simulation.
    pub reynolds: f64,
    /// Relaxation time used.
    pub tau: f64,
    /// Time (s), height of the sphere's lowest point above the bottom (m) and settling speed
    /// (m/s), one row per coupled step.
    pub history: Vec<(f64, f64, f64)>,
}

/// Runs the settling of ten Cate et al.'s sphere in `fluid`.
pub fn settle(fluid: &TenCateFluid) -> Result<Settling, ValidationError> {
    let nu = fluid.viscosity_pa_s / fluid.density_kg_m3;
    let d = SPHERE_DIAMETER_M;
    let u_sn =
        schiller_naumann_velocity_m_s(d, SPHERE_DENSITY_KG_M3, fluid.density_kg_m3, nu, G_M_S2);
    let dx = BOX_M[0] / CELLS_ACROSS as f64;
    let dt = U_LATTICE * dx / u_sn;
    let tau = 0.5 + 3.0 * nu * dt / (dx * dx);
    let dims = Dims {
        nx: CELLS_ACROSS,
        ny: (BOX_M[1] / dx).round() as usize,
        nz: (BOX_M[2] / dx).round() as usize,
    };
    let setup = Setup {
        dims,
        faces: [FaceBoundary::NoSlip; 6],
        tau,
        collision: Collision::default(),
        dx_m: dx,
        grain_density_kg_m3: SPHERE_DENSITY_KG_M3,
        gravity_m_s2: DVec3::new(0.0, 0.0, -G_M_S2),
        initial_velocity_lu: [0.0; 3],
        fluid_density_kg_m3: fluid.density_kg_m3,
        fluid_viscosity_m2_s: nu,
    };
    let a_cells = 0.5 * d / dx;
    // Node coordinates: node i sits at (i + 1/2) dx, the walls at 0 and n dx.
    let centre = [
        0.5 * dims.nx as f64 - 0.5,
        0.5 * dims.ny as f64 - 0.5,
        (RELEASE_GAP_M + 0.5 * d) / dx - 0.5,
    ];
    let mut model = setup.build_with(
        &[(centre, a_cells, Motion::Free)],
        CouplingMethod::MomentumExchange,
    )?;
    let max_steps = (20.0 * BOX_M[2] / u_sn / dt) as u64;
    let mut history = Vec::new();
    let mut u_max: f64 = 0.0;
    while model.lattice().steps() < max_steps {
        model.step()?;
        let p = model.grains().particles();
        let gap = p.position_m[0].z - 0.5 * d;
        let u = -p.velocity_m_s[0].z;
        history.push((model.time_s(), gap, u));
        u_max = u_max.max(u);
        if u < 0.98 * u_max || gap < 0.25 * d {
            break;
        }
    }
    Ok(Settling {
        u_max_m_s: u_max,
        u_sn_m_s: u_sn,
        box_factor: fluid.u_max_m_s / u_sn,
        reynolds: u_max * d / nu,
        tau,
        history,
    })
}

fn records(case: &str, fluid: &TenCateFluid) -> Vec<CaseResult> {
    match settle(fluid) {
        Ok(s) => vec![CaseResult::new(
            case,
            &format!(
                "u_max (m/s), {} Re {:.1}, tau {:.2}, u_SN {:.4}, box {:.3}",
                fluid.name, s.reynolds, s.tau, s.u_sn_m_s, s.box_factor
            ),
            s.u_max_m_s,
            fluid.u_max_m_s,
            TOL,
        )],
        Err(e) => vec![CaseResult::new(
            case,
            &format!("failed: {e}"),
            f64::NAN,
            fluid.u_max_m_s,
            TOL,
        )],
    }
}

/// The settling sphere in fluid E2 (Re 4.1).
pub fn settling_sphere() -> Vec<CaseResult> {
    records("settling_sphere", &TEN_CATE_FLUIDS[1])
}

/// The settling sphere in fluids E1-E3 (Re 1.5-11.6).
pub fn settling_sphere_all() -> Vec<CaseResult> {
    TEN_CATE_FLUIDS[..3]
        .iter()
        .flat_map(|f| records("settling_sphere_all", f))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Schiller-Naumann in the Stokes limit is Stokes' law to within its 0.15 Re^0.687 term.
    #[test]
    fn schiller_naumann_tends_to_stokes() {
        let (d, rho_p, rho_f, nu, g) = (1e-4, 2650.0, 1000.0, 1e-3, 9.81);
        let stokes = (rho_p - rho_f) * g * d * d / (18.0 * rho_f * nu);
        let u = schiller_naumann_velocity_m_s(d, rho_p, rho_f, nu, g);
        let re = u * d / nu;
        assert!(re < 1e-3);
        assert!((u / stokes - 1.0).abs() < 0.2 * re.powf(0.687));
    }

    /// The balance of buoyant weight and Schiller-Naumann drag holds at the returned velocity.
    #[test]
    fn schiller_naumann_balances_the_weight() {
        let f = TEN_CATE_FLUIDS[1];
        let nu = f.viscosity_pa_s / f.density_kg_m3;
        let d = SPHERE_DIAMETER_M;
        let u = schiller_naumann_velocity_m_s(d, SPHERE_DENSITY_KG_M3, f.density_kg_m3, nu, 9.81);
        let re = u * d / nu;
        let cd = 24.0 / re * (1.0 + 0.15 * re.powf(0.687));
        let drag = f.density_kg_m3 * cd * std::f64::consts::PI * d * d / 4.0 * u * u / 2.0;
        let weight =
            (SPHERE_DENSITY_KG_M3 - f.density_kg_m3) * 9.81 * std::f64::consts::PI * d.powi(3)
                / 6.0;
        assert!((drag / weight - 1.0).abs() < 1e-9);
    }
}
