//! The fluid-side sections of a scenario: `[run]`, `[domain]` with its faces, `[fluid]` and
//! `[[obstacle]]`. Plain data, read by serde; the models are built from them in
//! [`crate::assemble`].

use quicksand_lbm::Collision;
use serde::{Deserialize, Serialize};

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
