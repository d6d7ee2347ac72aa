//! The measurement of layer states: the Eulerian slab values of a grain system (contact
//! stress, porosity, coordination), the pore pressure of a lattice per layer, the buoyant
//! overburden to compare the stress with, and the layer velocity profile.

use glam::DVec3;
use quicksand_coupling::Grid;
use quicksand_dem::measure::layer_profile;
use quicksand_dem::{Motion, System};
use quicksand_lbm::LatticeD3Q15;
use quicksand_sim::CoupledModel;
use serde::{Deserialize, Serialize};

use super::Layers;
use crate::SoilError;

/// One layer at one time (Eulerian slab values).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LayerState {
    /// Mid-height (m).
    pub z_mid_m: f64,
    /// Mean lattice pressure of the slab's fluid cells relative to the reference density (Pa);
    /// 0 without a lattice.
    pub pore_pressure_pa: f64,
    /// Fluid cells averaged.
    pub fluid_cells: usize,
    /// Vertical effective stress sigma'_zz from the contact stress tensor (Pa, compression
    /// positive).
    pub vertical_effective_stress_pa: f64,
    /// Horizontal effective stress (sigma'_xx + sigma'_yy) / 2 (Pa).
    pub horizontal_effective_stress_pa: f64,
    /// Shear stress tau_xz = (sigma_xz + sigma_zx) / 2 (Pa).
    pub shear_stress_xz_pa: f64,
    /// Porosity (-).
    pub porosity: f64,
    /// Mean contacts per grain with centre in the slab (-).
    pub coordination: f64,
    /// Coordination without rattlers (Thornton 2000) (-).
    pub mechanical_coordination: f64,
    /// Grains with centre in the slab.
    pub grains: usize,
}

/// Mean lattice pressure (Pa, relative to the reference density) and fluid-cell count per layer.
/// Node (i, j, k) sits at `grid.origin_m + (i + 1/2, j + 1/2, k + 1/2) dx`.
pub fn layer_pore_pressure_pa(
    lattice: &LatticeD3Q15,
    grid: &Grid,
    layers: &Layers,
) -> Vec<(f64, usize)> {
    let dims = lattice.dims();
    let dx = grid.units.dx_m;
    let mut sum = vec![0.0; layers.count];
    let mut cells = vec![0usize; layers.count];
    for z in 0..dims.nz {
        let zc = grid.origin_m.z + (z as f64 + 0.5) * dx;
        let Some(k) = layers.index_of(zc) else {
            continue;
        };
        for y in 0..dims.ny {
            for x in 0..dims.nx {
                let c = dims.index(x, y, z);
                if lattice.is_solid(c) {
                    continue;
                }
                let rho = lattice.moments(c).density;
                sum[k] += grid.units.pressure_pa((rho - 1.0) / 3.0);
                cells[k] += 1;
            }
        }
    }
    sum.iter()
        .zip(&cells)
        .map(|(s, &n)| (if n > 0 { s / n as f64 } else { 0.0 }, n))
        .collect()
}

/// The Eulerian layer values of a grain system; `pore_pressure` gives (Pa, fluid cells) per
/// layer (e.g. from [`layer_pore_pressure_pa`]), `None` for a dry system.
pub fn measure_layers(
    sys: &System,
    layers: &Layers,
    pore_pressure: Option<&[(f64, usize)]>,
) -> Result<Vec<LayerState>, SoilError> {
    if let Some(p) = pore_pressure {
        if p.len() != layers.count {
            return Err(SoilError::InvalidRequest(format!(
                "{} pore pressures for {} layers",
                p.len(),
                layers.count
            )));
        }
    }
    let prof = layer_profile(sys, layers.z_base_m, layers.top_m(), layers.count)?;
    Ok(prof
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let (p, n) = pore_pressure.map(|p| p[k]).unwrap_or((0.0, 0));
            LayerState {
                z_mid_m: layers.mid_m(k),
                pore_pressure_pa: p,
                fluid_cells: n,
                vertical_effective_stress_pa: s.stress_pa[2][2],
                horizontal_effective_stress_pa: 0.5 * (s.stress_pa[0][0] + s.stress_pa[1][1]),
                shear_stress_xz_pa: 0.5 * (s.stress_pa[0][2] + s.stress_pa[2][0]),
                porosity: s.porosity,
                coordination: s.coordination.mean,
                mechanical_coordination: s.coordination.mechanical,
                grains: s.coordination.grains,
            }
        })
        .collect())
}

/// [`measure_layers`] of a coupled model, with the pore pressure from its lattice.
pub fn measure_model(model: &CoupledModel, layers: &Layers) -> Result<Vec<LayerState>, SoilError> {
    let p = layer_pore_pressure_pa(model.lattice(), model.coupling().grid(), layers);
    measure_layers(model.grains(), layers, Some(&p))
}

/// Buoyant overburden (Pa) at height `z_m`: the buoyant weight (1 - rho_f / rho_s) m |g| of the
/// free grains with centre above z, over the cross-section; the geostatic sigma'_v to compare
/// the contact stress with.
pub fn buoyant_overburden_pa(
    sys: &System,
    z_m: f64,
    fluid_density_kg_m3: f64,
    gravity_m_s2: f64,
) -> f64 {
    let p = sys.particles();
    let b = sys.periodic_box();
    let mut w = 0.0;
    for i in 0..p.len() {
        if matches!(p.motion[i], Motion::Free) && p.position_m[i].z > z_m {
            let v = 4.0 / 3.0 * std::f64::consts::PI * p.radius_m[i].powi(3);
            w += (p.mass_kg[i] - fluid_density_kg_m3 * v) * gravity_m_s2;
        }
    }
    w / (b.length_x_m * b.length_y_m)
}

/// Horizontal velocity profile helper: the mass-weighted mean velocity (m/s) of the free grains
/// with centre in each layer (Eulerian), in the system's frame.
pub fn layer_velocity_m_s(sys: &System, layers: &Layers) -> Vec<DVec3> {
    let p = sys.particles();
    let mut mv = vec![DVec3::ZERO; layers.count];
    let mut m = vec![0.0; layers.count];
    for i in 0..p.len() {
        if !matches!(p.motion[i], Motion::Free) {
            continue;
        }
        if let Some(k) = layers.index_of(p.position_m[i].z) {
            mv[k] += p.mass_kg[i] * p.velocity_m_s[i];
            m[k] += p.mass_kg[i];
        }
    }
    mv.iter()
        .zip(&m)
        .map(|(v, &w)| if w > 0.0 { *v / w } else { DVec3::ZERO })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layers::{test_deposit, D_M};
    use quicksand_dem::{ContactLaw, DemConfig, Material, PairContactLaw, ParticleSpec};
    use quicksand_lbm::{Collision, Dims, FaceBoundary, LatticeConfig};
    use quicksand_sim::CoupledSettings;
    use quicksand_units::LatticeUnits;

    fn lattice(dims: Dims, rho: impl Fn(usize) -> f64) -> LatticeD3Q15 {
        let mut l = LatticeD3Q15::new(&LatticeConfig {
            dims,
            faces: [FaceBoundary::Periodic; 6],
            collision: Collision::Bgk,
            tau: 0.8,
        })
        .unwrap();
        l.fill_equilibrium(|c| (rho(c), [0.0; 3]));
        l
    }

    #[test]
    fn pore_pressure_is_the_mean_over_fluid_cells_of_each_layer() {
        let dims = Dims {
            nx: 4,
            ny: 4,
            nz: 10,
        };
        let units = LatticeUnits {
            dx_m: 1e-4,
            dt_s: 1e-5,
            density_kg_m3: 1000.0,
        };
        let mut l = lattice(dims, |c| 1.0 + 1e-3 * dims.coords(c).2 as f64);
        // A solid cell with a wild value must not count.
        l.set_solid(1, 1, 3, true).unwrap();
        let grid = Grid {
            origin_m: DVec3::new(0.0, 0.0, -2e-4),
            units,
            dims,
            periodic: [true; 3],
        };
        // Layers of two cells from z = -2e-4 (cell centres at -1.5e-4 + k dx).
        let layers = Layers::new(-2e-4, 8e-4, 2e-4).unwrap();
        let p = layer_pore_pressure_pa(&l, &grid, &layers);
        for (k, (pk, n)) in p.iter().enumerate() {
            let (lo, hi) = ((2 * k) as f64, (2 * k + 1) as f64);
            let (cells, mean) = if k == 1 {
                (31, (16.0 * lo + 15.0 * hi) / 31.0)
            } else {
                (32, 0.5 * (lo + hi))
            };
            let expected = units.pressure_pa(1e-3 * mean) / 3.0;
            assert_eq!(*n, cells);
            assert!(
                (pk - expected).abs() < 1e-9 * expected.abs().max(1.0),
                "{k}: {pk}"
            );
        }
    }

    #[test]
    fn settled_deposit_stress_matches_buoyant_overburden() {
        let d = test_deposit();
        let st = d.stats;
        let layers = Layers::new(0.0, st.surface_height_m, 2.0 * D_M).unwrap();
        let m = measure_layers(&d.system, &layers, None).unwrap();
        let g = 9.80665;
        for (k, l) in m.iter().enumerate().take(layers.count - 1).skip(1) {
            let w = buoyant_overburden_pa(&d.system, layers.mid_m(k), 1000.0, g);
            let r = l.vertical_effective_stress_pa / w;
            assert!(
                (0.8..1.2).contains(&r),
                "layer {k}: {} vs {w}",
                l.vertical_effective_stress_pa
            );
            assert!((0.3..0.5).contains(&l.porosity));
            assert!(l.coordination > 3.0);
            assert!(l.shear_stress_xz_pa.abs() < 0.1 * w);
        }
        assert!(measure_layers(&d.system, &layers, Some(&[(0.0, 1)])).is_err());
    }

    #[test]
    fn coupled_model_layers_read_the_lattice() {
        let dims = Dims {
            nx: 12,
            ny: 12,
            nz: 12,
        };
        let units = LatticeUnits {
            dx_m: 1e-4,
            dt_s: 1e-5,
            density_kg_m3: 1000.0,
        };
        let lat = lattice(dims, |_| 1.003);
        let specs: Vec<ParticleSpec> = [DVec3::new(3e-4, 3e-4, 3e-4), DVec3::new(8e-4, 8e-4, 8e-4)]
            .iter()
            .map(|&c| {
                let mut s = ParticleSpec::at_rest(2e-4, 0, c);
                s.motion = Motion::Fixed;
                s
            })
            .collect();
        let mut cfg = DemConfig::new(1.2e-3, 1.2e-3, 2e-5, 1e-5);
        cfg.time_step_safety = 1.0;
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
            &specs,
            Vec::new(),
        )
        .unwrap();
        let model =
            CoupledModel::new(lat, units, DVec3::ZERO, sys, CoupledSettings::default()).unwrap();
        let layers = Layers::new(0.0, 1.2e-3, 4e-4).unwrap();
        let m = measure_model(&model, &layers).unwrap();
        // Grains placed at the start displace their fluid out of the box
        // (`MomentumExchange::place`), so the fluid keeps its density.
        let rho = model.lattice().moments(0).density;
        assert!((rho - 1.003).abs() < 1e-12, "{rho}");
        let expected = units.pressure_pa((rho - 1.0) / 3.0);
        let covered: usize = m.iter().map(|l| 4 * 144 - l.fluid_cells).sum();
        // Two spheres of radius 2 dx cover about 2 * 33.5 nodes.
        assert!((40..100).contains(&covered), "{covered}");
        for l in &m {
            assert!(
                (l.pore_pressure_pa - expected).abs() < 1e-9 * expected,
                "{} vs {expected}",
                l.pore_pressure_pa
            );
            assert!(l.fluid_cells < 4 * 144);
        }
    }
}
