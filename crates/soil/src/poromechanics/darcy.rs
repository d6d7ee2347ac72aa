//! A permeameter on the consolidated specimen: Darcy's law k = mu q / (-dp/dz) (Darcy 1856)
//! measured on the very grains whose consolidation is computed, so that Terzaghi's c_v is
//! built from the permeability of the same deposit.
//!
//! The grains are held fixed (a constant-head test on a rigid skeleton), the base face is at an
//! excess pressure `excess_pressure_pa` over the drained top, and the flow runs up through the
//! specimen until the superficial velocity q (the fluid momentum over the whole box, which in
//! steady one-dimensional flow equals the flux through every horizontal plane) changes by less
//! than `steady_tolerance` relative over a check interval. The gradient is the least-squares
//! slope of the layer pressures over the middle half of the specimen, away from the base's
//! fixed grains and the free water over the platen (a local gradient, as laboratory
//! permeameters read it from manometers along the sample).

use quicksand_dem::{Motion, System};
use serde::Serialize;

use super::saturated::{PoreFluidBase, PoreFluidSpec, PoreFluidTop, SaturatedSpecimen};
use crate::element_test::Consolidated;
use crate::SoilError;

/// The permeameter's settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DarcySpec {
    /// Excess pressure of the base over the top (Pa), > 0: a gradient small enough for
    /// creeping flow (pore Reynolds number well below 1).
    pub excess_pressure_pa: f64,
    /// Free-water cells over the platen (>= 1).
    pub water_cells: usize,
    /// Layers of the pressure profile over the specimen (>= 8).
    pub layers: usize,
    /// Steady when q changes by less than this relative over a check (-), in (0, 0.1).
    pub steady_tolerance: f64,
    /// Check interval (s), > 0.
    pub check_interval_s: f64,
    /// Give up after this much time (s), > 0.
    pub max_time_s: f64,
}

/// What the permeameter measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Darcy {
    /// Intrinsic permeability k (m^2).
    pub permeability_m2: f64,
    /// Superficial velocity q (m/s, upward positive).
    pub superficial_velocity_m_s: f64,
    /// Pressure gradient dp/dz over the middle half (Pa/m).
    pub gradient_pa_m: f64,
    /// Pore Reynolds number q d50 / nu (-).
    pub reynolds: f64,
    /// Simulated time to the steady state (s).
    pub time_s: f64,
}

/// Runs the permeameter on the grains of `cell`, held fixed.
pub fn darcy_permeability(
    cell: &Consolidated,
    fluid: &PoreFluidSpec,
    spec: &DarcySpec,
) -> Result<Darcy, SoilError> {
    if !(spec.excess_pressure_pa > 0.0
        && spec.excess_pressure_pa.is_finite()
        && spec.layers >= 8
        && spec.steady_tolerance > 0.0
        && spec.steady_tolerance < 0.1
        && spec.check_interval_s > 0.0
        && spec.max_time_s > 0.0)
    {
        return Err(SoilError::InvalidRequest(format!(
            "permeameter settings out of range: {spec:?} (excess pressure > 0, layers >= 8, \
             steady tolerance in (0, 0.1), positive times)"
        )));
    }
    let mut rigid = cell.clone();
    rigid.sys = fixed_grains(&rigid.sys)?;
    let mut sat = SaturatedSpecimen::with_base(
        rigid,
        fluid,
        PoreFluidTop::Drained {
            water_cells: spec.water_cells,
        },
        PoreFluidBase::Inflow {
            excess_pressure_pa: spec.excess_pressure_pa,
        },
        0.0,
    )?;
    let interval = quicksand_sim::FLUID_STEPS_PER_COUPLING as f64 * sat.units().dt_s;
    let per_check = ((spec.check_interval_s / interval).round() as usize).max(1);
    let mut last = f64::NAN;
    loop {
        for _ in 0..per_check {
            sat.step(0.0)?;
        }
        let q = sat.model().fluid_summary().superficial_velocity_m_s[2];
        if (q - last).abs() <= spec.steady_tolerance * q.abs() {
            break;
        }
        if sat.time_s() >= spec.max_time_s || !q.is_finite() {
            return Err(SoilError::InvalidRequest(format!(
                "the permeameter's flow did not become steady in {} s (q {q} m/s, last {last} \
                 m/s)",
                sat.time_s()
            )));
        }
        last = q;
    }
    let q = sat.model().fluid_summary().superficial_velocity_m_s[2];
    let h = sat.platen_z_m();
    let profile = sat.pore_pressure_profile_pa(spec.layers)?;
    let dz = h / spec.layers as f64;
    let (lo, hi) = (spec.layers / 4, spec.layers - spec.layers / 4);
    let pts: Vec<(f64, f64)> = (lo..hi)
        .map(|k| ((k as f64 + 0.5) * dz, profile[k]))
        .collect();
    let gradient = slope(&pts);
    let mu = fluid.dynamic_viscosity_pa_s();
    Ok(Darcy {
        permeability_m2: -mu * q / gradient,
        superficial_velocity_m_s: q,
        gradient_pa_m: gradient,
        reynolds: q.abs() * cell.d50_m / fluid.kinematic_viscosity_m2_s,
        time_s: sat.time_s(),
    })
}

/// Least-squares slope of y against x.
pub(crate) fn slope(pts: &[(f64, f64)]) -> f64 {
    let n = pts.len() as f64;
    let (mx, my) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), &(x, y)| (a + x / n, b + y / n));
    let (sxy, sxx) = pts.iter().fold((0.0, 0.0), |(a, b), &(x, y)| {
        (a + (x - mx) * (y - my), b + (x - mx) * (x - mx))
    });
    sxy / sxx
}

/// A copy of `sys` with every free grain fixed in place.
fn fixed_grains(sys: &System) -> Result<System, SoilError> {
    let mut out = sys.clone();
    let mut snap = out.snapshot();
    let q = &mut snap.particles;
    for i in 0..q.len() {
        if matches!(q.motion[i], Motion::Free) {
            q.motion[i] = Motion::Fixed;
            q.velocity_m_s[i] = glam::DVec3::ZERO;
            q.angular_velocity_rad_s[i] = glam::DVec3::ZERO;
            q.inv_mass_per_kg[i] = 0.0;
            q.inv_inertia[i] = 0.0;
        }
    }
    snap.forces_valid = false;
    out.restore(&snap)?;
    out.invalidate();
    Ok(out)
}
