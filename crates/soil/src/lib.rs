//! Soil scenarios as library functions: deposit preparation, base excitation, base-frame and
//! centrifuge scaling, and the per-layer measurements a geotechnical engineer reads (excess pore
//! pressure, effective stress, r_u, shear stress and strain, settlement, spectral ratio).
//!
//! SI units throughout, with the unit in every name. The crate sits between the simulation
//! driver and the scenario files: `sim <- soil <- io`. The choices and their references are in
//! `docs/soil.md`.

// Negated comparisons are deliberate: `!(x > 0.0)` also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod column;
pub mod deposit;
pub mod deposit_csv;
pub mod effective_medium;
pub mod element_test;
pub mod error;
pub mod excitation;
pub mod gradation;
pub mod layers;
pub mod oedometer;
pub mod poromechanics;
pub mod scaling;
pub mod shaken_model;
pub mod shaking;
pub mod shear_probe;

pub use error::SoilError;

/// Standard gravity g_n (m/s^2), the unit of accelerations given "in g" (CGPM 1901; PEER NGA
/// records in units of g use it).
pub const STANDARD_GRAVITY_M_S2: f64 = 9.80665;
