//! The specimen of a DEM simple shear test: a laterally periodic cell of grains between a rough
//! base and a rough top platen, consolidated one-dimensionally to a target vertical stress.
//!
//! **Rough platens as glued grain layers.** The DEM walls are smooth planes with the grains'
//! Coulomb friction: a shear stress reaches the specimen through them only by sliding
//! resistance, capped at mu sigma'_v, and the strain localises at the wall. A laboratory
//! simple shear device has porous stones with ridges or pins so that the specimen, not its
//! contact with the platen, is sheared. The DEM equivalent used here is the usual one (e.g.
//! Thornton & Zhang 2006, Geotechnique 56:443, for periodic shear cells with boundary layers):
//! after consolidation the grains whose centre lies within `platen_layer_d50` median
//! diameters of the top (bottom) of the specimen are taken out of the free grains and move
//! rigidly with the platen (the base): they become prescribed (fixed) grains, with their
//! contact histories kept, so that the stress state of the consolidated specimen is carried
//! over unchanged. Their surface is as rough as the packing itself.
//!
//! **Gravity off.** An element test wants a uniform stress over the specimen. The grains'
//! weight would add sigma_v = rho' g H over the height (10 grain layers of 1 mm quartz, buoyant,
//! at 50 g: about 0.8 kPa against a sigma'_v0 of a few kPa), so the cell is consolidated and
//! sheared without gravity: the platen's stress alone loads the specimen.
//!
//! **Consolidation.** A smooth wall of the grains' material is placed on the highest grain
//! (as in [`crate::oedometer`]) and driven by a velocity servo on its measured stress
//! sigma: its speed is `consolidation_strain_rate_per_s` times the specimen height times
//! (sigma'_v0 - sigma) / sigma'_v0, clipped to +-1 in that ratio, recomputed every
//! [`SERVO_UPDATES_PER_CHECK`]-th of a check interval. The servo stops when the stress is
//! within `stress_tolerance` of the target and the unbalanced-force ratio is below
//! `unbalanced_force_ratio` at one check; the layers are then glued and the wall moved one
//! diameter up, out of reach. Lateral strain is zero by periodicity (a K0 consolidation).

use glam::DVec3;
use quicksand_dem::measure::{porosity, Slab};
use quicksand_dem::{ContactLaw, DemConfig, Material, Motion, System, Wall, WallMotion};
use serde::{Deserialize, Serialize};

use crate::deposit::{settle_ratios, Deposit};
use crate::error::{check_ranges, RangeCheck};
use crate::oedometer::free_grains_top;
use crate::SoilError;

/// Servo updates of the consolidation per check interval.
pub const SERVO_UPDATES_PER_CHECK: usize = 20;

/// How the specimen is consolidated and its platens made.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CellSpec {
    /// Target vertical effective stress sigma'_v0 (Pa), > 0.
    pub sigma_v0_pa: f64,
    /// Relative tolerance on the consolidation stress (-), in (0, 0.2]. Default 0.01.
    pub stress_tolerance: f64,
    /// Vertical strain rate of the servo at a stress error equal to the target (1/s), > 0.
    /// The closed loop's time constant is sigma'_v0 / (rate M), M the constrained modulus;
    /// keep it well above the specimen's wave transit time (a few ms on the default sand).
    pub consolidation_strain_rate_per_s: f64,
    /// Thickness of each glued boundary layer in median diameters (-), in [0.5, 3]. Default 1:
    /// one layer of grains, the largest grains (radius below d50) included whenever they
    /// touch the consolidation wall.
    pub platen_layer_d50: f64,
    /// Unbalanced-force ratio of the consolidated state (-), in (0, 1). Default 0.01, the
    /// customary quasi-static threshold ([`crate::deposit::SettleCriteria`]).
    pub unbalanced_force_ratio: f64,
    /// Cundall local damping during consolidation (-), in [0, 1). Default 0.7 (Cundall 1987),
    /// the quasi-static preparation value.
    pub local_damping: f64,
    /// Check interval of the consolidation (s), > 0.
    pub check_interval_s: f64,
    /// Give up consolidating after this much simulated time (s), > 0.
    pub max_time_s: f64,
}

impl CellSpec {
    /// The documented defaults for a target stress `sigma_v0_pa`, a servo rate and check
    /// interval.
    pub fn new(
        sigma_v0_pa: f64,
        consolidation_strain_rate_per_s: f64,
        check_interval_s: f64,
    ) -> Self {
        Self {
            sigma_v0_pa,
            stress_tolerance: 0.01,
            consolidation_strain_rate_per_s,
            platen_layer_d50: 1.0,
            unbalanced_force_ratio: 0.01,
            local_damping: 0.7,
            check_interval_s,
            max_time_s: 2.0,
        }
    }

    pub(crate) fn validate(&self) -> Result<(), SoilError> {
        let positive = |v: f64| v > 0.0 && v.is_finite();
        let checks: [RangeCheck; 7] = [
            (
                "sigma_v0_pa",
                self.sigma_v0_pa,
                positive(self.sigma_v0_pa),
                "must be finite and > 0",
            ),
            (
                "stress_tolerance",
                self.stress_tolerance,
                self.stress_tolerance > 0.0 && self.stress_tolerance <= 0.2,
                "must lie in (0, 0.2]",
            ),
            (
                "consolidation_strain_rate_per_s",
                self.consolidation_strain_rate_per_s,
                positive(self.consolidation_strain_rate_per_s),
                "must be finite and > 0",
            ),
            (
                "platen_layer_d50",
                self.platen_layer_d50,
                (0.5..=3.0).contains(&self.platen_layer_d50),
                "must lie in [0.5, 3]",
            ),
            (
                "unbalanced_force_ratio",
                self.unbalanced_force_ratio,
                self.unbalanced_force_ratio > 0.0 && self.unbalanced_force_ratio < 1.0,
                "must lie in (0, 1)",
            ),
            (
                "check_interval_s",
                self.check_interval_s,
                positive(self.check_interval_s),
                "must be finite and > 0",
            ),
            (
                "max_time_s",
                self.max_time_s,
                positive(self.max_time_s),
                "must be finite and > 0",
            ),
        ];
        check_ranges(&checks)?;
        if !(0.0..1.0).contains(&self.local_damping) {
            return Err(SoilError::InvalidParameter {
                name: "local_damping",
                value: self.local_damping,
                reason: "must lie in [0, 1)",
            });
        }
        Ok(())
    }
}

/// The grain system of an element test built from a prepared deposit: its grains (fixed base
/// grains stay fixed) with `material` and `law` (the test's friction, not the deposition's),
/// the base wall at z = 0 as in the deposition, gravity off, no local damping, and a time
/// step of `time_step_fraction` (in (0, 0.2]) of the critical step.
pub fn element_system(
    deposit: &Deposit,
    material: Material,
    law: ContactLaw,
    time_step_fraction: f64,
) -> Result<System, SoilError> {
    if !(time_step_fraction > 0.0 && time_step_fraction <= 0.2) {
        return Err(SoilError::InvalidParameter {
            name: "time_step_fraction",
            value: time_step_fraction,
            reason: "must lie in (0, 0.2]",
        });
    }
    let d_min = deposit
        .grains
        .iter()
        .map(|g| 2.0 * g.radius_m)
        .fold(f64::INFINITY, f64::min);
    if !d_min.is_finite() {
        return Err(SoilError::InvalidRequest(
            "an element test needs grains".into(),
        ));
    }
    let mut cfg = DemConfig::new(deposit.length_x_m, deposit.length_y_m, 1e-12, 0.1 * d_min);
    cfg.gravity_m_s2 = DVec3::ZERO;
    let mut sys = System::single_material(
        cfg,
        material,
        law,
        &deposit.particle_specs(0),
        vec![Wall::fixed(DVec3::ZERO, DVec3::Z, 0)],
    )?;
    let (critical, _) = sys.critical_time_step();
    sys.set_time_step(time_step_fraction * critical)?;
    Ok(sys)
}

/// Forces the free grains exert on the platen and on the base (N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BoundaryForces {
    /// On the platen's grains.
    pub platen_n: DVec3,
    /// On the base grains (glued and originally fixed).
    pub base_n: DVec3,
}

/// A deposit consolidated one-dimensionally under a smooth platen: a DEM wall of the grains'
/// material on top of the grains, held by its servo at the target stress when it stopped. The
/// wall is a DEM wall only; a lattice built around the grains does not see it, so as the top of
/// a saturated specimen it is a permeable (porous-stone) platen.
#[derive(Debug, Clone)]
pub struct Consolidated {
    /// The grains and walls, gravity off, with the consolidation's local damping.
    pub sys: System,
    /// Index of the platen wall in `sys`.
    pub wall: usize,
    /// Height of the platen's face (m).
    pub platen_z_m: f64,
    /// The platen's displacement from where it was placed (m, upward positive): its
    /// `WallMotion::Table` displacement, from which a later motion must continue.
    pub displacement_m: f64,
    /// Base level of the specimen (m).
    pub base_level_m: f64,
    /// Median grain diameter the consolidation was given (m).
    pub d50_m: f64,
    /// Plan area of the cell (m^2).
    pub area_m2: f64,
    /// Simulated consolidation time (s).
    pub consolidation_time_s: f64,
}

impl Consolidated {
    /// Consolidates the grains of `sys` (laterally periodic on a base at `base_level_m`; gravity
    /// is switched off here) to `spec.sigma_v0_pa` under a smooth platen placed on the highest
    /// free grain, by the velocity servo of the module's documentation. `spec`'s platen layer
    /// thickness sets only the check that the specimen is at least four such layers high.
    pub fn under_platen(
        sys: System,
        base_level_m: f64,
        d50_m: f64,
        spec: &CellSpec,
    ) -> Result<Self, SoilError> {
        spec.validate()?;
        if !(d50_m > 0.0 && d50_m.is_finite()) {
            return Err(SoilError::InvalidParameter {
                name: "d50_m",
                value: d50_m,
                reason: "must be finite and > 0",
            });
        }
        let mut sys = sys;
        sys.set_gravity_m_s2(DVec3::ZERO)?;
        sys.set_local_damping(spec.local_damping)?;
        let Some((material, top)) = free_grains_top(&sys) else {
            return Err(SoilError::InvalidRequest(
                "a shear cell needs free grains".into(),
            ));
        };
        if !(top > base_level_m + 4.0 * spec.platen_layer_d50 * d50_m) {
            return Err(SoilError::InvalidRequest(format!(
                "the specimen's top {top} m is less than four boundary layers above its base \
                 {base_level_m} m: too few grains for a shear cell"
            )));
        }
        let area = sys.config().length_x_m * sys.config().length_y_m;
        let wall = sys.add_wall(Wall::fixed(
            DVec3::new(0.0, 0.0, top),
            DVec3::NEG_Z,
            material,
        ))?;
        let target = spec.sigma_v0_pa;
        let dt = sys.config().time_step_s;
        let check_steps = ((spec.check_interval_s / dt).round() as usize).max(1);
        let servo_steps = (check_steps / SERVO_UPDATES_PER_CHECK).max(1);
        let t0 = sys.time_s();
        let mut u = 0.0;
        loop {
            let mut done = 0;
            while done < check_steps {
                sys.ensure_forces();
                let stress = sys.wall_forces_n()[wall].z / area;
                let height = top + u - base_level_m;
                let error = ((target - stress) / target).clamp(-1.0, 1.0);
                let v = -spec.consolidation_strain_rate_per_s * height * error;
                let n = servo_steps.min(check_steps - done);
                let t = sys.time_s();
                let duration = n as f64 * dt;
                sys.set_wall_motion(
                    wall,
                    WallMotion::Table {
                        times_s: vec![t, t + duration],
                        displacements_m: vec![
                            DVec3::new(0.0, 0.0, u),
                            DVec3::new(0.0, 0.0, u + v * duration),
                        ],
                    },
                )?;
                sys.run(n);
                u += v * duration;
                done += n;
            }
            sys.ensure_forces();
            let stress = sys.wall_forces_n()[wall].z / area;
            let (_, unbalanced) = settle_ratios(&sys, d50_m);
            let error = (stress - target).abs() / target;
            let elapsed = sys.time_s() - t0;
            if error <= spec.stress_tolerance && unbalanced <= spec.unbalanced_force_ratio {
                break;
            }
            if elapsed >= spec.max_time_s || !stress.is_finite() {
                return Err(SoilError::NotConsolidated {
                    time_s: elapsed,
                    stress_pa: stress,
                    target_pa: target,
                    unbalanced_ratio: unbalanced,
                    unbalanced_threshold: spec.unbalanced_force_ratio,
                });
            }
        }
        Ok(Self {
            platen_z_m: top + u,
            displacement_m: u,
            consolidation_time_s: sys.time_s() - t0,
            sys,
            wall,
            base_level_m,
            d50_m,
            area_m2: area,
        })
    }

    /// Vertical stress on the platen at the last force evaluation (Pa, compression positive).
    pub fn platen_stress_pa(&self) -> f64 {
        self.sys.wall_forces_n()[self.wall].z / self.area_m2
    }
}

/// A consolidated specimen with glued platen and base layers, ready to be sheared.
#[derive(Debug, Clone)]
pub struct ShearCell {
    pub(crate) sys: System,
    /// Mean centre height of the platen's grains (m).
    pub(crate) platen_z_m: f64,
    /// Mean centre height of the glued base grains (m).
    pub(crate) base_z_m: f64,
    pub(crate) area_m2: f64,
    /// Porosity between the glued layers after consolidation (-).
    pub porosity: f64,
    /// Vertical stress on the platen when the layers were glued (Pa).
    pub consolidated_stress_pa: f64,
    /// Free grains (the specimen proper).
    pub free_grains: usize,
    /// Grains glued to the platen.
    pub platen_grains: usize,
    /// Simulated consolidation time (s).
    pub consolidation_time_s: f64,
}

impl ShearCell {
    /// Consolidates the grains of `sys` (an [`element_system`], or any laterally periodic
    /// system on a base at `base_level_m`, whose gravity is switched off here) to
    /// `spec.sigma_v0_pa` and glues the platen and base layers; `d50_m` sets the layers'
    /// thickness.
    pub fn consolidate(
        sys: System,
        base_level_m: f64,
        d50_m: f64,
        spec: &CellSpec,
    ) -> Result<Self, SoilError> {
        let consolidated = Consolidated::under_platen(sys, base_level_m, d50_m, spec)?;
        let consolidation_time_s = consolidated.consolidation_time_s;
        let Consolidated {
            mut sys,
            wall,
            platen_z_m: wall_z,
            displacement_m: u,
            area_m2: area,
            ..
        } = consolidated;
        let dt = sys.config().time_step_s;
        let t = sys.time_s();
        sys.set_wall_motion(
            wall,
            WallMotion::Table {
                times_s: vec![t, t + dt],
                displacements_m: vec![DVec3::new(0.0, 0.0, u), DVec3::new(0.0, 0.0, u + d50_m)],
            },
        )?;
        let layer = spec.platen_layer_d50 * d50_m;
        let mut snap = sys.snapshot();
        let q = &mut snap.particles;
        let (mut zp, mut np, mut zb, mut nb, mut nf) = (0.0, 0usize, 0.0, 0usize, 0usize);
        for i in 0..q.len() {
            if !matches!(q.motion[i], Motion::Free) {
                continue;
            }
            let z = q.position_m[i].z;
            let motion = if z > wall_z - layer {
                zp += z;
                np += 1;
                Motion::Prescribed {
                    velocity_m_s: DVec3::ZERO,
                    angular_velocity_rad_s: DVec3::ZERO,
                }
            } else if z < base_level_m + layer {
                zb += z;
                nb += 1;
                Motion::Fixed
            } else {
                nf += 1;
                continue;
            };
            q.motion[i] = motion;
            q.velocity_m_s[i] = DVec3::ZERO;
            q.angular_velocity_rad_s[i] = DVec3::ZERO;
            q.inv_mass_per_kg[i] = 0.0;
            q.inv_inertia[i] = 0.0;
        }
        if np == 0 || nb == 0 || nf < 3 {
            return Err(SoilError::InvalidRequest(format!(
                "the shear cell's layers hold {np} platen, {nb} base and {nf} free grains; \
                 need at least one, one and three"
            )));
        }
        snap.forces_valid = false;
        sys.restore(&snap)?;
        sys.invalidate();
        let (platen_z_m, base_z_m) = (zp / np as f64, zb / nb as f64);
        let mut cell = Self {
            sys,
            platen_z_m,
            base_z_m,
            area_m2: area,
            porosity: 0.0,
            consolidated_stress_pa: 0.0,
            free_grains: nf,
            platen_grains: np,
            consolidation_time_s,
        };
        cell.porosity = porosity(&cell.sys, &cell.specimen_slab()?);
        cell.consolidated_stress_pa = cell.boundary_forces().platen_n.z / area;
        Ok(cell)
    }

    /// The grain system.
    pub fn system(&self) -> &System {
        &self.sys
    }

    /// Specimen height H (m): the platen grains' mean centre height minus the glued base
    /// grains', the height over which the platen's displacement shears the specimen.
    pub fn height_m(&self) -> f64 {
        self.platen_z_m - self.base_z_m
    }

    /// Plan area of the cell (m^2).
    pub fn area_m2(&self) -> f64 {
        self.area_m2
    }

    /// The slab between the glued layers' mean centre heights.
    pub(crate) fn specimen_slab(&self) -> Result<Slab, SoilError> {
        Ok(Slab::new(self.base_z_m, self.platen_z_m)?)
    }

    /// Forces of the current state on the platen and the base, from the stored contact forces
    /// (pairs are listed only where a grain is free, so these are the free grains' forces).
    pub(crate) fn boundary_forces(&mut self) -> BoundaryForces {
        boundary_forces(&mut self.sys)
    }

    /// Sets the platen's horizontal velocity (m/s) along x.
    pub(crate) fn set_platen_velocity(&mut self, vx_m_s: f64) {
        set_platen_velocity(&mut self.sys, DVec3::new(vx_m_s, 0.0, 0.0));
    }
}

/// [`ShearCell::boundary_forces`] of the grains `sys` (a cell's, or those a coupled model
/// holds): the contact forces on the prescribed (platen) and fixed (base) grains, without the
/// fluid's loads.
pub(crate) fn boundary_forces(sys: &mut System) -> BoundaryForces {
    sys.ensure_forces();
    let p = sys.particles();
    let mut out = BoundaryForces {
        platen_n: DVec3::ZERO,
        base_n: DVec3::ZERO,
    };
    for i in 0..p.len() {
        match p.motion[i] {
            Motion::Prescribed { .. } => out.platen_n += p.force_n[i],
            Motion::Fixed => out.base_n += p.force_n[i],
            Motion::Free => {}
        }
    }
    out
}

/// Sets the velocity (m/s) of the platen's (prescribed) grains of `sys`.
pub(crate) fn set_platen_velocity(sys: &mut System, v: DVec3) {
    let p = sys.particles_mut();
    for i in 0..p.len() {
        if let Motion::Prescribed { velocity_m_s, .. } = &mut p.motion[i] {
            *velocity_m_s = v;
            p.velocity_m_s[i] = v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deposit::{prepare, test_spec};

    /// A small deposit consolidates to its target, and gluing the layers keeps the stress.
    #[test]
    fn a_deposit_consolidates_to_the_target_and_keeps_it_when_glued() {
        let prep = prepare(&test_spec(0.3, 300, 2)).unwrap();
        let st = prep.stats;
        let spec = CellSpec::new(200.0, 2.0, 0.002);
        let cell = ShearCell::consolidate(prep.system, st.base_level_m, st.d50_m, &spec).unwrap();
        let s = cell.consolidated_stress_pa;
        assert!((s / 200.0 - 1.0).abs() < 0.03, "{s}");
        assert!(cell.platen_grains > 0 && cell.free_grains > 150);
        assert!((0.3..0.5).contains(&cell.porosity), "{}", cell.porosity);
        let mut c = cell.clone();
        let f = c.boundary_forces();
        // Static: the base carries what the platen does.
        assert!(
            (f.base_n.z + f.platen_n.z).abs() < 0.05 * f.platen_n.z,
            "{f:?}"
        );
    }

    #[test]
    fn bad_specs_give_typed_errors() {
        let mut s = CellSpec::new(200.0, 2.0, 0.002);
        s.platen_layer_d50 = 5.0;
        assert!(matches!(
            s.validate(),
            Err(SoilError::InvalidParameter {
                name: "platen_layer_d50",
                ..
            })
        ));
        let s = CellSpec::new(-1.0, 2.0, 0.002);
        assert!(matches!(
            s.validate(),
            Err(SoilError::InvalidParameter {
                name: "sigma_v0_pa",
                ..
            })
        ));
    }
}
