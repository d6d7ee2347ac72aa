//! Re-seating: settling a deposit rebuilt from its grain records again, under its buoyant
//! weight, before the pore fluid is added.

use glam::DVec3;
use quicksand_dem::{Motion, System};

use super::{settle, SettleCriteria, SettleReport};
use crate::SoilError;

/// Criteria of [`reseat`]: kinetic energy ratio 1e-6 (as [`SettleCriteria::default`]),
/// unbalanced-force ratio 1e-3 (ten times stricter than the default: the compaction left at
/// 1e-2 becomes a start-up excess pore pressure of some percent of sigma'_v0 once the pore
/// fluid is undrained), tested every 1 ms, at most 1 s.
pub const RESEAT_CRITERIA: SettleCriteria = SettleCriteria {
    kinetic_energy_ratio: 1e-6,
    unbalanced_force_ratio: 1e-3,
    max_time_s: 1.0,
    check_interval_s: 1e-3,
};

/// Cundall local damping of [`reseat`] (-): 0.7, as in the deposition (Cundall 1987).
pub const RESEAT_LOCAL_DAMPING: f64 = 0.7;

/// Re-seats the contacts of a deposit in a grain system built from its grain records, before
/// the pore fluid is added.
///
/// A deposit file holds the grains' positions only: the tangential springs of the settled
/// packing (the Cundall-Strack history) are lost, and a loose frictional packing without them is
/// out of equilibrium. The 1,000-grain deposit of `scenarios/strong.toml` has an
/// unbalanced-force ratio of 2e-4 when settled and 0.67 rebuilt from its records; left to
/// itself it compacts by about 0.5 % of a grain diameter. Coupled at once, that compaction
/// meets an undrained pore fluid and starts the run with an excess pore pressure of 8-23 % of
/// sigma'_v0, which then dissipates during the shaking. Instead, the grains settle here without
/// fluid under their buoyant weight (an upward external force rho_f V |g| on every free grain,
/// the system's gravity being the full one) with Cundall local damping `local_damping` until
/// `criteria` hold (see [`RESEAT_CRITERIA`]); the external loads, velocities, the damping and
/// the clock are then reset (velocities to zero, damping to its previous value, time to 0).
/// `d50_m` scales the kinetic energy ratio. Returns how the settling ended.
pub fn reseat(
    sys: &mut System,
    fluid_density_kg_m3: f64,
    local_damping: f64,
    criteria: &SettleCriteria,
    d50_m: f64,
) -> Result<SettleReport, SoilError> {
    if !(fluid_density_kg_m3 >= 0.0 && fluid_density_kg_m3.is_finite()) {
        return Err(SoilError::InvalidParameter {
            name: "fluid_density_kg_m3",
            value: fluid_density_kg_m3,
            reason: "must be finite and >= 0",
        });
    }
    let damping = sys.config().local_damping;
    sys.set_local_damping(local_damping)?;
    set_buoyancy(sys, fluid_density_kg_m3);
    let report = settle(sys, criteria, d50_m);
    let p = sys.particles_mut();
    for i in 0..p.len() {
        p.external_force_n[i] = DVec3::ZERO;
        if matches!(p.motion[i], Motion::Free) {
            p.velocity_m_s[i] = DVec3::ZERO;
            p.angular_velocity_rad_s[i] = DVec3::ZERO;
        }
    }
    sys.set_local_damping(damping)?;
    sys.reset_clock();
    report
}

/// Sets each free grain's external force to its buoyancy -rho_f V g (the system's gravity g)
/// and every other grain's to zero.
fn set_buoyancy(sys: &mut System, fluid_density_kg_m3: f64) {
    let g = sys.config().gravity_m_s2;
    let p = sys.particles_mut();
    for i in 0..p.len() {
        p.external_force_n[i] = if matches!(p.motion[i], Motion::Free) {
            let volume = 4.0 / 3.0 * std::f64::consts::PI * p.radius_m[i].powi(3);
            -fluid_density_kg_m3 * volume * g
        } else {
            DVec3::ZERO
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deposit::{prepare, settle_ratios, test_spec as spec, D_M};
    use quicksand_dem::ContactLaw;

    /// A loose deposit rebuilt from its grain records (no contact history, full gravity, no
    /// damping, as a coupled run builds it) is out of equilibrium under its buoyant weight;
    /// [`reseat`] brings it back below the criteria, moving the grains by a small fraction of a
    /// diameter, and leaves no external load, velocity, damping or clock behind.
    #[test]
    fn reseat_restores_the_equilibrium_a_rebuilt_deposit_lost() {
        let s = spec(0.5, 300, 3);
        let prep = prepare(&s).unwrap();
        let d50 = prep.stats.d50_m;
        let mut cfg = prep.system.config().clone();
        cfg.gravity_m_s2 = DVec3::new(0.0, 0.0, -s.gravity_m_s2);
        cfg.local_damping = 0.0;
        let law = ContactLaw::linear_frictional(
            s.normal_stiffness_n_per_m,
            s.restitution,
            s.deposition_friction,
        );
        let laws = [quicksand_dem::PairContactLaw {
            material_a: 0,
            material_b: 0,
            law,
        }];
        let build = || {
            System::new(
                cfg.clone(),
                prep.system.materials().to_vec(),
                &laws,
                &prep.deposit.particle_specs(0),
                prep.system.walls().to_vec(),
            )
            .unwrap()
        };
        let rho_f = 1000.0;
        let with_buoyancy = |sys: &System| {
            let mut b = sys.clone();
            set_buoyancy(&mut b, rho_f);
            b.ensure_forces();
            settle_ratios(&b, d50).1
        };
        let (_, settled) = settle_ratios(&prep.system, d50);
        let mut sys = build();
        let rebuilt = with_buoyancy(&sys);
        assert!(settled <= s.criteria.unbalanced_force_ratio, "{settled}");
        assert!(
            rebuilt > 0.1,
            "rebuilt without history: unbalanced ratio {rebuilt}"
        );
        let before = sys.particles().position_m.clone();
        let report = reseat(&mut sys, rho_f, RESEAT_LOCAL_DAMPING, &RESEAT_CRITERIA, d50).unwrap();
        assert!(report.steps > 0);
        let after = with_buoyancy(&sys);
        assert!(after <= RESEAT_CRITERIA.unbalanced_force_ratio, "{after}");
        let moved = before
            .iter()
            .zip(&sys.particles().position_m)
            .map(|(a, b)| (*a - *b).length())
            .fold(0.0, f64::max);
        assert!(moved < 0.05 * D_M, "largest displacement {moved}");
        let p = sys.particles();
        assert!(p.external_force_n.iter().all(|f| *f == DVec3::ZERO));
        assert!(p.velocity_m_s.iter().all(|v| *v == DVec3::ZERO));
        assert_eq!((sys.time_s(), sys.steps()), (0.0, 0));
        assert_eq!(sys.config().local_damping, 0.0);
    }
}
