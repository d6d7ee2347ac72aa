//! Summaries of a recorded run: per layer (sigma'_v0, peak r_u, time to r_u = 0.9,
//! coordination, peak shear strain) and for the whole column (settlement, spectral ratio).

use serde::{Deserialize, Serialize};

use super::{spectral_ratio, LayerRecorder, Sample, SpectralOptions, SpectralRatio};
use crate::SoilError;

impl LayerRecorder {
    /// Summary values; `spectral` sets the band of the surface-to-base spectral ratio (`None`:
    /// no spectral ratio).
    pub fn summary(&self, spectral: Option<&SpectralOptions>) -> Result<ShakingSummary, SoilError> {
        let s = &self.samples;
        if s.is_empty() {
            return Err(SoilError::InvalidRequest("no records".into()));
        }
        let n = self.layers.count;
        let layers: Vec<LayerSummary> = (0..n)
            .map(|k| {
                let mut peak: Option<f64> = None;
                let mut t09: Option<f64> = None;
                let mut min_z = f64::INFINITY;
                let mut peak_strain: f64 = 0.0;
                for (i, rec) in s.iter().enumerate() {
                    let l = &rec.layers[k];
                    if let Some(r) = l.pore_pressure_ratio {
                        peak = Some(peak.map_or(r, |p: f64| p.max(r)));
                        if t09.is_none() && r >= 0.9 {
                            t09 = Some(
                                match i.checked_sub(1).and_then(|j| {
                                    s[j].layers[k].pore_pressure_ratio.map(|r0| (j, r0))
                                }) {
                                    Some((j, r0)) if r > r0 => {
                                        s[j].time_s
                                            + (0.9 - r0) / (r - r0) * (rec.time_s - s[j].time_s)
                                    }
                                    _ => rec.time_s,
                                },
                            );
                        }
                    }
                    min_z = min_z.min(l.state.coordination);
                    peak_strain = peak_strain.max(l.shear_strain.abs());
                }
                let first = &s[0].layers[k];
                LayerSummary {
                    z_mid_m: self.layers.mid_m(k),
                    initial_vertical_effective_stress_pa: first.state.vertical_effective_stress_pa,
                    peak_pore_pressure_ratio: peak,
                    time_to_pore_pressure_ratio_0_9_s: t09,
                    initial_coordination: first.state.coordination,
                    min_coordination: min_z,
                    peak_shear_strain: peak_strain,
                }
            })
            .collect();
        let mean_z = |rec: &Sample| {
            let (mut zs, mut g) = (0.0, 0usize);
            for l in &rec.layers {
                zs += l.state.coordination * l.state.grains as f64;
                g += l.state.grains;
            }
            if g > 0 {
                zs / g as f64
            } else {
                0.0
            }
        };
        let min_coordination = s.iter().map(mean_z).fold(f64::INFINITY, f64::min);
        let spectral_ratio = match spectral {
            Some(opt) if s.len() >= 4 => {
                let times: Vec<f64> = s.iter().map(|r| r.time_s).collect();
                let surface = self.layer_acceleration_m_s2(self.top_layer);
                let base: Vec<f64> = s.iter().map(|r| r.base.acceleration_m_s2).collect();
                Some(spectral_ratio(&times, &surface, &base, opt)?)
            }
            _ => None,
        };
        Ok(ShakingSummary {
            layers,
            initial_coordination: mean_z(&s[0]),
            min_coordination,
            final_settlement_m: s[s.len() - 1].surface_settlement_m,
            spectral_ratio,
        })
    }
}

/// Summary of one layer over the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LayerSummary {
    /// Mid-height (m).
    pub z_mid_m: f64,
    /// sigma'_v0 (Pa).
    pub initial_vertical_effective_stress_pa: f64,
    /// Peak r_u (-).
    pub peak_pore_pressure_ratio: Option<f64>,
    /// First time r_u reaches 0.9 (s), linearly interpolated between records; `None` if never.
    pub time_to_pore_pressure_ratio_0_9_s: Option<f64>,
    /// Coordination at the first record (-).
    pub initial_coordination: f64,
    /// Smallest coordination over the records (-).
    pub min_coordination: f64,
    /// Largest |shear strain| (-).
    pub peak_shear_strain: f64,
}

/// Per-run summary values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShakingSummary {
    /// Per layer, bottom first.
    pub layers: Vec<LayerSummary>,
    /// Grain-weighted mean coordination of all layers at the first record (-).
    pub initial_coordination: f64,
    /// Smallest grain-weighted mean coordination of all layers over the records (-).
    pub min_coordination: f64,
    /// Surface settlement at the last record (m).
    pub final_settlement_m: f64,
    /// Surface-to-base spectral ratio of the laboratory accelerations.
    pub spectral_ratio: Option<SpectralRatio>,
}
