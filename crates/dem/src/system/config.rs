//! Settings of a DEM run and the contact law of each pair of materials.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::contact::{ContactLaw, PairLaw};
use crate::material::Material;
use crate::DemError;

/// Global settings of a DEM run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DemConfig {
    /// Periodic box length along x (m), > 0.
    pub length_x_m: f64,
    /// Periodic box length along y (m), > 0.
    pub length_y_m: f64,
    /// Periodic box length along z (m), > 0, or `None` (default) for an open z (bounded by
    /// walls or gravity). A periodic z needs at least three neighbour cells along it,
    /// `length_z_m >= 3 (2 r_max + skin)`.
    #[serde(default)]
    pub length_z_m: Option<f64>,
    /// Gravitational acceleration (m/s^2), e.g. (0, 0, -9.81).
    pub gravity_m_s2: DVec3,
    /// Time step (s), > 0 and at most `time_step_safety` times the critical step.
    pub time_step_s: f64,
    /// Largest accepted fraction of the critical time step (-), in (0, 1]. Default 0.2: the
    /// critical step is the stability limit 2 sqrt(m*/k) of velocity Verlet for the stiffest
    /// linear contact of the two lightest grains, or the Rayleigh time for Hertz; grains with
    /// several contacts see a stiffer effective spring, and 0.2 of the Rayleigh time is the usual
    /// Hertz-Mindlin practice (EDEM, Yade use 0.2-0.3).
    pub time_step_safety: f64,
    /// Verlet skin (m), > 0: pairs closer than r_i + r_j + skin are listed and the list is
    /// rebuilt once some grain has moved more than skin / 2. A tenth of the mean radius or more
    /// is typical.
    pub skin_m: f64,
    /// Cundall local non-viscous damping coefficient alpha (-), in [0, 1): each force component
    /// is reduced by alpha |F| in the direction of the velocity (Cundall 1987). Default 0 (off);
    /// 0.7 is Cundall's value for quasi-static preparation. It is not physical: switch it off
    /// for dynamics.
    pub local_damping: f64,
}

impl DemConfig {
    /// A config with the documented defaults for the given box, gravity and step.
    pub fn new(length_x_m: f64, length_y_m: f64, time_step_s: f64, skin_m: f64) -> Self {
        Self {
            length_x_m,
            length_y_m,
            length_z_m: None,
            gravity_m_s2: DVec3::new(0.0, 0.0, -9.81),
            time_step_s,
            time_step_safety: 0.2,
            skin_m,
            local_damping: 0.0,
        }
    }

    /// Checks the documented ranges of the box, the step settings, the damping and gravity.
    pub(crate) fn validate(&self) -> Result<(), DemError> {
        for (name, v) in [
            ("length_x_m", self.length_x_m),
            ("length_y_m", self.length_y_m),
            ("time_step_s", self.time_step_s),
            ("skin_m", self.skin_m),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(DemError::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be finite and > 0",
                });
            }
        }
        if let Some(lz) = self.length_z_m {
            if !(lz > 0.0 && lz.is_finite()) {
                return Err(DemError::InvalidParameter {
                    name: "length_z_m",
                    value: lz,
                    reason: "must be finite and > 0",
                });
            }
        }
        if !(self.time_step_safety > 0.0 && self.time_step_safety <= 1.0) {
            return Err(DemError::InvalidParameter {
                name: "time_step_safety",
                value: self.time_step_safety,
                reason: "must lie in (0, 1]",
            });
        }
        if !(self.local_damping >= 0.0 && self.local_damping < 1.0) {
            return Err(DemError::InvalidParameter {
                name: "local_damping",
                value: self.local_damping,
                reason: "must lie in [0, 1)",
            });
        }
        if !self.gravity_m_s2.is_finite() {
            return Err(DemError::NonFinite {
                name: "gravity_m_s2",
                index: 0,
            });
        }
        Ok(())
    }
}

/// A contact law for one pair of material ids (order irrelevant).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairContactLaw {
    /// First material id.
    pub material_a: u16,
    /// Second material id.
    pub material_b: u16,
    /// The law.
    pub law: ContactLaw,
}

/// The law of every ordered pair of material ids, `table[a * n_mat + b]`, `None` where `laws`
/// gives none; checks each law and its material ids.
pub(super) fn resolve_laws(
    materials: &[Material],
    laws: &[PairContactLaw],
) -> Result<Vec<Option<PairLaw>>, DemError> {
    let n_mat = materials.len();
    let mut table: Vec<Option<PairLaw>> = vec![None; n_mat * n_mat];
    for pl in laws {
        pl.law.validate()?;
        let (a, b) = (pl.material_a as usize, pl.material_b as usize);
        for m in [a, b] {
            if m >= n_mat {
                return Err(DemError::UnknownMaterial {
                    material: m,
                    count: n_mat,
                });
            }
        }
        let r = PairLaw::resolve(&pl.law, &materials[a], &materials[b]);
        table[a * n_mat + b] = Some(r);
        table[b * n_mat + a] = Some(r);
    }
    Ok(table)
}
