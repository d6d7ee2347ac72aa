//! Measurements per horizontal layer and their time histories.
//!
//! A deposit is cut into horizontal layers of equal thickness (a few grain diameters: thin
//! enough to resolve the r_u profile, thick enough that each layer holds some tens of grains,
//! which keeps the contact-stress average meaningful). Two kinds of layer membership are used:
//!
//! - **Eulerian** (fixed slabs): excess pore pressure (mean lattice pressure of the fluid cells
//!   whose centre lies in the slab), contact stress tensor (Love-Weber, `dem::measure`, the
//!   branch vectors clipped to the slab), porosity (exact sphere-slab volumes), coordination
//!   number of the grains with centre in the slab;
//! - **Lagrangian** (the grains in each slab at the first record, followed by id): horizontal
//!   velocity and displacement (x unwrapped across the periodic box), from which shear strain
//!   and accelerations follow, and the surface settlement (the grains of the top layer).
//!
//! Shaking is along x. The vertical effective stress is the contact stress sigma'_zz (the
//! lattice carries only the excess pore pressure, gravity being kept out of the fluid), and
//! r_u = u_excess / sigma'_v0 with both at the same layer and sigma'_v0 the first record's
//! sigma'_zz.

use glam::DVec3;
use quicksand_coupling::Grid;
use quicksand_dem::measure::layer_profile;
use quicksand_dem::{Motion, System};
use quicksand_lbm::LatticeD3Q15;
use quicksand_sim::CoupledModel;
use serde::{Deserialize, Serialize};

use crate::SoilError;

/// Equal horizontal layers between a base and a top.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Layers {
    /// Bottom of the lowest layer (m).
    pub z_base_m: f64,
    /// Thickness of each layer (m), > 0.
    pub thickness_m: f64,
    /// Number of layers, >= 1.
    pub count: usize,
}

impl Layers {
    /// Layers from `z_base_m` to `z_top_m` of about `target_thickness_m` each (the count is
    /// rounded, at least 1, and the thickness adjusted to fill the span exactly).
    pub fn new(z_base_m: f64, z_top_m: f64, target_thickness_m: f64) -> Result<Self, SoilError> {
        if !(z_top_m > z_base_m && z_base_m.is_finite() && z_top_m.is_finite()) {
            return Err(SoilError::InvalidRequest(format!(
                "layers need finite z_base < z_top, got {z_base_m} .. {z_top_m}"
            )));
        }
        if !(target_thickness_m > 0.0 && target_thickness_m.is_finite()) {
            return Err(SoilError::InvalidParameter {
                name: "target_thickness_m",
                value: target_thickness_m,
                reason: "must be finite and > 0",
            });
        }
        let span = z_top_m - z_base_m;
        let count = ((span / target_thickness_m).round() as usize).clamp(1, 100_000);
        Ok(Self {
            z_base_m,
            thickness_m: span / count as f64,
            count,
        })
    }

    /// Bottom and top of layer `k` (m).
    pub fn bounds_m(&self, k: usize) -> (f64, f64) {
        let lo = self.z_base_m + k as f64 * self.thickness_m;
        (lo, lo + self.thickness_m)
    }

    /// Mid-height of layer `k` (m).
    pub fn mid_m(&self, k: usize) -> f64 {
        self.z_base_m + (k as f64 + 0.5) * self.thickness_m
    }

    /// Top of the highest layer (m).
    pub fn top_m(&self) -> f64 {
        self.z_base_m + self.count as f64 * self.thickness_m
    }

    /// The layer containing height `z_m` (bottom inclusive), if any.
    pub fn index_of(&self, z_m: f64) -> Option<usize> {
        let f = (z_m - self.z_base_m) / self.thickness_m;
        if f >= 0.0 && f < self.count as f64 {
            Some((f as usize).min(self.count - 1))
        } else {
            None
        }
    }
}

/// One layer at one time (Eulerian slab values).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LayerState {
    /// Mid-height (m).
    pub z_mid_m: f64,
    /// Mean lattice pressure of the slab's fluid cells relative to the reference density (Pa);
    /// 0 without a lattice.
    pub pore_pressure_pa: f64,
    /// Fluid cells averaged.
    pub fluid_cells: usize,
    /// Vertical effective stress sigma'_zz from the contact stress tensor (Pa, compression
    /// positive).
    pub vertical_effective_stress_pa: f64,
    /// Horizontal effective stress (sigma'_xx + sigma'_yy) / 2 (Pa).
    pub horizontal_effective_stress_pa: f64,
    /// Shear stress tau_xz = (sigma_xz + sigma_zx) / 2 (Pa).
    pub shear_stress_xz_pa: f64,
    /// Porosity (-).
    pub porosity: f64,
    /// Mean contacts per grain with centre in the slab (-).
    pub coordination: f64,
    /// Coordination without rattlers (Thornton 2000) (-).
    pub mechanical_coordination: f64,
    /// Grains with centre in the slab.
    pub grains: usize,
}

/// Mean lattice pressure (Pa, relative to the reference density) and fluid-cell count per layer.
/// Node (i, j, k) sits at `grid.origin_m + (i + 1/2, j + 1/2, k + 1/2) dx`.
pub fn layer_pore_pressure_pa(
    lattice: &LatticeD3Q15,
    grid: &Grid,
    layers: &Layers,
) -> Vec<(f64, usize)> {
    let dims = lattice.dims();
    let dx = grid.units.dx_m;
    let mut sum = vec![0.0; layers.count];
    let mut cells = vec![0usize; layers.count];
    for z in 0..dims.nz {
        let zc = grid.origin_m.z + (z as f64 + 0.5) * dx;
        let Some(k) = layers.index_of(zc) else {
            continue;
        };
        for y in 0..dims.ny {
            for x in 0..dims.nx {
                let c = dims.index(x, y, z);
                if lattice.is_solid(c) {
                    continue;
                }
                let rho = lattice.moments(c).density;
                sum[k] += grid.units.pressure_pa((rho - 1.0) / 3.0);
                cells[k] += 1;
            }
        }
    }
    sum.iter()
        .zip(&cells)
        .map(|(s, &n)| (if n > 0 { s / n as f64 } else { 0.0 }, n))
        .collect()
}

/// The Eulerian layer values of a grain system; `pore_pressure` gives (Pa, fluid cells) per
/// layer (e.g. from [`layer_pore_pressure_pa`]), `None` for a dry system.
pub fn measure_layers(
    sys: &System,
    layers: &Layers,
    pore_pressure: Option<&[(f64, usize)]>,
) -> Result<Vec<LayerState>, SoilError> {
    if let Some(p) = pore_pressure {
        if p.len() != layers.count {
            return Err(SoilError::InvalidRequest(format!(
                "{} pore pressures for {} layers",
                p.len(),
                layers.count
            )));
        }
    }
    let prof = layer_profile(sys, layers.z_base_m, layers.top_m(), layers.count)?;
    Ok(prof
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let (p, n) = pore_pressure.map(|p| p[k]).unwrap_or((0.0, 0));
            LayerState {
                z_mid_m: layers.mid_m(k),
                pore_pressure_pa: p,
                fluid_cells: n,
                vertical_effective_stress_pa: s.stress_pa[2][2],
                horizontal_effective_stress_pa: 0.5 * (s.stress_pa[0][0] + s.stress_pa[1][1]),
                shear_stress_xz_pa: 0.5 * (s.stress_pa[0][2] + s.stress_pa[2][0]),
                porosity: s.porosity,
                coordination: s.coordination.mean,
                mechanical_coordination: s.coordination.mechanical,
                grains: s.coordination.grains,
            }
        })
        .collect())
}

/// [`measure_layers`] of a coupled model, with the pore pressure from its lattice.
pub fn measure_model(model: &CoupledModel, layers: &Layers) -> Result<Vec<LayerState>, SoilError> {
    let p = layer_pore_pressure_pa(model.lattice(), model.coupling().grid(), layers);
    measure_layers(model.grains(), layers, Some(&p))
}

/// Buoyant overburden (Pa) at height `z_m`: the buoyant weight (1 - rho_f / rho_s) m |g| of the
/// free grains with centre above z, over the cross-section; the geostatic sigma'_v to compare
/// the contact stress with.
pub fn buoyant_overburden_pa(
    sys: &System,
    z_m: f64,
    fluid_density_kg_m3: f64,
    gravity_m_s2: f64,
) -> f64 {
    let p = sys.particles();
    let b = sys.periodic_box();
    let mut w = 0.0;
    for i in 0..p.len() {
        if matches!(p.motion[i], Motion::Free) && p.position_m[i].z > z_m {
            let v = 4.0 / 3.0 * std::f64::consts::PI * p.radius_m[i].powi(3);
            w += (p.mass_kg[i] - fluid_density_kg_m3 * v) * gravity_m_s2;
        }
    }
    w / (b.length_x_m * b.length_y_m)
}

/// The frame the grain velocities are expressed in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Frame {
    /// The base moves; velocities are laboratory ones.
    #[default]
    Laboratory,
    /// The base is at rest; velocities are relative to it (base-frame inertial loads).
    Base,
}

/// The base's laboratory motion along x at a record time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct BaseState {
    /// Acceleration (m/s^2).
    pub acceleration_m_s2: f64,
    /// Velocity (m/s).
    pub velocity_m_s: f64,
    /// Displacement (m).
    pub displacement_m: f64,
}

impl BaseState {
    /// From an (acceleration, velocity, displacement) triple such as
    /// [`crate::excitation::Excitation::state`].
    pub fn from_tuple(s: (f64, f64, f64)) -> Self {
        Self {
            acceleration_m_s2: s.0,
            velocity_m_s: s.1,
            displacement_m: s.2,
        }
    }
}

/// One layer in one record, with the derived quantities.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LayerSample {
    /// The slab values.
    pub state: LayerState,
    /// Excess pore pressure: pore pressure less the first record's (Pa).
    pub excess_pore_pressure_pa: f64,
    /// r_u = excess / sigma'_v0 (-); `None` where sigma'_v0 <= 0.
    pub pore_pressure_ratio: Option<f64>,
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
    layers: Layers,
    frame: Frame,
    /// Per id: Lagrangian layer (None outside), unwrapped x, last wrapped x, initial z.
    tracked: Vec<(Option<usize>, f64, f64, f64)>,
    /// Mass-weighted mean initial height of each layer's grains (m).
    reference_height_m: Vec<f64>,
    top_layer: usize,
    samples: Vec<Sample>,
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

    /// Records a coupled model (time from the model).
    pub fn record_model(&mut self, model: &CoupledModel, base: BaseState) -> Result<(), SoilError> {
        let states = measure_model(model, &self.layers)?;
        self.record(model.time_s(), model.grains(), states, base)
    }

    /// Records the layer `states` (from [`measure_layers`]) of `sys` at `time_s`. The first
    /// record is the reference (sigma'_v0, initial pore pressure and porosity, Lagrangian layer
    /// membership). Shear strain of layer k: centred difference of the relative displacement
    /// over the layers' mean initial grain heights, with the base (z_base, u = 0) as the node
    /// below the lowest layer and a one-sided difference at the top. Times must increase.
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
                let s0 = r.vertical_effective_stress_pa;
                LayerSample {
                    state: *s,
                    excess_pore_pressure_pa: excess,
                    pore_pressure_ratio: (s0 > 0.0).then(|| excess / s0),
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

    /// A copy whose pore pressure, excess pore pressure, r_u and effective stresses are
    /// low-pass filtered in time: two passes of a centred moving average over `window_s` (a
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
            let sv = smooth(&series(&|l| l.vertical_effective_stress_pa));
            let sh = smooth(&series(&|l| l.horizontal_effective_stress_pa));
            let r = self.samples[0].layers[k].state;
            for (i, s) in out.samples.iter_mut().enumerate() {
                let l = &mut s.layers[k];
                l.state.pore_pressure_pa = p[i];
                l.state.vertical_effective_stress_pa = sv[i];
                l.state.horizontal_effective_stress_pa = sh[i];
                l.excess_pore_pressure_pa = p[i] - r.pore_pressure_pa;
                l.pore_pressure_ratio = (r.vertical_effective_stress_pa > 0.0)
                    .then(|| l.excess_pore_pressure_pa / r.vertical_effective_stress_pa);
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

    /// Writes every record as CSV in long form, one row per (record, layer), with the columns
    /// of [`HISTORY_COLUMNS`] (SI units in the names; an empty r_u cell where sigma'_v0 <= 0).
    pub fn write_history_csv(&self, mut w: impl std::io::Write) -> Result<(), SoilError> {
        let io = |e: std::io::Error| SoilError::InvalidRequest(format!("writing history: {e}"));
        writeln!(w, "{}", HISTORY_COLUMNS.join(",")).map_err(io)?;
        let acc: Vec<Vec<f64>> = (0..self.layers.count)
            .map(|k| self.layer_acceleration_m_s2(k))
            .collect();
        for (i, s) in self.samples.iter().enumerate() {
            for (k, l) in s.layers.iter().enumerate() {
                let ru = l
                    .pore_pressure_ratio
                    .map(|r| r.to_string())
                    .unwrap_or_default();
                let a = acc[k].get(i).copied().unwrap_or(0.0);
                writeln!(
                    w,
                    "{},{k},{},{},{},{},{ru},{},{},{},{},{},{},{},{},{},{a},{}",
                    s.time_s,
                    l.state.z_mid_m,
                    s.base.acceleration_m_s2,
                    l.state.pore_pressure_pa,
                    l.excess_pore_pressure_pa,
                    l.state.vertical_effective_stress_pa,
                    l.state.horizontal_effective_stress_pa,
                    l.state.shear_stress_xz_pa,
                    l.shear_strain,
                    l.volumetric_strain,
                    l.state.porosity,
                    l.state.coordination,
                    l.velocity_x_lab_m_s,
                    l.displacement_x_rel_m,
                    s.surface_settlement_m
                )
                .map_err(io)?;
            }
        }
        Ok(())
    }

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

/// Columns of [`LayerRecorder::write_history_csv`].
pub const HISTORY_COLUMNS: [&str; 18] = [
    "time_s",
    "layer",
    "z_mid_m",
    "base_acceleration_m_s2",
    "pore_pressure_pa",
    "excess_pore_pressure_pa",
    "pore_pressure_ratio",
    "vertical_effective_stress_pa",
    "horizontal_effective_stress_pa",
    "shear_stress_xz_pa",
    "shear_strain",
    "volumetric_strain",
    "porosity",
    "coordination",
    "velocity_x_lab_m_s",
    "displacement_x_rel_m",
    "acceleration_x_lab_m_s2",
    "surface_settlement_m",
];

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

/// Centred moving average of `x` (samples at increasing times `t`) over the records within
/// +-`window_s` / 2 of each; O(n) with running sums, non-finite values left out.
fn moving_average(x: &[f64], t: &[f64], window_s: f64) -> Vec<f64> {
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

/// Options of [`spectral_ratio`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpectralOptions {
    /// Lowest frequency considered (Hz), >= 0.
    pub min_frequency_hz: f64,
    /// Highest frequency considered (Hz), > min; capped at the Nyquist frequency.
    pub max_frequency_hz: f64,
    /// Frequencies where the base amplitude is below this fraction of its maximum in the band
    /// are left out (the ratio of two small numbers is noise). Default 0.2: with 0.05 a Ricker
    /// pulse on the default column gave a spurious peak of 18 at the band's edge, 540 Hz, where
    /// the base held 5 % of its maximum, far above the resonance (4.4 at 282 Hz).
    pub base_threshold: f64,
    /// Smoothing of both amplitude spectra (over the band's bins) before the ratio. Default
    /// Konno-Ohmachi with b = 40, the usual choice in site-response and H/V practice.
    pub smoothing: SpectralSmoothing,
}

/// Smoothing of an amplitude spectrum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SpectralSmoothing {
    /// None.
    None,
    /// Centred moving average over `half_width_bins` bins either side (fewer at the band's ends).
    MovingAverage {
        /// Bins either side, >= 1.
        half_width_bins: usize,
    },
    /// Konno and Ohmachi (1998, BSSA 88:228), constant width on a logarithmic frequency axis:
    /// A_s(f_c) = sum_f W(f, f_c) A(f) / sum_f W(f, f_c), with
    /// W = [sin(b log10(f / f_c)) / (b log10(f / f_c))]^4 and W(f_c, f_c) = 1. A larger `b`
    /// smooths less: the window falls to half at log10(f / f_c) = +-1 / b, about +-6 % of f_c
    /// at b = 40.
    KonnoOhmachi {
        /// Bandwidth coefficient b (-), > 0.
        bandwidth: f64,
    },
}

impl SpectralOptions {
    /// The band [min, max] with the documented defaults.
    pub fn band(min_frequency_hz: f64, max_frequency_hz: f64) -> Self {
        Self {
            min_frequency_hz,
            max_frequency_hz,
            base_threshold: 0.2,
            smoothing: SpectralSmoothing::KonnoOhmachi { bandwidth: 40.0 },
        }
    }
}

/// The Konno-Ohmachi window W(f, f_c) of bandwidth coefficient `b` (see
/// [`SpectralSmoothing::KonnoOhmachi`]); frequencies > 0.
pub fn konno_ohmachi_weight(f_hz: f64, fc_hz: f64, b: f64) -> f64 {
    let x = b * (f_hz / fc_hz).log10();
    if x.abs() < 1e-6 {
        // sin(x) / x = 1 - x^2 / 6 + ...
        return (1.0 - x * x / 6.0).powi(4);
    }
    (x.sin() / x).powi(4)
}

impl SpectralSmoothing {
    /// The smoothed amplitudes `amp` at frequencies `freqs_hz` (> 0, increasing).
    pub fn apply(&self, freqs_hz: &[f64], amp: &[f64]) -> Vec<f64> {
        match *self {
            SpectralSmoothing::None => amp.to_vec(),
            SpectralSmoothing::MovingAverage { half_width_bins: m } => (0..amp.len())
                .map(|i| {
                    let (a, b) = (i.saturating_sub(m), (i + m).min(amp.len() - 1));
                    amp[a..=b].iter().sum::<f64>() / (b - a + 1) as f64
                })
                .collect(),
            SpectralSmoothing::KonnoOhmachi { bandwidth } => freqs_hz
                .iter()
                .map(|&fc| {
                    let (mut num, mut den) = (0.0, 0.0);
                    for (&f, &a) in freqs_hz.iter().zip(amp) {
                        let w = konno_ohmachi_weight(f, fc, bandwidth);
                        num += w * a;
                        den += w;
                    }
                    num / den
                })
                .collect(),
        }
    }
}

/// A spectral ratio |S(f)| / |B(f)| and its peak.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpectralRatio {
    /// Frequencies (Hz) of the retained bins.
    pub frequencies_hz: Vec<f64>,
    /// Ratio at each (-).
    pub ratio: Vec<f64>,
    /// Frequency of the largest ratio (Hz).
    pub peak_frequency_hz: f64,
    /// The largest ratio (-).
    pub peak_ratio: f64,
}

/// Fourier amplitude of samples `x` at times `t` for frequency `f_hz`: |sum x_j e^(-2 pi i f
/// t_j) w_j| with trapezoid-like weights w_j (the plain DFT times dt for uniform samples).
pub fn fourier_amplitude(t: &[f64], x: &[f64], f_hz: f64) -> f64 {
    let n = t.len().min(x.len());
    let (mut re, mut im) = (0.0, 0.0);
    for j in 0..n {
        let w = match (j.checked_sub(1), j + 1 < n) {
            (Some(a), true) => 0.5 * (t[j + 1] - t[a]),
            (None, true) => t[1] - t[0],
            (Some(a), false) => t[j] - t[a],
            (None, false) => 1.0,
        };
        let ph = -2.0 * std::f64::consts::PI * f_hz * t[j];
        re += w * x[j] * ph.cos();
        im += w * x[j] * ph.sin();
    }
    (re * re + im * im).sqrt()
}

/// Surface-to-base spectral ratio over the DFT frequencies k / T (T the record length plus one
/// mean step) in the band, the peak taken over bins where the base amplitude passes the
/// threshold.
pub fn spectral_ratio(
    times_s: &[f64],
    surface: &[f64],
    base: &[f64],
    options: &SpectralOptions,
) -> Result<SpectralRatio, SoilError> {
    let n = times_s.len();
    if n < 4 || surface.len() != n || base.len() != n {
        return Err(SoilError::InvalidRequest(format!(
            "spectral ratio needs >= 4 samples of equal length, got {n}, {}, {}",
            surface.len(),
            base.len()
        )));
    }
    if times_s.windows(2).any(|w| !(w[1] > w[0])) {
        return Err(SoilError::InvalidRequest(
            "spectral ratio times must increase strictly".into(),
        ));
    }
    if !(options.min_frequency_hz >= 0.0 && options.max_frequency_hz > options.min_frequency_hz) {
        return Err(SoilError::InvalidRequest(format!(
            "spectral band needs 0 <= min < max, got {} .. {}",
            options.min_frequency_hz, options.max_frequency_hz
        )));
    }
    if !(0.0..1.0).contains(&options.base_threshold) {
        return Err(SoilError::InvalidParameter {
            name: "base_threshold",
            value: options.base_threshold,
            reason: "must lie in [0, 1)",
        });
    }
    let dt = (times_s[n - 1] - times_s[0]) / (n - 1) as f64;
    let big_t = times_s[n - 1] - times_s[0] + dt;
    let nyquist = 0.5 / dt;
    let k_lo = (options.min_frequency_hz * big_t).ceil().max(1.0) as usize;
    let k_hi = (options.max_frequency_hz.min(nyquist) * big_t).floor() as usize;
    if k_hi < k_lo {
        return Err(SoilError::InvalidRequest(format!(
            "no DFT frequency (spacing {} Hz) in the band {} .. {} Hz",
            1.0 / big_t,
            options.min_frequency_hz,
            options.max_frequency_hz
        )));
    }
    let freqs: Vec<f64> = (k_lo..=k_hi).map(|k| k as f64 / big_t).collect();
    let t0 = times_s[0];
    let t: Vec<f64> = times_s.iter().map(|x| x - t0).collect();
    match options.smoothing {
        SpectralSmoothing::MovingAverage { half_width_bins: 0 } => {
            return Err(SoilError::InvalidParameter {
                name: "smoothing.half_width_bins",
                value: 0.0,
                reason: "must be >= 1 (use no smoothing instead)",
            })
        }
        SpectralSmoothing::KonnoOhmachi { bandwidth }
            if !(bandwidth > 0.0 && bandwidth.is_finite()) =>
        {
            return Err(SoilError::InvalidParameter {
                name: "smoothing.bandwidth",
                value: bandwidth,
                reason: "must be finite and > 0",
            })
        }
        _ => {}
    }
    let smooth = |v: Vec<f64>| options.smoothing.apply(&freqs, &v);
    let s_amp = smooth(
        freqs
            .iter()
            .map(|&f| fourier_amplitude(&t, surface, f))
            .collect(),
    );
    let b_amp = smooth(
        freqs
            .iter()
            .map(|&f| fourier_amplitude(&t, base, f))
            .collect(),
    );
    let b_max = b_amp.iter().fold(0.0, |m: f64, &x| m.max(x));
    if !(b_max > 0.0) {
        return Err(SoilError::InvalidRequest(
            "the base record has no energy in the band".into(),
        ));
    }
    let (mut fr, mut ra) = (Vec::new(), Vec::new());
    for ((f, s), b) in freqs.iter().zip(&s_amp).zip(&b_amp) {
        if *b >= options.base_threshold * b_max && *b > 0.0 {
            fr.push(*f);
            ra.push(s / b);
        }
    }
    let (mut pk_f, mut pk) = (fr[0], ra[0]);
    for (f, r) in fr.iter().zip(&ra) {
        if *r > pk {
            pk = *r;
            pk_f = *f;
        }
    }
    Ok(SpectralRatio {
        frequencies_hz: fr,
        ratio: ra,
        peak_frequency_hz: pk_f,
        peak_ratio: pk,
    })
}

/// Horizontal velocity profile helper: the mass-weighted mean velocity (m/s) of the free grains
/// with centre in each layer (Eulerian), in the system's frame.
pub fn layer_velocity_m_s(sys: &System, layers: &Layers) -> Vec<DVec3> {
    let p = sys.particles();
    let mut mv = vec![DVec3::ZERO; layers.count];
    let mut m = vec![0.0; layers.count];
    for i in 0..p.len() {
        if !matches!(p.motion[i], Motion::Free) {
            continue;
        }
        if let Some(k) = layers.index_of(p.position_m[i].z) {
            mv[k] += p.mass_kg[i] * p.velocity_m_s[i];
            m[k] += p.mass_kg[i];
        }
    }
    mv.iter()
        .zip(&m)
        .map(|(v, &w)| if w > 0.0 { *v / w } else { DVec3::ZERO })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deposit::{normal_stiffness_for_overlap, prepare, DepositSpec, Prepared};
    use crate::gradation::Gradation;
    use quicksand_dem::{ContactLaw, DemConfig, Material, PairContactLaw, ParticleSpec};
    use quicksand_lbm::{Collision, Dims, FaceBoundary, LatticeConfig};
    use quicksand_sim::CoupledSettings;
    use quicksand_units::LatticeUnits;
    use std::f64::consts::PI;

    const D_M: f64 = 1.0e-3;

    fn deposit() -> Prepared {
        let k = normal_stiffness_for_overlap(D_M, 150.0, 1e-3).unwrap();
        let mut s = DepositSpec::new(
            6.0 * D_M,
            6.0 * D_M,
            Gradation::Uniform {
                min_diameter_m: 0.9 * D_M,
                max_diameter_m: 1.1 * D_M,
            },
            500,
            k,
        );
        s.deposition_friction = 0.3;
        prepare(&s).unwrap()
    }

    #[test]
    fn layer_geometry() {
        let l = Layers::new(1.0, 2.0, 0.3).unwrap();
        assert_eq!(l.count, 3);
        assert!((l.thickness_m - 1.0 / 3.0).abs() < 1e-15);
        assert_eq!(l.index_of(1.0), Some(0));
        assert_eq!(l.index_of(1.999), Some(2));
        assert_eq!(l.index_of(2.0), None);
        assert_eq!(l.index_of(0.99), None);
        assert!((l.mid_m(1) - 1.5).abs() < 1e-15);
        assert!(Layers::new(2.0, 1.0, 0.1).is_err());
        assert!(Layers::new(0.0, 1.0, 0.0).is_err());
    }

    #[test]
    fn spectral_ratio_of_known_sines() {
        let dt = 0.01;
        let t: Vec<f64> = (0..1000).map(|k| k as f64 * dt).collect();
        let s = |f: f64, a: f64, ph: f64| t.iter().map(move |&x| a * (2.0 * PI * f * x + ph).sin());
        let base: Vec<f64> = s(2.0, 1.0, 0.0)
            .zip(s(5.0, 1.0, 0.0))
            .zip(s(8.0, 1.0, 0.0))
            .map(|((a, b), c)| a + b + c)
            .collect();
        let surf: Vec<f64> = s(2.0, 1.5, 0.2)
            .zip(s(5.0, 4.0, 0.3))
            .zip(s(8.0, 0.5, -1.0))
            .map(|((a, b), c)| a + b + c)
            .collect();
        let mut plain = SpectralOptions::band(0.5, 20.0);
        plain.smoothing = SpectralSmoothing::None;
        let r = spectral_ratio(&t, &surf, &base, &plain).unwrap();
        assert!(
            (r.peak_frequency_hz - 5.0).abs() < 1e-9,
            "{}",
            r.peak_frequency_hz
        );
        assert!((r.peak_ratio - 4.0).abs() < 1e-6, "{}", r.peak_ratio);
        let at = |f: f64| {
            let i = r
                .frequencies_hz
                .iter()
                .position(|x| (x - f).abs() < 1e-9)
                .unwrap();
            r.ratio[i]
        };
        assert!((at(2.0) - 1.5).abs() < 1e-6);
        assert!((at(8.0) - 0.5).abs() < 1e-6);
        // Only the three excited bins pass the base threshold.
        assert_eq!(r.frequencies_hz.len(), 3);
        // Smoothing keeps the peak where it is.
        let mut o = SpectralOptions::band(0.5, 20.0);
        o.smoothing = SpectralSmoothing::MovingAverage { half_width_bins: 1 };
        o.base_threshold = 0.2;
        let r = spectral_ratio(&t, &surf, &base, &o).unwrap();
        assert!((r.peak_frequency_hz - 5.0).abs() < 0.11);
        assert!(spectral_ratio(&t[..3], &surf[..3], &base[..3], &o).is_err());
        assert!(spectral_ratio(&t, &surf, &base, &SpectralOptions::band(60.0, 70.0)).is_err());
    }

    /// The Konno-Ohmachi window: 1 at the centre, symmetric in log frequency, half at a log10
    /// distance of 1 / b (sin(1)^4 = 0.501); smoothing keeps a flat spectrum flat and a single
    /// line's peak in place; bad parameters are refused.
    #[test]
    fn konno_ohmachi_smoothing() {
        let b = 40.0;
        assert_eq!(konno_ohmachi_weight(7.0, 7.0, b), 1.0);
        let r = 1.37;
        let (up, down) = (
            konno_ohmachi_weight(7.0 * r, 7.0, b),
            konno_ohmachi_weight(7.0 / r, 7.0, b),
        );
        assert!((up - down).abs() < 1e-12 * up.max(1e-300), "{up} {down}");
        let half = konno_ohmachi_weight(7.0 * 10f64.powf(1.0 / b), 7.0, b);
        assert!((half - 1f64.sin().powi(4)).abs() < 1e-12, "{half}");
        let ko = SpectralSmoothing::KonnoOhmachi { bandwidth: b };
        let f: Vec<f64> = (1..=400).map(|k| k as f64 * 0.25).collect();
        let flat = ko.apply(&f, &vec![3.0; f.len()]);
        assert!(flat.iter().all(|a| (a - 3.0).abs() < 1e-12));
        let mut line = vec![0.0; f.len()];
        line[199] = 1.0;
        let smoothed = ko.apply(&f, &line);
        let peak = (0..f.len())
            .max_by(|&i, &j| smoothed[i].total_cmp(&smoothed[j]))
            .unwrap();
        assert_eq!(peak, 199);
        // A single line: the smoothed value at f_c is W(f_0, f_c) / sum_f W(f, f_c).
        for c in [150, 190, 199, 260] {
            let den: f64 = f.iter().map(|&x| konno_ohmachi_weight(x, f[c], b)).sum();
            let expected = konno_ohmachi_weight(f[199], f[c], b) / den;
            assert!((smoothed[c] - expected).abs() < 1e-15, "{c}");
        }
        let t: Vec<f64> = (0..100).map(|k| k as f64 * 0.01).collect();
        let x: Vec<f64> = t.iter().map(|t| (2.0 * PI * 5.0 * t).sin()).collect();
        for bad in [
            SpectralSmoothing::KonnoOhmachi { bandwidth: 0.0 },
            SpectralSmoothing::KonnoOhmachi {
                bandwidth: f64::NAN,
            },
            SpectralSmoothing::MovingAverage { half_width_bins: 0 },
        ] {
            let mut o = SpectralOptions::band(1.0, 20.0);
            o.smoothing = bad;
            assert!(spectral_ratio(&t, &x, &x, &o).is_err(), "{bad:?}");
        }
    }

    fn lattice(dims: Dims, rho: impl Fn(usize) -> f64) -> LatticeD3Q15 {
        let mut l = LatticeD3Q15::new(&LatticeConfig {
            dims,
            faces: [FaceBoundary::Periodic; 6],
            collision: Collision::Bgk,
            tau: 0.8,
        })
        .unwrap();
        l.fill_equilibrium(|c| (rho(c), [0.0; 3]));
        l
    }

    #[test]
    fn pore_pressure_is_the_mean_over_fluid_cells_of_each_layer() {
        let dims = Dims {
            nx: 4,
            ny: 4,
            nz: 10,
        };
        let units = LatticeUnits {
            dx_m: 1e-4,
            dt_s: 1e-5,
            density_kg_m3: 1000.0,
        };
        let mut l = lattice(dims, |c| 1.0 + 1e-3 * dims.coords(c).2 as f64);
        // A solid cell with a wild value must not count.
        l.set_solid(1, 1, 3, true).unwrap();
        let grid = Grid {
            origin_m: DVec3::new(0.0, 0.0, -2e-4),
            units,
            dims,
            periodic: [true; 3],
        };
        // Layers of two cells from z = -2e-4 (cell centres at -1.5e-4 + k dx).
        let layers = Layers::new(-2e-4, 8e-4, 2e-4).unwrap();
        let p = layer_pore_pressure_pa(&l, &grid, &layers);
        for (k, (pk, n)) in p.iter().enumerate() {
            let (lo, hi) = ((2 * k) as f64, (2 * k + 1) as f64);
            let (cells, mean) = if k == 1 {
                (31, (16.0 * lo + 15.0 * hi) / 31.0)
            } else {
                (32, 0.5 * (lo + hi))
            };
            let expected = units.pressure_pa(1e-3 * mean) / 3.0;
            assert_eq!(*n, cells);
            assert!(
                (pk - expected).abs() < 1e-9 * expected.abs().max(1.0),
                "{k}: {pk}"
            );
        }
    }

    #[test]
    fn settled_deposit_stress_matches_buoyant_overburden() {
        let d = deposit();
        let st = d.stats;
        let layers = Layers::new(0.0, st.surface_height_m, 2.0 * D_M).unwrap();
        let m = measure_layers(&d.system, &layers, None).unwrap();
        let g = 9.80665;
        for (k, l) in m.iter().enumerate().take(layers.count - 1).skip(1) {
            let w = buoyant_overburden_pa(&d.system, layers.mid_m(k), 1000.0, g);
            let r = l.vertical_effective_stress_pa / w;
            assert!(
                (0.8..1.2).contains(&r),
                "layer {k}: {} vs {w}",
                l.vertical_effective_stress_pa
            );
            assert!((0.3..0.5).contains(&l.porosity));
            assert!(l.coordination > 3.0);
            assert!(l.shear_stress_xz_pa.abs() < 0.1 * w);
        }
        assert!(measure_layers(&d.system, &layers, Some(&[(0.0, 1)])).is_err());
    }

    #[test]
    fn recorder_derives_ratio_strain_settlement_and_times() {
        let mut d = deposit();
        let st = d.stats;
        let layers = Layers::new(0.0, st.surface_height_m, 2.0 * D_M).unwrap();
        let mut rec = LayerRecorder::new(layers, Frame::Laboratory);
        let s0 = measure_layers(&d.system, &layers, None).unwrap();
        rec.record(0.0, &d.system, s0.clone(), BaseState::default())
            .unwrap();
        let with_pressure = |sys: &System, f: f64| {
            let p: Vec<(f64, usize)> = s0
                .iter()
                .map(|l| (f * l.vertical_effective_stress_pa, 1))
                .collect();
            measure_layers(sys, &layers, Some(&p)).unwrap()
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
        let sum = rec.summary(None).unwrap();
        assert!((sum.final_settlement_m - sink).abs() < 1e-12);
        for l in &sum.layers {
            if l.initial_vertical_effective_stress_pa > 0.0 {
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

    #[test]
    fn coupled_model_layers_read_the_lattice() {
        let dims = Dims {
            nx: 12,
            ny: 12,
            nz: 12,
        };
        let units = LatticeUnits {
            dx_m: 1e-4,
            dt_s: 1e-5,
            density_kg_m3: 1000.0,
        };
        let lat = lattice(dims, |_| 1.003);
        let specs: Vec<ParticleSpec> = [DVec3::new(3e-4, 3e-4, 3e-4), DVec3::new(8e-4, 8e-4, 8e-4)]
            .iter()
            .map(|&c| {
                let mut s = ParticleSpec::at_rest(2e-4, 0, c);
                s.motion = Motion::Fixed;
                s
            })
            .collect();
        let mut cfg = DemConfig::new(1.2e-3, 1.2e-3, 2e-5, 1e-5);
        cfg.time_step_safety = 1.0;
        let sys = System::new(
            cfg,
            vec![Material {
                density_kg_m3: 2650.0,
                youngs_modulus_pa: 1e7,
                poisson_ratio: 0.3,
            }],
            &[PairContactLaw {
                material_a: 0,
                material_b: 0,
                law: ContactLaw::hertz_mindlin(0.5, 0.5),
            }],
            &specs,
            Vec::new(),
        )
        .unwrap();
        let model =
            CoupledModel::new(lat, units, DVec3::ZERO, sys, CoupledSettings::default()).unwrap();
        let layers = Layers::new(0.0, 1.2e-3, 4e-4).unwrap();
        let m = measure_model(&model, &layers).unwrap();
        // Grains placed at the start displace their fluid out of the box
        // (`MomentumExchange::place`), so the fluid keeps its density.
        let rho = model.lattice().moments(0).density;
        assert!((rho - 1.003).abs() < 1e-12, "{rho}");
        let expected = units.pressure_pa((rho - 1.0) / 3.0);
        let covered: usize = m.iter().map(|l| 4 * 144 - l.fluid_cells).sum();
        // Two spheres of radius 2 dx cover about 2 * 33.5 nodes.
        assert!((40..100).contains(&covered), "{covered}");
        for l in &m {
            assert!(
                (l.pore_pressure_pa - expected).abs() < 1e-9 * expected,
                "{} vs {expected}",
                l.pore_pressure_pa
            );
            assert!(l.fluid_cells < 4 * 144);
        }
    }
}
