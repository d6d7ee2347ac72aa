//! The rules that span keys, checked on the parsed scenario: periodic pairs, wall motion,
//! obstacles, the derived tau, Mach number and lattice size against memory here; the grains in
//! [`grains`] and the soil job in [`soil`].

use quicksand_units::DerivedFluid;

use super::locate::LineCol;
use super::Finding;
use crate::cost::GrainLoad;
use crate::sections::fluid::{FaceSpec, Obstacle};
use crate::Scenario;

mod grains;
mod soil;

pub use grains::MAX_START_OVERLAP;

/// The rules that span keys, checked on the parsed scenario.
pub(super) struct Rules<'a> {
    pub(super) origin: &'a str,
    pub(super) at: &'a dyn Fn(&str) -> LineCol,
    pub(super) problems: Vec<Finding>,
    pub(super) warnings: Vec<Finding>,
    /// The grains, for the wall-time estimate.
    pub(super) grain_load: Option<GrainLoad>,
}

impl Rules<'_> {
    fn finding(&self, key: &str, value: Option<String>, message: String) -> Finding {
        let (line, column) = (self.at)(key);
        Finding {
            file: self.origin.to_string(),
            line,
            column,
            key: key.to_string(),
            value,
            message,
        }
    }

    pub(super) fn problem(&mut self, key: &str, value: Option<String>, message: String) {
        let f = self.finding(key, value, message);
        self.problems.push(f);
    }

    pub(super) fn warn(&mut self, key: &str, message: String) {
        let f = self.finding(key, None, message);
        self.warnings.push(f);
    }

    fn faces(s: &Scenario) -> [(&'static str, FaceSpec); 6] {
        let d = &s.domain;
        [
            ("x_min", d.x_min),
            ("x_max", d.x_max),
            ("y_min", d.y_min),
            ("y_max", d.y_max),
            ("z_min", d.z_min),
            ("z_max", d.z_max),
        ]
    }

    pub(super) fn cross_key(&mut self, s: &Scenario) {
        if s.run.deposition_only() && s.deposit.is_none() {
            self.problem(
                "run.stop_after",
                Some("\"deposition\"".into()),
                "there is no [deposit] to prepare: add one, or remove run.stop_after".into(),
            );
        }
        let faces = Self::faces(s);
        for a in 0..3 {
            let (lo, hi) = (faces[2 * a], faces[2 * a + 1]);
            let lp = matches!(lo.1, FaceSpec::Periodic);
            let hp = matches!(hi.1, FaceSpec::Periodic);
            if lp != hp {
                let (p, other) = if lp { (lo, hi) } else { (hi, lo) };
                self.problem(
                    &format!("domain.{}", p.0),
                    Some("periodic".into()),
                    format!(
                        "periodic faces come in pairs, but domain.{} is not periodic: make both \
                         periodic or neither (a face left out is periodic)",
                        other.0
                    ),
                );
            }
        }
        for (k, (name, face)) in faces.iter().enumerate() {
            if let FaceSpec::MovingWall { velocity_m_s } = face {
                let normal = velocity_m_s[k / 2];
                if normal != 0.0 {
                    self.problem(
                        &format!("domain.{name}.velocity_m_s"),
                        Some(format!("{velocity_m_s:?}")),
                        format!(
                            "a moving wall moves in its own plane: the {} component (normal to \
                             the face) must be 0; a normal component would add or remove fluid \
                             without moving the wall",
                            ["x", "y", "z"][k / 2]
                        ),
                    );
                }
            }
        }
        for (k, o) in s.obstacle.iter().enumerate() {
            if let Obstacle::Box { min_m, max_m } = o {
                if (0..3).any(|a| max_m[a] < min_m[a]) {
                    self.problem(
                        &format!("obstacle[{k}].max_m"),
                        Some(format!("{max_m:?}")),
                        format!("must be >= min_m = {min_m:?} along every axis"),
                    );
                }
            }
        }
        let deposition_only = s.run.deposition_only() && s.deposit.is_some();
        if s.run.csv_every_steps > s.run.steps && !deposition_only {
            self.warn(
                "run.csv_every_steps",
                format!(
                    "larger than run.steps = {}: fluid_summary.csv gets only the first and last \
                     records",
                    s.run.steps
                ),
            );
        }
        if s.run.vtk_every_steps > s.run.steps && !deposition_only {
            self.warn(
                "run.vtk_every_steps",
                format!(
                    "larger than run.steps = {}: only the final state is written",
                    s.run.steps
                ),
            );
        }
    }

    pub(super) fn with_derived(
        &mut self,
        s: &Scenario,
        d: &DerivedFluid,
        g: &crate::cost::Geometry,
    ) {
        let u = d.units;
        if g.cells_total.is_none() {
            self.problem(
                "domain.cells",
                Some(format!("{:?}", s.domain.cells)),
                "at most 2^32 cells per lattice (4.3e9); coarsen dx_m or shrink the box".into(),
            );
            return;
        }
        if let (Some(need), Some(have)) = (g.memory_bytes, crate::cost::physical_memory_bytes()) {
            if need > have {
                self.problem(
                    "domain.cells",
                    Some(format!("{:?}", s.domain.cells)),
                    format!(
                        "needs about {} of memory, this machine has {}",
                        crate::cost::bytes_text(need),
                        crate::cost::bytes_text(have)
                    ),
                );
            } else if need > have / 2 {
                self.warn(
                    "domain.cells",
                    format!(
                        "needs about {} of this machine's {} of memory",
                        crate::cost::bytes_text(need),
                        crate::cost::bytes_text(have)
                    ),
                );
            }
        }
        if g.fluid_cells == Some(0) {
            self.problem(
                "obstacle",
                None,
                "the obstacles cover every cell: there is no fluid".into(),
            );
        }
        for (k, covered) in g.cells_per_obstacle.iter().enumerate() {
            if *covered == 0 {
                self.warn(
                    &format!("obstacle[{k}]"),
                    "covers no cell centre of the domain, so it has no effect".into(),
                );
            }
        }
        for (k, o) in s.obstacle.iter().enumerate() {
            if let Obstacle::Sphere { radius_m, .. } = o {
                let cells = 2.0 * radius_m / u.dx_m;
                if cells < crate::cost::MIN_CELLS_PER_DIAMETER {
                    self.warn(
                        &format!("obstacle[{k}].radius_m"),
                        format!(
                            "{cells:.1} cells across the diameter; below {} the staircase \
                             sphere's drag and the permeability are off by several per cent",
                            crate::cost::MIN_CELLS_PER_DIAMETER
                        ),
                    );
                }
            }
        }
        let sound = d.sound_speed_m_s;
        for (name, face) in Self::faces(s) {
            match face {
                FaceSpec::MovingWall { velocity_m_s } => {
                    let speed = velocity_m_s.iter().map(|v| v * v).sum::<f64>().sqrt();
                    if speed > s.fluid.max_velocity_m_s {
                        self.warn(
                            "fluid.max_velocity_m_s",
                            format!(
                                "{} m/s is below the speed of domain.{name} ({speed:.3e} m/s): the \
                                 Mach number {:.3} of the wall is what counts",
                                s.fluid.max_velocity_m_s,
                                speed / sound
                            ),
                        );
                    }
                }
                FaceSpec::Pressure { excess_pressure_pa } => {
                    let rel = u.density_lu_for_pressure(excess_pressure_pa) - 1.0;
                    if rel <= -1.0 {
                        self.problem(
                            &format!("domain.{name}.excess_pressure_pa"),
                            Some(excess_pressure_pa.to_string()),
                            format!(
                                "gives a non-positive lattice density; it must be above -{:.4e} \
                                 Pa (-rho c_s^2)",
                                d.bulk_modulus_pa
                            ),
                        );
                    } else if rel.abs() > crate::cost::PRESSURE_DENSITY_WARN {
                        self.warn(
                            &format!("domain.{name}.excess_pressure_pa"),
                            format!(
                                "changes the lattice density by {:.1} %: compressibility errors \
                                 of that order (raise the sound speed or lower the pressure)",
                                100.0 * rel
                            ),
                        );
                    }
                }
                _ => {}
            }
        }
        let force = s.fluid.body_force_n_m3.iter().any(|&f| f != 0.0);
        let faces = Self::faces(s);
        let wall = faces
            .iter()
            .any(|(_, f)| matches!(f, FaceSpec::MovingWall { .. }));
        let pressures: Vec<f64> = faces
            .iter()
            .filter_map(|(_, f)| match f {
                FaceSpec::Pressure { excess_pressure_pa } => Some(*excess_pressure_pa),
                _ => None,
            })
            .collect();
        let drop = pressures.iter().any(|p| *p != pressures[0]);
        // Grains (moving, spinning or sinking) drive the fluid themselves.
        if !force && !wall && !drop && s.grains.is_none() {
            self.warn(
                "fluid.body_force_n_m3",
                "nothing drives the flow (no body force, moving wall or pressure difference): \
                 the fluid stays at rest"
                    .into(),
            );
        }
        if let Some(ratio) = g.simulated_over_viscous.filter(|_| s.grains.is_none()) {
            if ratio < crate::cost::STEADY_RATIO_WARN {
                self.warn(
                    "run.steps",
                    format!(
                        "the run covers {:.1e} s, {:.1} % of the viscous time L^2/nu = {:.3e} s \
                         across the {:.3e} m the flow must diffuse over: the flow will be far \
                         from steady",
                        g.simulated_s,
                        100.0 * ratio,
                        g.viscous_time_s.unwrap_or(f64::NAN),
                        g.viscous_length_m.unwrap_or(f64::NAN)
                    ),
                );
            }
        }
    }
}
