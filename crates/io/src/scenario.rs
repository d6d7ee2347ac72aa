//! The scenario file (TOML): what `quicksand run SCENARIO.toml` reads. Every key is in SI units
//! with the unit in its name; unknown keys are refused.
//!
//! This module holds the fluid part; the grain, coupling and probe sections are in
//! [`crate::coupled_scenario`], the soil sections (deposit, shaking, centrifuge) in
//! [`crate::shaking_scenario`].

use quicksand_lbm::{Collision, Dims, FaceBoundary, LatticeConfig, LatticeD3Q15};
use quicksand_sim::FluidModel;
use quicksand_units::{derive, DerivedFluid, FluidSpec, Resolution, TimeScale, Warning};
use serde::{Deserialize, Serialize};

use crate::IoError;

/// The embedded default scenario run by `quicksand run` without arguments: a small loose
/// deposit in a 50-g centrifuge model, saturated and shaken until it liquefies
/// (docs/soil.md, "The default run").
pub const DEFAULT_SCENARIO: &str = include_str!("default_scenario.toml");

/// A fluid-only scenario (water through a periodic array of fixed grains, also
/// `examples/sc_array_permeability.toml`), the document the parser and checker tests mutate.
pub const FLUID_EXAMPLE: &str = include_str!("fluid_example.toml");

/// A whole scenario.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Run control.
    pub run: RunSpec,
    /// Lattice extent and face boundaries.
    pub domain: DomainSpec,
    /// Pore-fluid properties.
    pub fluid: FluidSection,
    /// Fixed solid obstacles (resting grains, walls inside the box).
    #[serde(default)]
    pub obstacle: Vec<Obstacle>,
    /// Grains: material, contact law and source. Present = a coupled fluid-grain run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grains: Option<crate::coupled_scenario::GrainsSection>,
    /// Grains given one by one.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub grain: Vec<crate::coupled_scenario::GrainEntry>,
    /// Coupling method and options.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coupling: Option<crate::coupled_scenario::CouplingSection>,
    /// Extra measurements of a coupled run.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub probe: Vec<crate::coupled_scenario::Probe>,
    /// Grains prepared before the run (a soil deposit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub deposit: Option<crate::shaking_scenario::DepositSection>,
    /// Base shaking of the saturated column. Present = a shaking run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shaking: Option<crate::shaking_scenario::ShakingSection>,
    /// Centrifuge scaling of the shaking.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub centrifuge: Option<crate::shaking_scenario::CentrifugeSection>,
}

/// `[run]`: how long and how often to write.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Fluid time steps to run (>= 1).
    pub steps: u64,
    /// Steps between CSV records (>= 1). Default 100: cheap, and fine enough to see transients.
    #[serde(default = "default_csv_every")]
    pub csv_every_steps: u64,
    /// Steps between VTK field files (0 = only the final state). Default 0.
    #[serde(default)]
    pub vtk_every_steps: u64,
    /// Steps between stability checks (>= 1). Default 100: a scan costs about one step, so the
    /// guard adds ~1 % and catches a blow-up within 100 steps of its start.
    #[serde(default = "default_guard_every")]
    pub guard_every_steps: u64,
    /// Steps between checkpoints written into the output folder (0 = none). Default 0.
    #[serde(default)]
    pub checkpoint_every_steps: u64,
    /// Wall-clock minutes between checkpoints (0 = none), in addition to
    /// `checkpoint_every_steps`. Default 0. Checkpoints never change the results, so a run
    /// with them writes the same files as one without.
    #[serde(default)]
    pub checkpoint_every_minutes: f64,
    /// Where the run ends: `"end"` runs all `steps`; `"deposition"` stops once the
    /// `[deposit]` is prepared (deposit.csv, deposit.json, deposit.vtu), for a deposit that
    /// several shaking runs then share through `grains.file`. Default `"end"`.
    #[serde(default = "default_stop_after", skip_serializing_if = "stops_at_end")]
    pub stop_after: String,
}

fn default_stop_after() -> String {
    "end".into()
}
fn stops_at_end(s: &str) -> bool {
    s == "end"
}

impl RunSpec {
    /// Whether the run ends after its deposition (`stop_after = "deposition"`).
    pub fn deposition_only(&self) -> bool {
        self.stop_after == "deposition"
    }
}

fn default_csv_every() -> u64 {
    100
}
fn default_guard_every() -> u64 {
    100
}

/// `[domain]`: the box in lattice cells and its six faces.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainSpec {
    /// Cells along x, y, z (each >= 1).
    pub cells: [usize; 3],
    /// Face x = 0. Default periodic.
    #[serde(default)]
    pub x_min: FaceSpec,
    /// Face x = nx dx. Default periodic.
    #[serde(default)]
    pub x_max: FaceSpec,
    /// Face y = 0. Default periodic.
    #[serde(default)]
    pub y_min: FaceSpec,
    /// Face y = ny dx. Default periodic.
    #[serde(default)]
    pub y_max: FaceSpec,
    /// Face z = 0 (the base). Default periodic.
    #[serde(default)]
    pub z_min: FaceSpec,
    /// Face z = nz dx (the surface). Default periodic.
    #[serde(default)]
    pub z_max: FaceSpec,
}

/// Boundary of one face, SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum FaceSpec {
    /// Wraps onto the opposite face (set both faces of an axis).
    #[default]
    Periodic,
    /// Resting no-slip wall.
    NoSlip,
    /// Wall moving in its own plane.
    MovingWall {
        /// Wall velocity (m/s).
        velocity_m_s: [f64; 3],
    },
    /// Open boundary at a fixed pressure (a drained surface).
    Pressure {
        /// Pressure above the reference (Pa); 0 keeps the reference pressure.
        excess_pressure_pa: f64,
    },
}

/// `[fluid]`: the pore fluid in SI units.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidSection {
    /// Density (kg/m^3, > 0).
    pub density_kg_m3: f64,
    /// Kinematic viscosity (m^2/s, > 0).
    pub kinematic_viscosity_m2_s: f64,
    /// Lattice spacing (m). Give this or `cells_per_length`.
    pub dx_m: Option<f64>,
    /// Cells across a reference length. Give this or `dx_m`.
    pub cells_per_length: Option<CellsPerLength>,
    /// Relaxation time (> 0.5). Give exactly one of `tau`, `dt_s`, `sound_speed_m_s`.
    pub tau: Option<f64>,
    /// Fluid time step (s).
    pub dt_s: Option<f64>,
    /// Lattice sound speed (m/s).
    pub sound_speed_m_s: Option<f64>,
    /// Largest velocity expected in the fluid (m/s, >= 0); sets the reported Mach number.
    pub max_velocity_m_s: f64,
    /// Collision operator. Default TRT with Lambda = 3/16 (exact half-way walls).
    #[serde(default)]
    pub collision: Collision,
    /// Uniform body-force density (N/m^3), e.g. a driving pressure gradient. Default zero.
    #[serde(default)]
    pub body_force_n_m3: [f64; 3],
}

/// `cells_per_length = { length_m = .., cells = .. }`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellsPerLength {
    /// Reference length (m), e.g. a grain diameter.
    pub length_m: f64,
    /// Cells across it.
    pub cells: f64,
}

/// A fixed solid region; cells whose centre lies inside are solid.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case", deny_unknown_fields)]
pub enum Obstacle {
    /// A sphere.
    Sphere {
        /// Centre (m), measured from the corner of cell (0, 0, 0).
        center_m: [f64; 3],
        /// Radius (m, > 0).
        radius_m: f64,
    },
    /// An axis-aligned box.
    Box {
        /// Lower corner (m).
        min_m: [f64; 3],
        /// Upper corner (m).
        max_m: [f64; 3],
    },
}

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
    /// Parses TOML text; `origin` names the file in messages.
    pub fn parse(text: &str, origin: &str) -> Result<Self, IoError> {
        toml::from_str(text).map_err(|e| IoError::Scenario {
            path: origin.to_string(),
            message: e.to_string().trim_end().to_string(),
        })
    }

    /// Reads and parses a scenario file.
    pub fn read(path: &std::path::Path) -> Result<Self, IoError> {
        let text = std::fs::read_to_string(path).map_err(|source| IoError::File {
            action: "cannot read scenario",
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, &path.display().to_string())
    }

    /// Validates the scenario and derives the lattice units, without allocating the lattice.
    pub fn derive(&self, origin: &str) -> Result<(DerivedFluid, Vec<Warning>), IoError> {
        let f = &self.fluid;
        let value_err = |key: &str, value: String, allowed: &str| IoError::Value {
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
        let (derived, warnings) = derive(&spec, "fluid").map_err(|e| IoError::Value {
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
    pub fn build(&self, origin: &str) -> Result<Built, IoError> {
        let (derived, warnings) = self.derive(origin)?;
        let [nx, ny, nz] = self.domain.cells;
        let dims = Dims { nx, ny, nz };
        let mut lattice = LatticeD3Q15::new(&LatticeConfig {
            dims,
            faces: self.faces(&derived),
            collision: self.fluid.collision,
            tau: derived.tau,
        })
        .map_err(|e| IoError::Scenario {
            path: origin.to_string(),
            message: e.to_string(),
        })?;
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

impl Obstacle {
    /// `true` if point `p` (m) is inside.
    pub fn contains(&self, p: [f64; 3]) -> bool {
        match self {
            Obstacle::Sphere { center_m, radius_m } => {
                (0..3).map(|a| (p[a] - center_m[a]).powi(2)).sum::<f64>() < radius_m * radius_m
            }
            Obstacle::Box { min_m, max_m } => (0..3).all(|a| p[a] >= min_m[a] && p[a] <= max_m[a]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_scenario_parses_and_derives() {
        let s = Scenario::parse(FLUID_EXAMPLE, "<default>").unwrap();
        let (d, w) = s.derive("<default>").unwrap();
        assert!(w.is_empty(), "{w:?}");
        assert!(d.mach < 0.1);
    }

    #[test]
    fn unknown_keys_and_bad_values_are_refused_with_their_names() {
        let bad = FLUID_EXAMPLE.replace("kinematic_viscosity_m2_s", "kinematic_viscosity");
        let e = Scenario::parse(&bad, "s.toml").unwrap_err().to_string();
        assert!(
            e.contains("s.toml") && e.contains("kinematic_viscosity"),
            "{e}"
        );
        let mut s = Scenario::parse(FLUID_EXAMPLE, "s.toml").unwrap();
        s.fluid.tau = Some(0.5);
        let e = s.derive("s.toml").unwrap_err().to_string();
        assert!(e.contains("fluid.tau") && e.contains("0.5"), "{e}");
    }
}
