//! Skempton's B in undrained one-dimensional loading: the saturated specimen in a closed box,
//! its platen pushed down by a small strain, the excess pore pressure against the total stress
//! change (Skempton 1954, Geotechnique 4:143; for one-dimensional loading and incompressible
//! grains B = 1 / (1 + n M / K_f), e.g. Wang 2000, "Theory of Linear Poroelasticity",
//! Eq. 3.26 with the constrained modulus M in place of the bulk modulus).
//!
//! **Displacement control.** The platen moves by a strain `strain` of the box height over
//! `ramp_s` and is then held; the skeleton's share (the platen's contact stress) and the pore
//! fluid's (the mean excess pressure of the box) are read once the box has come to rest, as
//! means over the second half of the hold. In a linear response the ratio of pore pressure to
//! total stress does not depend on which of strain or stress is prescribed, and a prescribed
//! strain needs no servo whose gain would depend on the undrained stiffness being measured.
//!
//! **What B is compared with.** The same platen step on the same consolidated grains without
//! fluid ([`drained_loading`]) gives the drained stress change, from which
//! B = 1 / (1 + V_f dsigma'_d / (A dH K_f)), with V_f the fluid volume of the closed box (the
//! gap of less than a cell between the platen and the lattice's top face included: the piston
//! squeezes all of it) and A dH the volume the platen sweeps. With the box height H this is
//! 1 / (1 + n M / K_f), n = V_f / (A H), M = dsigma'_d H / dH.

use glam::DVec3;
use quicksand_dem::WallMotion;
use serde::Serialize;

use super::saturated::{PoreFluidSpec, PoreFluidTop, SaturatedSpecimen};
use crate::element_test::Consolidated;
use crate::error::{check_ranges, RangeCheck};
use crate::SoilError;

/// The platen step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PlatenStep {
    /// Platen strain of the step dH / H, H the platen's height above the base z = 0 (-,
    /// compression positive), in (0, 1e-3]: small enough for an elastic response and a piston
    /// stroke far below one cell.
    pub strain: f64,
    /// Rest before the step (s), > 0; the second half gives the reference state.
    pub rest_s: f64,
    /// Duration of the ramp (s), > 0: several wave transits of the box.
    pub ramp_s: f64,
    /// Hold after the ramp (s), > 0; the second half gives the loaded state.
    pub hold_s: f64,
}

impl PlatenStep {
    fn validate(&self) -> Result<(), SoilError> {
        let positive = |v: f64| v > 0.0 && v.is_finite();
        let checks: [RangeCheck; 4] = [
            (
                "strain",
                self.strain,
                self.strain > 0.0 && self.strain <= 1e-3,
                "must lie in (0, 1e-3]",
            ),
            ("rest_s", self.rest_s, positive(self.rest_s), "must be > 0"),
            ("ramp_s", self.ramp_s, positive(self.ramp_s), "must be > 0"),
            ("hold_s", self.hold_s, positive(self.hold_s), "must be > 0"),
        ];
        check_ranges(&checks)
    }

    /// Platen velocity at time `t` since the start of the rest (m/s, upward positive) for a
    /// box of height `h_m`.
    fn velocity_m_s(&self, t: f64, h_m: f64) -> f64 {
        if t >= self.rest_s && t < self.rest_s + self.ramp_s {
            -self.strain * h_m / self.ramp_s
        } else {
            0.0
        }
    }

    fn total_s(&self) -> f64 {
        self.rest_s + self.ramp_s + self.hold_s
    }

    /// Which averaging window time `t` lies in: 0 the rest's second half, 1 the hold's.
    fn window(&self, t: f64) -> Option<usize> {
        if t >= 0.5 * self.rest_s && t < self.rest_s {
            Some(0)
        } else if t >= self.rest_s + self.ramp_s + 0.5 * self.hold_s {
            Some(1)
        } else {
            None
        }
    }
}

/// One record of a loading history.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LoadingRecord {
    /// Time since the start of the rest (s).
    pub time_s: f64,
    /// Platen displacement since the start (m, upward positive).
    pub platen_displacement_m: f64,
    /// Contact stress of the grains on the platen (Pa).
    pub platen_stress_pa: f64,
    /// Mean excess pore pressure below the platen (Pa); 0 without fluid.
    pub pore_pressure_pa: f64,
}

/// The result of the drained (grains-only) platen step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DrainedLoading {
    /// Platen stress of the reference state (Pa).
    pub reference_stress_pa: f64,
    /// Change of the platen stress (Pa).
    pub effective_stress_change_pa: f64,
    /// Platen stroke dH (m).
    pub stroke_m: f64,
    /// Box height H: the platen above z = 0 (m).
    pub height_m: f64,
    /// Constrained modulus of the step M = dsigma' H / dH (Pa).
    pub constrained_modulus_pa: f64,
}

/// The result of the undrained platen step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UndrainedLoading {
    /// Change of the mean excess pore pressure below the platen du (Pa).
    pub pore_pressure_change_pa: f64,
    /// Change of the platen's contact stress dsigma' (Pa).
    pub effective_stress_change_pa: f64,
    /// Skempton's B = du / (du + dsigma') (-).
    pub b: f64,
    /// Platen stroke dH (m).
    pub stroke_m: f64,
    /// Box height H (m).
    pub height_m: f64,
    /// Fluid volume of the closed box V_f (m^3).
    pub fluid_volume_m3: f64,
    /// n = V_f / (A H) (-).
    pub fluid_fraction: f64,
    /// The lattice fluid's bulk modulus K_f (Pa).
    pub bulk_modulus_pa: f64,
    /// The pore pressure the piston alone gives, K_f A dH / V_f (Pa): the fluid's share if the
    /// fluid and the skeleton strain together.
    pub piston_pressure_pa: f64,
    /// The history, one record per coupled step.
    pub history: Vec<LoadingRecord>,
}

/// B of one-dimensional undrained loading with incompressible grains, 1 / (1 + n M / K_f).
pub fn skempton_b(porosity: f64, constrained_modulus_pa: f64, fluid_bulk_modulus_pa: f64) -> f64 {
    1.0 / (1.0 + porosity * constrained_modulus_pa / fluid_bulk_modulus_pa)
}

/// The platen step on the consolidated grains without fluid (drained), with the
/// consolidation's local damping; the grains take time steps of their own.
pub fn drained_loading(
    cell: &Consolidated,
    step: &PlatenStep,
) -> Result<DrainedLoading, SoilError> {
    step.validate()?;
    let mut sys = cell.sys.clone();
    let h = cell.platen_z_m;
    let dt = sys.config().time_step_s;
    let chunk = ((step.total_s() / dt / 2000.0).round() as usize).max(1);
    let t0 = sys.time_s();
    let mut u = cell.displacement_m;
    let mut sums = [(0.0, 0usize); 2];
    loop {
        let t = sys.time_s() - t0;
        if t >= step.total_s() {
            break;
        }
        let v = step.velocity_m_s(t, h);
        let duration = chunk as f64 * dt;
        let now = sys.time_s();
        sys.set_wall_motion(
            cell.wall,
            WallMotion::Table {
                times_s: vec![now, now + duration],
                displacements_m: vec![
                    DVec3::new(0.0, 0.0, u),
                    DVec3::new(0.0, 0.0, u + v * duration),
                ],
            },
        )?;
        sys.run(chunk);
        u += v * duration;
        if let Some(w) = step.window(sys.time_s() - t0) {
            sums[w].0 += sys.wall_forces_n()[cell.wall].z / cell.area_m2;
            sums[w].1 += 1;
        }
    }
    let [s0, s1] = means(&sums)?;
    let stroke = cell.displacement_m - u;
    Ok(DrainedLoading {
        reference_stress_pa: s0,
        effective_stress_change_pa: s1 - s0,
        stroke_m: stroke,
        height_m: h,
        constrained_modulus_pa: (s1 - s0) * h / stroke,
    })
}

/// The platen step on the consolidated grains saturated with `fluid` in a closed box, the
/// grains with Cundall's local damping `local_damping` (in [0, 1)).
pub fn undrained_loading(
    cell: &Consolidated,
    fluid: &PoreFluidSpec,
    step: &PlatenStep,
    local_damping: f64,
) -> Result<UndrainedLoading, SoilError> {
    step.validate()?;
    let mut sat = SaturatedSpecimen::new(cell.clone(), fluid, PoreFluidTop::Closed, local_damping)?;
    let h = sat.platen_z_m();
    let z0 = h;
    let t0 = sat.time_s();
    let mut history = Vec::new();
    let mut sums = [(0.0, 0usize); 2];
    let mut psums = [(0.0, 0usize); 2];
    loop {
        let t = sat.time_s() - t0;
        if t >= step.total_s() {
            break;
        }
        sat.step(step.velocity_m_s(t, h))?;
        let t = sat.time_s() - t0;
        let (p, _) = sat.pore_pressure_pa()?;
        let s = sat.platen_stress_pa();
        if let Some(w) = step.window(t) {
            sums[w].0 += s;
            sums[w].1 += 1;
            psums[w].0 += p;
            psums[w].1 += 1;
        }
        history.push(LoadingRecord {
            time_s: t,
            platen_displacement_m: sat.platen_z_m() - z0,
            platen_stress_pa: s,
            pore_pressure_pa: p,
        });
    }
    let [s0, s1] = means(&sums)?;
    let [p0, p1] = means(&psums)?;
    let stroke = z0 - sat.platen_z_m();
    let (du, ds) = (p1 - p0, s1 - s0);
    let vf = sat.fluid_volume_m3();
    let k_f = fluid.bulk_modulus_pa();
    Ok(UndrainedLoading {
        pore_pressure_change_pa: du,
        effective_stress_change_pa: ds,
        b: du / (du + ds),
        stroke_m: stroke,
        height_m: h,
        fluid_volume_m3: vf,
        fluid_fraction: vf / (sat.area_m2() * h),
        bulk_modulus_pa: k_f,
        piston_pressure_pa: k_f * sat.area_m2() * stroke / vf,
        history,
    })
}

fn means(sums: &[(f64, usize); 2]) -> Result<[f64; 2], SoilError> {
    if sums.iter().any(|s| s.1 == 0) {
        return Err(SoilError::InvalidRequest(
            "the rest or the hold is shorter than one step".into(),
        ));
    }
    Ok(sums.map(|(s, n)| s / n as f64))
}
