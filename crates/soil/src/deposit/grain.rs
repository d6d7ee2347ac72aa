//! The grain records of a deposit and the deposit itself: grains in a laterally periodic box.

use glam::DVec3;
use quicksand_dem::{Motion, ParticleSpec, System};
use serde::{Deserialize, Serialize};

use crate::SoilError;

/// One grain of a prepared deposit, the row of a deposit CSV file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DepositGrain {
    /// Centre (m); x in [0, L_x), y in [0, L_y), z above the base.
    pub position_m: DVec3,
    /// Radius (m), > 0.
    pub radius_m: f64,
    /// Grain density (kg/m^3); `None` uses the scenario's material density.
    pub density_kg_m3: Option<f64>,
    /// A glued grain of the rough base (does not move).
    pub fixed: bool,
    /// Velocity (m/s).
    pub velocity_m_s: DVec3,
    /// Angular velocity (rad/s).
    pub angular_velocity_rad_s: DVec3,
}

impl DepositGrain {
    /// A free grain at rest without its own density.
    pub fn at_rest(position_m: DVec3, radius_m: f64) -> Self {
        Self {
            position_m,
            radius_m,
            density_kg_m3: None,
            fixed: false,
            velocity_m_s: DVec3::ZERO,
            angular_velocity_rad_s: DVec3::ZERO,
        }
    }

    /// The grain solver's input form, with material id `material`.
    pub fn to_spec(&self, material: u16) -> ParticleSpec {
        let mut s = ParticleSpec::at_rest(self.radius_m, material, self.position_m);
        if self.fixed {
            s.motion = Motion::Fixed;
        } else {
            s.velocity_m_s = self.velocity_m_s;
            s.angular_velocity_rad_s = self.angular_velocity_rad_s;
        }
        s
    }
}

/// A prepared deposit: grains and box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Deposit {
    /// Periodic box length along x (m).
    pub length_x_m: f64,
    /// Periodic box length along y (m).
    pub length_y_m: f64,
    /// Top of the base (m), see [`DepositStats::base_level_m`](super::DepositStats::base_level_m).
    pub base_level_m: f64,
    /// The grains, base grains first.
    pub grains: Vec<DepositGrain>,
}

impl Deposit {
    /// Removes the free grains whose centre lies above `height_m` (levelling the surface by
    /// centres keeps the mean grain top about one radius above the cut); returns how many.
    pub fn level(&mut self, height_m: f64) -> Result<usize, SoilError> {
        if !height_m.is_finite() {
            return Err(SoilError::InvalidParameter {
                name: "height_m",
                value: height_m,
                reason: "must be finite",
            });
        }
        let before = self.grains.len();
        self.grains
            .retain(|g| g.fixed || g.position_m.z <= height_m);
        Ok(before - self.grains.len())
    }

    /// The grains in the grain solver's input form, all with material id `material`.
    pub fn particle_specs(&self, material: u16) -> Vec<ParticleSpec> {
        self.grains.iter().map(|g| g.to_spec(material)).collect()
    }

    /// Replaces the grain states with those of a grain system built from this deposit's
    /// [`Deposit::particle_specs`] (matched by stable id).
    pub fn update_from_system(&mut self, sys: &System) -> Result<(), SoilError> {
        let p = sys.particles();
        if p.len() != self.grains.len() {
            return Err(SoilError::InvalidRequest(format!(
                "system has {} grains, deposit {}",
                p.len(),
                self.grains.len()
            )));
        }
        let bx = sys.periodic_box();
        for i in 0..p.len() {
            let g = &mut self.grains[p.id[i] as usize];
            g.position_m = bx.wrap(p.position_m[i]);
            g.velocity_m_s = p.velocity_m_s[i];
            g.angular_velocity_rad_s = p.angular_velocity_rad_s[i];
        }
        Ok(())
    }
}
