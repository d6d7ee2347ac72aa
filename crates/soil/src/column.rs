//! The numbers that decide whether a saturated column can liquefy
//! (`../shared/reference/scaling.md`, items 3 and 4): the pore fluid's stiffness against the
//! skeleton's constrained modulus, Skempton's B that follows from them, and the drainage time
//! against the loading period.
//!
//! The skeleton's small-strain moduli are estimated by the effective-medium theory of Walton
//! (1987) for a random pack of identical spheres with Hertz contacts (the form of Mavko, Mukerji
//! & Dvorkin 2009, The Rock Physics Handbook, Sec. 5.4; `crate::effective_medium`):
//!
//! K = [Z^2 (1 - n)^2 G_s^2 p / (18 pi^2 (1 - nu)^2)]^(1/3),
//! G_rough = (5 - 4 nu) / (5 (2 - nu)) [3 Z^2 (1 - n)^2 G_s^2 p / (2 pi^2 (1 - nu)^2)]^(1/3),
//! G_smooth = 3 K / 5,
//!
//! with Z the coordination number, n the porosity, G_s and nu the grains' shear modulus and
//! Poisson ratio, p the mean effective stress. The constrained modulus is taken from the smooth
//! limit, M = K + 4/3 G_smooth: on the DEM oedometer test of the deposits (docs/soil.md,
//! section 7; validation `oedometer_modulus`, `oedometer_modulus_strong`) it lies within 11 % of
//! the measured elastic M on both deposits and both stress levels tested, where the rough
//! (Hertz-Mindlin) limit is 1.6 times too stiff: the affine theory holds for K, not for the
//! shear part (Makse et al. 1999, PRL 83:5070). The shear modulus reported is still the rough
//! limit's (an upper bound; the shear probe of docs/soil.md, section 6, measures 2.4 times
//! less).
//!
//! Skempton's B of one-dimensional undrained loading is B = 1 / (1 + n M / K_f) (incompressible
//! grains; the `skempton_b` validation case checks it on the lattice to 0.4 %). Laboratory
//! practice counts a sample as saturated at B >= 0.95 ([`SATURATED_B`]).
//!
//! The permeability is Kozeny-Carman's, k = d^2 n^3 / (180 (1 - n)^2), which the
//! `kozeny_carman_permeability` validation case checks against the lattice within 15 %.
//! Consolidation: Biot's c_v = k / (mu (1/M + n/K_f)) = k M B / mu (the fluid's storage
//! included, as in `crate::poromechanics::consolidation_coefficient_m2_s`), and the drainage time
//! of a layer drained at its top only is H^2 / c_v (Terzaghi; the time factor T_v = 1 gives about
//! 93 % consolidation).

use serde::{Deserialize, Serialize};

use crate::effective_medium::walton_moduli;
use crate::SoilError;

/// Skempton's B from which a laboratory sample counts as saturated (-): 0.95 (e.g. ASTM D5311
/// and D4767 practice for cyclic and consolidated undrained triaxial tests; Idriss and
/// Boulanger 2008).
pub const SATURATED_B: f64 = 0.95;

/// Inputs of [`column_numbers`], SI.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ColumnInputs {
    /// Porosity n (-), in (0, 1).
    pub porosity: f64,
    /// Mean coordination number Z (-), > 0.
    pub coordination: f64,
    /// Mass-median grain diameter (m), > 0.
    pub d50_m: f64,
    /// Deposit thickness above the base (m), > 0.
    pub thickness_m: f64,
    /// Height of the fluid from the closed base to the drained surface (m), >= thickness_m:
    /// the deposit plus the water layer above it.
    pub fluid_column_height_m: f64,
    /// Grain density (kg/m^3), > fluid density.
    pub grain_density_kg_m3: f64,
    /// Grains' shear modulus (Pa), > 0.
    pub grain_shear_modulus_pa: f64,
    /// Grains' Poisson ratio (-), in [0, 0.5).
    pub grain_poisson_ratio: f64,
    /// Gravity magnitude on the grains (m/s^2), > 0.
    pub gravity_m_s2: f64,
    /// Pore-fluid density (kg/m^3), > 0.
    pub fluid_density_kg_m3: f64,
    /// Pore-fluid kinematic viscosity (m^2/s), > 0.
    pub fluid_kinematic_viscosity_m2_s: f64,
    /// Speed of sound of the lattice fluid (m/s), > 0.
    pub fluid_sound_speed_m_s: f64,
    /// Coefficient of lateral earth pressure at rest K0 (-), for the mean stress. 0.5 is the
    /// usual value for normally consolidated sand (Jaky: 1 - sin 30 deg).
    pub earth_pressure_coefficient: f64,
    /// Main loading period (s), > 0: the inverse of the shaking's dominant frequency.
    pub loading_period_s: f64,
}

/// What [`column_numbers`] derives.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ColumnNumbers {
    /// Vertical effective stress at mid-depth, buoyant weight of the grains above (Pa).
    pub mid_vertical_effective_stress_pa: f64,
    /// Skeleton bulk modulus at mid-depth (Pa).
    pub skeleton_bulk_modulus_pa: f64,
    /// Skeleton shear modulus at mid-depth (Pa), Walton's rough (Hertz-Mindlin) limit: an upper
    /// bound.
    pub skeleton_shear_modulus_pa: f64,
    /// Constrained modulus M = K + 4/3 G_smooth at mid-depth (Pa), Walton's smooth limit (see
    /// the module documentation for why).
    pub constrained_modulus_pa: f64,
    /// Constrained modulus of the rough (Hertz-Mindlin) limit, K + 4/3 G_rough (Pa), for
    /// comparison.
    pub rough_constrained_modulus_pa: f64,
    /// Fluid bulk modulus K_f = rho_f c_s^2 (Pa).
    pub fluid_bulk_modulus_pa: f64,
    /// K_f / (n M) (-): at least about 1 for undrained pore-pressure build-up.
    pub fluid_to_skeleton_stiffness: f64,
    /// Skempton's B = 1 / (1 + n M / K_f) at mid-depth (-).
    pub skempton_b: f64,
    /// Speed of sound of the lattice fluid at which B reaches [`SATURATED_B`] at mid-depth,
    /// sqrt(n M B / ((1 - B) rho_f)) (m/s).
    pub saturating_sound_speed_m_s: f64,
    /// Saturated density (kg/m^3).
    pub saturated_density_kg_m3: f64,
    /// Shear-wave speed sqrt(G / rho_sat) (m/s).
    pub shear_wave_speed_m_s: f64,
    /// Fundamental frequency of the column, V_s / (4 H) (Hz).
    pub fundamental_frequency_hz: f64,
    /// Kozeny-Carman intrinsic permeability (m^2).
    pub permeability_m2: f64,
    /// Coefficient of consolidation c_v = k / (mu (1/M + n/K_f)) (m^2/s).
    pub consolidation_coefficient_m2_s: f64,
    /// Drainage time H^2 / c_v (s).
    pub drainage_time_s: f64,
    /// Drainage time over the loading period (-): well above 1 for undrained loading.
    pub drainage_to_loading: f64,
    /// Undrained P-wave speed of the saturated deposit, sqrt((K_f / n + M) / rho_sat) (m/s)
    /// (Gassmann's undrained modulus for incompressible grains).
    pub undrained_p_wave_speed_m_s: f64,
    /// Period of the column's first acoustic mode (s): four travel times from the closed base
    /// to the drained surface, through the deposit at the undrained P-wave speed and the
    /// water layer at c_s (a quarter-wave resonator). The compressible lattice fluid rings at
    /// it; the layer pore pressures are filtered over this period.
    pub acoustic_period_s: f64,
}

/// Derives the column's stiffness and drainage numbers (see the module documentation).
pub fn column_numbers(c: &ColumnInputs) -> Result<ColumnNumbers, SoilError> {
    let positive = [
        ("porosity", c.porosity),
        ("coordination", c.coordination),
        ("d50_m", c.d50_m),
        ("thickness_m", c.thickness_m),
        ("grain_shear_modulus_pa", c.grain_shear_modulus_pa),
        ("gravity_m_s2", c.gravity_m_s2),
        ("fluid_density_kg_m3", c.fluid_density_kg_m3),
        (
            "fluid_kinematic_viscosity_m2_s",
            c.fluid_kinematic_viscosity_m2_s,
        ),
        ("fluid_sound_speed_m_s", c.fluid_sound_speed_m_s),
        ("earth_pressure_coefficient", c.earth_pressure_coefficient),
        ("loading_period_s", c.loading_period_s),
    ];
    for (name, v) in positive {
        if !(v > 0.0 && v.is_finite()) {
            return Err(SoilError::InvalidParameter {
                name,
                value: v,
                reason: "must be finite and > 0",
            });
        }
    }
    if !(c.porosity < 1.0) {
        return Err(SoilError::InvalidParameter {
            name: "porosity",
            value: c.porosity,
            reason: "must lie in (0, 1)",
        });
    }
    if !(c.grain_density_kg_m3 > c.fluid_density_kg_m3 && c.grain_density_kg_m3.is_finite()) {
        return Err(SoilError::InvalidParameter {
            name: "grain_density_kg_m3",
            value: c.grain_density_kg_m3,
            reason: "must exceed the fluid density",
        });
    }
    if !(0.0..0.5).contains(&c.grain_poisson_ratio) {
        return Err(SoilError::InvalidParameter {
            name: "grain_poisson_ratio",
            value: c.grain_poisson_ratio,
            reason: "must lie in [0, 0.5)",
        });
    }
    let (n, z, nu, gs) = (
        c.porosity,
        c.coordination,
        c.grain_poisson_ratio,
        c.grain_shear_modulus_pa,
    );
    let buoyant_unit_weight =
        (1.0 - n) * (c.grain_density_kg_m3 - c.fluid_density_kg_m3) * c.gravity_m_s2;
    let sigma_v = buoyant_unit_weight * 0.5 * c.thickness_m;
    let p = sigma_v * (1.0 + 2.0 * c.earth_pressure_coefficient) / 3.0;
    let medium = walton_moduli(z, n, gs, nu, p)?;
    let (k, g) = (medium.bulk_modulus_pa, medium.rough_shear_modulus_pa);
    let m = medium.smooth_constrained_modulus_pa();
    let kf = c.fluid_density_kg_m3 * c.fluid_sound_speed_m_s.powi(2);
    let b = 1.0 / (1.0 + n * m / kf);
    let rho_sat = (1.0 - n) * c.grain_density_kg_m3 + n * c.fluid_density_kg_m3;
    let vs = (g / rho_sat).sqrt();
    let perm = c.d50_m.powi(2) * n.powi(3) / (180.0 * (1.0 - n).powi(2));
    let mu = c.fluid_density_kg_m3 * c.fluid_kinematic_viscosity_m2_s;
    let cv = perm / (mu * (1.0 / m + n / kf));
    let t_drain = c.thickness_m.powi(2) / cv;
    let vp = ((kf / n + m) / rho_sat).sqrt();
    let water = (c.fluid_column_height_m - c.thickness_m).max(0.0);
    let acoustic = 4.0 * (c.thickness_m / vp + water / c.fluid_sound_speed_m_s);
    Ok(ColumnNumbers {
        mid_vertical_effective_stress_pa: sigma_v,
        skeleton_bulk_modulus_pa: k,
        skeleton_shear_modulus_pa: g,
        constrained_modulus_pa: m,
        rough_constrained_modulus_pa: medium.rough_constrained_modulus_pa(),
        fluid_bulk_modulus_pa: kf,
        fluid_to_skeleton_stiffness: kf / (n * m),
        skempton_b: b,
        saturating_sound_speed_m_s: (n * m * SATURATED_B
            / ((1.0 - SATURATED_B) * c.fluid_density_kg_m3))
            .sqrt(),
        saturated_density_kg_m3: rho_sat,
        shear_wave_speed_m_s: vs,
        fundamental_frequency_hz: vs / (4.0 * c.thickness_m),
        permeability_m2: perm,
        consolidation_coefficient_m2_s: cv,
        drainage_time_s: t_drain,
        drainage_to_loading: t_drain / c.loading_period_s,
        undrained_p_wave_speed_m_s: vp,
        acoustic_period_s: acoustic,
    })
}

/// The cyclic stress ratio of a level-ground deposit under base shaking by the simplified
/// procedure of Seed and Idriss (1971, J. Soil Mech. Found. Div. 97:1249),
/// CSR = 0.65 (a_max / g) (sigma_v / sigma'_v) r_d, at a depth where the soil above is
/// saturated: sigma_v / sigma'_v = rho_sat / rho' (a free water layer above carries no shear and
/// is left out), with r_d = 1 - 0.00765 z for a prototype depth z <= 9.15 m (Liao and Whitman
/// 1986, J. Geotech. Eng. 112:373) and 1.174 - 0.0267 z to 23 m.
///
/// `peak_acceleration_over_g` is the peak ground acceleration over gravity (-, >= 0; the base's
/// peak is the caller's choice where the column's own amplification is not known),
/// `saturated_density_kg_m3` and `buoyant_density_kg_m3` the soil's (> 0), and
/// `prototype_depth_m` the depth below the ground surface at prototype scale (m, in [0, 23]).
/// The 0.65 turns the peak into the equivalent uniform cyclic stress of about 10-15 cycles of an
/// earthquake record; for uniform sine cycles it is a convention kept so that CSR compares with
/// laboratory curves read in the same way.
pub fn simplified_cyclic_stress_ratio(
    peak_acceleration_over_g: f64,
    saturated_density_kg_m3: f64,
    buoyant_density_kg_m3: f64,
    prototype_depth_m: f64,
) -> Result<f64, SoilError> {
    for (name, v) in [
        ("saturated_density_kg_m3", saturated_density_kg_m3),
        ("buoyant_density_kg_m3", buoyant_density_kg_m3),
    ] {
        if !(v > 0.0 && v.is_finite()) {
            return Err(SoilError::InvalidParameter {
                name,
                value: v,
                reason: "must be finite and > 0",
            });
        }
    }
    if !(peak_acceleration_over_g >= 0.0 && peak_acceleration_over_g.is_finite()) {
        return Err(SoilError::InvalidParameter {
            name: "peak_acceleration_over_g",
            value: peak_acceleration_over_g,
            reason: "must be finite and >= 0",
        });
    }
    if !(0.0..=23.0).contains(&prototype_depth_m) {
        return Err(SoilError::InvalidParameter {
            name: "prototype_depth_m",
            value: prototype_depth_m,
            reason: "must lie in [0, 23] m, the range of Liao and Whitman's r_d",
        });
    }
    let z = prototype_depth_m;
    let r_d = if z <= 9.15 {
        1.0 - 0.00765 * z
    } else {
        1.174 - 0.0267 * z
    };
    Ok(0.65 * peak_acceleration_over_g * saturated_density_kg_m3 / buoyant_density_kg_m3 * r_d)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs() -> ColumnInputs {
        ColumnInputs {
            porosity: 0.4,
            coordination: 6.0,
            d50_m: 1e-3,
            thickness_m: 0.01,
            fluid_column_height_m: 0.012,
            grain_density_kg_m3: 2650.0,
            grain_shear_modulus_pa: 2.9e10,
            grain_poisson_ratio: 0.15,
            gravity_m_s2: 9.81,
            fluid_density_kg_m3: 1000.0,
            fluid_kinematic_viscosity_m2_s: 1e-6,
            fluid_sound_speed_m_s: 1480.0,
            earth_pressure_coefficient: 0.5,
            loading_period_s: 0.5,
        }
    }

    /// The effective-medium moduli grow as p^(1/3): eight times the gravity doubles them.
    #[test]
    fn moduli_scale_with_the_cube_root_of_stress() {
        let a = column_numbers(&inputs()).unwrap();
        let mut i = inputs();
        i.gravity_m_s2 *= 8.0;
        let b = column_numbers(&i).unwrap();
        assert!((b.skeleton_bulk_modulus_pa / a.skeleton_bulk_modulus_pa - 2.0).abs() < 1e-12);
        assert!((b.skeleton_shear_modulus_pa / a.skeleton_shear_modulus_pa - 2.0).abs() < 1e-12);
    }

    /// B = 1 / (1 + n M / K_f), and the fluid at the saturating sound speed gives B = 0.95.
    #[test]
    fn skempton_b_and_the_saturating_sound_speed_agree() {
        let mut i = inputs();
        i.fluid_sound_speed_m_s = 30.0;
        let a = column_numbers(&i).unwrap();
        let b = 1.0 / (1.0 + 1.0 / a.fluid_to_skeleton_stiffness);
        assert!((a.skempton_b - b).abs() < 1e-12);
        assert!(a.skempton_b < 0.95);
        i.fluid_sound_speed_m_s = a.saturating_sound_speed_m_s;
        let s = column_numbers(&i).unwrap();
        assert!((s.skempton_b - SATURATED_B).abs() < 1e-12);
        assert!(a.constrained_modulus_pa < a.rough_constrained_modulus_pa);
    }

    /// Seed and Idriss's example numbers: 0.3 g at 5 m depth in sand of rho_sat / rho' = 2
    /// gives 0.65 x 0.3 x 2 x 0.962 = 0.375; r_d is continuous at 9.15 m within 1 %.
    #[test]
    fn the_simplified_cyclic_stress_ratio_follows_seed_and_idriss() {
        let c = simplified_cyclic_stress_ratio(0.3, 2000.0, 1000.0, 5.0).unwrap();
        assert!((c - 0.65 * 0.3 * 2.0 * (1.0 - 0.00765 * 5.0)).abs() < 1e-12);
        let below = simplified_cyclic_stress_ratio(1.0, 2.0, 1.0, 9.15).unwrap();
        let above = simplified_cyclic_stress_ratio(1.0, 2.0, 1.0, 9.1500001).unwrap();
        assert!((below / above - 1.0).abs() < 0.01);
        assert!(simplified_cyclic_stress_ratio(0.3, 2000.0, 1000.0, 30.0).is_err());
        assert!(simplified_cyclic_stress_ratio(-0.1, 2000.0, 1000.0, 1.0).is_err());
    }

    #[test]
    fn real_water_is_far_stiffer_than_a_shallow_skeleton() {
        let a = column_numbers(&inputs()).unwrap();
        assert!(a.fluid_to_skeleton_stiffness > 100.0);
        let kc = 1e-6 * 0.064 / (180.0 * 0.36);
        assert!((a.permeability_m2 / kc - 1.0).abs() < 1e-12);
        let mut bad = inputs();
        bad.porosity = 1.2;
        assert!(column_numbers(&bad).is_err());
    }
}
