//! Summaries of a recorded run: per layer (sigma'_v0 geostatic and Love-Weber, peak r_u, time
//! to r_u = 0.9, peak Love-Weber stress-reduction ratio, coordination, peak shear strain, final
//! volumetric strain) and for the whole column (settlement and volumetric strain, spectral ratio;
//! the dissipation of the excess pore pressure and the stop criterion are added by the run).

use serde::{Deserialize, Serialize};

use super::{spectral_ratio, Dissipation, LayerRecorder, Sample, SpectralOptions, SpectralRatio};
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
                let mut peak_lw: Option<f64> = None;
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
                    if let Some(r) = l.stress_reduction_ratio {
                        peak_lw = Some(peak_lw.map_or(r, |p: f64| p.max(r)));
                    }
                    min_z = min_z.min(l.state.coordination);
                    peak_strain = peak_strain.max(l.shear_strain.abs());
                }
                let first = &s[0].layers[k];
                let last = &s[s.len() - 1].layers[k];
                LayerSummary {
                    z_mid_m: self.layers.mid_m(k),
                    sigma_v0_geostatic_pa: first.state.buoyant_overburden_pa,
                    sigma_v0_love_weber_pa: first.state.vertical_effective_stress_pa,
                    peak_pore_pressure_ratio: peak,
                    time_to_pore_pressure_ratio_0_9_s: t09,
                    peak_stress_reduction_ratio_love_weber: peak_lw,
                    initial_coordination: first.state.coordination,
                    min_coordination: min_z,
                    peak_shear_strain: peak_strain,
                    final_volumetric_strain: last.volumetric_strain,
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
        let settlement = s[s.len() - 1].surface_settlement_m;
        let height = self.layers.top_m() - self.layers.z_base_m;
        Ok(ShakingSummary {
            layers,
            initial_coordination: mean_z(&s[0]),
            min_coordination,
            final_settlement_m: settlement,
            initial_height_m: height,
            final_volumetric_strain: settlement / height,
            spectral_ratio,
            dissipation: None,
            stop: None,
        })
    }
}

/// Summary of one layer over the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LayerSummary {
    /// Mid-height (m).
    pub z_mid_m: f64,
    /// sigma'_v0 of r_u: the buoyant geostatic vertical stress at the layer's mid-height at the
    /// first record (Pa; [`LayerState::buoyant_overburden_pa`](super::LayerState)).
    pub sigma_v0_geostatic_pa: f64,
    /// The Love-Weber contact stress sigma'_zz of the layer at the first record (Pa).
    pub sigma_v0_love_weber_pa: f64,
    /// Peak r_u (-), r_u by the geostatic sigma'_v0.
    pub peak_pore_pressure_ratio: Option<f64>,
    /// First time r_u reaches 0.9 (s), linearly interpolated between records; `None` if never.
    pub time_to_pore_pressure_ratio_0_9_s: Option<f64>,
    /// Peak of 1 - sigma'_v / sigma'_v0, both Love-Weber (-); `None` where sigma'_v0 <= 0.
    pub peak_stress_reduction_ratio_love_weber: Option<f64>,
    /// Coordination at the first record (-).
    pub initial_coordination: f64,
    /// Smallest coordination over the records (-).
    pub min_coordination: f64,
    /// Largest |shear strain| (-).
    pub peak_shear_strain: f64,
    /// Volumetric strain of the layer's fixed slab at the last record, (n0 - n) / (1 - n) from
    /// its porosity (-, compression positive). The top slab's includes the surface falling
    /// through it (its porosity rises as grains leave), so it reads low or negative.
    pub final_volumetric_strain: f64,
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
    /// Surface settlement at the last record (m): the mean drop of the first record's top-layer
    /// grains.
    pub final_settlement_m: f64,
    /// Height of the deposit at the first record, from the base level to the surface (m): the
    /// layers' span.
    pub initial_height_m: f64,
    /// The column's volumetric strain at the last record, settlement / initial height (-,
    /// compression positive): in one-dimensional compression (no lateral strain, the box is
    /// periodic) the volumetric strain is the vertical strain.
    pub final_volumetric_strain: f64,
    /// Surface-to-base spectral ratio of the laboratory accelerations.
    pub spectral_ratio: Option<SpectralRatio>,
    /// The dissipation of the excess pore pressure after the shaking
    /// ([`LayerRecorder::dissipation_history`]); `None` without a final filtered record after
    /// the shaking or without excess pore pressure. Set by the run, which knows the shaking's
    /// end and the filter window.
    #[serde(default)]
    pub dissipation: Option<Dissipation>,
    /// The stop criterion `shaking.stop_at_dissipated_fraction` and whether it ended the run;
    /// `None` without one.
    #[serde(default)]
    pub stop: Option<DissipationStop>,
}

/// A run's stop criterion on the dissipated fraction (`shaking.stop_at_dissipated_fraction`)
/// and its outcome.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DissipationStop {
    /// The fraction of the peak excess pore pressure after the shaking whose dissipation ends
    /// the run (-, in (0, 1)).
    pub dissipated_fraction: f64,
    /// Whether it was reached before `run.steps`.
    pub reached: bool,
    /// Time after the end of the shaking at which it was reached (s); `None` if not.
    pub time_after_shaking_s: Option<f64>,
    /// The fluid step the run ended at: the record at which the criterion was reached, or
    /// `run.steps`.
    pub step: u64,
}
