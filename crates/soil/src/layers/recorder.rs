//! The recorder of layer samples: per record, the slab values with the derived excess pore
//! pressure, r_u (by the buoyant geostatic sigma'_v0), the Love-Weber stress-reduction ratio,
//! Lagrangian velocity and displacement, shear and volumetric strain, and the surface
//! settlement; its time filtering and the layer accelerations.

use quicksand_dem::{Motion, System};
use serde::{Deserialize, Serialize};

use super::{BaseState, Frame, LayerState, Layers};
use crate::SoilError;

/// One layer in one record, with the derived quantities.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LayerSample {
    /// The slab values.
    pub state: LayerState,
    /// Excess pore pressure: pore pressure less the first record's (Pa).
    pub excess_pore_pressure_pa: f64,
    /// Excess of the pore pressure the skeleton carries, (1 - a_c) u less the first record's,
    /// with a_c the layer's [`LayerState::contact_area_ratio`] (Pa): Skempton's (1960) part of
    /// the pore pressure in sigma = sigma' + (1 - a_c) u, the part that the lattice's pressure
    /// exerts on the grains.
    pub skeleton_excess_pore_pressure_pa: f64,
    /// r_u = skeleton excess / sigma'_v0 (-), sigma'_v0 the buoyant geostatic stress of the
    /// layer at the first record ([`LayerState::buoyant_overburden_pa`]); `None` where
    /// sigma'_v0 <= 0. It is 1 where the pore pressure carries the whole buoyant weight above
    /// (docs/soil.md, section 4).
    pub pore_pressure_ratio: Option<f64>,
    /// 1 - sigma'_v / sigma'_v0 with both the Love-Weber contact stress sigma'_zz, sigma'_v0 at
    /// the first record (-): the loss of effective stress that r_u measures through the pore
    /// pressure, measured through the skeleton instead; `None` where that sigma'_v0 <= 0.
    pub stress_reduction_ratio: Option<f64>,
    /// Mean laboratory x velocity of the layer's (Lagrangian) grains (m/s).
    pub velocity_x_lab_m_s: f64,
    /// Mean x displacement of the layer's grains relative to the base since the first record
    /// (m).
    pub displacement_x_rel_m: f64,
    /// Shear strain gamma_xz (-) from the displacement profile (see
    /// [`LayerRecorder::record`]).
    pub shear_strain: f64,
    /// Volumetric strain from the slab porosity, (n0 - n) / (1 - n) (-, compression positive).
    pub volumetric_strain: f64,
}

/// One record of all layers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Time (s).
    pub time_s: f64,
    /// The base.
    pub base: BaseState,
    /// Layers, bottom first.
    pub layers: Vec<LayerSample>,
    /// Surface settlement: mean downward displacement of the grains of the top layer since
    /// the first record (m).
    pub surface_settlement_m: f64,
}

/// Time-history recorder of layer measurements.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LayerRecorder {
    pub(super) layers: Layers,
    frame: Frame,
    /// Per id: Lagrangian layer (None outside), unwrapped x, last wrapped x, initial z.
    tracked: Vec<(Option<usize>, f64, f64, f64)>,
    /// Mass-weighted mean initial height of each layer's grains (m).
    reference_height_m: Vec<f64>,
    pub(super) top_layer: usize,
    pub(super) samples: Vec<Sample>,
    length_x_m: f64,
}

impl LayerRecorder {
    /// A recorder for `layers`; `frame` says whether recorded velocities are laboratory or
    /// relative to the base.
    pub fn new(layers: Layers, frame: Frame) -> Self {
        Self {
            layers,
            frame,
            tracked: Vec::new(),
            reference_height_m: Vec::new(),
            top_layer: layers.count - 1,
            samples: Vec::new(),
            length_x_m: 0.0,
        }
    }

    /// The layers.
    pub fn layers(&self) -> &Layers {
        &self.layers
    }

    /// The records.
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// Records the layer `states` (from [`measure_layers`](super::measure_layers)) of `sys` at
    /// `time_s`. The first record is the reference (sigma'_v0, both the buoyant geostatic one
    /// of r_u and the Love-Weber one of the stress-reduction ratio, initial pore pressure and
    /// porosity, Lagrangian layer membership). Shear strain of layer k: centred difference of
    /// the relative displacement over the layers' mean initial grain heights, with the base
    /// (z_base, u = 0) as the node below the lowest layer and a one-sided difference at the
    /// top. Times must increase.
    pub fn record(
        &mut self,
        time_s: f64,
        sys: &System,
        states: Vec<LayerState>,
        base: BaseState,
    ) -> Result<(), SoilError> {
        if states.len() != self.layers.count {
            return Err(SoilError::InvalidRequest(format!(
                "{} layer states for {} layers",
                states.len(),
                self.layers.count
            )));
        }
        if let Some(last) = self.samples.last() {
            if !(time_s > last.time_s) {
                return Err(SoilError::InvalidRequest(format!(
                    "record times must increase: {time_s} s after {} s",
                    last.time_s
                )));
            }
        }
        let p = sys.particles();
        let first = self.samples.is_empty();
        if first {
            self.length_x_m = sys.periodic_box().length_x_m;
            self.tracked = vec![(None, 0.0, 0.0, 0.0); p.len()];
            let mut zsum = vec![(0.0, 0usize, 0.0); self.layers.count];
            for i in 0..p.len() {
                let x = p.position_m[i];
                let layer = if matches!(p.motion[i], Motion::Free) {
                    self.layers.index_of(x.z)
                } else {
                    None
                };
                if let Some(k) = layer {
                    zsum[k].0 += p.mass_kg[i] * x.z;
                    zsum[k].1 += 1;
                    zsum[k].2 += p.mass_kg[i];
                }
                self.tracked[p.id[i] as usize] = (layer, 0.0, x.x, x.z);
            }
            self.reference_height_m = zsum
                .iter()
                .enumerate()
                .map(
                    |(k, &(s, n, m))| {
                        if n > 0 {
                            s / m
                        } else {
                            self.layers.mid_m(k)
                        }
                    },
                )
                .collect();
            self.top_layer = (0..self.layers.count)
                .rev()
                .find(|&k| zsum[k].1 > 0)
                .unwrap_or(self.layers.count - 1);
        } else if self.tracked.len() != p.len() {
            return Err(SoilError::InvalidRequest(format!(
                "the system has {} grains, the first record had {}",
                p.len(),
                self.tracked.len()
            )));
        }
        let lx = self.length_x_m;
        let n = self.layers.count;
        let (mut vel, mut disp, mut mass) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut settle, mut n_top) = (0.0, 0usize);
        for i in 0..p.len() {
            let t = &mut self.tracked[p.id[i] as usize];
            let x = p.position_m[i];
            let mut d = x.x - t.2;
            d -= lx * (d / lx).round();
            t.1 += d;
            t.2 = x.x;
            if let Some(k) = t.0 {
                let m = p.mass_kg[i];
                vel[k] += m * p.velocity_m_s[i].x;
                disp[k] += m * t.1;
                mass[k] += m;
                if k == self.top_layer {
                    settle += t.3 - x.z;
                    n_top += 1;
                }
            }
        }
        let base_u0 = self
            .samples
            .first()
            .map(|s| s.base.displacement_m)
            .unwrap_or(base.displacement_m);
        let mut u_rel = vec![0.0; n];
        let mut v_lab = vec![0.0; n];
        for k in 0..n {
            if mass[k] > 0.0 {
                let v = vel[k] / mass[k];
                v_lab[k] = match self.frame {
                    Frame::Laboratory => v,
                    Frame::Base => v + base.velocity_m_s,
                };
                // In the laboratory frame the grains' displacement includes the base's since
                // the first record.
                u_rel[k] = match self.frame {
                    Frame::Laboratory => disp[k] / mass[k] - (base.displacement_m - base_u0),
                    Frame::Base => disp[k] / mass[k],
                };
            }
        }
        let zb = self.layers.z_base_m;
        let zr = &self.reference_height_m;
        let strain: Vec<f64> = (0..n)
            .map(|k| {
                let (z_lo, u_lo) = if k == 0 {
                    (zb, 0.0)
                } else {
                    (zr[k - 1], u_rel[k - 1])
                };
                let (z_hi, u_hi) = if k + 1 < n {
                    (zr[k + 1], u_rel[k + 1])
                } else {
                    (zr[k], u_rel[k])
                };
                if z_hi > z_lo {
                    (u_hi - u_lo) / (z_hi - z_lo)
                } else {
                    0.0
                }
            })
            .collect();
        let reference: Vec<LayerState> = match self.samples.first() {
            Some(s) => s.layers.iter().map(|l| l.state).collect(),
            None => states.clone(),
        };
        let layers = states
            .iter()
            .zip(&reference)
            .enumerate()
            .map(|(k, (s, r))| {
                let excess = s.pore_pressure_pa - r.pore_pressure_pa;
                let skeleton = skeleton_pressure_pa(s) - skeleton_pressure_pa(r);
                LayerSample {
                    state: *s,
                    excess_pore_pressure_pa: excess,
                    skeleton_excess_pore_pressure_pa: skeleton,
                    pore_pressure_ratio: pore_pressure_ratio(skeleton, r),
                    stress_reduction_ratio: stress_reduction_ratio(s, r),
                    velocity_x_lab_m_s: v_lab[k],
                    displacement_x_rel_m: u_rel[k],
                    shear_strain: strain[k],
                    volumetric_strain: if s.porosity < 1.0 {
                        (r.porosity - s.porosity) / (1.0 - s.porosity)
                    } else {
                        0.0
                    },
                }
            })
            .collect();
        self.samples.push(Sample {
            time_s,
            base,
            layers,
            surface_settlement_m: if n_top > 0 {
                settle / n_top as f64
            } else {
                0.0
            },
        });
        Ok(())
    }

    /// A copy whose pore pressure, excess pore pressures, r_u, effective stresses and
    /// stress-reduction ratio are low-pass filtered in time (the skeleton's pore pressure
    /// (1 - a_c) u filtered as one series, a_c left as recorded): two passes of a centred moving average over `window_s` (a
    /// triangular kernel of total width 2 `window_s`, shortened at the ends of the record),
    /// the reference values (first record) kept. The lattice fluid is compressible, so the
    /// column rings at its acoustic frequency (quarter wave over the lattice height, at the
    /// undrained P-wave speed, see `crate::column`); a window of one acoustic period puts the
    /// filter's zeros on that mode and its harmonics and passes the loading frequency when the
    /// two are well apart. `window_s <= 0` returns an unfiltered copy.
    pub fn smoothed(&self, window_s: f64) -> LayerRecorder {
        let mut out = self.clone();
        if !(window_s > 0.0) || self.samples.len() < 3 {
            return out;
        }
        let t: Vec<f64> = self.samples.iter().map(|s| s.time_s).collect();
        let smooth = |x: &[f64]| moving_average(&moving_average(x, &t, window_s), &t, window_s);
        for k in 0..self.layers.count {
            let series = |f: &dyn Fn(&LayerState) -> f64| -> Vec<f64> {
                self.samples.iter().map(|s| f(&s.layers[k].state)).collect()
            };
            let p = smooth(&series(&|l| l.pore_pressure_pa));
            let psk = smooth(&series(&skeleton_pressure_pa));
            let sv = smooth(&series(&|l| l.vertical_effective_stress_pa));
            let sh = smooth(&series(&|l| l.horizontal_effective_stress_pa));
            let r = self.samples[0].layers[k].state;
            for (i, s) in out.samples.iter_mut().enumerate() {
                let l = &mut s.layers[k];
                l.state.pore_pressure_pa = p[i];
                l.state.vertical_effective_stress_pa = sv[i];
                l.state.horizontal_effective_stress_pa = sh[i];
                l.excess_pore_pressure_pa = p[i] - r.pore_pressure_pa;
                l.skeleton_excess_pore_pressure_pa = psk[i] - skeleton_pressure_pa(&r);
                l.pore_pressure_ratio = pore_pressure_ratio(l.skeleton_excess_pore_pressure_pa, &r);
                l.stress_reduction_ratio = stress_reduction_ratio(&l.state, &r);
            }
        }
        out
    }

    /// Laboratory x acceleration of layer `k` at every record (m/s^2): centred differences of
    /// its velocity (one-sided at the ends); empty for fewer than two records.
    pub fn layer_acceleration_m_s2(&self, k: usize) -> Vec<f64> {
        let s = &self.samples;
        let n = s.len();
        if n < 2 || k >= self.layers.count {
            return Vec::new();
        }
        let v = |i: usize| s[i].layers[k].velocity_x_lab_m_s;
        (0..n)
            .map(|i| {
                let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
                (v(b) - v(a)) / (s[b].time_s - s[a].time_s)
            })
            .collect()
    }
}

/// The pore pressure the skeleton carries, (1 - a_c) u (Pa), of a layer state.
fn skeleton_pressure_pa(state: &LayerState) -> f64 {
    (1.0 - state.contact_area_ratio) * state.pore_pressure_pa
}

/// r_u = `excess_pa` / sigma'_v0 (-) with sigma'_v0 the buoyant overburden of the `reference`
/// (first) record; `None` where it is not positive.
fn pore_pressure_ratio(excess_pa: f64, reference: &LayerState) -> Option<f64> {
    let s0 = reference.buoyant_overburden_pa;
    (s0 > 0.0).then(|| excess_pa / s0)
}

/// 1 - sigma'_v / sigma'_v0 (-), both the Love-Weber sigma'_zz, of `state` against the
/// `reference` (first) record; `None` where sigma'_v0 is not positive.
fn stress_reduction_ratio(state: &LayerState, reference: &LayerState) -> Option<f64> {
    let s0 = reference.vertical_effective_stress_pa;
    (s0 > 0.0).then(|| 1.0 - state.vertical_effective_stress_pa / s0)
}

/// Centred moving average of `x` (samples at increasing times `t`) over the records within
/// +-`window_s` / 2 of each; O(n) with running sums, non-finite values left out.
pub(super) fn moving_average(x: &[f64], t: &[f64], window_s: f64) -> Vec<f64> {
    let n = x.len();
    let (mut lo, mut hi) = (0usize, 0usize);
    let (mut sum, mut count) = (0.0, 0usize);
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        while hi < n && t[hi] <= t[i] + 0.5 * window_s {
            if x[hi].is_finite() {
                sum += x[hi];
                count += 1;
            }
            hi += 1;
        }
        while t[lo] < t[i] - 0.5 * window_s {
            if x[lo].is_finite() {
                sum -= x[lo];
                count -= 1;
            }
            lo += 1;
        }
        out.push(if count > 0 { sum / count as f64 } else { x[i] });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layers::{measure_layers, test_deposit, D_M, HISTORY_COLUMNS};

    #[test]
    fn recorder_derives_ratio_strain_settlement_and_times() {
        let mut d = test_deposit();
        let st = d.stats;
        let layers = Layers::new(0.0, st.surface_height_m, 2.0 * D_M).unwrap();
        let mut rec = LayerRecorder::new(layers, Frame::Laboratory);
        // The test deposit settled under its buoyant weight as a reduced gravity, without
        // fluid: its overburden needs no fluid density.
        let s0 = measure_layers(&d.system, &layers, None, 0.0).unwrap();
        rec.record(0.0, &d.system, s0.clone(), BaseState::default())
            .unwrap();
        let with_pressure = |sys: &System, f: f64| {
            let p: Vec<(f64, usize)> = s0
                .iter()
                .map(|l| (f * l.buoyant_overburden_pa, 1))
                .collect();
            measure_layers(sys, &layers, Some(&p), 0.0).unwrap()
        };
        let (gamma, shift, v, sink) = (0.01, 2.5e-3, 0.03, 1e-4);
        {
            let p = d.system.particles_mut();
            for i in 0..p.len() {
                if matches!(p.motion[i], Motion::Free) {
                    p.position_m[i].x += gamma * p.position_m[i].z + shift;
                    p.velocity_m_s[i].x = v;
                }
            }
        }
        d.system.invalidate();
        let base = BaseState {
            acceleration_m_s2: 0.0,
            velocity_m_s: v,
            displacement_m: shift,
        };
        let s1 = with_pressure(&d.system, 0.5);
        rec.record(1.0, &d.system, s1, base).unwrap();
        {
            let p = d.system.particles_mut();
            for i in 0..p.len() {
                if matches!(p.motion[i], Motion::Free) {
                    p.position_m[i].z -= sink;
                }
            }
        }
        d.system.invalidate();
        let s2 = with_pressure(&d.system, 1.0);
        rec.record(2.0, &d.system, s2, base).unwrap();
        let last = &rec.samples()[1];
        for l in &last.layers {
            assert!((l.shear_strain - gamma).abs() < 1e-9, "{}", l.shear_strain);
            assert!((l.velocity_x_lab_m_s - v).abs() < 1e-12);
            if let Some(r) = l.pore_pressure_ratio {
                assert!((r - 0.5).abs() < 1e-12);
            }
        }
        // r_u is by the first record's geostatic stress, the stress-reduction ratio by its
        // Love-Weber stress, in every record.
        for rec_k in rec.samples() {
            for (l, r) in rec_k.layers.iter().zip(&s0) {
                if r.buoyant_overburden_pa > 0.0 {
                    let ru = l.excess_pore_pressure_pa / r.buoyant_overburden_pa;
                    assert_eq!(l.pore_pressure_ratio, Some(ru));
                }
                if r.vertical_effective_stress_pa > 0.0 {
                    let lw =
                        1.0 - l.state.vertical_effective_stress_pa / r.vertical_effective_stress_pa;
                    assert_eq!(l.stress_reduction_ratio, Some(lw));
                }
            }
        }
        let sum = rec.summary(None).unwrap();
        assert!((sum.final_settlement_m - sink).abs() < 1e-12);
        for l in &sum.layers {
            if l.sigma_v0_geostatic_pa > 0.0 {
                assert!((l.peak_pore_pressure_ratio.unwrap() - 1.0).abs() < 1e-12);
                let t = l.time_to_pore_pressure_ratio_0_9_s.unwrap();
                assert!((t - 1.8).abs() < 1e-12, "{t}");
            }
            assert!((l.peak_shear_strain - gamma).abs() < 1e-9);
        }
        assert!(sum.min_coordination <= sum.initial_coordination);
        assert!(rec.record(1.5, &d.system, s0.clone(), base).is_err());
        let mut csv = Vec::new();
        rec.write_history_csv(&mut csv).unwrap();
        let text = String::from_utf8(csv).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 1 + 3 * layers.count);
        assert!(lines
            .iter()
            .all(|l| l.split(',').count() == HISTORY_COLUMNS.len()));
        let acc = rec.layer_acceleration_m_s2(0);
        assert_eq!(acc.len(), 3);
        // The settled grains' residual velocities are tiny against v.
        assert!((acc[0] - v).abs() < 1e-3 * v, "{}", acc[0]);
    }
}
