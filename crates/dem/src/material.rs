//! Materials: the bulk properties of grains and walls and the effective moduli of a pair. The
//! contact laws that use them live in [`crate::contact`]; their types are re-exported here
//! under their former paths.

use serde::{Deserialize, Serialize};

pub use crate::contact::{
    hertz_damping_ratio, linear_damping_ratio, linear_from_restitution_duration, ContactLaw,
    DampingModel, LinearParameters, NormalModel, RollingModel, TangentialModel,
};
use crate::DemError;

/// Bulk properties of a grain or wall material.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Solid density (kg/m^3), > 0. Unused for walls.
    pub density_kg_m3: f64,
    /// Young's modulus (Pa), > 0; `f64::INFINITY` makes a rigid body (a rigid plane in the
    /// Chung-Ooi tests). Used by Hertz-Mindlin and the Rayleigh time step.
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio (-), in (-1, 0.5).
    pub poisson_ratio: f64,
}

impl Material {
    /// Shear modulus G = E / (2 (1 + nu)) (Pa).
    pub fn shear_modulus_pa(&self) -> f64 {
        self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// Checks the documented ranges.
    pub fn validate(&self) -> Result<(), DemError> {
        if !(self.density_kg_m3 > 0.0 && self.density_kg_m3.is_finite()) {
            return Err(DemError::InvalidParameter {
                name: "density_kg_m3",
                value: self.density_kg_m3,
                reason: "must be finite and > 0",
            });
        }
        if !(self.youngs_modulus_pa > 0.0) {
            return Err(DemError::InvalidParameter {
                name: "youngs_modulus_pa",
                value: self.youngs_modulus_pa,
                reason: "must be > 0 (infinity = rigid)",
            });
        }
        if !(self.poisson_ratio > -1.0 && self.poisson_ratio < 0.5) {
            return Err(DemError::InvalidParameter {
                name: "poisson_ratio",
                value: self.poisson_ratio,
                reason: "must lie in (-1, 0.5)",
            });
        }
        Ok(())
    }

    /// Rayleigh time T_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766) (s) of a grain of radius
    /// `radius_m` (Li, Xu & Thornton 2005, Powder Technol. 160:219, eq. 2).
    pub fn rayleigh_time_s(&self, radius_m: f64) -> f64 {
        std::f64::consts::PI * radius_m * (self.density_kg_m3 / self.shear_modulus_pa()).sqrt()
            / (0.1631 * self.poisson_ratio + 0.8766)
    }
}

/// Effective Young's modulus E* = [(1 - nu1^2)/E1 + (1 - nu2^2)/E2]^-1 (Pa) (Johnson 1985).
pub fn effective_youngs_modulus_pa(a: &Material, b: &Material) -> f64 {
    1.0 / ((1.0 - a.poisson_ratio * a.poisson_ratio) / a.youngs_modulus_pa
        + (1.0 - b.poisson_ratio * b.poisson_ratio) / b.youngs_modulus_pa)
}

/// Effective shear modulus G* = [(2 - nu1)/G1 + (2 - nu2)/G2]^-1 (Pa) of Mindlin's no-slip
/// tangential stiffness k_t = 8 G* sqrt(R* delta) (Mindlin 1949; Di Renzo & Di Maio 2004).
pub fn effective_shear_modulus_pa(a: &Material, b: &Material) -> f64 {
    1.0 / ((2.0 - a.poisson_ratio) / a.shear_modulus_pa()
        + (2.0 - b.poisson_ratio) / b.shear_modulus_pa())
}
