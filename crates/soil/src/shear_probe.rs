//! The small-strain shear modulus of a prepared deposit, measured by a pseudo-static cyclic
//! shear of its grains (issue 5, item 6: "Vs = sqrt(G0 / rho) from the deposit's small-strain
//! shear modulus, measured by a small cyclic shear of the prepared deposit").
//!
//! Every free grain of the settled deposit is pushed by a horizontal body force m a along x,
//! then by -m a, each time until the grains are at rest again (the settling criteria, with the
//! grains' own local damping). Half the difference of the two equilibrium positions is the
//! deposit's elastic response to a uniform horizontal body force rho_b a, rho_b the deposit's
//! bulk density (grain mass per volume): the shear stress at depth s below the surface is
//! tau = rho_b a s, so a uniform layer of shear modulus G on a fixed base moves at its surface by
//! delta = rho_b a H^2 / (2 G), its deflection being u(z) = (rho_b a / G) (H z - z^2 / 2). The
//! uniform-equivalent modulus G0 is that of the uniform layer whose deflection fits the
//! measured profile best (least squares over the slabs). The layer's fundamental shear
//! frequency is then Vs / (4 H) with Vs = sqrt(G0 / rho), rho the saturated density when the
//! pores are filled (the pore fluid moves with the grains in undrained shear). Before the
//! pushes the deposit is settled to the probe's own (tight) criteria, so that creep left from
//! the deposition does not enter the displacements. The secant modulus depends on the push:
//! push gently enough (strains below about 1e-6 on the default column) to reach its plateau,
//! the small-strain modulus.
//!
//! The displacement profile u(z) is also returned per slab; it gives Rayleigh's estimate of the
//! fundamental frequency of the actual, non-uniform layer (the static deflection under a
//! uniform load as the trial shape; within 1 % of exact for a uniform layer):
//! omega^2 = a (rho_b / rho) int u dz / int u^2 dz.

use glam::DVec3;
use quicksand_dem::{Motion, System};
use serde::Serialize;

use crate::deposit::{settle, SettleCriteria};
use crate::SoilError;

/// What [`pseudo_static_shear`] measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShearProbe {
    /// Horizontal body acceleration applied (m/s^2), both ways.
    pub acceleration_m_s2: f64,
    /// Deposit thickness H, surface height minus base level (m).
    pub thickness_m: f64,
    /// Bulk density rho_b of the deposit: free-grain mass over the volume between base and
    /// surface (kg/m^3).
    pub bulk_density_kg_m3: f64,
    /// Surface displacement delta of the fitted uniform layer, c H^2 / 2 (m).
    pub surface_displacement_m: f64,
    /// Uniform-equivalent small-strain shear modulus G0 = rho_b a H^2 / (2 delta) (Pa): the
    /// modulus of the uniform layer whose deflection c (H z - z^2 / 2) fits the profile best.
    pub shear_modulus_pa: f64,
    /// Mean shear strain of the probe, delta / H (-).
    pub shear_strain: f64,
    /// Per slab from the base up: (mid-height above the base (m), half peak-to-peak mean x
    /// displacement of its free grains (m)).
    pub profile: Vec<(f64, f64)>,
}

impl ShearProbe {
    /// Vs / (4 H) with Vs = sqrt(G0 / rho) for a deposit of density `density_kg_m3` (the
    /// saturated density when saturated) (Hz).
    pub fn quarter_wave_frequency_hz(&self, density_kg_m3: f64) -> f64 {
        (self.shear_modulus_pa / density_kg_m3).sqrt() / (4.0 * self.thickness_m)
    }

    /// Rayleigh's estimate of the fundamental shear frequency from the displacement profile,
    /// for a deposit of density `density_kg_m3` (Hz).
    pub fn rayleigh_frequency_hz(&self, density_kg_m3: f64) -> f64 {
        let (su, su2) = self
            .profile
            .iter()
            .fold((0.0, 0.0), |(a, b), &(_, u)| (a + u, b + u * u));
        let w2 = self.acceleration_m_s2 * self.bulk_density_kg_m3 / density_kg_m3 * su / su2;
        w2.sqrt() / (2.0 * std::f64::consts::PI)
    }
}

/// Measures the small-strain shear modulus of the settled grain system `sys` (left unchanged)
/// as the modulus of the uniform layer whose deflection under the load best fits (least
/// squares) the measured profile:
/// a deposit on a base at `base_level_m` with its surface at `surface_m`, pushed both ways by a
/// horizontal body acceleration `acceleration_m_s2` (> 0) and settled each time to `criteria`
/// (tighter than a deposition's: the displacements are small); `slabs` (>= 1) slabs for the
/// profile, the top one giving the surface displacement; `d50_m` scales the kinetic energy
/// criterion.
pub fn pseudo_static_shear(
    sys: &System,
    base_level_m: f64,
    surface_m: f64,
    acceleration_m_s2: f64,
    slabs: usize,
    criteria: &SettleCriteria,
    d50_m: f64,
) -> Result<ShearProbe, SoilError> {
    let thickness = surface_m - base_level_m;
    if !(acceleration_m_s2 > 0.0 && acceleration_m_s2.is_finite()) {
        return Err(SoilError::InvalidParameter {
            name: "acceleration_m_s2",
            value: acceleration_m_s2,
            reason: "must be finite and > 0",
        });
    }
    if !(thickness > 0.0 && thickness.is_finite()) || slabs == 0 {
        return Err(SoilError::InvalidRequest(format!(
            "a shear probe needs a surface above the base and >= 1 slab, got base {base_level_m} \
             m, surface {surface_m} m, {slabs} slabs"
        )));
    }
    let mut s = sys.clone();
    // The reference state: the deposit at rest to the probe's criteria, which are tighter than
    // a deposition's, so that no creep left from the deposition enters the displacements.
    settle(&mut s, criteria, d50_m)?;
    let p = s.particles();
    let order = p.index_of_id();
    let start: Vec<DVec3> = order.iter().map(|&i| p.position_m[i]).collect();
    let lx = s.config().length_x_m;
    let mut push = |sign: f64| -> Result<Vec<f64>, SoilError> {
        let p = s.particles_mut();
        for i in 0..p.len() {
            if matches!(p.motion[i], Motion::Free) {
                p.external_force_n[i] =
                    DVec3::new(sign * p.mass_kg[i] * acceleration_m_s2, 0.0, 0.0);
            }
        }
        s.invalidate();
        settle(&mut s, criteria, d50_m)?;
        let p = s.particles();
        Ok(p.index_of_id()
            .iter()
            .zip(&start)
            .map(|(&i, x0)| {
                let d = p.position_m[i].x - x0.x;
                d - lx * (d / lx).round()
            })
            .collect())
    };
    let forward = push(1.0)?;
    let backward = push(-1.0)?;
    let p = sys.particles();
    let slab_h = thickness / slabs as f64;
    let (mut sum, mut count) = (vec![0.0; slabs], vec![0usize; slabs]);
    let mut mass = 0.0;
    for (k, &i) in order.iter().enumerate() {
        if !matches!(p.motion[i], Motion::Free) {
            continue;
        }
        mass += p.mass_kg[i];
        let z = start[k].z - base_level_m;
        let slab = ((z / slab_h).floor().max(0.0) as usize).min(slabs - 1);
        sum[slab] += 0.5 * (forward[k] - backward[k]);
        count[slab] += 1;
    }
    if count.contains(&0) {
        return Err(SoilError::InvalidRequest(format!(
            "a slab of the shear probe holds no grain ({slabs} slabs over {thickness} m)"
        )));
    }
    let profile: Vec<(f64, f64)> = (0..slabs)
        .map(|k| ((k as f64 + 0.5) * slab_h, sum[k] / count[k] as f64))
        .collect();
    // The uniform layer's deflection c (H z - z^2 / 2), c = rho_b a / G, fitted by least squares.
    let shape = |z: f64| thickness * z - 0.5 * z * z;
    let (num, den) = profile.iter().fold((0.0, 0.0), |(n, d), &(z, u)| {
        (n + u * shape(z), d + shape(z) * shape(z))
    });
    let c = num / den;
    let area = lx * s.config().length_y_m;
    let rho_b = mass / (area * thickness);
    let delta = 0.5 * c * thickness * thickness;
    Ok(ShearProbe {
        acceleration_m_s2,
        thickness_m: thickness,
        bulk_density_kg_m3: rho_b,
        surface_displacement_m: delta,
        shear_modulus_pa: rho_b * acceleration_m_s2 / c,
        shear_strain: delta / thickness,
        profile,
    })
}
