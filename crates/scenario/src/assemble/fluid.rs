//! The fluid model of a scenario: the lattice units derived from `[fluid]` and `[domain]`, the
//! faces, the obstacles, and the [`FluidModel`] built from them.

use quicksand_lbm::{Collision, Dims, FaceBoundary, LatticeConfig, LatticeD3Q15};
use quicksand_sim::FluidModel;
use quicksand_units::{derive, DerivedFluid, FluidSpec, Resolution, TimeScale, Warning};

use crate::sections::fluid::{FaceSpec, Obstacle};
use crate::{Scenario, ScenarioError};

/// A scenario turned into a runnable model, with what was derived on the way.
pub struct Built {
    /// The fluid model, initialised at rest.
    pub model: FluidModel,
    /// Derived fluid quantities (dx, dt, tau, c_s, K_f, Mach).
    pub derived: DerivedFluid,
    /// Doubtful choices.
    pub warnings: Vec<Warning>,
}
impl Scenario {
    /// Validates the scenario and derives the lattice units, without allocating the lattice.
    pub fn derive(&self, origin: &str) -> Result<(DerivedFluid, Vec<Warning>), ScenarioError> {
        let f = &self.fluid;
        let value_err = |key: &str, value: String, allowed: &str| ScenarioError::Value {
            path: origin.to_string(),
            key: key.to_string(),
            value,
            allowed: allowed.to_string(),
        };
        let resolution = match (f.dx_m, f.cells_per_length) {
            (Some(dx), None) => Resolution::SpacingM(dx),
            (None, Some(c)) => Resolution::CellsPerLength {
                length_m: c.length_m,
                cells: c.cells,
            },
            _ => {
                return Err(value_err(
                    "fluid.dx_m",
                    format!("{:?} / cells_per_length {:?}", f.dx_m, f.cells_per_length),
                    "give exactly one of fluid.dx_m and fluid.cells_per_length",
                ))
            }
        };
        let time = match (f.tau, f.dt_s, f.sound_speed_m_s) {
            (Some(t), None, None) => TimeScale::Tau(t),
            (None, Some(dt), None) => TimeScale::TimeStepS(dt),
            (None, None, Some(c)) => TimeScale::SoundSpeedMS(c),
            _ => {
                return Err(value_err(
                    "fluid.tau",
                    format!(
                        "tau {:?}, dt_s {:?}, sound_speed_m_s {:?}",
                        f.tau, f.dt_s, f.sound_speed_m_s
                    ),
                    "give exactly one of fluid.tau, fluid.dt_s and fluid.sound_speed_m_s",
                ))
            }
        };
        let spec = FluidSpec {
            density_kg_m3: f.density_kg_m3,
            kinematic_viscosity_m2_s: f.kinematic_viscosity_m2_s,
            resolution,
            time,
            max_velocity_m_s: f.max_velocity_m_s,
            bgk: matches!(f.collision, Collision::Bgk),
        };
        let (derived, warnings) = derive(&spec, "fluid").map_err(|e| ScenarioError::Value {
            path: origin.to_string(),
            key: e.key,
            value: format!("{}", e.value),
            allowed: e.allowed,
        })?;
        if let Collision::Trt { magic } = f.collision {
            if !(magic > 0.0 && magic.is_finite()) {
                return Err(value_err(
                    "fluid.collision.magic",
                    magic.to_string(),
                    "must be > 0; 3/16 places bounce-back walls exactly mid-link",
                ));
            }
        }
        let [nx, ny, nz] = self.domain.cells;
        if nx == 0 || ny == 0 || nz == 0 {
            return Err(value_err(
                "domain.cells",
                format!("{:?}", self.domain.cells),
                "at least 1 cell along every axis",
            ));
        }
        if self.run.steps == 0 || self.run.csv_every_steps == 0 || self.run.guard_every_steps == 0 {
            return Err(value_err(
                "run",
                format!(
                    "steps {}, csv_every_steps {}, guard_every_steps {}",
                    self.run.steps, self.run.csv_every_steps, self.run.guard_every_steps
                ),
                "steps, csv_every_steps and guard_every_steps must be >= 1",
            ));
        }
        let faces = self.faces(&derived);
        for (a, axis) in ["x", "y", "z"].into_iter().enumerate() {
            let lo = matches!(faces[2 * a], FaceBoundary::Periodic);
            let hi = matches!(faces[2 * a + 1], FaceBoundary::Periodic);
            if lo != hi {
                return Err(value_err(
                    &format!("domain.{axis}_min / domain.{axis}_max"),
                    format!("{:?} / {:?}", faces[2 * a], faces[2 * a + 1]),
                    "periodic must be set on both faces of an axis or on neither",
                ));
            }
        }
        for (k, o) in self.obstacle.iter().enumerate() {
            if let Obstacle::Sphere { radius_m, .. } = o {
                if !(*radius_m > 0.0 && radius_m.is_finite()) {
                    return Err(value_err(
                        &format!("obstacle[{k}].radius_m"),
                        radius_m.to_string(),
                        "must be a finite number > 0 (m)",
                    ));
                }
            }
        }
        Ok((derived, warnings))
    }

    /// Face boundaries in lattice units.
    fn faces(&self, d: &DerivedFluid) -> [FaceBoundary; 6] {
        let u = d.units;
        let conv = |f: &FaceSpec| match *f {
            FaceSpec::Periodic => FaceBoundary::Periodic,
            FaceSpec::NoSlip => FaceBoundary::NoSlip,
            FaceSpec::MovingWall { velocity_m_s } => FaceBoundary::MovingWall {
                velocity_lu: velocity_m_s.map(|v| u.velocity_lu(v)),
            },
            FaceSpec::Pressure { excess_pressure_pa } => FaceBoundary::Pressure {
                density_lu: u.density_lu_for_pressure(excess_pressure_pa),
            },
        };
        let d = &self.domain;
        [&d.x_min, &d.x_max, &d.y_min, &d.y_max, &d.z_min, &d.z_max].map(conv)
    }

    /// Validates, then allocates and initialises the model.
    pub fn build(&self, origin: &str) -> Result<Built, ScenarioError> {
        let (derived, warnings) = self.derive(origin)?;
        let [nx, ny, nz] = self.domain.cells;
        let dims = Dims { nx, ny, nz };
        let mut lattice = LatticeD3Q15::new(&LatticeConfig {
            dims,
            faces: self.faces(&derived),
            collision: self.fluid.collision,
            tau: derived.tau,
        })
        .map_err(ScenarioError::model(origin, ""))?;
        let dx = derived.units.dx_m;
        for c in 0..dims.cells() {
            let (x, y, z) = dims.coords(c);
            let p = [x, y, z].map(|i| (i as f64 + 0.5) * dx);
            if self.obstacle.iter().any(|o| o.contains(p)) {
                lattice
                    .set_solid(x, y, z, true)
                    .expect("coordinates come from the lattice itself");
            }
        }
        let mut model = FluidModel::new(
            lattice,
            derived.units,
            self.run.guard_every_steps,
            quicksand_lbm::guard::DEFAULT_MACH_LIMIT,
        );
        model.set_body_force_n_m3(self.fluid.body_force_n_m3);
        Ok(Built {
            model,
            derived,
            warnings,
        })
    }
}
