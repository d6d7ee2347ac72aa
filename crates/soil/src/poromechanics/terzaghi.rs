//! Terzaghi's one-dimensional consolidation of the saturated specimen: a step surcharge on its
//! platen, the top drained, the base impervious.
//!
//! **Theory.** With a compressible pore fluid and incompressible grains, Biot's one-dimensional
//! consolidation under a constant total stress is Terzaghi's diffusion equation
//! du/dt = c_v d2u/dz2 with c_v = k / (mu (1/M + n/K_f)) (e.g. Verruijt 2013, "Theory and
//! Problems of Poroelasticity", ch. 2; the storage n/K_f of the pore fluid adds to the
//! skeleton's 1/M; K_f -> infinity gives Terzaghi's c_v = k M / mu), and the initial excess
//! pressure the undrained response B dsigma, B = 1 / (1 + n M / K_f). Drained at the top (u = 0
//! at z = H), impervious at the base (du/dz = 0 at z = 0):
//! u / u_0 = sum over m of (2 / N) sin(N (H - z) / H) exp(-N^2 T_v), N = pi (2m + 1) / 2, and the
//! average degree of consolidation U = 1 - sum of (2 / N^2) exp(-N^2 T_v), T_v = c_v t / H^2
//! (Terzaghi 1925; Craig's Soil Mechanics, 8th ed., Eqs. 7.21-7.24).
//!
//! **The test.** The platen is a DEM wall (a porous stone: the lattice does not see it) with
//! free water and the drained pressure face above it. After a rest, a velocity servo on the
//! platen's contact stress brings it to sigma'_v0 + dsigma within a few servo time constants
//! and holds it there, as the dead load of a laboratory oedometer does: at the drained top the
//! pore pressure is zero, so the platen's contact stress is the total stress there. The excess
//! pore pressure profile (layer means of the lattice pressure) and the settlement are recorded
//! over time.

use serde::Serialize;

use super::saturated::{PoreFluidSpec, PoreFluidTop, SaturatedSpecimen};
use crate::element_test::Consolidated;
use crate::SoilError;

/// Terzaghi's excess pore pressure u / u_0 at depth ratio `depth` = (H - z) / H below the
/// drained boundary (0 at the drained top, 1 at the impervious base) and time factor `t_v`.
pub fn terzaghi_pressure_ratio(depth: f64, t_v: f64) -> f64 {
    if t_v <= 0.0 {
        return if depth > 0.0 { 1.0 } else { 0.0 };
    }
    let mut sum = 0.0;
    for m in 0..20_000 {
        let n = std::f64::consts::PI * (2 * m + 1) as f64 / 2.0;
        let decay = (-n * n * t_v).exp();
        sum += 2.0 / n * (n * depth).sin() * decay;
        if decay < 1e-16 {
            break;
        }
    }
    sum
}

/// Terzaghi's average degree of consolidation U(T_v).
pub fn terzaghi_degree(t_v: f64) -> f64 {
    if t_v <= 0.0 {
        return 0.0;
    }
    let mut rest = 0.0;
    for m in 0..20_000 {
        let n = std::f64::consts::PI * (2 * m + 1) as f64 / 2.0;
        let decay = (-n * n * t_v).exp();
        rest += 2.0 / (n * n) * decay;
        if decay < 1e-16 {
            break;
        }
    }
    1.0 - rest
}

/// The time factor at which U = 0.5, T_50 = 0.1967 (found by bisection of [`terzaghi_degree`]).
pub fn terzaghi_t50() -> f64 {
    terzaghi_time_factor(0.5).expect("0.5 lies in (0, 1)")
}

/// The time factor T_v = c_v t / H^2 at which Terzaghi's average degree of consolidation
/// reaches `degree` (-, in (0, 1)): bisection of [`terzaghi_degree`] to round-off; T_50 =
/// 0.1967, T_90 = 0.848 (Taylor 1948; Craig's Soil Mechanics, 8th ed., Eq. 7.24). The time to
/// that degree is T_v H^2 / c_v, H the drainage path (the height of a column drained at its top
/// only).
pub fn terzaghi_time_factor(degree: f64) -> Result<f64, SoilError> {
    if !(degree > 0.0 && degree < 1.0) {
        return Err(SoilError::InvalidParameter {
            name: "degree",
            value: degree,
            reason: "must lie in (0, 1)",
        });
    }
    // U(T_v) > 1 - 8 / pi^2 exp(-pi^2 T_v / 4) reaches 1 - 1e-15 below T_v = 14.
    let (mut lo, mut hi) = (0.0, 16.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if terzaghi_degree(mid) < degree {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// Excess pore pressure at `depth` (as in [`terzaghi_pressure_ratio`]) and time factor `t_v`
/// under a load applied in steps, `steps` = (time factor of the step, load increment), each
/// step's response Terzaghi's with the initial value `b` times its increment: the
/// superposition (Duhamel) of the linear theory, which turns the step solution into that of
/// the load history a servo actually applied. In the units of the increments.
pub fn terzaghi_superposed(steps: &[(f64, f64)], b: f64, depth: f64, t_v: f64) -> f64 {
    steps
        .iter()
        .filter(|(t, _)| *t < t_v)
        .map(|(t, dl)| b * dl * terzaghi_pressure_ratio(depth, t_v - t))
        .sum()
}

/// The depth mean of [`terzaghi_superposed`]: sum of b dL (1 - U(T_v - T_step)).
pub fn terzaghi_superposed_mean(steps: &[(f64, f64)], b: f64, t_v: f64) -> f64 {
    steps
        .iter()
        .filter(|(t, _)| *t < t_v)
        .map(|(t, dl)| b * dl * (1.0 - terzaghi_degree(t_v - t)))
        .sum()
}

/// Biot's one-dimensional consolidation coefficient c_v = k / (mu (1/M + n/K_f)) (m^2/s).
pub fn consolidation_coefficient_m2_s(
    permeability_m2: f64,
    dynamic_viscosity_pa_s: f64,
    constrained_modulus_pa: f64,
    porosity: f64,
    fluid_bulk_modulus_pa: f64,
) -> f64 {
    permeability_m2
        / (dynamic_viscosity_pa_s
            * (1.0 / constrained_modulus_pa + porosity / fluid_bulk_modulus_pa))
}

/// The consolidation test's settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ConsolidationSpec {
    /// The surcharge dsigma on the platen (Pa), > 0.
    pub surcharge_pa: f64,
    /// Rest before loading (s), > 0.
    pub rest_s: f64,
    /// Time after the load is applied (s), > 0.
    pub duration_s: f64,
    /// Time constant of the platen's stress servo (s), > 0: several wave transits of the
    /// specimen, and a small fraction of its consolidation time.
    pub servo_time_s: f64,
    /// Modulus the servo's gain is set with (Pa), > 0: the undrained constrained modulus
    /// M + K_f / n, so that the first response takes about `servo_time_s`.
    pub servo_modulus_pa: f64,
    /// Record interval (s), > 0.
    pub record_every_s: f64,
    /// Layers of the pore pressure profile (>= 4).
    pub layers: usize,
    /// Free-water cells above the platen, under the drained face (>= 1).
    pub water_cells: usize,
}

/// One record of the consolidation test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConsolidationRecord {
    /// Time since the load began (s; negative during the rest).
    pub time_s: f64,
    /// The platen's contact stress (Pa).
    pub platen_stress_pa: f64,
    /// Settlement of the platen since the load began (m, downward positive).
    pub settlement_m: f64,
    /// Layer mean excess pore pressures over the rest's mean (Pa), base first.
    pub pore_pressure_pa: Vec<f64>,
}

/// The consolidation test's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Consolidation {
    /// Drainage length H: the platen's height above the impervious base at loading (m).
    pub height_m: f64,
    /// Mid-heights of the layers (m).
    pub layer_mid_m: Vec<f64>,
    /// Fluid fraction of the lattice below the platen (-).
    pub fluid_fraction: f64,
    /// The platen's contact stress before loading, mean over the rest's second half (Pa).
    pub reference_stress_pa: f64,
    /// The records, one per `record_every_s`.
    pub records: Vec<ConsolidationRecord>,
}

/// Loads the saturated `cell` by a step surcharge with a drained top.
pub fn consolidation_test(
    cell: &Consolidated,
    fluid: &PoreFluidSpec,
    spec: &ConsolidationSpec,
) -> Result<Consolidation, SoilError> {
    let positive = |v: f64| v > 0.0 && v.is_finite();
    if !(positive(spec.surcharge_pa)
        && positive(spec.rest_s)
        && positive(spec.duration_s)
        && positive(spec.servo_time_s)
        && positive(spec.servo_modulus_pa)
        && positive(spec.record_every_s)
        && spec.layers >= 4
        && spec.water_cells >= 1)
    {
        return Err(SoilError::InvalidRequest(format!(
            "consolidation settings out of range: {spec:?} (positive finite values, layers \
             >= 4, water cells >= 1)"
        )));
    }
    let mut sat = SaturatedSpecimen::new(
        cell.clone(),
        fluid,
        PoreFluidTop::Drained {
            water_cells: spec.water_cells,
        },
        0.0,
    )?;
    let h = sat.platen_z_m();
    let layer_h = h / spec.layers as f64;
    let layer_mid_m = (0..spec.layers)
        .map(|k| (k as f64 + 0.5) * layer_h)
        .collect();
    let fluid_fraction = {
        let (_, n) = sat.pore_pressure_pa()?;
        let d = sat.model().lattice().dims();
        let dx = sat.units().dx_m;
        let below = (h / dx).floor().max(1.0) as usize;
        n as f64 / (d.nx * d.ny * below) as f64
    };
    let interval = quicksand_sim::FLUID_STEPS_PER_COUPLING as f64 * sat.units().dt_s;
    let every = ((spec.record_every_s / interval).round() as usize).max(1);
    let t_start = sat.time_s();
    let mut base_profile = vec![0.0; spec.layers];
    let mut rest_samples = 0usize;
    let mut reference_stress = 0.0;
    while sat.time_s() - t_start < spec.rest_s {
        sat.step(0.0)?;
        if sat.time_s() - t_start >= 0.5 * spec.rest_s {
            for (b, p) in base_profile
                .iter_mut()
                .zip(sat.pore_pressure_profile_pa(spec.layers)?)
            {
                *b += p;
            }
            reference_stress += sat.platen_stress_pa();
            rest_samples += 1;
        }
    }
    let n = rest_samples.max(1) as f64;
    base_profile.iter_mut().for_each(|b| *b /= n);
    let reference_stress_pa = reference_stress / n;
    let target = reference_stress_pa + spec.surcharge_pa;
    let z0 = sat.platen_z_m();
    let t0 = sat.time_s();
    let gain = h / (spec.servo_modulus_pa * spec.servo_time_s);
    let mut records = Vec::new();
    let mut k = 0usize;
    while sat.time_s() - t0 < spec.duration_s {
        let error = target - sat.platen_stress_pa();
        sat.step(-gain * error)?;
        k += 1;
        if k % every == 0 {
            let profile = sat.pore_pressure_profile_pa(spec.layers)?;
            records.push(ConsolidationRecord {
                time_s: sat.time_s() - t0,
                platen_stress_pa: sat.platen_stress_pa(),
                settlement_m: z0 - sat.platen_z_m(),
                pore_pressure_pa: profile
                    .iter()
                    .zip(&base_profile)
                    .map(|(p, b)| p - b)
                    .collect(),
            });
        }
    }
    Ok(Consolidation {
        height_m: h,
        layer_mid_m,
        fluid_fraction,
        reference_stress_pa,
        records,
    })
}

/// The surcharge on the consolidated grains without fluid (drained), by the same servo with
/// the drained modulus estimate `servo_modulus_pa`, held for `duration_s` with the
/// consolidation's local damping; returns the settlement (m, downward positive) as the mean
/// over the last fifth of the hold and the platen stress change reached (Pa).
pub fn drained_surcharge(
    cell: &Consolidated,
    surcharge_pa: f64,
    servo_time_s: f64,
    servo_modulus_pa: f64,
    duration_s: f64,
) -> Result<(f64, f64), SoilError> {
    let positive = |v: f64| v > 0.0 && v.is_finite();
    if !(positive(surcharge_pa)
        && positive(servo_time_s)
        && positive(servo_modulus_pa)
        && positive(duration_s))
    {
        return Err(SoilError::InvalidRequest(format!(
            "drained surcharge settings must be positive and finite: {surcharge_pa} Pa, \
             {servo_time_s} s, {servo_modulus_pa} Pa, {duration_s} s"
        )));
    }
    let mut sys = cell.sys.clone();
    let h = cell.platen_z_m;
    let area = cell.area_m2;
    let dt = sys.config().time_step_s;
    let chunk = ((servo_time_s / dt / 50.0).round() as usize).max(1);
    let gain = h / (servo_modulus_pa * servo_time_s);
    sys.ensure_forces();
    let s0 = sys.wall_forces_n()[cell.wall].z / area;
    let target = s0 + surcharge_pa;
    let t0 = sys.time_s();
    let mut u = cell.displacement_m;
    let (mut sum_u, mut sum_s, mut n) = (0.0, 0.0, 0usize);
    while sys.time_s() - t0 < duration_s {
        let stress = sys.wall_forces_n()[cell.wall].z / area;
        let v = -gain * (target - stress);
        let now = sys.time_s();
        let span = chunk as f64 * dt;
        sys.set_wall_motion(
            cell.wall,
            quicksand_dem::WallMotion::Table {
                times_s: vec![now, now + span],
                displacements_m: vec![
                    glam::DVec3::new(0.0, 0.0, u),
                    glam::DVec3::new(0.0, 0.0, u + v * span),
                ],
            },
        )?;
        sys.run(chunk);
        u += v * span;
        if sys.time_s() - t0 >= 0.8 * duration_s {
            sum_u += cell.displacement_m - u;
            sum_s += sys.wall_forces_n()[cell.wall].z / area - s0;
            n += 1;
        }
    }
    let n = n.max(1) as f64;
    Ok((sum_u / n, sum_s / n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_series_meets_terzaghis_tabulated_values() {
        // Craig's Soil Mechanics, Table 7.x / Taylor (1948): T_v = 0.197 at U = 50 %, 0.848
        // at U = 90 %; U = 2 sqrt(T_v / pi) for small T_v.
        assert!((terzaghi_t50() - 0.1967).abs() < 2e-4);
        assert!((terzaghi_degree(0.848) - 0.90).abs() < 1e-3);
        let t90 = terzaghi_time_factor(0.9).unwrap();
        assert!((t90 - 0.848).abs() < 1e-3, "{t90}");
        assert!((terzaghi_degree(t90) - 0.9).abs() < 1e-12);
        assert!(terzaghi_time_factor(1.0).is_err() && terzaghi_time_factor(0.0).is_err());
        let t: f64 = 0.01;
        assert!((terzaghi_degree(t) - 2.0 * (t / std::f64::consts::PI).sqrt()).abs() < 1e-6);
        assert!(terzaghi_pressure_ratio(0.0, 0.1).abs() < 1e-12);
        assert!((terzaghi_pressure_ratio(1.0, 1e-4) - 1.0).abs() < 1e-9);
        // The mean of the isochrone is 1 - U.
        let t_v = 0.2;
        let n = 2000;
        let mean = (0..n)
            .map(|i| terzaghi_pressure_ratio((i as f64 + 0.5) / n as f64, t_v))
            .sum::<f64>()
            / n as f64;
        assert!((mean - (1.0 - terzaghi_degree(t_v))).abs() < 1e-6);
    }
}
