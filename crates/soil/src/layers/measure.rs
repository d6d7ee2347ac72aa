//! The measurement of layer states: the Eulerian slab values of a grain system (contact
//! stress, porosity, coordination, buoyant overburden), the pore pressure of a lattice per
//! layer, and the layer velocity profile.

use glam::DVec3;
use quicksand_coupling::Grid;
use quicksand_dem::measure::layer_profile;
use quicksand_dem::{Motion, System};
use quicksand_lbm::LatticeD3Q15;
use quicksand_sim::{CoupledModel, CoupledSettings};
use serde::{Deserialize, Serialize};

use super::planes::{whole_lattice_sums, LatticeLayers};
use super::Layers;
use crate::SoilError;

/// One layer at one time (Eulerian slab values).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LayerState {
    /// Mid-height (m).
    pub z_mid_m: f64,
    /// Lattice pressure of the slab relative to the reference density (Pa): the mean over its
    /// lattice planes of each plane's fluid-cell mean ([`layer_pore_pressure_pa`]); 0 without
    /// a lattice.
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
    /// Buoyant geostatic vertical stress at the layer's mid-height (Pa, >= 0 under downward
    /// gravity): the buoyant weight of the free grains' volume above that height over the
    /// box's plan area ([`layer_buoyant_overburden_pa`]). The first record's value is the
    /// sigma'_v0 of r_u.
    pub buoyant_overburden_pa: f64,
    /// Contact-area ratio a_c of the slab (-, 0 without a lattice; about 0.1 for touching
    /// grains at 6 lattice cells per diameter): the downward force per plan area that a
    /// uniform excess pore pressure of 1 Pa exerts on the free grains above a horizontal
    /// plane, averaged over the planes of the slab ([`layer_contact_area_ratio`]). Near a
    /// contact the lattice has no fluid node between two grains, so the pressure does not act
    /// there and the grains feel only (1 - a_c) of the pore pressure: Skempton's (1960)
    /// effective stress with a finite contact area, sigma = sigma' + (1 - a_c) u.
    pub contact_area_ratio: f64,
}

/// Lattice pressure (Pa, relative to the reference density) and fluid-cell count per layer:
/// the mean over the layer's lattice planes (those whose node height lies in it) of each
/// plane's mean over its fluid cells, planes without fluid left out. Node (i, j, k) sits at
/// `grid.origin_m + (i + 1/2, j + 1/2, k + 1/2) dx`. Each plane counts alike, as each height
/// does in the slab means of the contact stress and of the overburden it is compared with: a
/// mean over the layer's fluid cells would weight the heights by their porosity, and at the
/// deposit's surface, where the porosity rises towards the free water and the pressure falls
/// towards the drained surface's, it would put the layer's pressure below its mean over the
/// layer's height (by about a tenth of it in the default column's top layer).
pub fn layer_pore_pressure_pa(
    lattice: &LatticeD3Q15,
    grid: &Grid,
    layers: &Layers,
) -> Vec<(f64, usize)> {
    // Each plane's sum in parallel, in the same order as one thread would take it; the planes
    // are combined in z order, so the result does not depend on the thread count.
    let planes = whole_lattice_sums(lattice, grid, Some(layers), 0);
    LatticeLayers::combine(&planes, grid, layers.count, 0).pore_pressure
}

/// The Eulerian layer values of a grain system; `pore_pressure` gives (Pa, fluid cells) per
/// layer (e.g. from [`layer_pore_pressure_pa`]), `None` for a dry system;
/// `fluid_density_kg_m3` is the density of the fluid whose buoyancy the grains carry (kg/m^3,
/// finite and >= 0; 0 for dry grains), for the buoyant overburden.
pub fn measure_layers(
    sys: &System,
    layers: &Layers,
    pore_pressure: Option<&[(f64, usize)]>,
    fluid_density_kg_m3: f64,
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
    let overburden = layer_buoyant_overburden_pa(sys, layers, fluid_density_kg_m3)?;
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
                buoyant_overburden_pa: overburden[k],
                contact_area_ratio: 0.0,
            }
        })
        .collect())
}

/// [`measure_layers`] of a coupled model, with the pore pressure from its lattice and the
/// buoyant overburden from its fluid density (0 when the model adds no buoyancy to the grains,
/// which then carry their full weight).
pub fn measure_model(model: &CoupledModel, layers: &Layers) -> Result<Vec<LayerState>, SoilError> {
    let grid = model.coupling().grid();
    let bodies = bodies(model.grains());
    let planes = whole_lattice_sums(model.lattice(), grid, Some(layers), bodies);
    let lattice = LatticeLayers::combine(&planes, grid, layers.count, bodies);
    let rho_f = fluid_density_kg_m3(model.settings(), grid);
    measure_with_lattice(model.grains(), layers, &lattice, rho_f)
}

/// The density of the fluid whose buoyancy the grains of a coupled model with `settings` on
/// `grid` carry (kg/m^3): 0 when the model adds no buoyancy to the grains, which then carry
/// their full weight.
pub(crate) fn fluid_density_kg_m3(settings: &CoupledSettings, grid: &Grid) -> f64 {
    match settings.buoyancy {
        true => grid.units.density_kg_m3,
        false => 0.0,
    }
}

/// The bodies a lattice of the grains of `sys` can hold (one past the largest grain id).
pub(crate) fn bodies(sys: &System) -> usize {
    sys.particles()
        .id
        .iter()
        .map(|&i| i as usize + 1)
        .max()
        .unwrap_or(0)
}

/// [`measure_layers`] of the grains `sys` with the lattice's layer values `lattice` (the pore
/// pressure and the lift of each body, from which the contact-area ratio follows) and the
/// buoyancy of `fluid_density_kg_m3`.
pub fn measure_with_lattice(
    sys: &System,
    layers: &Layers,
    lattice: &LatticeLayers,
    fluid_density_kg_m3: f64,
) -> Result<Vec<LayerState>, SoilError> {
    let mut states = measure_layers(
        sys,
        layers,
        Some(&lattice.pore_pressure),
        fluid_density_kg_m3,
    )?;
    let a = contact_area_ratio_from_lift(&lattice.lift_m2, sys, layers);
    for (s, a) in states.iter_mut().zip(a) {
        s.contact_area_ratio = a;
    }
    Ok(states)
}

/// Upward force (N) that a uniform excess pressure of 1 Pa exerts on each lattice body, by
/// body index (the grain id), through its bounce-back links: a link from fluid node x into a
/// node covered by body b in direction e_i carries 2 w_i e_i rho_excess per step, and with
/// p = c_s^2 rho_excess = rho_excess / 3 (lattice units) that is 6 w_i e_i p dx^2 in SI.
/// The sum vanishes for a fully wetted body (a discrete divergence theorem: the links of a
/// closed set of nodes sum to zero) and not for grains whose covered nodes touch another
/// body's or a wall, where links are missing. Only the vertical component is returned.
fn uniform_pressure_lift_m2(lattice: &LatticeD3Q15, grid: &Grid, bodies: usize) -> Vec<f64> {
    // The links of each plane in parallel, as (body, direction) in the order one thread would
    // meet them; the sums are then taken in that order, plane after plane, so the result does
    // not depend on the thread count.
    let planes = whole_lattice_sums(lattice, grid, None, bodies);
    LatticeLayers::combine(&planes, grid, 0, bodies).lift_m2
}

/// The contact-area ratio a_c of every layer (-, bottom first; [`LayerState::contact_area_ratio`]):
/// minus the vertical force per plan area that a uniform excess pressure of 1 Pa exerts on the
/// free grains whose centre lies above a horizontal plane, through their bounce-back links
/// ([`uniform_pressure_lift_m2`]), averaged over the planes of the slab (a grain counts by the
/// fraction of the slab's height below its centre, clamped to [0, 1]). The grains above a
/// plane are pushed down and those below it up where they touch across it: where two grains'
/// lattice surfaces meet there is no fluid node between them and the pressure is missing from
/// both, as over the contact area a_c of Skempton's (1960) effective stress
/// sigma = sigma' + (1 - a_c) u (Skempton, "Effective stress in soils, concrete and rocks",
/// Pore Pressure and Suction in Soils, Butterworths, 4-16). For the grains in contact the DEM
/// transmits that part of the pore pressure as contact force, so the Love-Weber sigma'_zz is
/// sigma - (1 - a_c) u. Zero for a lattice without moving bodies (partially saturated cells,
/// whose pressure acts on every grain's whole volume).
pub fn layer_contact_area_ratio(
    lattice: &LatticeD3Q15,
    grid: &Grid,
    sys: &System,
    layers: &Layers,
) -> Vec<f64> {
    let lift = uniform_pressure_lift_m2(lattice, grid, bodies(sys));
    contact_area_ratio_from_lift(&lift, sys, layers)
}

/// [`layer_contact_area_ratio`] from the lift of each body `lift_m2` (by grain id; m^2).
fn contact_area_ratio_from_lift(lift_m2: &[f64], sys: &System, layers: &Layers) -> Vec<f64> {
    let p = sys.particles();
    let b = sys.periodic_box();
    let area = b.length_x_m * b.length_y_m;
    (0..layers.count)
        .map(|k| {
            let (lo, hi) = layers.bounds_m(k);
            let mut f = 0.0;
            for i in 0..p.len() {
                if !matches!(p.motion[i], Motion::Free) {
                    continue;
                }
                let above = ((p.position_m[i].z - lo) / (hi - lo)).clamp(0.0, 1.0);
                f += above * lift_m2[p.id[i] as usize];
            }
            -f / area
        })
        .collect()
}

/// Fraction (0..=1) of a sphere of centre height `z_centre_m` and radius `radius_m` (> 0) that
/// lies above the horizontal plane at `z_m`: the cap of height h = z_c + r - z, clamped to
/// [0, 2 r], has the volume pi h^2 (3 r - h) / 3, so the fraction is h^2 (3 r - h) / (4 r^3).
fn volume_fraction_above(z_centre_m: f64, radius_m: f64, z_m: f64) -> f64 {
    let h = (z_centre_m + radius_m - z_m).clamp(0.0, 2.0 * radius_m);
    h * h * (3.0 * radius_m - h) / (4.0 * radius_m.powi(3))
}

/// Buoyant overburden (Pa) at height `z_m`: the buoyant weight (m - rho_f V) |g| of the free
/// grains' volume above the plane z, over the box's plan area; `gravity_m_s2` is the magnitude
/// of the gravity the grains feel (m/s^2, >= 0), `fluid_density_kg_m3` that of the fluid whose
/// buoyancy they carry (kg/m^3, >= 0; 0 for dry grains or for a system whose gravity is
/// already reduced by buoyancy, as in a deposit settled submerged).
///
/// This is the geostatic vertical effective stress
/// sigma'_v0(z) = integral from z to the surface of (1 - n(z')) (rho_s - rho_f) g dz', with
/// 1 - n(z') the solid fraction of the plane at height z': the integral of that fraction over
/// the planes above z is exactly the grains' volume above z per plan area, so a grain cut by
/// the plane counts by the cap above it (each grain with its own density m / V) and the sum
/// evaluates the definition without approximation for any packing. Counting cut grains by
/// their centre instead puts each wholly on one side: a plane through a row of grain centres
/// would be off by half that row's weight.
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
        if !matches!(p.motion[i], Motion::Free) {
            continue;
        }
        let f = volume_fraction_above(p.position_m[i].z, p.radius_m[i], z_m);
        if f > 0.0 {
            let v = 4.0 / 3.0 * std::f64::consts::PI * p.radius_m[i].powi(3);
            w += f * (p.mass_kg[i] - fluid_density_kg_m3 * v) * gravity_m_s2;
        }
    }
    w / (b.length_x_m * b.length_y_m)
}

/// [`buoyant_overburden_pa`] at the mid-height of every layer (Pa, bottom first), with the
/// vertical component of the system's own gravity, -g_z (the centrifuge's N g where the run
/// scales gravity; the base-frame inertial loads of the shaking are horizontal and leave it
/// unchanged). The layers' pore pressure and contact stress are slab means, and across a slab
/// of uniform porosity the overburden is linear in z, so its value at mid-height is its slab
/// mean. `fluid_density_kg_m3` as in [`buoyant_overburden_pa`] (finite and >= 0).
pub fn layer_buoyant_overburden_pa(
    sys: &System,
    layers: &Layers,
    fluid_density_kg_m3: f64,
) -> Result<Vec<f64>, SoilError> {
    if !(fluid_density_kg_m3 >= 0.0 && fluid_density_kg_m3.is_finite()) {
        return Err(SoilError::InvalidParameter {
            name: "fluid_density_kg_m3",
            value: fluid_density_kg_m3,
            reason: "must be finite and >= 0",
        });
    }
    let g = -sys.config().gravity_m_s2.z;
    Ok((0..layers.count)
        .map(|k| buoyant_overburden_pa(sys, layers.mid_m(k), fluid_density_kg_m3, g))
        .collect())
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
    use quicksand_lbm::{Collision, Dims, FaceBoundary, LatticeConfig, Stencil, D3Q15};
    use quicksand_units::LatticeUnits;

    /// A DEM system of one soft material (E = 1e7 Pa, Poisson 0.3) of density `rho_kg_m3`,
    /// Hertz-Mindlin contacts (friction and restitution 0.5), no walls.
    fn soft_grains(cfg: DemConfig, rho_kg_m3: f64, specs: &[ParticleSpec]) -> System {
        System::new(
            cfg,
            vec![Material {
                density_kg_m3: rho_kg_m3,
                youngs_modulus_pa: 1e7,
                poisson_ratio: 0.3,
            }],
            &[PairContactLaw {
                material_a: 0,
                material_b: 0,
                law: ContactLaw::hertz_mindlin(0.5, 0.5),
            }],
            specs,
            Vec::new(),
        )
        .unwrap()
    }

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
    fn pore_pressure_is_the_mean_over_the_planes_of_each_layer() {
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
        // Solid cells do not count, and their plane weighs as much as the others.
        for (x, y) in [(1, 1), (2, 1), (1, 2), (2, 2), (0, 0), (3, 3)] {
            l.set_solid(x, y, 3, true).unwrap();
        }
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
            let expected = units.pressure_pa(1e-3 * 0.5 * (lo + hi)) / 3.0;
            assert_eq!(*n, if k == 1 { 26 } else { 32 });
            assert!(
                (pk - expected).abs() < 1e-9 * expected.abs().max(1.0),
                "{k}: {pk} vs {expected}"
            );
        }
        // The fluid-cell mean of layer 1 would be (16 * 2 + 10 * 3) / 26 of the unit step.
        let cell_mean = units.pressure_pa(1e-3 * (16.0 * 2.0 + 10.0 * 3.0) / 26.0) / 3.0;
        assert!((p[1].0 - cell_mean).abs() > 1e-3 * cell_mean);
    }

    #[test]
    fn settled_deposit_stress_matches_buoyant_overburden() {
        let d = test_deposit();
        let st = d.stats;
        let layers = Layers::new(0.0, st.surface_height_m, 2.0 * D_M).unwrap();
        let m = measure_layers(&d.system, &layers, None, 0.0).unwrap();
        let g = 9.80665;
        for (k, l) in m.iter().enumerate().take(layers.count - 1).skip(1) {
            let w = buoyant_overburden_pa(&d.system, layers.mid_m(k), 1000.0, g);
            // The deposit settled under the reduced gravity g (1 - rho_f / rho_s) without
            // fluid, so its own overburden (no fluid density) is the same buoyant weight.
            assert!(
                (l.buoyant_overburden_pa - w).abs() < 1e-9 * w,
                "layer {k}: {} vs {w}",
                l.buoyant_overburden_pa
            );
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
        assert!(measure_layers(&d.system, &layers, Some(&[(0.0, 1)]), 0.0).is_err());
        assert!(measure_layers(&d.system, &layers, None, -1.0).is_err());
        assert!(measure_layers(&d.system, &layers, None, f64::NAN).is_err());
    }

    /// A simple cubic lattice of equal spheres (spacing a, radius 0.45 a, rows centred at
    /// z = (j + 1/2) a, j < 8, so the lattice top is H = 8 a) under a 50-g centrifuge gravity
    /// has the solid fraction 1 - n = (4/3) pi 0.45^3, and its geostatic stress is
    /// (1 - n) (rho_s - rho_f) g (H - z) where the solid fraction's integral is linear: on the
    /// planes through a row of centres and on those between rows. Between them the grains'
    /// volume above the plane departs from the linear integral by a part D of one row's
    /// grains: with z = (j + 1/2) a + u r, D(u) = u (3/4 - r/a) - u^3 / 4 inside a row
    /// (|u| <= 1), largest at u^2 = (3 - 4 r / a) / 3, where it is 0.1265 of a row. So the
    /// tolerance is round-off on those planes and 0.1265 (1 - n) (rho_s - rho_f) g a (the
    /// weight of 0.1265 of a row per plan area) anywhere; counting the cut grains by their
    /// centre instead would miss the first by half a row. A fixed grain above the lattice
    /// carries no weight into the sum.
    #[test]
    fn buoyant_overburden_of_a_grain_lattice_is_the_geostatic_stress() {
        let (a, rows, cells) = (1e-3, 8usize, 3usize);
        let r = 0.45 * a;
        let (rho_s, rho_f, g) = (2650.0, 1000.0, 50.0 * 9.80665);
        let mut specs = Vec::new();
        for j in 0..rows {
            for iy in 0..cells {
                for ix in 0..cells {
                    let c = (DVec3::new(ix as f64, iy as f64, j as f64) + 0.5) * a;
                    specs.push(ParticleSpec::at_rest(r, 0, c));
                }
            }
        }
        let mut lid =
            ParticleSpec::at_rest(r, 0, DVec3::new(0.5 * a, 0.5 * a, (rows as f64 + 1.0) * a));
        lid.motion = Motion::Fixed;
        specs.push(lid);
        let l = cells as f64 * a;
        let mut cfg = DemConfig::new(l, l, 1e-5, 1e-5);
        cfg.time_step_safety = 1.0;
        cfg.gravity_m_s2 = DVec3::new(0.0, 0.0, -g);
        let sys = soft_grains(cfg, rho_s, &specs);
        let top = rows as f64 * a;
        let solid = 4.0 / 3.0 * std::f64::consts::PI * (r / a).powi(3);
        let analytic = |z: f64| solid * (rho_s - rho_f) * g * (top - z);
        let row_weight = solid * (rho_s - rho_f) * g * a;
        let d_max = {
            let u = ((3.0 - 4.0 * r / a) / 3.0f64).sqrt();
            u * (0.75 - r / a) - u.powi(3) / 4.0
        };
        assert!((d_max - 0.1265).abs() < 1e-4, "{d_max}");
        // Layers one spacing thick: their mid-heights are the planes through the rows.
        let centres = Layers::new(0.0, top, a).unwrap();
        let w = layer_buoyant_overburden_pa(&sys, &centres, rho_f).unwrap();
        for (k, wk) in w.iter().enumerate() {
            let want = analytic(centres.mid_m(k));
            assert!((wk - want).abs() < 1e-12 * want, "row {k}: {wk} vs {want}");
        }
        // Between rows, and at planes anywhere in a row.
        for j in 0..=rows {
            let z = j as f64 * a;
            let got = buoyant_overburden_pa(&sys, z, rho_f, g);
            assert!(
                (got - analytic(z)).abs() < 1e-12 * row_weight,
                "z = {z}: {got}"
            );
        }
        let mut worst: f64 = 0.0;
        for i in 0..=400 {
            let z = top * i as f64 / 400.0;
            let e = (buoyant_overburden_pa(&sys, z, rho_f, g) - analytic(z)).abs();
            assert!(e <= d_max * row_weight * (1.0 + 1e-9), "z = {z}: {e}");
            worst = worst.max(e);
        }
        // The bound is reached, so it is the error of the method, not a loose allowance.
        assert!(worst > 0.99 * d_max * row_weight, "{worst}");
        // Layers of 2.3 spacings put the mid-heights at arbitrary places in a row.
        let odd = Layers::new(0.0, top, 2.3 * a).unwrap();
        for (k, wk) in layer_buoyant_overburden_pa(&sys, &odd, rho_f)
            .unwrap()
            .iter()
            .enumerate()
        {
            let e = (wk - analytic(odd.mid_m(k))).abs();
            assert!(e <= d_max * row_weight * (1.0 + 1e-9), "layer {k}: {e}");
        }
        // Dry grains carry their whole weight.
        let dry = buoyant_overburden_pa(&sys, 0.0, 0.0, g);
        assert!((dry / w[0] - rho_s / (rho_s - rho_f) * top / (top - 0.5 * a)).abs() < 1e-12);
    }

    /// A uniform excess pressure p at rest bounces back from every link as 2 w_i e_i p / c_s^2
    /// per step, so the momentum exchange of the lattice itself gives each grain the force
    /// p times its uniform-pressure lift: zero for a grain wetted all round, equal and opposite
    /// for two grains whose covered nodes touch (the upper one pushed down). The contact-area
    /// ratio of a plane between them is then the lift over the plan area.
    #[test]
    fn uniform_pressure_lift_is_the_lattice_force_and_vanishes_on_a_wetted_grain() {
        let dims = Dims {
            nx: 16,
            ny: 16,
            nz: 20,
        };
        let units = LatticeUnits {
            dx_m: 1e-4,
            dt_s: 1e-5,
            density_kg_m3: 1000.0,
        };
        let rho = 1.002;
        let lat = lattice(dims, |_| rho);
        let r = 2.3e-4;
        let centres = [
            DVec3::new(4e-4, 4e-4, 5e-4),
            DVec3::new(4e-4, 4e-4, 5e-4 + 2.0 * r - 1e-6),
            DVec3::new(1.2e-3, 1.2e-3, 1.2e-3),
        ];
        let specs: Vec<ParticleSpec> = centres
            .iter()
            .map(|&c| {
                let mut s = ParticleSpec::at_rest(r, 0, c);
                s.motion = Motion::Fixed;
                s
            })
            .collect();
        let mut cfg = DemConfig::new(1.6e-3, 1.6e-3, 2e-5, 1e-5);
        cfg.time_step_safety = 1.0;
        let sys = soft_grains(cfg, 2650.0, &specs);
        let mut model =
            CoupledModel::new(lat, units, DVec3::ZERO, sys, CoupledSettings::default()).unwrap();
        model.step().unwrap();
        let grid = model.coupling().grid();
        let p_pa = units.pressure_pa((rho - 1.0) / 3.0);
        let lift = uniform_pressure_lift_m2(model.lattice(), grid, 3);
        let loads = model.hydro_loads();
        let scale = p_pa * units.dx_m * units.dx_m;
        for (id, l) in lift.iter().enumerate() {
            let f = loads[id].force_n.z;
            assert!(
                (f - p_pa * l).abs() < 1e-9 * scale,
                "grain {id}: {f} vs {}",
                p_pa * l
            );
        }
        assert!(
            lift[2].abs() < 1e-12 * units.dx_m * units.dx_m,
            "{}",
            lift[2]
        );
        assert!(lift[1] < -units.dx_m * units.dx_m, "{}", lift[1]);
        assert!((lift[0] + lift[1]).abs() < 1e-12 * units.dx_m * units.dx_m);
        let top = centres[1].z;
        let layers = Layers::new(centres[0].z, top, top - centres[0].z).unwrap();
        let a = layer_contact_area_ratio(model.lattice(), grid, model.grains(), &layers);
        assert_eq!(a, vec![0.0]);
        let mut free = model.grains().clone();
        for m in &mut free.particles_mut().motion {
            *m = Motion::Free;
        }
        let a = layer_contact_area_ratio(model.lattice(), grid, &free, &layers);
        // The upper grain's centre is at the top of the slab, above every plane; the lower
        // one's at its bottom; the wetted one is above the slab and adds nothing.
        let want = -lift[1] / (1.6e-3 * 1.6e-3);
        assert!((a[0] - want).abs() < 1e-9 * want, "{} vs {want}", a[0]);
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
        let sys = soft_grains(cfg, 2650.0, &specs);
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

    /// The old one-thread scans, kept as the plain references of the parallel ones.
    fn pore_pressure_serial(
        lattice: &LatticeD3Q15,
        grid: &Grid,
        layers: &Layers,
    ) -> Vec<(f64, usize)> {
        let dims = lattice.dims();
        let dx = grid.units.dx_m;
        let mut sum = vec![0.0; layers.count];
        let mut planes = vec![0usize; layers.count];
        let mut cells = vec![0usize; layers.count];
        for z in 0..dims.nz {
            let zc = grid.origin_m.z + (z as f64 + 0.5) * dx;
            let Some(k) = layers.index_of(zc) else {
                continue;
            };
            let (mut plane, mut n) = (0.0, 0usize);
            for y in 0..dims.ny {
                for x in 0..dims.nx {
                    let c = dims.index(x, y, z);
                    if lattice.is_solid(c) {
                        continue;
                    }
                    let rho = lattice.moments(c).density;
                    plane += grid.units.pressure_pa((rho - 1.0) / 3.0);
                    n += 1;
                }
            }
            if n > 0 {
                sum[k] += plane / n as f64;
                planes[k] += 1;
                cells[k] += n;
            }
        }
        sum.iter()
            .zip(&planes)
            .zip(&cells)
            .map(|((s, &m), &n)| (if m > 0 { s / m as f64 } else { 0.0 }, n))
            .collect()
    }

    fn lift_serial(lattice: &LatticeD3Q15, grid: &Grid, bodies: usize) -> Vec<f64> {
        let d = lattice.dims();
        let owners = lattice.owners();
        let dx2 = grid.units.dx_m * grid.units.dx_m;
        let mut lift = vec![0.0; bodies];
        let wrap = |v: i64, n: usize, periodic: bool| -> Option<usize> {
            if periodic {
                Some(v.rem_euclid(n as i64) as usize)
            } else {
                (0..n as i64).contains(&v).then_some(v as usize)
            }
        };
        for z in 0..d.nz {
            for y in 0..d.ny {
                for x in 0..d.nx {
                    if lattice.is_solid(d.index(x, y, z)) {
                        continue;
                    }
                    for i in 1..15 {
                        let e = D3Q15::E[i];
                        if e[2] == 0 {
                            continue;
                        }
                        let (Some(xn), Some(yn), Some(zn)) = (
                            wrap(x as i64 + e[0] as i64, d.nx, grid.periodic[0]),
                            wrap(y as i64 + e[1] as i64, d.ny, grid.periodic[1]),
                            wrap(z as i64 + e[2] as i64, d.nz, grid.periodic[2]),
                        ) else {
                            continue;
                        };
                        let o = owners[d.index(xn, yn, zn)];
                        if let Some(l) = lift.get_mut(o as usize) {
                            *l += 6.0 * D3Q15::W[i] * e[2] as f64 * dx2;
                        }
                    }
                }
            }
        }
        lift
    }

    /// The parallel layer scans give bit for bit the one-thread scans' results, on one thread
    /// and on three, for moving grains across the periodic x and y seams of a non-uniform fluid.
    #[test]
    fn layer_scans_match_their_serial_references_on_any_thread_count() {
        let dims = Dims {
            nx: 14,
            ny: 12,
            nz: 16,
        };
        let units = LatticeUnits {
            dx_m: 1e-4,
            dt_s: 1e-5,
            density_kg_m3: 1000.0,
        };
        let lat = lattice(dims, |c| {
            let (x, y, z) = dims.coords(c);
            1.0 + 1e-3 * ((x * 7 + y * 3 + z * 5) % 11) as f64
        });
        let specs: Vec<ParticleSpec> = [
            DVec3::new(0.5e-4, 3e-4, 3e-4),
            DVec3::new(8e-4, 1.15e-3, 8e-4),
            DVec3::new(8e-4, 6e-4, 1.2e-3),
        ]
        .iter()
        .map(|&c| {
            let mut s = ParticleSpec::at_rest(2.2e-4, 0, c);
            s.velocity_m_s = DVec3::new(0.3, -0.2, 0.1);
            s
        })
        .collect();
        let mut cfg = DemConfig::new(1.4e-3, 1.2e-3, 1e-5, 1e-5);
        cfg.time_step_safety = 1.0;
        let sys = soft_grains(cfg, 2650.0, &specs);
        let mut model =
            CoupledModel::new(lat, units, DVec3::ZERO, sys, CoupledSettings::default()).unwrap();
        let layers = Layers::new(0.0, 1.6e-3, 3e-4).unwrap();
        for _ in 0..3 {
            model.step().unwrap();
            let grid = model.coupling().grid();
            let p_ref = pore_pressure_serial(model.lattice(), grid, &layers);
            let l_ref = lift_serial(model.lattice(), grid, 3);
            assert!(l_ref.iter().any(|&v| v != 0.0));
            for threads in [1, 3] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let (p, l) = pool.install(|| {
                    (
                        layer_pore_pressure_pa(model.lattice(), grid, &layers),
                        uniform_pressure_lift_m2(model.lattice(), grid, 3),
                    )
                });
                let bits = |v: &[(f64, usize)]| -> Vec<(u64, usize)> {
                    v.iter().map(|&(a, n)| (a.to_bits(), n)).collect()
                };
                assert_eq!(bits(&p), bits(&p_ref), "{threads} threads");
                let lb: Vec<u64> = l.iter().map(|v| v.to_bits()).collect();
                let lr: Vec<u64> = l_ref.iter().map(|v| v.to_bits()).collect();
                assert_eq!(lb, lr, "{threads} threads");
            }
        }
    }
}
