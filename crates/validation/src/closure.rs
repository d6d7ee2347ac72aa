//! The total-stress closure of the saturated column (issue 21, item 1): the loss of effective
//! stress measured through the pore pressure, r_u, against the one measured through the
//! skeleton, 1 - sigma'_v / sigma'_v0, in every layer, at rest and during shaking.
//!
//! The vertical momentum balance of the column above a horizontal plane (grains and fluid,
//! gravity on the grains only, the lattice pressure the excess pore pressure, the drained
//! surface at zero excess) is sigma'_v + (1 - a_c) u = W' + I: the buoyant weight W' of the
//! grains above, plus I, the upward rate of change of their momentum per plan area. a_c is the
//! layer's contact-area ratio (`quicksand_soil::layers::layer_contact_area_ratio`): the
//! lattice has no fluid between touching grains, so the grains feel (1 - a_c) of the pore
//! pressure. r_u = Delta[(1 - a_c) u] / sigma'_v0 and 1 - sigma'_v / sigma'_v0 then differ by
//! (I + W' - W'_0) / sigma'_v0 and by the fluid's own imbalance (its inertia, the viscous
//! normal stress, the acoustic waves the filter leaves). The case reports the two ratios and,
//! beside them, I and W' - W'_0 of the grains above each layer (slab means over the layer's
//! planes, grains counted above a plane by their centre), so that a failure says which part
//! of the balance is missing.
//!
//! Records: at rest, the first record (the end of the rest after saturation), with r_u from
//! the absolute skeleton pore pressure (the drained surface's excess being zero) and sigma'_v
//! the Love-Weber stress against the geostatic sigma'_v0; during shaking, every record from
//! its start to its end of the records filtered over the column's acoustic period
//! (`LayerRecorder::smoothed`, as the run's summary uses them), the balance terms filtered
//! the same way.

use std::path::Path;

use quicksand_dem::Motion;
use quicksand_run::RunControl;
use quicksand_scenario::assemble::soil::deposit_from_records;
use quicksand_scenario::Scenario;
use quicksand_sim::{CoupledModel, FLUID_STEPS_PER_COUPLING};
use quicksand_soil::layers::{LayerRecorder, Layers};
use quicksand_soil::shaking::{Schedule, ShakingJob};

use crate::ValidationError;

/// Tolerance of the closure, |r_u - (1 - sigma'_v / sigma'_v0)| (issue 21, item 1).
pub const CLOSURE_TOLERANCE: f64 = 0.05;

/// One layer in one record of the closure (every ratio over the layer's geostatic
/// sigma'_v0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosureLayer {
    /// r_u (-).
    pub pore_pressure_ratio: f64,
    /// 1 - sigma'_v / sigma'_v0 with sigma'_v the Love-Weber sigma'_zz (-).
    pub stress_reduction_ratio: f64,
    /// The layer's contact-area ratio a_c (-).
    pub contact_area_ratio: f64,
    /// r_u of the lattice pressure alone, Delta u / sigma'_v0 (-).
    pub lattice_pore_pressure_ratio: f64,
    /// I / sigma'_v0: upward rate of change of momentum of the grains above (-).
    pub inertia_ratio: f64,
    /// (W' - W'_0) / sigma'_v0: change of the buoyant weight above the layer's planes since
    /// the first record (-).
    pub weight_change_ratio: f64,
}

impl ClosureLayer {
    /// r_u - (1 - sigma'_v / sigma'_v0) (-).
    pub fn misclosure(&self) -> f64 {
        self.pore_pressure_ratio - self.stress_reduction_ratio
    }
}

/// The closure of a column run.
#[derive(Debug, Clone)]
pub struct Closure {
    /// Per layer at the end of the rest (bottom first).
    pub at_rest: Vec<ClosureLayer>,
    /// (time (s), layers) of every filtered record during the shaking.
    pub shaking: Vec<(f64, Vec<ClosureLayer>)>,
    /// Geostatic sigma'_v0 per layer (Pa).
    pub sigma_v0_pa: Vec<f64>,
}

impl Closure {
    /// The largest |misclosure| per layer at rest and during the shaking, with the record
    /// (time, layer values) where the latter is reached.
    pub fn worst(&self) -> Vec<(f64, (f64, ClosureLayer))> {
        (0..self.at_rest.len())
            .map(|k| {
                let rest = self.at_rest[k].misclosure().abs();
                let shaking = self
                    .shaking
                    .iter()
                    .map(|(t, l)| (*t, l[k]))
                    .max_by(|a, b| a.1.misclosure().abs().total_cmp(&b.1.misclosure().abs()))
                    .unwrap_or((f64::NAN, self.at_rest[k]));
                (rest, shaking)
            })
            .collect()
    }
}

/// Per layer: (I, W') of the free grains above the layer's planes (Pa), slab means with the
/// grains counted above a plane by their centre; I from the change of the grains' vertical
/// velocity over the last coupled step (`previous_velocity_z_m_s` by id, `interval_s`).
fn grain_balance(
    model: &CoupledModel,
    layers: &Layers,
    previous_velocity_z_m_s: &[f64],
    interval_s: f64,
) -> Vec<(f64, f64)> {
    let sys = model.grains();
    let p = sys.particles();
    let b = sys.periodic_box();
    let area = b.length_x_m * b.length_y_m;
    let g = -sys.config().gravity_m_s2.z;
    let rho_f = if model.settings().buoyancy {
        model.coupling().grid().units.density_kg_m3
    } else {
        0.0
    };
    (0..layers.count)
        .map(|k| {
            let (lo, hi) = layers.bounds_m(k);
            let (mut inertia, mut weight) = (0.0, 0.0);
            for i in 0..p.len() {
                if !matches!(p.motion[i], Motion::Free) {
                    continue;
                }
                let f = ((p.position_m[i].z - lo) / (hi - lo)).clamp(0.0, 1.0);
                let v = 4.0 / 3.0 * std::f64::consts::PI * p.radius_m[i].powi(3);
                weight += f * (p.mass_kg[i] - rho_f * v) * g;
                let dv = p.velocity_m_s[i].z - previous_velocity_z_m_s[p.id[i] as usize];
                inertia += f * p.mass_kg[i] * dv / interval_s;
            }
            (inertia / area, weight / area)
        })
        .collect()
}

/// Two passes of a centred moving average over `window_s` (as `LayerRecorder::smoothed`).
fn smooth(x: &[f64], t: &[f64], window_s: f64) -> Vec<f64> {
    let pass = |x: &[f64]| -> Vec<f64> {
        let n = x.len();
        let (mut lo, mut hi, mut sum) = (0usize, 0usize, 0.0);
        let mut out = Vec::with_capacity(n);
        for i in 0..n {
            while hi < n && t[hi] <= t[i] + 0.5 * window_s {
                sum += x[hi];
                hi += 1;
            }
            while t[lo] < t[i] - 0.5 * window_s {
                sum -= x[lo];
                lo += 1;
            }
            out.push(sum / (hi - lo) as f64);
        }
        out
    };
    pass(&pass(x))
}

/// Runs the column scenario `text` (with `[deposit]`, prepared in `work_dir`, and
/// `[shaking]`) and returns its closure; with `rest_only` it stops at the first record, the
/// end of the rest, and the shaking list is empty.
pub fn column_closure(
    text: &str,
    work_dir: &Path,
    rest_only: bool,
) -> Result<Closure, ValidationError> {
    let case = |e: &dyn std::fmt::Display| ValidationError::Case(e.to_string());
    let origin = "column.toml";
    let mut scenario = Scenario::parse(text, origin).map_err(|e| case(&e))?;
    let mut files = Vec::new();
    if scenario.deposit.is_some() {
        quicksand_run::deposition::deposition_phase(
            &mut scenario,
            origin,
            work_dir,
            &mut files,
            &RunControl::default(),
        )
        .map_err(|e| case(&e))?;
    }
    let built = scenario
        .build_coupled(origin, work_dir)
        .map_err(|e| case(&e))?;
    let mut model = built.model;
    let units = built.derived.units;
    let sh = scenario
        .shaking
        .as_ref()
        .ok_or_else(|| ValidationError::Case("the column needs [shaking]".into()))?;
    let records = scenario.grain_records(work_dir).map_err(|e| case(&e))?;
    let [nx, ny, nz] = scenario.domain.cells;
    let deposit = deposit_from_records(&records, nx as f64 * units.dx_m, ny as f64 * units.dx_m);
    let stats = deposit.stats(None)?;
    let layers = Layers::new(
        stats.base_level_m,
        stats.surface_height_m,
        sh.layer_thickness_m,
    )?;
    let excitation = scenario
        .excitation(origin, work_dir)
        .map_err(|e| case(&e))?;
    let duration = excitation.duration_s();
    let schedule = Schedule::from_durations(units.dt_s, sh.rest_s, duration, 0.0)?;
    let column = quicksand_scenario::assemble::soil::column_for(
        &scenario,
        origin,
        &units,
        &stats,
        nz as f64 * units.dx_m,
        &excitation,
    )
    .map_err(|e| case(&e))?;
    let mut job = ShakingJob::new(
        excitation.prepared()?,
        schedule,
        layers,
        sh.record_every_steps,
        units.dt_s,
    )?;
    let interval = FLUID_STEPS_PER_COUPLING as f64 * units.dt_s;
    let end = schedule.rest_steps + if rest_only { 0 } else { schedule.shaking_steps };
    let mut vz = vec![0.0; model.grains().particles().len()];
    let mut balance = Vec::new();
    loop {
        let p = model.grains().particles();
        for i in 0..p.len() {
            vz[p.id[i] as usize] = p.velocity_m_s[i].z;
        }
        let before = job.recorder().samples().len();
        if model.lattice().steps() >= end {
            job.record_if_due(&model)?;
        } else {
            job.step(&mut model)?;
        }
        for _ in before..job.recorder().samples().len() {
            balance.push(grain_balance(&model, &layers, &vz, interval));
        }
        if model.lattice().steps() >= end && !job.recorder().samples().is_empty() {
            break;
        }
    }
    Ok(closure_of(
        job.recorder(),
        &balance,
        column.acoustic_period_s,
        job.shaking_start_s() + duration,
    ))
}

fn closure_of(
    raw: &LayerRecorder,
    balance: &[Vec<(f64, f64)>],
    window_s: f64,
    shaking_end_s: f64,
) -> Closure {
    let first = &raw.samples()[0];
    let sigma_v0_pa: Vec<f64> = first
        .layers
        .iter()
        .map(|l| l.state.buoyant_overburden_pa)
        .collect();
    let at_rest = first
        .layers
        .iter()
        .zip(&sigma_v0_pa)
        .map(|(l, &s0)| {
            let s = &l.state;
            ClosureLayer {
                pore_pressure_ratio: (1.0 - s.contact_area_ratio) * s.pore_pressure_pa / s0,
                stress_reduction_ratio: 1.0 - s.vertical_effective_stress_pa / s0,
                contact_area_ratio: s.contact_area_ratio,
                lattice_pore_pressure_ratio: s.pore_pressure_pa / s0,
                inertia_ratio: balance[0][0].0 / s0,
                weight_change_ratio: 0.0,
            }
        })
        .collect();
    let smoothed = raw.smoothed(window_s);
    let t: Vec<f64> = raw.samples().iter().map(|s| s.time_s).collect();
    let n_layers = sigma_v0_pa.len();
    let terms: Vec<(Vec<f64>, Vec<f64>)> = (0..n_layers)
        .map(|k| {
            let i: Vec<f64> = balance.iter().map(|b| b[k].0).collect();
            let w: Vec<f64> = balance.iter().map(|b| b[k].1 - balance[0][k].1).collect();
            (smooth(&i, &t, window_s), smooth(&w, &t, window_s))
        })
        .collect();
    let shaking = smoothed
        .samples()
        .iter()
        .enumerate()
        .skip(1)
        .filter(|(_, s)| s.time_s <= shaking_end_s)
        .map(|(j, s)| {
            let layers = s
                .layers
                .iter()
                .enumerate()
                .map(|(k, l)| {
                    let s0 = sigma_v0_pa[k];
                    ClosureLayer {
                        pore_pressure_ratio: l.pore_pressure_ratio.unwrap_or(f64::NAN),
                        stress_reduction_ratio: 1.0 - l.state.vertical_effective_stress_pa / s0,
                        contact_area_ratio: l.state.contact_area_ratio,
                        lattice_pore_pressure_ratio: l.excess_pore_pressure_pa / s0,
                        inertia_ratio: terms[k].0[j] / s0,
                        weight_change_ratio: terms[k].1[j] / s0,
                    }
                })
                .collect();
            (s.time_s, layers)
        })
        .collect();
    Closure {
        at_rest,
        shaking,
        sigma_v0_pa,
    }
}
