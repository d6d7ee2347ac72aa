//! The dissipation of the column's excess pore pressure after the shaking: how much of it has
//! drained, the times to 50 % and 90 % and the criterion that ends a run once reconsolidation
//! is (nearly) complete.
//!
//! **The measure.** The column's excess pore pressure is the depth mean over the layers (all of
//! one thickness, so the mean is the depth integral over the deposit's height) of the layers'
//! excess lattice pressure, `excess_pore_pressure_pa` (the pore water's own pressure, not the
//! skeleton's part (1 - a_c) u of r_u), filtered as the layer records are
//! ([`LayerRecorder::smoothed`]: two passes of a centred moving average over the pore-pressure
//! window). Its dissipated fraction at time t is 1 - u(t) / u_peak(t), u_peak(t) the largest
//! value from the end of the shaking to t: the average degree of consolidation U of Terzaghi's
//! theory (U = 1 - integral of u dz / integral of u_0 dz; Craig's Soil Mechanics, 8th ed.,
//! Eq. 7.23) with the peak after the shaking as u_0 (the middle of a liquefied column keeps
//! rising for a while after the base stops, fed by the water from below).
//!
//! **Only settled values count.** A filtered value is final once the records reach one window
//! past it (each pass reaches half a window to either side); later records would still change
//! the ones after that. So the measure is evaluated on the records with t + window < t_last,
//! and its value at a record is a pure function of the records taken so far: a run that
//! evaluates it at every record, stopped and resumed from a checkpoint of its records, decides
//! at the same record.

use serde::{Deserialize, Serialize};

use super::recorder::moving_average;
use super::LayerRecorder;

/// The dissipation of the column's excess pore pressure after the shaking (module
/// documentation); times are model times from the start of the run (s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Dissipation {
    /// End of the shaking (s).
    pub shaking_end_s: f64,
    /// Time of the largest filtered depth-mean excess pore pressure at or after the end of the
    /// shaking (s).
    pub peak_time_s: f64,
    /// That largest value (Pa), the reference of the dissipated fraction.
    pub peak_excess_pore_pressure_pa: f64,
    /// The last record whose filtered value is final (s): about one filter window before the
    /// last record.
    pub time_s: f64,
    /// The filtered depth-mean excess pore pressure then (Pa).
    pub excess_pore_pressure_pa: f64,
    /// Its dissipated fraction then, 1 - u / u_peak (-): 0 at the peak, 1 fully drained, never
    /// negative (the peak is the running maximum).
    pub dissipated_fraction: f64,
    /// Time after the end of the shaking at which the dissipated fraction first reaches 0.5
    /// (s); `None` if not yet.
    pub time_to_50_percent_s: Option<f64>,
    /// Time after the end of the shaking at which it first reaches 0.9 (s); `None` if not yet.
    pub time_to_90_percent_s: Option<f64>,
}

/// The filtered depth-mean excess pore pressure of the final records at or after the end of the
/// shaking, with its running peak (module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct DissipationHistory {
    shaking_end_s: f64,
    times_s: Vec<f64>,
    excess_pa: Vec<f64>,
    peak_pa: Vec<f64>,
    peak_index: Vec<usize>,
}

impl DissipationHistory {
    /// Record times (s).
    pub fn times_s(&self) -> &[f64] {
        &self.times_s
    }

    /// Filtered depth-mean excess pore pressure at each record (Pa).
    pub fn excess_pore_pressure_pa(&self) -> &[f64] {
        &self.excess_pa
    }

    /// Dissipated fraction 1 - u / u_peak at record `i` (-); `None` while the peak is not
    /// positive (no excess pore pressure to dissipate).
    pub fn dissipated_fraction(&self, i: usize) -> Option<f64> {
        let peak = *self.peak_pa.get(i)?;
        (peak > 0.0).then(|| 1.0 - self.excess_pa[i] / peak)
    }

    /// The first record time (s) at which the dissipated fraction reaches `fraction`; `None`
    /// if it has not yet.
    pub fn time_reaching_s(&self, fraction: f64) -> Option<f64> {
        (0..self.times_s.len())
            .find(|&i| self.dissipated_fraction(i).is_some_and(|f| f >= fraction))
            .map(|i| self.times_s[i])
    }

    /// The summary values; `None` without a final record after the shaking or without a
    /// positive excess pore pressure to dissipate.
    pub fn summary(&self) -> Option<Dissipation> {
        let last = self.times_s.len().checked_sub(1)?;
        let fraction = self.dissipated_fraction(last)?;
        let after = |f: f64| self.time_reaching_s(f).map(|t| t - self.shaking_end_s);
        let p = self.peak_index[last];
        Some(Dissipation {
            shaking_end_s: self.shaking_end_s,
            peak_time_s: self.times_s[p],
            peak_excess_pore_pressure_pa: self.peak_pa[last],
            time_s: self.times_s[last],
            excess_pore_pressure_pa: self.excess_pa[last],
            dissipated_fraction: fraction,
            time_to_50_percent_s: after(0.5),
            time_to_90_percent_s: after(0.9),
        })
    }
}

impl LayerRecorder {
    /// The dissipation history after the shaking that ends at model time `shaking_end_s` (s),
    /// the pore pressures filtered over `window_s` (s; <= 0: unfiltered) as by
    /// [`LayerRecorder::smoothed`], on the records whose filtered value is final (module
    /// documentation). O(records).
    pub fn dissipation_history(&self, window_s: f64, shaking_end_s: f64) -> DissipationHistory {
        let s = &self.samples;
        let t: Vec<f64> = s.iter().map(|r| r.time_s).collect();
        let mut out = DissipationHistory {
            shaking_end_s,
            times_s: Vec::new(),
            excess_pa: Vec::new(),
            peak_pa: Vec::new(),
            peak_index: Vec::new(),
        };
        let (Some(first), Some(&t_last)) = (s.first(), t.last()) else {
            return out;
        };
        if t_last < shaking_end_s {
            return out;
        }
        let n = self.layers.count.max(1) as f64;
        let reference: f64 = first
            .layers
            .iter()
            .map(|l| l.state.pore_pressure_pa)
            .sum::<f64>()
            / n;
        let mean: Vec<f64> = s
            .iter()
            .map(|r| {
                r.layers
                    .iter()
                    .map(|l| l.state.pore_pressure_pa)
                    .sum::<f64>()
                    / n
            })
            .collect();
        let filtered = if window_s > 0.0 && s.len() >= 3 {
            moving_average(&moving_average(&mean, &t, window_s), &t, window_s)
        } else {
            mean
        };
        let (mut peak, mut at) = (f64::NEG_INFINITY, 0usize);
        for (&ti, &p) in t.iter().zip(&filtered) {
            if ti < shaking_end_s {
                continue;
            }
            if window_s > 0.0 && ti >= t_last - window_s {
                break;
            }
            let u = p - reference;
            if u > peak {
                peak = u;
                at = out.times_s.len();
            }
            out.times_s.push(ti);
            out.excess_pa.push(u);
            out.peak_pa.push(peak);
            out.peak_index.push(at);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layers::{BaseState, Frame, LayerSample, LayerState, Layers, Sample};

    fn state(p: f64) -> LayerState {
        LayerState {
            z_mid_m: 0.0,
            pore_pressure_pa: p,
            fluid_cells: 1,
            vertical_effective_stress_pa: 0.0,
            horizontal_effective_stress_pa: 0.0,
            shear_stress_xz_pa: 0.0,
            porosity: 0.4,
            coordination: 4.0,
            mechanical_coordination: 4.0,
            grains: 10,
            buoyant_overburden_pa: 100.0,
            contact_area_ratio: 0.0,
        }
    }

    fn sample(t: f64, p: [f64; 2]) -> Sample {
        Sample {
            time_s: t,
            base: BaseState::default(),
            layers: p
                .iter()
                .map(|&p| LayerSample {
                    state: state(p),
                    excess_pore_pressure_pa: 0.0,
                    skeleton_excess_pore_pressure_pa: 0.0,
                    pore_pressure_ratio: None,
                    stress_reduction_ratio: None,
                    velocity_x_lab_m_s: 0.0,
                    displacement_x_rel_m: 0.0,
                    shear_strain: 0.0,
                    volumetric_strain: 0.0,
                })
                .collect(),
            surface_settlement_m: 0.0,
        }
    }

    /// Two layers whose excess pressures (the first record's 5 Pa offset removed) rise linearly
    /// to 100 and 60 Pa at t = 1 s, the end of the shaking, keep rising to t = 1.2 s, then
    /// decay as exp(-(t - 1.2) / 0.5 s); records every 0.01 s to `end_s`.
    fn recorder(end_s: f64) -> LayerRecorder {
        let mut rec = LayerRecorder::new(Layers::new(0.0, 2.0, 1.0).unwrap(), Frame::Base);
        let shape = |t: f64| {
            if t <= 1.2 {
                t / 1.2
            } else {
                (-(t - 1.2) / 0.5).exp()
            }
        };
        let mut i = 0;
        loop {
            let t = i as f64 * 0.01;
            if t > end_s + 1e-9 {
                break;
            }
            let f = shape(t);
            rec.samples
                .push(sample(t, [5.0 + 100.0 * f, 5.0 + 60.0 * f]));
            i += 1;
        }
        rec
    }

    #[test]
    fn the_dissipated_fraction_follows_the_depth_mean_from_its_peak_after_the_shaking() {
        let rec = recorder(3.0);
        // Unfiltered: exactly the synthetic curve, 80 Pa at the peak.
        let h = rec.dissipation_history(0.0, 1.0);
        let d = h.summary().unwrap();
        assert!((d.peak_excess_pore_pressure_pa - 80.0).abs() < 1e-9);
        assert!((d.peak_time_s - 1.2).abs() < 1e-9);
        assert!((d.time_s - 3.0).abs() < 1e-9);
        let expected = 1.0 - (-(3.0 - 1.2) / 0.5f64).exp();
        assert!((d.dissipated_fraction - expected).abs() < 1e-9);
        // 50 % at 1.2 + 0.5 ln 2 = 1.547 s, 90 % at 1.2 + 0.5 ln 10 = 2.351 s: the first
        // records at or after them, 0.55 s and 1.36 s after the shaking.
        assert!(
            (d.time_to_50_percent_s.unwrap() - 0.55).abs() < 1e-9,
            "{d:?}"
        );
        assert!(
            (d.time_to_90_percent_s.unwrap() - 1.36).abs() < 1e-9,
            "{d:?}"
        );
        // Before the peak the fraction is 0: the peak is the running maximum.
        assert_eq!(h.dissipated_fraction(0), Some(0.0));
        // A run not yet past 90 % says so.
        let early = recorder(2.3)
            .dissipation_history(0.0, 1.0)
            .summary()
            .unwrap();
        assert!(early.time_to_90_percent_s.is_none() && early.dissipated_fraction < 0.9);
    }

    #[test]
    fn filtered_values_are_used_once_final_and_do_not_change_with_later_records() {
        let window = 0.1;
        let full = recorder(3.0);
        let h = full.dissipation_history(window, 1.0);
        // The last final record lies more than one window before the last record.
        let d = h.summary().unwrap();
        assert!(
            d.time_s < 3.0 - window && d.time_s > 3.0 - window - 0.0101,
            "{d:?}"
        );
        // The filtered values agree with the smoothed layers' depth mean.
        let smoothed = full.smoothed(window);
        for (i, &t) in h.times_s().iter().enumerate() {
            let s = smoothed
                .samples()
                .iter()
                .find(|s| (s.time_s - t).abs() < 1e-12)
                .unwrap();
            let mean =
                0.5 * (s.layers[0].excess_pore_pressure_pa + s.layers[1].excess_pore_pressure_pa);
            assert!((h.excess_pore_pressure_pa()[i] - mean).abs() < 1e-9);
        }
        // A shorter record gives the same values, bit for bit, where both are final: the
        // decision at a record does not depend on records after it.
        let short = recorder(2.0).dissipation_history(window, 1.0);
        assert!(!short.times_s().is_empty());
        for (i, &t) in short.times_s().iter().enumerate() {
            assert_eq!(t, h.times_s()[i]);
            assert_eq!(
                short.excess_pore_pressure_pa()[i],
                h.excess_pore_pressure_pa()[i]
            );
        }
        assert!(short.times_s().len() < h.times_s().len());
        // Nothing after the shaking yet: no history.
        assert!(recorder(0.9)
            .dissipation_history(window, 1.0)
            .summary()
            .is_none());
    }
}
