//! The drained constrained modulus M of a prepared deposit, measured by a DEM oedometer test
//! (issue 21, item 1: the number Skempton's B and Terzaghi's c_v need).
//!
//! The settled deposit is laterally periodic on its base, so its lateral strain is zero by
//! construction: loading it through a rigid top platen is a one-dimensional (oedometric)
//! compression. The platen is a DEM wall of the grains' own material and contact law, lowered
//! onto the surface and then displaced by prescribed steps (displacement control, the stress
//! measured); after every step the grains are settled to equilibrium with their own local
//! damping, so that every measured state is static. The test, with gravity on (the deposit's
//! own buoyant weight, as it was settled):
//!
//! 1. **Seating**: the platen starts at the highest grain top and moves down in steps (doubling
//!    while it carries nothing, then by secant steps on the force it carries) until its stress
//!    lies within `seating_tolerance` of `seating_stress_pa`. The column then carries the
//!    seating stress plus its own weight: sigma'_v(z) = sigma_seat + buoyant weight above z per
//!    area.
//! 2. **Loading**: a platen displacement of `strain_increment` times the column height, settled.
//!    The deposit is normally consolidated (it has never carried more than its weight and the
//!    seating stress), and many of its contacts are at the Coulomb limit since it came to rest
//!    under friction, so this first, virgin loading slides some of them: it is softer than the
//!    elastic response.
//! 3. **Unloading**: back to the seated position, settled.
//! 4. **Reloading**: to the loaded position again, settled. Unloading and reloading move the
//!    contacts inside their friction cones: the elastic response.
//!
//! Gravity stays on, so that the column is tested at the stress state and the fabric it has in
//! the shaking run (the stress grows with depth, and a Hertzian skeleton's stiffness with it);
//! switching it off and replacing the weight by a platen stress would unload the lower half of
//! the column and load the upper half, changing the state whose modulus is wanted. With gravity
//! on the stress increment is still uniform over the depth (the weight does not change), and M
//! is read where the issue asks, about the mid-depth stress, from the grains' own displacements
//! (a local strain gauge, as laboratory practice measures small-strain stiffness away from the
//! platens to avoid bedding errors; Jardine, Symes & Burland 1984, Geotechnique 34:323):
//!
//! - the vertical strain increment of the gauge is the least-squares slope of the free grains'
//!   vertical displacement against their height, over the grains whose centre lies within
//!   `gauge_fraction` of the column height centred at mid-depth;
//! - the stress increment is the mean of the platen's and the base's (both measured; in
//!   equilibrium they are equal, since the grains' weight does not change, and their
//!   difference is reported as a check that the states are static);
//! - M = d sigma'_v / d eps_v for each step. The constrained modulus of the deposit
//!   ([`Oedometer::constrained_modulus_pa`]) is the elastic one, the mean of the unloading and
//!   the reloading moduli; their agreement is the elastic check (unloading-reloading
//!   consistency). The virgin loading modulus is returned beside it (the tangent of a first
//!   load step on the normally consolidated deposit, e.g. a surcharge).
//!
//! The platen-to-base modulus (platen stress increment over platen displacement per column
//! height) is also returned: it averages the compliance over the whole column, including the
//! loosely packed grains under the platen and the soft top of the column where the stress is
//! near zero, so it is below the mid-depth M.
//!
//! Quasi-static: every measured state meets `criteria` (kinetic energy and unbalanced-force
//! ratios of [`SettleCriteria`]); the platen moves at `platen_speed_m_s` between states, which
//! only sets how far from equilibrium the grains start each settling. The relative difference of
//! the platen's and the base's stress increments is returned
//! ([`Oedometer::stress_increment_mismatch`]): it is zero in a static state.

use glam::DVec3;
use quicksand_dem::measure::{contact_stress_pa, coordination, porosity, weight_above_n, Slab};
use quicksand_dem::{Motion, System, Wall, WallMotion};
use serde::{Deserialize, Serialize};

use crate::deposit::{settle, SettleCriteria};
use crate::error::{check_ranges, RangeCheck};
use crate::SoilError;

/// How [`oedometer_test`] loads the deposit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OedometerSpec {
    /// Seating stress of the platen (Pa), > 0: small against the mid-depth stress of the
    /// deposit's own weight (a few to ten per cent), large enough for the platen to bear on
    /// many surface grains.
    pub seating_stress_pa: f64,
    /// Relative tolerance on the seating stress reached (-), in (0, 1).
    pub seating_tolerance: f64,
    /// Vertical strain increment of the loading step (-), platen displacement over the column
    /// height, in (0, 0.01]: small (1e-5 to 1e-4) for the tangent modulus.
    pub strain_increment: f64,
    /// Platen speed between states (m/s), > 0.
    pub platen_speed_m_s: f64,
    /// Height of the local strain gauge over the column height (-), in (0, 1], centred at
    /// mid-depth.
    pub gauge_fraction: f64,
    /// Equilibrium of every measured state.
    pub criteria: SettleCriteria,
    /// Most platen steps of the seating, >= 1.
    pub max_seating_steps: usize,
}

/// One static state of the test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct OedometerState {
    /// Platen height (m).
    pub platen_height_m: f64,
    /// Platen stress (Pa), compression positive.
    pub platen_stress_pa: f64,
    /// Base stress (Pa): the support the free grains get from the base wall and the fixed base
    /// grains, over the plan area, compression positive.
    pub base_stress_pa: f64,
    /// Kinetic energy ratio at equilibrium (-).
    pub kinetic_energy_ratio: f64,
    /// Unbalanced-force ratio at equilibrium (-).
    pub unbalanced_force_ratio: f64,
}

/// What [`oedometer_test`] measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Oedometer {
    /// Column height H, seated platen height minus base level (m).
    pub column_height_m: f64,
    /// The seated state (after seating).
    pub seated: OedometerState,
    /// The loaded state.
    pub loaded: OedometerState,
    /// The unloaded state.
    pub unloaded: OedometerState,
    /// The reloaded state.
    pub reloaded: OedometerState,
    /// Platen steps the seating took.
    pub seating_steps: usize,
    /// Vertical effective stress at mid-depth in the seated state (Pa): platen stress plus the
    /// buoyant weight of the grains whose centre lies above mid-depth, per plan area.
    pub mid_depth_vertical_stress_pa: f64,
    /// Love-Weber contact stress of the gauge slab in the seated state (Pa): vertical
    /// sigma'_zz and horizontal (sigma'_xx + sigma'_yy) / 2.
    pub gauge_vertical_stress_pa: f64,
    /// See [`Oedometer::gauge_vertical_stress_pa`].
    pub gauge_horizontal_stress_pa: f64,
    /// Porosity of the gauge slab (-).
    pub gauge_porosity: f64,
    /// Mean coordination of the grains in the gauge slab (-), rattlers included.
    pub gauge_coordination: f64,
    /// Mechanical coordination of the gauge slab, rattlers left out (-; Thornton 2000).
    pub gauge_mechanical_coordination: f64,
    /// Gauge strain of the loading step (-), compression positive.
    pub loading_strain: f64,
    /// Gauge strain of the unloading step (-), compression positive (the recovered strain).
    pub unloading_strain: f64,
    /// Gauge strain of the reloading step (-), compression positive.
    pub reloading_strain: f64,
    /// Constrained modulus of the virgin loading step at mid-depth, d sigma'_v / d eps_v (Pa).
    pub loading_modulus_pa: f64,
    /// Constrained modulus of the unloading step at mid-depth (Pa).
    pub unloading_modulus_pa: f64,
    /// Constrained modulus of the reloading step at mid-depth (Pa).
    pub reloading_modulus_pa: f64,
    /// Platen-to-base modulus of the loading step: platen stress increment over platen
    /// displacement per column height (Pa).
    pub column_modulus_pa: f64,
    /// Largest |platen - base stress increment| / their mean over the three steps (-): 0 when
    /// static.
    pub stress_increment_mismatch: f64,
}

impl Oedometer {
    /// The elastic mid-depth constrained modulus M (Pa): the mean of the unloading and
    /// reloading moduli.
    pub fn constrained_modulus_pa(&self) -> f64 {
        0.5 * (self.unloading_modulus_pa + self.reloading_modulus_pa)
    }

    /// Coefficient of earth pressure at rest in the gauge, sigma'_h / sigma'_v (-).
    pub fn earth_pressure_coefficient(&self) -> f64 {
        self.gauge_horizontal_stress_pa / self.gauge_vertical_stress_pa
    }
}

/// Runs the oedometer test of the module documentation on a copy of the settled grain system
/// `sys` (left unchanged): a laterally periodic deposit on a base at `base_level_m` (the top of
/// the base wall or of the fixed base grains), gravity along -z; `d50_m` scales the kinetic
/// energy criterion. The platen is a wall of the grains' material; the base support is read
/// from the contacts of the free grains with the fixed grains and with every wall but the
/// platen. The mid-depth stress counts the grains' weight with the system's gravity, so the
/// grains' effective weight must be their gravity alone (as in the system that
/// [`crate::deposit::prepare`] returns, whose settling gravity is the buoyant one), not gravity
/// plus external loads.
pub fn oedometer_test(
    sys: &System,
    base_level_m: f64,
    d50_m: f64,
    spec: &OedometerSpec,
) -> Result<Oedometer, SoilError> {
    validate(spec)?;
    let mut s = sys.clone();
    let Some((material, top)) = free_grains_top(&s) else {
        return Err(SoilError::InvalidRequest(
            "an oedometer test needs free grains".into(),
        ));
    };
    if !(top > base_level_m) {
        return Err(SoilError::InvalidRequest(format!(
            "the deposit's top {top} m is not above its base {base_level_m} m"
        )));
    }
    let area = s.config().length_x_m * s.config().length_y_m;
    let platen = s.add_wall(Wall::fixed(
        DVec3::new(0.0, 0.0, top),
        DVec3::NEG_Z,
        material,
    ))?;
    let mut lab = Lab {
        sys: s,
        platen,
        top,
        displacement_m: 0.0,
        area,
        d50_m,
        spec: *spec,
    };

    // Seating.
    let target = spec.seating_stress_pa;
    let mut step = 1e-4 * d50_m;
    let mut state = lab.measure();
    let mut previous: Option<(f64, f64)> = None;
    let mut seating_steps = 0;
    while (state.platen_stress_pa - target).abs() > spec.seating_tolerance * target {
        if seating_steps == spec.max_seating_steps {
            return Err(SoilError::InvalidRequest(format!(
                "oedometer seating: platen stress {} Pa after {seating_steps} steps, target \
                 {target} Pa",
                state.platen_stress_pa
            )));
        }
        let u = lab.displacement_m;
        let next = match previous {
            Some((u0, s0)) if state.platen_stress_pa > 0.0 && state.platen_stress_pa != s0 => {
                // Secant on the platen stress, at most twice the last step further.
                let slope = (state.platen_stress_pa - s0) / (u - u0);
                let du = (target - state.platen_stress_pa) / slope;
                u + du.clamp(-2.0 * step, 2.0 * step)
            }
            _ => {
                step *= 2.0;
                u - step
            }
        };
        step = (next - u).abs().max(1e-6 * d50_m);
        previous = Some((u, state.platen_stress_pa));
        state = lab.move_to(next)?;
        seating_steps += 1;
    }
    let seated = state;
    let u_seated = lab.displacement_m;
    let height = seated.platen_height_m - base_level_m;
    let z_mid = base_level_m + 0.5 * height;
    let gauge = Slab::new(
        z_mid - 0.5 * spec.gauge_fraction * height,
        z_mid + 0.5 * spec.gauge_fraction * height,
    )?;
    let stress = contact_stress_pa(&lab.sys, &gauge);
    let mid_stress = seated.platen_stress_pa + weight_above_n(&lab.sys, z_mid) / area;
    let n_gauge = porosity(&lab.sys, &gauge);
    let z_gauge = coordination(&lab.sys, &gauge);
    let x0 = lab.positions();

    let loaded = lab.move_to(u_seated - spec.strain_increment * height)?;
    let x1 = lab.positions();
    let unloaded = lab.move_to(u_seated)?;
    let x2 = lab.positions();
    let reloaded = lab.move_to(u_seated - spec.strain_increment * height)?;
    let x3 = lab.positions();

    let loading_strain = -gauge_slope(&x0, &x1, &gauge)?;
    let unloading_strain = gauge_slope(&x1, &x2, &gauge)?;
    let reloading_strain = -gauge_slope(&x2, &x3, &gauge)?;
    let increment = |a: &OedometerState, b: &OedometerState| {
        let dp = b.platen_stress_pa - a.platen_stress_pa;
        let db = b.base_stress_pa - a.base_stress_pa;
        (0.5 * (dp + db), dp, db)
    };
    let steps = [
        increment(&seated, &loaded),
        increment(&unloaded, &loaded),
        increment(&unloaded, &reloaded),
    ];
    let mismatch = steps
        .iter()
        .map(|&(d, dp, db)| (dp - db).abs() / d.abs())
        .fold(0.0, f64::max);
    let (d_load, dp_load, _) = steps[0];
    Ok(Oedometer {
        column_height_m: height,
        seated,
        loaded,
        unloaded,
        reloaded,
        seating_steps,
        mid_depth_vertical_stress_pa: mid_stress,
        gauge_vertical_stress_pa: stress[2][2],
        gauge_horizontal_stress_pa: 0.5 * (stress[0][0] + stress[1][1]),
        gauge_porosity: n_gauge,
        gauge_coordination: z_gauge.mean,
        gauge_mechanical_coordination: z_gauge.mechanical,
        loading_strain,
        unloading_strain,
        reloading_strain,
        loading_modulus_pa: d_load / loading_strain,
        unloading_modulus_pa: steps[1].0 / unloading_strain,
        reloading_modulus_pa: steps[2].0 / reloading_strain,
        column_modulus_pa: dp_load / spec.strain_increment,
        stress_increment_mismatch: mismatch,
    })
}

/// The material of the first free grain and the highest top of a free grain (m), `None`
/// without free grains: where a platen lowered onto a deposit starts, and its material.
pub(crate) fn free_grains_top(sys: &System) -> Option<(u16, f64)> {
    let p = sys.particles();
    let free = (0..p.len()).filter(|&i| matches!(p.motion[i], Motion::Free));
    let first = free.clone().next()?;
    let top = free
        .map(|i| p.position_m[i].z + p.radius_m[i])
        .fold(f64::NEG_INFINITY, f64::max);
    Some((p.material[first], top))
}

fn validate(spec: &OedometerSpec) -> Result<(), SoilError> {
    let checks: [RangeCheck; 5] = [
        (
            "seating_stress_pa",
            spec.seating_stress_pa,
            spec.seating_stress_pa > 0.0 && spec.seating_stress_pa.is_finite(),
            "must be finite and > 0",
        ),
        (
            "seating_tolerance",
            spec.seating_tolerance,
            spec.seating_tolerance > 0.0 && spec.seating_tolerance < 1.0,
            "must lie in (0, 1)",
        ),
        (
            "strain_increment",
            spec.strain_increment,
            spec.strain_increment > 0.0 && spec.strain_increment <= 0.01,
            "must lie in (0, 0.01]",
        ),
        (
            "platen_speed_m_s",
            spec.platen_speed_m_s,
            spec.platen_speed_m_s > 0.0 && spec.platen_speed_m_s.is_finite(),
            "must be finite and > 0",
        ),
        (
            "gauge_fraction",
            spec.gauge_fraction,
            spec.gauge_fraction > 0.0 && spec.gauge_fraction <= 1.0,
            "must lie in (0, 1]",
        ),
    ];
    check_ranges(&checks)?;
    if spec.max_seating_steps == 0 {
        return Err(SoilError::InvalidRequest(
            "an oedometer test needs at least one seating step".into(),
        ));
    }
    Ok(())
}

/// The grain system with its platen, and where the platen stands.
struct Lab {
    sys: System,
    platen: usize,
    /// Platen height at displacement 0 (m).
    top: f64,
    /// Platen displacement along z from `top` (m), negative downwards.
    displacement_m: f64,
    area: f64,
    d50_m: f64,
    spec: OedometerSpec,
}

impl Lab {
    /// Moves the platen to displacement `u_m` at the spec's speed, settles, measures.
    fn move_to(&mut self, u_m: f64) -> Result<OedometerState, SoilError> {
        let t0 = self.sys.time_s();
        let duration = ((u_m - self.displacement_m).abs() / self.spec.platen_speed_m_s)
            .max(self.sys.config().time_step_s);
        self.sys.set_wall_motion(
            self.platen,
            WallMotion::Table {
                times_s: vec![t0, t0 + duration],
                displacements_m: vec![
                    DVec3::new(0.0, 0.0, self.displacement_m),
                    DVec3::new(0.0, 0.0, u_m),
                ],
            },
        )?;
        let dt = self.sys.config().time_step_s;
        self.sys.run((duration / dt).ceil() as usize);
        self.displacement_m = u_m;
        settle(&mut self.sys, &self.spec.criteria, self.d50_m)?;
        Ok(self.measure())
    }

    /// The current state (forces evaluated).
    fn measure(&mut self) -> OedometerState {
        self.sys.ensure_forces();
        let (ke, ub) = crate::deposit::settle_ratios(&self.sys, self.d50_m);
        let platen_force = self.sys.wall_forces_n()[self.platen].z;
        let p = self.sys.particles();
        let mut support = 0.0;
        self.sys.for_each_contact(|c| {
            let free_i = matches!(p.motion[c.i], Motion::Free);
            match (c.j, c.wall) {
                (Some(j), _) => {
                    let free_j = matches!(p.motion[j], Motion::Free);
                    if free_i && !free_j {
                        support += c.force_on_i_n.z;
                    } else if free_j && !free_i {
                        support -= c.force_on_i_n.z;
                    }
                }
                (None, Some(w)) if w != self.platen && free_i => support += c.force_on_i_n.z,
                _ => {}
            }
        });
        OedometerState {
            platen_height_m: self.top + self.displacement_m,
            platen_stress_pa: platen_force / self.area,
            base_stress_pa: support / self.area,
            kinetic_energy_ratio: ke,
            unbalanced_force_ratio: ub,
        }
    }

    /// The vertical position (m) of every free grain, indexed by id (`None` for fixed grains).
    fn positions(&self) -> Vec<Option<f64>> {
        let p = self.sys.particles();
        let mut out = vec![None; p.len()];
        for i in 0..p.len() {
            if matches!(p.motion[i], Motion::Free) {
                out[p.id[i] as usize] = Some(p.position_m[i].z);
            }
        }
        out
    }
}

/// Least-squares slope of the vertical displacement from `a` to `b` against the height in `a`,
/// over the grains whose height in `a` lies in `gauge` (-).
fn gauge_slope(a: &[Option<f64>], b: &[Option<f64>], gauge: &Slab) -> Result<f64, SoilError> {
    let pts: Vec<(f64, f64)> = a
        .iter()
        .zip(b)
        .filter_map(|(&z0, &z1)| Some((z0?, z1? - z0?)))
        .filter(|&(z, _)| z >= gauge.z_min_m && z < gauge.z_max_m)
        .collect();
    if pts.len() < 3 {
        return Err(SoilError::InvalidRequest(format!(
            "the oedometer's strain gauge holds {} grains, need >= 3",
            pts.len()
        )));
    }
    let k = pts.len() as f64;
    let (mz, mu) = pts
        .iter()
        .fold((0.0, 0.0), |(s, t), &(z, u)| (s + z / k, t + u / k));
    let (num, den) = pts.iter().fold((0.0, 0.0), |(n, d), &(z, u)| {
        (n + (z - mz) * (u - mu), d + (z - mz) * (z - mz))
    });
    Ok(num / den)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deposit::{prepare, test_spec};

    fn spec() -> OedometerSpec {
        OedometerSpec {
            seating_stress_pa: 5.0,
            seating_tolerance: 0.1,
            strain_increment: 2e-5,
            platen_speed_m_s: 1e-3,
            gauge_fraction: 0.5,
            criteria: SettleCriteria {
                // A rattler may keep spinning without contacts, so the kinetic energy
                // criterion is the settling default's.
                kinetic_energy_ratio: 1e-6,
                unbalanced_force_ratio: 1e-6,
                max_time_s: 1.0,
                check_interval_s: 0.002,
            },
            max_seating_steps: 40,
        }
    }

    /// A small frictional deposit (linear contacts) seats, loads, unloads and reloads to static
    /// states: the platen's and the base's stress increments agree, the seated base carries
    /// the platen plus the grains' weight, unloading and reloading give one elastic modulus,
    /// and the virgin loading is no stiffer.
    #[test]
    fn a_settled_deposit_gives_a_reversible_constrained_modulus() {
        let prep = prepare(&test_spec(0.5, 300, 3)).unwrap();
        let st = prep.stats;
        let o = oedometer_test(&prep.system, st.base_level_m, st.d50_m, &spec()).unwrap();
        eprintln!("{o:#?}");
        let s = spec();
        assert!((o.seated.platen_stress_pa / s.seating_stress_pa - 1.0).abs() <= 0.1);
        let area = 36.0 * crate::deposit::D_M * crate::deposit::D_M;
        let g = prep.system.config().gravity_m_s2.z.abs();
        let p = prep.system.particles();
        let weight: f64 = (0..p.len())
            .filter(|&i| matches!(p.motion[i], Motion::Free))
            .map(|i| p.mass_kg[i] * g)
            .sum();
        let expected = o.seated.platen_stress_pa + weight / area;
        assert!((o.seated.base_stress_pa / expected - 1.0).abs() < 1e-3);
        assert!(o.stress_increment_mismatch < 0.01, "{o:?}");
        assert!(o.constrained_modulus_pa() > 0.0);
        let ratio = o.reloading_modulus_pa / o.unloading_modulus_pa;
        assert!((ratio - 1.0).abs() < 0.1, "{ratio}");
        assert!(o.loading_modulus_pa <= 1.05 * o.constrained_modulus_pa());
        // The platen-to-base modulus includes the soft top and the bedding under the platen.
        assert!(o.column_modulus_pa < o.constrained_modulus_pa());
    }

    #[test]
    fn bad_requests_give_typed_errors() {
        let prep = prepare(&test_spec(0.5, 60, 3)).unwrap();
        let st = prep.stats;
        let run = |s: OedometerSpec| oedometer_test(&prep.system, st.base_level_m, st.d50_m, &s);
        let mut s = spec();
        s.strain_increment = 0.1;
        assert!(matches!(
            run(s),
            Err(SoilError::InvalidParameter {
                name: "strain_increment",
                ..
            })
        ));
        let mut s = spec();
        s.gauge_fraction = 0.0;
        assert!(matches!(
            run(s),
            Err(SoilError::InvalidParameter {
                name: "gauge_fraction",
                ..
            })
        ));
        let mut s = spec();
        s.max_seating_steps = 1;
        s.seating_tolerance = 1e-9;
        assert!(matches!(run(s), Err(SoilError::InvalidRequest(_))));
        assert!(matches!(
            oedometer_test(&prep.system, 1.0, st.d50_m, &spec()),
            Err(SoilError::InvalidRequest(_))
        ));
    }
}
