//! What a deposit is prepared from: the grain material, the base, dry or submerged settling
//! and the whole [`DepositSpec`] with its validation.

use serde::{Deserialize, Serialize};

use super::SettleCriteria;
use crate::gradation::Gradation;
use crate::{SoilError, STANDARD_GRAVITY_M_S2};

/// Elastic constants of a Hertz-Mindlin grain material.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HertzMaterial {
    /// Young's modulus (Pa), > 0.
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio (-), in (-1, 0.5).
    pub poisson_ratio: f64,
}

/// The base of the deposit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Base {
    /// A smooth rigid wall at z = 0 (with the grains' friction).
    Wall,
    /// One layer of fixed grains resting on the wall at z = 0 (centres at z = r), placed by
    /// random sequential addition in the horizontal plane until `attempts` consecutive trials
    /// fail (this approaches the jamming coverage of random disc addition, about 0.547; Feder
    /// 1980, J. Theor. Biol. 87:237). It prevents the slip of the deposit on a smooth base.
    Rough {
        /// Diameter of the base grains (m), > 0; the deposit's D50 is the usual choice.
        diameter_m: f64,
        /// Consecutive failed trials that end the placement (default 2000).
        attempts: usize,
    },
}

/// Dry or submerged settling.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Settling {
    /// Full weight m g.
    Dry,
    /// Buoyant weight only, (rho_s - rho_f) V g, applied as a reduced gravity g (1 - rho_f /
    /// rho_s): the hydrostatic pressure field is not simulated during preparation (no fluid
    /// drag either, so local damping takes its dissipating role).
    Submerged {
        /// Pore-fluid density (kg/m^3), in [0, grain density); water 1000.
        fluid_density_kg_m3: f64,
    },
}

/// Everything needed to prepare a deposit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DepositSpec {
    /// Periodic box length along x (m), > 0.
    pub length_x_m: f64,
    /// Periodic box length along y (m), > 0.
    pub length_y_m: f64,
    /// Grain sizes.
    pub gradation: Gradation,
    /// Number of free grains, >= 1.
    pub grain_count: usize,
    /// Seed of the random generator (sizes and positions).
    pub seed: u64,
    /// Grain density (kg/m^3), > 0. Quartz sand: 2650.
    pub grain_density_kg_m3: f64,
    /// Normal contact stiffness of the linear spring (N/m), > 0; see
    /// [`normal_stiffness_for_overlap`]. Not used when [`Self::hertz`] is set.
    pub normal_stiffness_n_per_m: f64,
    /// Settle with a Hertz-Mindlin law of this grain material (Young's modulus in Pa, Poisson
    /// ratio) instead of the linear spring, e.g. the law a shaking run will use, so that the
    /// deposit's overlaps are already those of that law. Default `None` (linear spring).
    #[serde(default)]
    pub hertz: Option<HertzMaterial>,
    /// Normal restitution coefficient (-), in (0, 1]. 0.5 is a common value for sand.
    pub restitution: f64,
    /// Coulomb friction during deposition (-), >= 0: 0 gives the densest, 0.5 and above the
    /// loosest packings.
    pub deposition_friction: f64,
    /// Cundall local damping during settling (-), in [0, 1); 0.7 (Cundall 1987) for a
    /// quasi-static pluviation.
    pub local_damping: f64,
    /// Gravitational acceleration magnitude (m/s^2), > 0; default standard gravity. For a
    /// centrifuge model, N times it.
    pub gravity_m_s2: f64,
    /// Dry or submerged.
    pub settling: Settling,
    /// The base.
    pub base: Base,
    /// Solid fraction of the random cloud the grains start from (-), in (0, 0.3]. Default 0.2:
    /// random sequential addition of spheres jams near 0.38, and trials grow quickly above 0.3.
    pub generation_solid_fraction: f64,
    /// Time step as a fraction of the critical step (-), in (0, 0.2]. Default 0.15.
    pub time_step_fraction: f64,
    /// Settling criteria.
    pub criteria: SettleCriteria,
    /// Maximum void ratio of the sand (-), for the relative density; `None` if unknown.
    pub max_void_ratio: Option<f64>,
    /// Minimum void ratio of the sand (-), for the relative density; `None` if unknown.
    pub min_void_ratio: Option<f64>,
}

impl DepositSpec {
    /// A spec with the documented defaults: dense deposition (friction 0), submerged in water,
    /// smooth wall base, quartz density, restitution 0.5, local damping 0.7, seed 1.
    pub fn new(
        length_x_m: f64,
        length_y_m: f64,
        gradation: Gradation,
        grain_count: usize,
        normal_stiffness_n_per_m: f64,
    ) -> Self {
        Self {
            length_x_m,
            length_y_m,
            gradation,
            grain_count,
            seed: 1,
            grain_density_kg_m3: 2650.0,
            normal_stiffness_n_per_m,
            hertz: None,
            restitution: 0.5,
            deposition_friction: 0.0,
            local_damping: 0.7,
            gravity_m_s2: STANDARD_GRAVITY_M_S2,
            settling: Settling::Submerged {
                fluid_density_kg_m3: 1000.0,
            },
            base: Base::Wall,
            generation_solid_fraction: 0.2,
            time_step_fraction: 0.15,
            criteria: SettleCriteria::default(),
            max_void_ratio: None,
            min_void_ratio: None,
        }
    }

    pub(super) fn validate(&self) -> Result<(), SoilError> {
        let positive = |name, v: f64| {
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(SoilError::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be finite and > 0",
                })
            }
        };
        positive("length_x_m", self.length_x_m)?;
        positive("length_y_m", self.length_y_m)?;
        positive("grain_density_kg_m3", self.grain_density_kg_m3)?;
        positive("normal_stiffness_n_per_m", self.normal_stiffness_n_per_m)?;
        positive("gravity_m_s2", self.gravity_m_s2)?;
        positive(
            "criteria.kinetic_energy_ratio",
            self.criteria.kinetic_energy_ratio,
        )?;
        positive(
            "criteria.unbalanced_force_ratio",
            self.criteria.unbalanced_force_ratio,
        )?;
        positive("criteria.max_time_s", self.criteria.max_time_s)?;
        positive("criteria.check_interval_s", self.criteria.check_interval_s)?;
        if self.grain_count == 0 {
            return Err(SoilError::InvalidParameter {
                name: "grain_count",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        if !(self.restitution > 0.0 && self.restitution <= 1.0) {
            return Err(SoilError::InvalidParameter {
                name: "restitution",
                value: self.restitution,
                reason: "must lie in (0, 1]",
            });
        }
        if !(self.deposition_friction >= 0.0 && self.deposition_friction.is_finite()) {
            return Err(SoilError::InvalidParameter {
                name: "deposition_friction",
                value: self.deposition_friction,
                reason: "must be finite and >= 0",
            });
        }
        if !(0.0..1.0).contains(&self.local_damping) {
            return Err(SoilError::InvalidParameter {
                name: "local_damping",
                value: self.local_damping,
                reason: "must lie in [0, 1)",
            });
        }
        if !(self.generation_solid_fraction > 0.0 && self.generation_solid_fraction <= 0.3) {
            return Err(SoilError::InvalidParameter {
                name: "generation_solid_fraction",
                value: self.generation_solid_fraction,
                reason: "must lie in (0, 0.3]",
            });
        }
        if !(self.time_step_fraction > 0.0 && self.time_step_fraction <= 0.2) {
            return Err(SoilError::InvalidParameter {
                name: "time_step_fraction",
                value: self.time_step_fraction,
                reason: "must lie in (0, 0.2]",
            });
        }
        if let Settling::Submerged {
            fluid_density_kg_m3,
        } = self.settling
        {
            if !(fluid_density_kg_m3 >= 0.0 && fluid_density_kg_m3 < self.grain_density_kg_m3) {
                return Err(SoilError::InvalidParameter {
                    name: "fluid_density_kg_m3",
                    value: fluid_density_kg_m3,
                    reason: "must lie in [0, grain_density_kg_m3): the grains must sink",
                });
            }
        }
        if let Base::Rough {
            diameter_m,
            attempts,
        } = self.base
        {
            positive("base.diameter_m", diameter_m)?;
            if attempts == 0 {
                return Err(SoilError::InvalidParameter {
                    name: "base.attempts",
                    value: 0.0,
                    reason: "must be >= 1",
                });
            }
        }
        void_ratio_limits(self.max_void_ratio, self.min_void_ratio)?;
        Ok(())
    }

    /// Effective gravity of the settling run (m/s^2): full, or reduced by buoyancy.
    pub fn settling_gravity_m_s2(&self) -> f64 {
        match self.settling {
            Settling::Dry => self.gravity_m_s2,
            Settling::Submerged {
                fluid_density_kg_m3,
            } => self.gravity_m_s2 * (1.0 - fluid_density_kg_m3 / self.grain_density_kg_m3),
        }
    }
}

pub(super) fn void_ratio_limits(
    e_max: Option<f64>,
    e_min: Option<f64>,
) -> Result<Option<(f64, f64)>, SoilError> {
    match (e_max, e_min) {
        (Some(hi), Some(lo)) => {
            if !(lo > 0.0 && hi > lo && hi.is_finite()) {
                return Err(SoilError::InvalidRequest(format!(
                    "void ratio limits need 0 < min_void_ratio < max_void_ratio, got {lo} and {hi}"
                )));
            }
            Ok(Some((hi, lo)))
        }
        (None, None) => Ok(None),
        _ => Err(SoilError::InvalidRequest(
            "give both max_void_ratio and min_void_ratio, or neither".into(),
        )),
    }
}

/// A normal stiffness (N/m) that keeps the contact overlap near `overlap_ratio` of a diameter
/// under the vertical stress `stress_pa`, estimating the force per contact as stress_pa d^2
/// (the mean contact force in a random packing is of that order: sigma d^2 pi / ((1 - n) Z)
/// with n ~ 0.4, Z ~ 5 gives ~ 1.05 sigma d^2; Rothenburg & Bathurst 1989): k = stress_pa d /
/// overlap_ratio. `overlap_ratio` of 1e-3 to 1e-2 is the usual range (scaling.md: about 1 % or
/// less).
pub fn normal_stiffness_for_overlap(
    diameter_m: f64,
    stress_pa: f64,
    overlap_ratio: f64,
) -> Result<f64, SoilError> {
    for (name, v) in [
        ("diameter_m", diameter_m),
        ("stress_pa", stress_pa),
        ("overlap_ratio", overlap_ratio),
    ] {
        if !(v > 0.0 && v.is_finite()) {
            return Err(SoilError::InvalidParameter {
                name,
                value: v,
                reason: "must be finite and > 0",
            });
        }
    }
    Ok(stress_pa * diameter_m / overlap_ratio)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deposit::{prepare, test_spec as spec};

    #[test]
    fn bad_specs_are_refused() {
        let mut s = spec(0.0, 10, 1);
        s.restitution = 0.0;
        assert!(prepare(&s).is_err());
        let mut s = spec(0.0, 10, 1);
        s.settling = Settling::Submerged {
            fluid_density_kg_m3: 3000.0,
        };
        assert!(prepare(&s).is_err());
        let mut s = spec(0.0, 10, 1);
        s.max_void_ratio = Some(0.5);
        s.min_void_ratio = Some(0.9);
        assert!(prepare(&s).is_err());
        let mut s = spec(0.0, 10, 1);
        s.grain_count = 0;
        assert!(prepare(&s).is_err());
        assert!(normal_stiffness_for_overlap(1e-3, -1.0, 1e-3).is_err());
    }
}
