//! The rules of a shaking run: the deposit (estimated before it is prepared), the column's
//! stiffness and drainage numbers, the phases and the centrifuge scaling.

use std::path::Path;

use quicksand_units::DerivedFluid;

use super::grains::dem_sub_steps;
use super::Rules;
use crate::cost::{GrainLoad, Quantity};
use crate::sections::fluid::FaceSpec;
use crate::Scenario;

impl Rules<'_> {
    /// The rows and checks of a shaking run (`[deposit]`, `[shaking]`, `[centrifuge]`): the
    /// deposit (estimated before it is prepared), the column's stiffness and drainage numbers
    /// (`quicksand_soil::column`), the phases, and the centrifuge scaling; warnings where the
    /// deposit cannot liquefy (K_f / (n M) < 1, drainage faster than loading, Ma > 0.1).
    pub(in crate::check) fn soil(&mut self, s: &Scenario, d: &DerivedFluid) -> Vec<Quantity> {
        use crate::cost::quantity;
        let mut rows = Vec::new();
        let g_level = match s.centrifuge_scaling(self.origin) {
            Ok(c) => c,
            Err(e) => {
                self.problem("centrifuge.g_level", None, e.to_string());
                return rows;
            }
        };
        if let (Some(c), Some(gs)) = (g_level, &s.grains) {
            let g = gs.gravity_m_s2.iter().map(|v| v * v).sum::<f64>().sqrt();
            let model = c.model_gravity_m_s2();
            if (g / model - 1.0).abs() > 0.01 {
                self.problem(
                    "grains.gravity_m_s2",
                    Some(format!("{:?}", gs.gravity_m_s2)),
                    format!(
                        "a {}-g centrifuge model has gravity {model} m/s^2: set \
                         grains.gravity_m_s2 = [0.0, 0.0, -{model}]",
                        c.g_level
                    ),
                );
            }
            rows.push(quantity(
                "centrifuge g-level N",
                Some(c.g_level),
                "-",
                None,
                "",
            ));
        }
        if s.deposit.is_some() && s.grains.is_none() {
            self.problem(
                "deposit",
                None,
                "a [deposit] needs a [grains] section for the grain material".into(),
            );
            return rows;
        }
        let Some(sh) = &s.shaking else {
            return rows;
        };
        if s.grains.is_none() {
            self.problem(
                "shaking",
                None,
                "a shaking run needs a [grains] section and a [deposit] or grains.file".into(),
            );
            return rows;
        }
        if !matches!(s.domain.z_min, FaceSpec::NoSlip) {
            self.problem(
                "domain.z_min",
                None,
                "a shaking run stands on a rigid base: domain.z_min = { kind = \"no_slip\" }"
                    .into(),
            );
        }
        let base = Path::new(self.origin)
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        let u = d.units;
        let excitation = match s.excitation(self.origin, &base) {
            Ok(e) => e,
            Err(e) => {
                self.problem("shaking.excitation", None, e.to_string());
                return rows;
            }
        };
        let stats = match s.expected_deposit_stats(self.origin, &base, u.dx_m) {
            Ok(st) => st,
            Err(e) => {
                self.problem("deposit", None, e.to_string());
                return rows;
            }
        };
        let top = s.domain.cells[2] as f64 * u.dx_m;
        if stats.top_m >= top {
            self.problem(
                "domain.cells",
                Some(format!("{:?}", s.domain.cells)),
                format!(
                    "the deposit reaches {:.4e} m (estimated), the lattice only {top:.4e} m: \
                     raise nz so that water covers it",
                    stats.top_m
                ),
            );
        }
        let column =
            match crate::assemble::soil::column_for(s, self.origin, &u, &stats, top, &excitation) {
                Ok(c) => c,
                Err(e) => {
                    self.problem("shaking", None, e.to_string());
                    return rows;
                }
            };
        let sched = match quicksand_soil::shaking::Schedule::from_durations(
            u.dt_s,
            sh.rest_s,
            excitation.duration_s(),
            0.0,
        ) {
            Ok(x) => x,
            Err(e) => {
                self.problem("shaking.rest_s", None, e.to_string());
                return rows;
            }
        };
        let steps = s.run.steps.div_ceil(2) * 2;
        let need = sched.rest_steps + sched.shaking_steps;
        if steps < need && !s.run.deposition_only() {
            self.problem(
                "run.steps",
                Some(s.run.steps.to_string()),
                format!(
                    "a shaking run needs at least {need} steps: {} of rest and {} of shaking; \
                     steps beyond are the dissipation phase",
                    sched.rest_steps, sched.shaking_steps
                ),
            );
        }
        // Terzaghi's time to the stop fraction (U = 90 % without one) over the drainage path H,
        // the deposit's height above its impervious base: t = T_v(U) H^2 / c_v.
        let fraction = sh.stop_at_dissipated_fraction.unwrap_or(0.9);
        let t_v = quicksand_soil::poromechanics::terzaghi_time_factor(fraction).unwrap_or(f64::NAN);
        let t_terzaghi = t_v * column.drainage_time_s;
        if let Some(f) = sh.stop_at_dissipated_fraction {
            let after_s = steps.saturating_sub(need) as f64 * u.dt_s;
            if steps >= need && after_s < t_terzaghi && !s.run.deposition_only() {
                let want = need + (t_terzaghi / u.dt_s).ceil() as u64;
                self.warn(
                    "run.steps",
                    format!(
                        "the run ends {after_s:.4} s after the shaking, before Terzaghi's time to \
                         U = {:.0} % from the column's c_v, {t_terzaghi:.4} s (T_v = {t_v:.3}, \
                         drainage time H^2 / c_v {:.4} s): it would stop at run.steps before \
                         shaking.stop_at_dissipated_fraction = {f} is reached; give run.steps \
                         >= {want}, several times more for a liquefied deposit, which \
                         reconsolidates more slowly (docs/soil.md, section 11)",
                        100.0 * f,
                        column.drainage_time_s
                    ),
                );
            }
        }
        let cs = u.dx_m / u.dt_s / 3f64.sqrt();
        let v_peak = match excitation.prepared() {
            Ok(p) => p.peak_velocity_m_s(excitation.duration_s()),
            Err(_) => 0.0,
        };
        let period = excitation.dominant_period_s();
        let estimated = if s.deposit.is_some() {
            " (estimated)"
        } else {
            ""
        };
        let name = |n: &str| format!("{n}{estimated}");
        rows.extend([
            quantity(
                &name("deposit porosity n"),
                Some(stats.porosity),
                "-",
                None,
                "",
            ),
            quantity(
                &name("deposit coordination"),
                Some(stats.coordination),
                "-",
                None,
                "",
            ),
            quantity(
                &name("deposit thickness H"),
                Some(stats.surface_height_m - stats.base_level_m),
                "m",
                Some((stats.surface_height_m - stats.base_level_m) / u.dx_m),
                "dx",
            ),
            quantity(
                "sigma'_v at mid-depth",
                Some(column.mid_vertical_effective_stress_pa),
                "Pa",
                None,
                "",
            ),
            quantity(
                "skeleton constrained modulus M (Walton smooth limit)",
                Some(column.constrained_modulus_pa),
                "Pa",
                None,
                "",
            ),
            quantity(
                "K_f / (n M)",
                Some(column.fluid_to_skeleton_stiffness),
                "-",
                None,
                "",
            ),
            quantity(
                "Skempton's B = 1 / (1 + n M / K_f)",
                Some(column.skempton_b),
                "-",
                None,
                "",
            ),
            quantity(
                "sound speed for B = 0.95",
                Some(column.saturating_sound_speed_m_s),
                "m/s",
                None,
                "",
            ),
            quantity(
                "shear-wave speed V_s",
                Some(column.shear_wave_speed_m_s),
                "m/s",
                Some(column.shear_wave_speed_m_s / cs / 3f64.sqrt()),
                "dx/dt",
            ),
            quantity(
                "fundamental frequency V_s / (4 H)",
                Some(column.fundamental_frequency_hz),
                "Hz",
                None,
                "",
            ),
            quantity(
                "loading period",
                Some(period),
                "s",
                Some(period / u.dt_s),
                "dt",
            ),
            quantity(
                "Kozeny-Carman permeability",
                Some(column.permeability_m2),
                "m^2",
                Some(column.permeability_m2 / (u.dx_m * u.dx_m)),
                "dx^2",
            ),
            quantity(
                "drainage time H^2 / c_v",
                Some(column.drainage_time_s),
                "s",
                Some(column.drainage_time_s / u.dt_s),
                "dt",
            ),
            quantity(
                "drainage time / loading period",
                Some(column.drainage_to_loading),
                "-",
                None,
                "",
            ),
            quantity(
                &format!(
                    "Terzaghi time to U = {:.0} %, T_v H^2 / c_v (T_v = {t_v:.3})",
                    100.0 * fraction
                ),
                Some(t_terzaghi),
                "s",
                Some(t_terzaghi / u.dt_s),
                "dt",
            ),
            quantity(
                "acoustic period of the column",
                Some(column.acoustic_period_s),
                "s",
                Some(column.acoustic_period_s / u.dt_s),
                "dt",
            ),
            quantity(
                "base velocity Mach number",
                Some(v_peak / cs),
                "-",
                None,
                "",
            ),
            quantity("rest steps", Some(sched.rest_steps as f64), "-", None, ""),
            quantity(
                "shaking steps",
                Some(sched.shaking_steps as f64),
                "-",
                None,
                "",
            ),
            quantity(
                "dissipation steps",
                Some(steps.saturating_sub(need) as f64),
                "-",
                None,
                "",
            ),
        ]);
        if let Some(csr) = shaking_csr(
            s,
            &stats,
            &column,
            excitation.peak_acceleration_m_s2(),
            g_level,
        ) {
            rows.push(quantity(
                "cyclic stress ratio at mid-depth (Seed-Idriss)",
                Some(csr),
                "-",
                None,
                "",
            ));
        }
        if let Some(c) = g_level {
            rows.push(quantity(
                "prototype thickness N H",
                Some(c.length_to_prototype_m(stats.surface_height_m - stats.base_level_m)),
                "m",
                None,
                "",
            ));
            rows.push(quantity(
                "prototype duration of the run",
                Some(c.time_to_prototype_s(steps as f64 * u.dt_s)),
                "s",
                None,
                "",
            ));
        }
        if column.fluid_to_skeleton_stiffness < 1.0 {
            self.warn(
                "fluid.sound_speed_m_s",
                format!(
                    "K_f / (n M) = {:.2} < 1: the lattice fluid is softer than the skeleton and \
                     little pore pressure can build up; raise the sound speed or soften the \
                     grains (scaling.md, item 3)",
                    column.fluid_to_skeleton_stiffness
                ),
            );
        }
        if column.fluid_to_skeleton_stiffness >= 1.0
            && column.skempton_b < quicksand_soil::column::SATURATED_B
        {
            self.warn(
                "fluid.sound_speed_m_s",
                format!(
                    "Skempton's B = {:.3} < {}: a laboratory sample this compliant would not \
                     count as saturated (an undrained load raises the pore pressure by B times \
                     the load); a sound speed of {:.0} m/s gives B = {} at mid-depth \
                     (docs/soil.md, section 10)",
                    column.skempton_b,
                    quicksand_soil::column::SATURATED_B,
                    column.saturating_sound_speed_m_s.ceil(),
                    quicksand_soil::column::SATURATED_B
                ),
            );
        }
        if column.drainage_to_loading < 1.0 {
            self.warn(
                "fluid.kinematic_viscosity_m2_s",
                format!(
                    "the deposit drains in {:.2} loading periods: faster than it is loaded, so \
                     it cannot liquefy; raise the viscosity (scaling.md, item 4)",
                    column.drainage_to_loading
                ),
            );
        }
        if v_peak / cs > 0.1 {
            self.warn(
                "shaking.excitation",
                format!(
                    "the base velocity reaches Mach {:.3} of the lattice fluid: compressibility \
                     errors grow as Ma^2",
                    v_peak / cs
                ),
            );
        }
        rows
    }
}

/// The cyclic stress ratio of the shaking at the deposit's mid-depth by Seed and Idriss's
/// simplified procedure (`quicksand_soil::column::simplified_cyclic_stress_ratio`), with the
/// base's peak acceleration (the column's amplification left out) over the grains' gravity, the
/// estimated porosity and the prototype depth (model depth times the g-level); `None` without
/// grains or gravity, or where the procedure does not apply.
fn shaking_csr(
    s: &Scenario,
    stats: &quicksand_soil::deposit::DepositStats,
    column: &quicksand_soil::column::ColumnNumbers,
    peak_acceleration_m_s2: f64,
    g_level: Option<quicksand_soil::scaling::Centrifuge>,
) -> Option<f64> {
    let gs = s.grains.as_ref()?;
    let g = gs.gravity_m_s2.iter().map(|v| v * v).sum::<f64>().sqrt();
    if g.is_nan() || g <= 0.0 {
        return None;
    }
    let rho_f = s.fluid.density_kg_m3;
    let buoyant = (1.0 - stats.porosity) * (gs.density_kg_m3 - rho_f);
    let half_depth_m = 0.5 * (stats.surface_height_m - stats.base_level_m);
    let depth = g_level.map_or(half_depth_m, |c| c.length_to_prototype_m(half_depth_m));
    quicksand_soil::column::simplified_cyclic_stress_ratio(
        peak_acceleration_m_s2 / g,
        column.saturated_density_kg_m3,
        buoyant,
        depth,
    )
    .ok()
}

/// The grains of a run with `[deposit]`, for the wall-time estimate: the diameters it will
/// draw (same seed), a rough base of about 0.7 L_x L_y / d^2 grains, and a deposition of
/// [`crate::cost::SETTLING_OVER_FREE_FALL`] free-fall times of the generation cloud at the
/// deposition's DEM step ([`crate::cost::DepositionPlan`]).
pub(super) fn deposit_load(
    s: &Scenario,
    origin: &str,
    gs: &crate::sections::grains::GrainsSection,
    d: &DerivedFluid,
    r_min: f64,
) -> Option<GrainLoad> {
    let spec = s.deposit_spec(origin).ok()?;
    let plan = crate::cost::DepositionPlan::of(&spec)?;
    let dx = d.units.dx_m;
    let surface = |dm: f64| std::f64::consts::PI * (dm / dx).powi(2);
    let (t_r, sub_steps) = dem_sub_steps(gs, d, r_min, gs.density_kg_m3);
    Some(GrainLoad {
        grains: plan.grains(),
        surface_cells: plan.diameters_m.iter().map(|&dm| surface(dm)).sum::<f64>()
            + plan.base_grains * surface(plan.base_diameter_m),
        sub_steps,
        deposition_grain_steps: Some(plan.grain_steps(t_r)),
    })
}
