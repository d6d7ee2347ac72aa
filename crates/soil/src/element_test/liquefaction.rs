//! Cycles to liquefaction from the records of a cyclic test, the pore-pressure curve of Seed,
//! Martin & Lysmer (1976) they are compared with, and the summary another program reads.
//!
//! N_L is counted in fractional cycles, at the first record where the criterion holds,
//! interpolated linearly between that record and the one before:
//! - by r_u: the first time r_u >= the limit (initial liquefaction, Seed & Lee 1966);
//! - by strain: the first time the double-amplitude shear strain over the preceding cycle
//!   reaches the limit.

use serde::Serialize;

use super::cyclic_simple_shear::{CyclicSimpleShearSpec, ShearSample, StopReason};
use super::undrained::UndrainedNumbers;

/// The summary of a cyclic simple shear test. The first five keys are the ones a sweep reads:
/// `csr`, `sigma_v0_pa`, `porosity`, `n_cycles_liquefaction_ru`,
/// `n_cycles_liquefaction_strain` (null when not reached).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CyclicSimpleShearSummary {
    /// Cyclic stress ratio tau_cyc / sigma'_v0 (-).
    pub csr: f64,
    /// sigma'_v0, the platen stress when the shearing began (Pa).
    pub sigma_v0_pa: f64,
    /// Porosity of the specimen between the glued layers after consolidation (-).
    pub porosity: f64,
    /// N_L by the r_u criterion (cycles), `None` if not reached.
    pub n_cycles_liquefaction_ru: Option<f64>,
    /// N_L by the double-amplitude strain criterion (cycles), `None` if not reached.
    pub n_cycles_liquefaction_strain: Option<f64>,
    /// The consolidation target (Pa).
    pub sigma_v0_target_pa: f64,
    /// Platen stress when the consolidation ended and the layers were glued (Pa); the
    /// stiffness probe and the settling after it move it slightly before the shearing.
    pub consolidated_stress_pa: f64,
    /// r_u limit (-).
    pub pore_pressure_ratio_limit: f64,
    /// Double-amplitude strain limit (-).
    pub double_amplitude_strain_limit: f64,
    /// Loading period (s).
    pub period_s: f64,
    /// Cycles sheared (-).
    pub cycles_run: f64,
    /// Why the shearing stopped (`null` while running).
    pub stop_reason: Option<StopReason>,
    /// Largest r_u recorded (-).
    pub max_pore_pressure_ratio: f64,
    /// Largest double-amplitude strain recorded (-).
    pub max_double_amplitude_strain: f64,
    /// Secant shear modulus of the stiffness probe (Pa).
    pub probe_shear_modulus_pa: f64,
    /// Free grains of the specimen.
    pub free_grains: usize,
    /// Specimen height H (m).
    pub height_m: f64,
    /// Drainage mode.
    pub drainage: &'static str,
    /// The saturated cell's numbers (Skempton's B, lattice, cost) of an undrained test, null at
    /// constant volume.
    pub undrained: Option<UndrainedNumbers>,
}

#[allow(clippy::too_many_arguments)]
pub(crate) fn summarise(
    samples: &[ShearSample],
    spec: &CyclicSimpleShearSpec,
    sigma_v0_pa: f64,
    consolidated_stress_pa: f64,
    porosity: f64,
    probe_shear_modulus_pa: f64,
    free_grains: usize,
    height_m: f64,
    stop: Option<StopReason>,
) -> CyclicSimpleShearSummary {
    let ru_limit = spec.pore_pressure_ratio_limit;
    let da_limit = spec.double_amplitude_strain_limit;
    CyclicSimpleShearSummary {
        csr: spec.csr,
        sigma_v0_pa,
        porosity,
        n_cycles_liquefaction_ru: first_crossing(samples, |s| s.pore_pressure_ratio, ru_limit),
        n_cycles_liquefaction_strain: first_crossing(
            samples,
            |s| s.double_amplitude_strain,
            da_limit,
        ),
        sigma_v0_target_pa: spec.cell.sigma_v0_pa,
        consolidated_stress_pa,
        pore_pressure_ratio_limit: ru_limit,
        double_amplitude_strain_limit: da_limit,
        period_s: spec.period_s,
        cycles_run: samples.last().map_or(0.0, |s| s.cycles),
        stop_reason: stop,
        max_pore_pressure_ratio: samples
            .iter()
            .map(|s| s.pore_pressure_ratio)
            .fold(f64::NEG_INFINITY, f64::max),
        max_double_amplitude_strain: samples
            .iter()
            .map(|s| s.double_amplitude_strain)
            .fold(0.0, f64::max),
        probe_shear_modulus_pa,
        free_grains,
        height_m,
        drainage: spec.drainage.name(),
        undrained: None,
    }
}

/// The cycle count where `value` first reaches `limit`, interpolated linearly from the record
/// before (cycles); `None` if it never does.
pub fn first_crossing(
    samples: &[ShearSample],
    value: impl Fn(&ShearSample) -> f64,
    limit: f64,
) -> Option<f64> {
    let k = samples.iter().position(|s| value(s) >= limit)?;
    if k == 0 {
        return Some(samples[0].cycles);
    }
    let (a, b) = (&samples[k - 1], &samples[k]);
    let (va, vb) = (value(a), value(b));
    let w = if vb > va {
        ((limit - va) / (vb - va)).clamp(0.0, 1.0)
    } else {
        1.0
    };
    Some(a.cycles + w * (b.cycles - a.cycles))
}

/// r_u at each half cycle (N = 1/2, 1, 3/2, ... up to the last record), where the target shear
/// stress passes zero: the residual excess pore pressure of the cycle, as (N, r_u), r_u
/// interpolated linearly between the records around N.
pub fn half_cycle_pore_pressure(samples: &[ShearSample]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let last = samples.last().map_or(0.0, |s| s.cycles);
    let mut k = 1;
    let mut j = 0;
    loop {
        let n = 0.5 * k as f64;
        if n > last + 1e-9 {
            break;
        }
        while j + 1 < samples.len() && samples[j + 1].cycles < n - 1e-12 {
            j += 1;
        }
        if j + 1 >= samples.len() {
            break;
        }
        let (a, b) = (&samples[j], &samples[j + 1]);
        let w = if b.cycles > a.cycles {
            ((n - a.cycles) / (b.cycles - a.cycles)).clamp(0.0, 1.0)
        } else {
            1.0
        };
        out.push((
            n,
            a.pore_pressure_ratio + w * (b.pore_pressure_ratio - a.pore_pressure_ratio),
        ));
        k += 1;
    }
    out
}

/// Seed, Martin & Lysmer (1976, J. Geotech. Eng. Div. 102(GT4):323, eq. 10) pore-pressure
/// generation curve: r_u = 1/2 + arcsin(2 x^(1/alpha) - 1) / pi with x = N / N_L in [0, 1]
/// (clamped), alpha about 0.7 for sands (0.6-1.0 in their tests).
pub fn seed_pore_pressure_ratio(cycle_ratio: f64, alpha: f64) -> f64 {
    let x = cycle_ratio.clamp(0.0, 1.0);
    0.5 + (2.0 * x.powf(1.0 / alpha) - 1.0).asin() / std::f64::consts::PI
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(cycles: f64, ru: f64, da: f64) -> ShearSample {
        ShearSample {
            time_s: cycles,
            cycles,
            target_shear_stress_pa: 0.0,
            shear_stress_pa: 0.0,
            shear_strain: 0.0,
            double_amplitude_strain: da,
            vertical_stress_pa: 1.0 - ru,
            pore_pressure_ratio: ru,
            pore_pressure_pa: ru,
            total_vertical_stress_change_pa: 0.0,
            mean_stress_pa: 0.0,
            deviatoric_stress_pa: 0.0,
        }
    }

    #[test]
    fn crossings_interpolate_between_records() {
        let s: Vec<_> = (0..=10)
            .map(|k| sample(0.5 * k as f64, 0.1 * k as f64, 0.01 * k as f64))
            .collect();
        let n = first_crossing(&s, |x| x.pore_pressure_ratio, 0.95).unwrap();
        assert!((n - 4.75).abs() < 1e-9, "{n}");
        assert_eq!(first_crossing(&s, |x| x.double_amplitude_strain, 0.2), None);
        let h = half_cycle_pore_pressure(&s);
        assert_eq!(h.len(), 10);
        assert!((h[1].0 - 1.0).abs() < 1e-12 && (h[1].1 - 0.2).abs() < 1e-12);
    }

    #[test]
    fn seed_curve_passes_its_anchor_points() {
        assert!(seed_pore_pressure_ratio(0.0, 0.7).abs() < 1e-12);
        assert!((seed_pore_pressure_ratio(1.0, 0.7) - 1.0).abs() < 1e-12);
        // alpha = 1: r_u = 1/2 at x = 1/2.
        assert!((seed_pore_pressure_ratio(0.5, 1.0) - 0.5).abs() < 1e-12);
        // alpha = 0.7: r_u = 1/2 where x^(1/0.7) = 1/2, x = 0.5^0.7 = 0.616.
        assert!((seed_pore_pressure_ratio(0.5f64.powf(0.7), 0.7) - 0.5).abs() < 1e-12);
    }
}
