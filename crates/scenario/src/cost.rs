//! What a valid scenario will cost and what it derives, without allocating its lattice: the
//! cell counts, the table of derived quantities, memory and disk, and the expected wall time
//! from a measured lattice throughput (a cached `quicksand bench lbm --json` result, see
//! [`bench_cache_path`], or a one-second calibration run).

use std::path::PathBuf;
use std::time::Instant;

use quicksand_units::DerivedFluid;
use serde::Serialize;

use crate::sections::fluid::{FaceSpec, Obstacle};
use crate::Scenario;

/// One derived quantity, in physical and (where it has one) lattice units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Quantity {
    /// What it is, with its symbol.
    pub name: String,
    /// Value in SI units.
    pub si: Option<f64>,
    /// SI unit ("-" when dimensionless).
    pub si_unit: &'static str,
    /// Value in lattice units (dx = dt = 1, fluid density 1).
    pub lattice: Option<f64>,
    /// Lattice unit.
    pub lattice_unit: &'static str,
}

/// Where the default lattice throughput measurement is cached: `$QUICKSAND_BENCH_JSON` if set,
/// else `$XDG_CACHE_HOME/quicksand/bench-lbm.json`, else `$HOME/.cache/quicksand/bench-lbm.json`.
pub fn bench_cache_path() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("QUICKSAND_BENCH_JSON") {
        return Some(PathBuf::from(p));
    }
    let base = std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))?;
    Some(base.join("quicksand").join("bench-lbm.json"))
}

/// Below this many cells across a sphere's diameter a warning is given: staircase spheres of
/// fewer than about 6 cells give drag and permeability errors of several per cent (Ladd 1994;
/// Pan, Luo and Miller 2006 find ~10 cells per diameter for 1-2 % with TRT).
pub const MIN_CELLS_PER_DIAMETER: f64 = 6.0;
/// Relative lattice density change of a pressure face above which a warning is given: the
/// compressibility error of the weakly compressible lattice fluid is of this order.
pub const PRESSURE_DENSITY_WARN: f64 = 0.01;
/// Simulated time over viscous time below which the flow is warned to be far from steady.
pub const STEADY_RATIO_WARN: f64 = 0.1;
/// Bytes per cell of the populations: 15 directions of f64.
pub const POPULATION_BYTES_PER_CELL: u64 = 15 * 8;
/// Bytes per cell of the solid flags.
pub const FLAG_BYTES_PER_CELL: u64 = 1;
/// Bytes per cell held while a VTK field file is written: the moments (32), the four output
/// fields (6 doubles, 48) and the encoded file before it is written atomically (about 64).
pub const VTK_TRANSIENT_BYTES_PER_CELL: u64 = 32 + 48 + 64;
/// Bytes per cell of one VTK field file on disk (six doubles, base64-encoded, measured on the
/// examples).
pub const VTK_FILE_BYTES_PER_CELL: u64 = 64;
/// Cells per edge of the calibration box (an N^3 periodic box, 31 MiB: larger than the caches,
/// like the runs worth estimating).
pub const CALIBRATION_N: usize = 64;
/// Seconds the calibration aims to take in all.
pub const CALIBRATION_S: f64 = 1.0;
/// Largest number of cells the lattice accepts.
pub const MAX_CELLS: u64 = u32::MAX as u64;
/// Cell-obstacle tests above which cells are not counted one by one.
const COUNT_LIMIT: u64 = 200_000_000;

/// Cell counts and times of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Geometry {
    /// Cells of the lattice, `None` if above [`MAX_CELLS`].
    pub cells_total: Option<u64>,
    /// Fluid cells, when counted.
    pub fluid_cells: Option<u64>,
    /// Cell centres inside each obstacle (overlaps counted for each).
    pub cells_per_obstacle: Vec<u64>,
    /// Smallest sphere diameter in cells.
    pub smallest_sphere_cells: Option<f64>,
    /// Peak memory of the run (bytes), populations, flags and a VTK write.
    pub memory_bytes: Option<u64>,
    /// Simulated time steps * dt (s).
    pub simulated_s: f64,
    /// The length the flow must diffuse over: the smallest extent bounded by walls, else the
    /// smallest extent of the box (m).
    pub viscous_length_m: Option<f64>,
    /// L^2 / nu (s).
    pub viscous_time_s: Option<f64>,
    /// simulated_s / viscous_time_s.
    pub simulated_over_viscous: Option<f64>,
}

/// Counts cells and times; cheap (no lattice is allocated).
pub fn geometry(s: &Scenario, d: &DerivedFluid) -> Geometry {
    let [nx, ny, nz] = s.domain.cells.map(|n| n as u64);
    let cells_total = nx
        .checked_mul(ny)
        .and_then(|v| v.checked_mul(nz))
        .filter(|&c| c <= MAX_CELLS);
    let dx = d.units.dx_m;
    let mut per_obstacle = Vec::with_capacity(s.obstacle.len());
    let mut budget = COUNT_LIMIT;
    for o in &s.obstacle {
        let (lo, hi) = match o {
            Obstacle::Sphere { center_m, radius_m } => (
                center_m.map(|c| c - radius_m),
                center_m.map(|c| c + radius_m),
            ),
            Obstacle::Box { min_m, max_m } => (*min_m, *max_m),
        };
        let range = |a: usize, n: u64| {
            let first = ((lo[a] / dx - 0.5).floor().max(0.0) as u64).min(n);
            let last = ((hi[a] / dx - 0.5).ceil().max(-1.0) + 1.0).max(0.0) as u64;
            first..last.min(n)
        };
        let (rx, ry, rz) = (range(0, nx), range(1, ny), range(2, nz));
        let volume = (rx.end - rx.start) * (ry.end - ry.start) * (rz.end - rz.start);
        if volume > budget {
            per_obstacle.push(u64::MAX);
            continue;
        }
        budget -= volume;
        let mut n = 0;
        for z in rz.clone() {
            for y in ry.clone() {
                for x in rx.clone() {
                    let p = [x, y, z].map(|i| (i as f64 + 0.5) * dx);
                    n += o.contains(p) as u64;
                }
            }
        }
        per_obstacle.push(n);
    }
    let fluid_cells = cells_total.and_then(|c| {
        if s.obstacle.is_empty() {
            Some(c)
        } else if c.saturating_mul(s.obstacle.len() as u64) <= COUNT_LIMIT {
            let mut solid = 0;
            for z in 0..nz {
                for y in 0..ny {
                    for x in 0..nx {
                        let p = [x, y, z].map(|i| (i as f64 + 0.5) * dx);
                        solid += s.obstacle.iter().any(|o| o.contains(p)) as u64;
                    }
                }
            }
            Some(c - solid)
        } else {
            None
        }
    });
    per_obstacle.retain(|&n| n != u64::MAX);
    if per_obstacle.len() != s.obstacle.len() {
        per_obstacle.clear();
    }
    let smallest_sphere_cells = s
        .obstacle
        .iter()
        .filter_map(|o| match o {
            Obstacle::Sphere { radius_m, .. } => Some(2.0 * radius_m / dx),
            Obstacle::Box { .. } => None,
        })
        .min_by(f64::total_cmp);
    let memory_bytes = cells_total.map(|c| {
        let vtk = VTK_TRANSIENT_BYTES_PER_CELL;
        c * (POPULATION_BYTES_PER_CELL + FLAG_BYTES_PER_CELL + vtk)
    });
    let faces = [
        [s.domain.x_min, s.domain.x_max],
        [s.domain.y_min, s.domain.y_max],
        [s.domain.z_min, s.domain.z_max],
    ];
    let extent = s.domain.cells.map(|n| n as f64 * dx);
    let walled = (0..3)
        .filter(|&a| {
            faces[a]
                .iter()
                .any(|f| matches!(f, FaceSpec::NoSlip | FaceSpec::MovingWall { .. }))
        })
        .map(|a| extent[a])
        .min_by(f64::total_cmp);
    let viscous_length_m = walled.or_else(|| extent.into_iter().min_by(f64::total_cmp));
    let nu = s.fluid.kinematic_viscosity_m2_s;
    let viscous_time_s = viscous_length_m.map(|l| l * l / nu);
    let simulated_s = s.run.steps as f64 * d.units.dt_s;
    Geometry {
        cells_total,
        fluid_cells,
        cells_per_obstacle: per_obstacle,
        smallest_sphere_cells,
        memory_bytes,
        simulated_s,
        viscous_length_m,
        viscous_time_s,
        simulated_over_viscous: viscous_time_s.map(|t| simulated_s / t),
    }
}

/// A row of the derived table.
pub fn quantity(
    name: &str,
    si: Option<f64>,
    si_unit: &'static str,
    lattice: Option<f64>,
    lattice_unit: &'static str,
) -> Quantity {
    q(name, si, si_unit, lattice, lattice_unit)
}

fn q(
    name: &str,
    si: Option<f64>,
    si_unit: &'static str,
    lattice: Option<f64>,
    lattice_unit: &'static str,
) -> Quantity {
    Quantity {
        name: name.to_string(),
        si,
        si_unit,
        lattice,
        lattice_unit,
    }
}

/// The table of derived quantities printed by `quicksand check`.
pub fn quantities(s: &Scenario, d: &DerivedFluid, g: &Geometry) -> Vec<Quantity> {
    let u = d.units;
    let mut v = vec![
        q("lattice spacing dx", Some(u.dx_m), "m", Some(1.0), "dx"),
        q("time step dt", Some(u.dt_s), "s", Some(1.0), "dt"),
        q("relaxation time tau", Some(d.tau), "-", Some(d.tau), "-"),
    ];
    if let quicksand_lbm::Collision::Trt { magic } = s.fluid.collision {
        let tau_minus = 0.5 + magic / (d.tau - 0.5);
        v.push(q(
            "TRT antisymmetric relaxation tau-",
            Some(tau_minus),
            "-",
            Some(tau_minus),
            "-",
        ));
    }
    v.extend([
        q(
            "kinematic viscosity nu",
            Some(s.fluid.kinematic_viscosity_m2_s),
            "m^2/s",
            Some(d.viscosity_lu),
            "dx^2/dt",
        ),
        q(
            "lattice speed C = dx/dt",
            Some(d.lattice_speed_m_s),
            "m/s",
            Some(1.0),
            "dx/dt",
        ),
        q(
            "sound speed c_s = C/sqrt(3)",
            Some(d.sound_speed_m_s),
            "m/s",
            Some(1.0 / 3f64.sqrt()),
            "dx/dt",
        ),
        q(
            "fluid bulk modulus K_f = rho c_s^2",
            Some(d.bulk_modulus_pa),
            "Pa",
            Some(1.0 / 3.0),
            "rho dx^2/dt^2",
        ),
        q(
            "max velocity u_max",
            Some(s.fluid.max_velocity_m_s),
            "m/s",
            Some(d.max_velocity_lu),
            "dx/dt",
        ),
        q(
            "Mach number u_max / c_s",
            Some(d.mach),
            "-",
            Some(d.mach),
            "-",
        ),
    ]);
    let f = s.fluid.body_force_n_m3;
    let fmag = f.iter().map(|x| x * x).sum::<f64>().sqrt();
    if fmag > 0.0 {
        v.push(q(
            "body force density |f|",
            Some(fmag),
            "N/m^3",
            Some(u.force_density_lu(fmag)),
            "rho dx/dt^2",
        ));
    }
    let names = ["x", "y", "z"];
    for (a, n) in s.domain.cells.iter().enumerate() {
        v.push(q(
            &format!("box length along {}", names[a]),
            Some(*n as f64 * u.dx_m),
            "m",
            Some(*n as f64),
            "dx",
        ));
    }
    if let Some(c) = g.cells_total {
        v.push(q("cells", None, "", Some(c as f64), "cells"));
        if let Some(fl) = g.fluid_cells {
            v.push(q("fluid cells", None, "", Some(fl as f64), "cells"));
            v.push(q(
                "solid fraction",
                Some(1.0 - fl as f64 / c as f64),
                "-",
                None,
                "",
            ));
        }
    }
    if let Some(sc) = g.smallest_sphere_cells {
        v.push(q(
            "cells per smallest sphere diameter",
            Some(sc * u.dx_m),
            "m",
            Some(sc),
            "dx",
        ));
    }
    if let (Some(l), Some(t)) = (g.viscous_length_m, g.viscous_time_s) {
        v.push(q(
            "Reynolds number u_max L / nu",
            Some(s.fluid.max_velocity_m_s * l / s.fluid.kinematic_viscosity_m2_s),
            "-",
            None,
            "",
        ));
        v.push(q(
            "viscous time L^2 / nu",
            Some(t),
            "s",
            Some(t / u.dt_s),
            "dt",
        ));
    }
    v.push(q(
        "simulated time",
        Some(g.simulated_s),
        "s",
        Some(s.run.steps as f64),
        "dt",
    ));
    v
}

/// How to obtain the lattice throughput for the wall-time estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ThroughputChoice {
    /// The cached benchmark if present, else a calibration run of about one second.
    CachedOrCalibrate,
    /// The cached benchmark only (no estimate without it).
    CachedOnly,
    /// No throughput, no wall-time estimate.
    Skip,
}

/// A measured lattice throughput, with what the wall-time model needs.
///
/// The model of one step is `step_overhead_s + bulk_cells / (mlups 1e6) + boundary_cells /
/// (boundary_mlups 1e6)`: cells in the first layer of a non-periodic face take the kernel's
/// general per-link path, and every step has a fixed cost (thread dispatch) that dominates
/// lattices of a few thousand cells.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Throughput {
    /// Million lattice-cell updates per second in the bulk (periodic box).
    pub mlups: f64,
    /// Million cell updates per second of cells next to a non-periodic face.
    pub boundary_mlups: f64,
    /// Fixed cost of a step (s).
    pub step_overhead_s: f64,
    /// Threads it was measured with.
    pub threads: usize,
    /// Where it comes from.
    pub source: String,
}

/// Bulk over boundary-cell throughput assumed with a cached benchmark (which measures the bulk
/// only): 25, measured on this project's machine (a 32^3 box walled on all faces ran at 47
/// MLUPS, its periodic twin at 255).
pub const DEFAULT_BOUNDARY_SLOWDOWN: f64 = 25.0;
/// Fixed cost of a step assumed with a cached benchmark: 6 us, measured on this project's
/// machine (a 4^3 periodic box, 2 threads).
pub const DEFAULT_STEP_OVERHEAD_S: f64 = 6e-6;

/// Extra work per grain surface cell (4 pi r^2 / dx^2) and fluid step, in bulk cell updates:
/// 12.4, measured on the default main job (docs/performance.md: with 425 grains of radius 3 dx,
/// 48,000 surface cells, its fluid and coupling parts took 114 s more than the fluid alone is
/// estimated at). It covers the kernel's per-link path at grain surfaces and the coupling
/// (mapping, covering, plan updates, loads); it predicts `scenarios/strong.toml` within 2 %.
pub const GRAIN_SURFACE_CELL_COST: f64 = 12.4;
/// Factor on [`GRAIN_SURFACE_CELL_COST`] with `coupling.surface = "interpolated"`: 2.2, measured
/// on the default main job (docs/performance.md, 2026-12-20: its fluid steps and coupling took
/// 211 s against 111 s with half-way links, of which about 27 s is the fluid alone).
pub const INTERPOLATED_SURFACE_COST_FACTOR: f64 = 2.2;
/// Work of one grain over one DEM sub-step, in bulk cell updates: 44, measured on the default
/// main job (5.9 M grain-steps/s against 259 MLUPS in the bulk, docs/performance.md).
pub const DEM_GRAIN_STEP_COST: f64 = 44.0;
/// Work of one grain over one DEM step of a deposition (no fluid loads to gather, no lattice
/// to map), in bulk cell updates: 21, measured on the default deposit (9.6 M grain-steps in
/// 0.8 s against 259 MLUPS in the bulk).
pub const DEPOSITION_GRAIN_STEP_COST: f64 = 21.0;
/// Settling time of a deposit over the free-fall time of its generation cloud: about 10
/// (the default deposit settles in 0.060 s, 9.4 free-fall times). A rough guide: the criteria
/// end the settling, capped at `max_time_s`.
pub const SETTLING_OVER_FREE_FALL: f64 = 10.0;

/// Cost of one grain-step of the cyclic simple shear element test's shearing over one of the
/// DEM calibration's cubic array ([`calibrate_dem`]) at the same thread count (-): 1.0,
/// measured on `examples/cyclic_simple_shear.toml` (1,043 grains): 1.22 on one thread and 0.83
/// on two (the 512-grain array gains less from a second thread than the 1,043-grain
/// specimen), their geometric mean (docs/soil.md, "Cost of an element test").
pub const ELEMENT_TEST_SHEAR_OVER_CALIBRATION: f64 = 1.0;
/// The same for a grain-step of the element test's deposition as [`DepositionPlan`] counts
/// them (its settling time estimated, not known) (-): 0.6, measured on the same example
/// (0.47-0.84 over four runs on one and two threads).
pub const ELEMENT_TEST_DEPOSITION_OVER_CALIBRATION: f64 = 0.6;
/// Grains per edge of the DEM calibration's simple cubic array (-): 8^3 = 512 grains of 1 mm
/// with six contacts each, about the coordination of a consolidated packing.
pub const DEM_CALIBRATION_EDGE: usize = 8;
/// Seconds the DEM calibration aims to take.
pub const DEM_CALIBRATION_S: f64 = 0.4;
/// Timed repetitions of the DEM calibration, odd: the median is kept, so that another
/// process's burst on a shared machine moves it less.
pub const DEM_CALIBRATION_REPETITIONS: usize = 5;
/// Simulated time of the consolidation and the stiffness probe over the loading period (-):
/// 0.8. It holds the probe's two displacements of T/8 each, the settling after each and the
/// servo's consolidation (checked every 0.02 T); measured on
/// `examples/cyclic_simple_shear.toml` as the wall time from the start of the consolidation
/// to the start of the shearing over that of one cycle: 0.66-0.90 over six runs, mean 0.78.
pub const ELEMENT_TEST_PRE_SHEAR_PERIODS: f64 = 0.8;

/// The grains of a deposit still to be prepared and the simulated time of its settling, for
/// the wall-time estimates of a coupled run with `[deposit]` and of an element test.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct DepositionPlan {
    /// Diameters of the free grains the deposit will draw (same seed) (m).
    pub diameters_m: Vec<f64>,
    /// Grains of the rough base, about 0.7 L_x L_y / d^2 (0 on a smooth wall).
    pub base_grains: f64,
    /// Diameter of the rough base's grains (m; 0 on a smooth wall).
    pub base_diameter_m: f64,
    /// Settling time: [`SETTLING_OVER_FREE_FALL`] free-fall times of the generation cloud,
    /// at most the criteria's `max_time_s` (s).
    pub settle_s: f64,
    /// DEM step of the deposition over the critical step (-).
    pub time_step_fraction: f64,
}

impl DepositionPlan {
    /// The plan of preparing `spec`; `None` for a gradation that cannot be sampled.
    pub(crate) fn of(spec: &quicksand_soil::deposit::DepositSpec) -> Option<Self> {
        let sampler = spec.gradation.sampler().ok()?;
        let mut rng = quicksand_dem::rng::SplitMix64::new(spec.seed);
        let diameters_m = sampler.sample_diameters_m(spec.grain_count, &mut rng);
        let area = spec.length_x_m * spec.length_y_m;
        let (base_grains, base_diameter_m) = match spec.base {
            quicksand_soil::deposit::Base::Rough { diameter_m, .. } => {
                ((0.7 * area / (diameter_m * diameter_m)).floor(), diameter_m)
            }
            quicksand_soil::deposit::Base::Wall => (0.0, 0.0),
        };
        let v_solid: f64 = diameters_m
            .iter()
            .map(|dm| std::f64::consts::PI / 6.0 * dm.powi(3))
            .sum();
        let height = v_solid / (area * spec.generation_solid_fraction);
        let g = spec.settling_gravity_m_s2();
        let settle_s =
            (SETTLING_OVER_FREE_FALL * (2.0 * height / g).sqrt()).min(spec.criteria.max_time_s);
        Some(Self {
            diameters_m,
            base_grains,
            base_diameter_m,
            settle_s,
            time_step_fraction: spec.time_step_fraction,
        })
    }

    /// Grains of the deposit, the base's included.
    pub(crate) fn grains(&self) -> f64 {
        self.diameters_m.len() as f64 + self.base_grains
    }

    /// DEM grain-steps of the settling at the critical step `critical_step_s` (s).
    pub(crate) fn grain_steps(&self, critical_step_s: f64) -> f64 {
        self.grains() * self.settle_s / (self.time_step_fraction * critical_step_s)
    }
}

/// What the wall-time estimate of a cyclic simple shear element test needs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ElementTestLoad {
    /// Grains of the system: the deposit's, its rough base included.
    pub grains: f64,
    /// DEM grain-steps of the deposit's preparation.
    pub deposition_grain_steps: f64,
    /// DEM step of the test (s).
    pub time_step_s: f64,
    /// Loading period T (s).
    pub period_s: f64,
    /// Most cycles sheared: the test stops at liquefaction, at the latest here.
    pub max_cycles: f64,
    /// Records per cycle.
    pub samples_per_cycle: usize,
}

/// The parts of an element test's cost.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ElementTestCost {
    /// Grains of the system.
    pub grains: f64,
    /// DEM step of the test (s).
    pub time_step_s: f64,
    /// DEM grain-steps of the preparation.
    pub preparation_grain_steps: f64,
    /// DEM grain-steps of the consolidation and the stiffness probe.
    pub consolidation_grain_steps: f64,
    /// DEM grain-steps of one loading cycle.
    pub grain_steps_per_cycle: f64,
    /// Most cycles sheared.
    pub max_cycles: f64,
    /// Expected wall time of the preparation (s), with a throughput.
    pub preparation_s: Option<f64>,
    /// Expected wall time of the consolidation and the probe (s), with a throughput.
    pub consolidation_s: Option<f64>,
    /// Expected wall time of one loading cycle (s), with a throughput.
    pub per_cycle_s: Option<f64>,
    /// The DEM rate the wall times are estimated from.
    pub dem_throughput: Option<DemThroughput>,
}

/// A measured DEM rate ([`calibrate_dem`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DemThroughput {
    /// Wall time of one grain-step of the calibration's cubic array (s).
    pub seconds_per_grain_step: f64,
    /// Threads it was measured with.
    pub threads: usize,
    /// Where it comes from.
    pub source: String,
}

/// Estimates the cost of a cyclic simple shear element test (DEM only, no lattice): the
/// deposit's preparation, the consolidation and the stiffness probe
/// ([`ELEMENT_TEST_PRE_SHEAR_PERIODS`] loading periods), and `max_cycles` cycles of shearing,
/// each grain-step costing [`ELEMENT_TEST_DEPOSITION_OVER_CALIBRATION`] (preparation) or
/// [`ELEMENT_TEST_SHEAR_OVER_CALIBRATION`] (the test) grain-steps of the DEM calibration run
/// here ([`calibrate_dem`], with `ThroughputChoice::CachedOrCalibrate` only: there is no cached
/// DEM benchmark). The wall time is an upper bound: the test stops at liquefaction, often well
/// before `max_cycles`.
pub fn estimate_element_test_cost(load: &ElementTestLoad, choice: ThroughputChoice) -> Cost {
    let mut notes = Vec::new();
    let dem = match choice {
        ThroughputChoice::CachedOrCalibrate => calibrate_dem(&mut notes),
        ThroughputChoice::CachedOnly | ThroughputChoice::Skip => None,
    };
    element_test_cost(load, dem, notes)
}

/// [`estimate_element_test_cost`] with a given DEM rate.
pub fn element_test_cost(
    load: &ElementTestLoad,
    dem: Option<DemThroughput>,
    mut notes: Vec<String>,
) -> Cost {
    let steps_per_cycle = load.period_s / load.time_step_s;
    let per_cycle = load.grains * steps_per_cycle;
    let consolidation = ELEMENT_TEST_PRE_SHEAR_PERIODS * per_cycle;
    let step_s = dem.as_ref().map(|t| t.seconds_per_grain_step);
    let shear_s = step_s.map(|c| c * ELEMENT_TEST_SHEAR_OVER_CALIBRATION);
    let element = ElementTestCost {
        grains: load.grains,
        time_step_s: load.time_step_s,
        preparation_grain_steps: load.deposition_grain_steps,
        consolidation_grain_steps: consolidation,
        grain_steps_per_cycle: per_cycle,
        max_cycles: load.max_cycles,
        preparation_s: step_s
            .map(|c| load.deposition_grain_steps * ELEMENT_TEST_DEPOSITION_OVER_CALIBRATION * c),
        consolidation_s: shear_s.map(|c| consolidation * c),
        per_cycle_s: shear_s.map(|c| per_cycle * c),
        dem_throughput: dem.clone(),
    };
    let wall_parts = match (
        element.preparation_s,
        element.consolidation_s,
        element.per_cycle_s,
    ) {
        (Some(p), Some(c), Some(k)) => Some(WallParts {
            fluid_s: 0.0,
            grain_surfaces_s: 0.0,
            dem_s: c + k * load.max_cycles,
            deposition_s: p,
        }),
        _ => None,
    };
    if let Some(t) = &dem {
        let now = rayon::current_num_threads();
        if t.threads != now {
            notes.push(format!(
                "DEM rate measured with {} threads, this run would use {now}",
                t.threads
            ));
        }
        notes.push(format!(
            "an upper bound: {} cycles at most; the test stops at liquefaction, often well \
             before (DEM costs per grain-step against the calibration measured on \
             examples/cyclic_simple_shear.toml: docs/soil.md, \"Cost of an element test\")",
            load.max_cycles
        ));
    }
    let records = (load.max_cycles * load.samples_per_cycle as f64).ceil() + 1.0;
    Cost {
        steps: 0,
        grain_steps: load.deposition_grain_steps + consolidation + per_cycle * load.max_cycles,
        wall_s: wall_parts.map(|w| w.dem_s + w.deposition_s),
        wall_parts,
        cell_updates: 0.0,
        boundary_cells: 0,
        memory_bytes: None,
        vtk_files: 0,
        output_bytes: Some(
            (records * ELEMENT_TEST_CSV_BYTES_PER_RECORD
                + load.grains * DEPOSIT_CSV_BYTES_PER_GRAIN
                + ELEMENT_TEST_PLOT_BYTES) as u64,
        ),
        throughput: None,
        notes,
        element_test: Some(element),
    }
}

/// About [`DEM_CALIBRATION_S`] of the grain solver on this machine with the current threads:
/// a simple cubic array of [`DEM_CALIBRATION_EDGE`]^3 Hertz-Mindlin grains of 1 mm (the
/// default sand's material: quartz density, E = 50 MPa, nu = 0.25, friction 0.5, restitution
/// 0.5), each overlapping its six neighbours by 1e-6 of its diameter, periodic laterally on a
/// base wall, gravity off, at 0.15 of the critical step. Its grain-steps cost about what a
/// consolidated packing's do; the ratios to the element test's are measured constants. Kept
/// for the process: a sweep calibrates once.
pub fn calibrate_dem(notes: &mut Vec<String>) -> Option<DemThroughput> {
    static DONE: std::sync::Mutex<Option<DemThroughput>> = std::sync::Mutex::new(None);
    if let Some(t) = DONE.lock().ok().and_then(|d| d.clone()) {
        return Some(t);
    }
    match calibrate_dem_now() {
        Ok(t) => {
            if let Ok(mut d) = DONE.lock() {
                *d = Some(t.clone());
            }
            Some(t)
        }
        Err(e) => {
            notes.push(format!("DEM calibration failed: {e}"));
            None
        }
    }
}

fn calibrate_dem_now() -> Result<DemThroughput, quicksand_dem::DemError> {
    use quicksand_dem::{ContactLaw, DVec3, DemConfig, Material, ParticleSpec, System, Wall};
    let start = Instant::now();
    let n = DEM_CALIBRATION_EDGE;
    let radius = 0.5e-3;
    let spacing = 2.0 * radius * (1.0 - 1e-6);
    let mut grains = Vec::with_capacity(n * n * n);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let c = DVec3::new(i as f64 + 0.5, j as f64 + 0.5, 0.0) * spacing
                    + DVec3::new(0.0, 0.0, radius * (1.0 - 1e-6) + k as f64 * spacing);
                grains.push(ParticleSpec::at_rest(radius, 0, c));
            }
        }
    }
    let length = n as f64 * spacing;
    let mut cfg = DemConfig::new(length, length, 1e-12, 0.2 * radius);
    cfg.gravity_m_s2 = DVec3::ZERO;
    let material = Material {
        density_kg_m3: 2650.0,
        youngs_modulus_pa: 5e7,
        poisson_ratio: 0.25,
    };
    let mut sys = System::single_material(
        cfg,
        material,
        ContactLaw::hertz_mindlin(0.5, 0.5),
        &grains,
        vec![Wall::fixed(DVec3::ZERO, DVec3::Z, 0)],
    )?;
    let (critical, _) = sys.critical_time_step();
    sys.set_time_step(0.15 * critical)?;
    sys.run(20);
    let probe = Instant::now();
    sys.run(20);
    let per_step = probe.elapsed().as_secs_f64() / 20.0;
    let reps = DEM_CALIBRATION_REPETITIONS;
    let steps =
        ((DEM_CALIBRATION_S / reps as f64 / per_step.max(1e-9)) as usize).clamp(10, 100_000);
    let mut rates: Vec<f64> = (0..reps)
        .map(|_| {
            let timed = Instant::now();
            sys.run(steps);
            timed.elapsed().as_secs_f64() / (steps * grains.len()) as f64
        })
        .collect();
    rates.sort_by(f64::total_cmp);
    Ok(DemThroughput {
        seconds_per_grain_step: rates[reps / 2],
        threads: rayon::current_num_threads(),
        source: format!(
            "DEM calibrated here in {:.1} s ({} grains, median of {reps} x {steps} steps)",
            start.elapsed().as_secs_f64(),
            grains.len()
        ),
    })
}

/// Bytes of one row of `element_test.csv` (ten numbers in `{:e}`): 210, measured on the
/// example (67,683 bytes for 322 records and the header).
const ELEMENT_TEST_CSV_BYTES_PER_RECORD: f64 = 210.0;
/// Bytes of `deposit.csv` per grain: 220, measured on the example (229,490 bytes, 1,043
/// grains).
const DEPOSIT_CSV_BYTES_PER_GRAIN: f64 = 220.0;
/// Bytes of the three PNG plots of an element test: 2.1 MB on the example (the stress path
/// 1.05 MB, the loops 0.57 MB, r_u 0.45 MB); they grow with the records plotted.
const ELEMENT_TEST_PLOT_BYTES: f64 = 2.1e6;

/// The grains of a run, for its wall-time estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GrainLoad {
    /// Grains, fixed ones included.
    pub grains: f64,
    /// Sum over the grains of 4 pi r^2 / dx^2 (cells).
    pub surface_cells: f64,
    /// DEM sub-steps per coupled step (two fluid steps).
    pub sub_steps: f64,
    /// DEM grain-steps of the deposition (`[deposit]`), estimated.
    pub deposition_grain_steps: Option<f64>,
}

/// Expected wall time by part (s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WallParts {
    /// The lattice as if it held no grains.
    pub fluid_s: f64,
    /// The grains' surfaces: the kernel's link path and the coupling.
    pub grain_surfaces_s: f64,
    /// The DEM sub-steps of the coupled steps.
    pub dem_s: f64,
    /// The deposition.
    pub deposition_s: f64,
}

/// The cost of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cost {
    /// Fluid time steps (0 for a deposition-only run).
    pub steps: u64,
    /// DEM grain-steps (grains x sub-steps) of the coupled steps and of the deposition.
    pub grain_steps: f64,
    /// Expected wall time by part, with a throughput.
    pub wall_parts: Option<WallParts>,
    /// Lattice-cell updates, cells * steps.
    pub cell_updates: f64,
    /// Cells in the first layer of a non-periodic face (the kernel's slower general path).
    pub boundary_cells: u64,
    /// Peak memory (bytes).
    pub memory_bytes: Option<u64>,
    /// VTK field files written.
    pub vtk_files: u64,
    /// Output written to disk, mostly VTK (bytes).
    pub output_bytes: Option<u64>,
    /// The throughput the wall time is estimated from.
    pub throughput: Option<Throughput>,
    /// Expected wall time of the stepping (s).
    pub wall_s: Option<f64>,
    /// Caveats of the estimate.
    pub notes: Vec<String>,
    /// The parts of an element test's cost (absent for other scenarios).
    pub element_test: Option<ElementTestCost>,
}

/// Cells in the first layer of a non-periodic face.
pub fn boundary_cells(s: &Scenario) -> u64 {
    let d = &s.domain;
    let walled = [
        !matches!(d.x_min, FaceSpec::Periodic),
        !matches!(d.y_min, FaceSpec::Periodic),
        !matches!(d.z_min, FaceSpec::Periodic),
    ];
    let n = d.cells.map(|c| c as u64);
    let total = n[0].saturating_mul(n[1]).saturating_mul(n[2]);
    let inner: u64 = (0..3)
        .map(|a| n[a].saturating_sub(if walled[a] { 2 } else { 0 }))
        .product();
    total - inner.min(total)
}

/// Estimates the cost of `s`.
pub fn estimate_cost(
    s: &Scenario,
    g: &Geometry,
    choice: ThroughputChoice,
    load: Option<&GrainLoad>,
) -> Cost {
    let deposition_only = s.run.deposition_only() && s.deposit.is_some();
    let steps = if deposition_only { 0 } else { s.run.steps };
    let cells = g.cells_total.unwrap_or(0);
    let vtk_every = s.run.vtk_every_steps;
    // Every vtk_every steps, plus the final state when it falls between; 0: final state only.
    let vtk_files = match (deposition_only, steps.checked_div(vtk_every)) {
        (true, _) => 0,
        (false, Some(k)) => k + u64::from(steps % vtk_every != 0),
        (false, None) => 1,
    };
    let csv_rows = steps / s.run.csv_every_steps + 2;
    let output_bytes = match deposition_only {
        // deposit.csv (~150 B a grain) and deposit.vtu (~250 B).
        true => Some(load.map_or(0.0, |l| l.grains * 400.0) as u64),
        false => cells
            .checked_mul(VTK_FILE_BYTES_PER_CELL)
            .and_then(|b| b.checked_mul(vtk_files))
            .map(|b| b + csv_rows * 200),
    };
    let mut notes = Vec::new();
    let throughput = match choice {
        ThroughputChoice::Skip => None,
        ThroughputChoice::CachedOnly => cached_throughput(&mut notes),
        ThroughputChoice::CachedOrCalibrate => {
            cached_throughput(&mut notes).or_else(|| calibrate(s.fluid.collision, &mut notes))
        }
    };
    let cell_updates = cells as f64 * steps as f64;
    let boundary = boundary_cells(s).min(cells);
    let coupled_grain_steps = load.map_or(0.0, |l| l.grains * l.sub_steps * steps as f64 / 2.0);
    let deposition_grain_steps = load.and_then(|l| l.deposition_grain_steps).unwrap_or(0.0);
    let interpolated = s.coupling.as_ref().is_some_and(|c| {
        c.method == crate::sections::grains::CouplingMethodSpec::MomentumExchange
            && c.surface == crate::sections::grains::SurfaceSpec::Interpolated
    });
    let surface_factor = if interpolated {
        INTERPOLATED_SURFACE_COST_FACTOR
    } else {
        1.0
    };
    let wall_parts = throughput.as_ref().map(|t| {
        let guard = 1.0 + 1.0 / s.run.guard_every_steps as f64;
        let step = t.step_overhead_s
            + (cells - boundary) as f64 / (t.mlups * 1e6)
            + boundary as f64 / (t.boundary_mlups * 1e6);
        let bulk_cell_s = 1.0 / (t.mlups * 1e6);
        WallParts {
            fluid_s: step * steps as f64 * guard,
            grain_surfaces_s: load.map_or(0.0, |l| l.surface_cells)
                * steps as f64
                * GRAIN_SURFACE_CELL_COST
                * surface_factor
                * bulk_cell_s,
            dem_s: coupled_grain_steps * DEM_GRAIN_STEP_COST * bulk_cell_s,
            deposition_s: deposition_grain_steps * DEPOSITION_GRAIN_STEP_COST * bulk_cell_s,
        }
    });
    let wall_s = wall_parts.map(|w| w.fluid_s + w.grain_surfaces_s + w.dem_s + w.deposition_s);
    if let Some(t) = &throughput {
        let now = rayon::current_num_threads();
        if t.threads != now {
            notes.push(format!(
                "throughput measured with {} threads, this run would use {now}",
                t.threads
            ));
        }
        notes.push(
            "within a factor of about 2 on the examples: obstacles and VTK writes are not \
             modelled"
                .into(),
        );
        if load.is_some() {
            notes.push(
                "grains from costs per surface cell and per DEM step measured on the default \
                 main job (docs/performance.md); grains that move little cost less"
                    .into(),
            );
        }
        if load.is_some() && interpolated {
            notes.push(format!(
                "interpolated grain surface: {INTERPOLATED_SURFACE_COST_FACTOR}x the half-way \
                 cost per surface cell (docs/performance.md)"
            ));
        }
        if deposition_grain_steps > 0.0 {
            notes.push(format!(
                "deposition estimated at {SETTLING_OVER_FREE_FALL} free-fall times of the \
                 grain cloud; it ends when the settling criteria hold"
            ));
        }
    }
    Cost {
        steps,
        grain_steps: coupled_grain_steps + deposition_grain_steps,
        wall_parts,
        cell_updates,
        boundary_cells: boundary,
        // A deposition-only run allocates no lattice; its grains take a few hundred bytes each.
        memory_bytes: if deposition_only {
            None
        } else {
            g.memory_bytes
        },
        vtk_files,
        output_bytes,
        throughput,
        wall_s,
        notes,
        element_test: None,
    }
}

fn cached_throughput(notes: &mut Vec<String>) -> Option<Throughput> {
    let path = bench_cache_path()?;
    let text = std::fs::read_to_string(&path).ok()?;
    let v: serde_json::Value = match serde_json::from_str(&text) {
        Ok(v) => v,
        Err(e) => {
            notes.push(format!("ignored {}: not JSON ({e})", path.display()));
            return None;
        }
    };
    let ok = v["kind"] == "lbm" && v["lattice"] == "D3Q15" && v["precision"] == "f64";
    let mlups = v["mlups"].as_f64().filter(|m| m.is_finite() && *m > 0.0);
    match (ok, mlups) {
        (true, Some(mlups)) => Some(Throughput {
            mlups,
            boundary_mlups: mlups / DEFAULT_BOUNDARY_SLOWDOWN,
            step_overhead_s: DEFAULT_STEP_OVERHEAD_S,
            threads: v["threads"].as_u64().unwrap_or(0) as usize,
            source: format!("cached `quicksand bench lbm` result {}", path.display()),
        }),
        _ => {
            notes.push(format!(
                "ignored {}: not a `quicksand bench lbm --json` result for D3Q15 f64",
                path.display()
            ));
            None
        }
    }
}

/// Seconds per step of `lat`, over `steps` steps after two untimed ones.
fn seconds_per_step(lat: &mut quicksand_lbm::LatticeD3Q15, steps: usize) -> f64 {
    lat.step();
    lat.step();
    let t = Instant::now();
    for _ in 0..steps {
        lat.step();
    }
    t.elapsed().as_secs_f64() / steps as f64
}

/// About one second of the production kernel: the bulk rate on a [`CALIBRATION_N`]^3 periodic
/// box, the fixed cost of a step on a 4^3 box, and the rate of boundary cells on a 32^3 box
/// walled on every face.
///
/// The result is kept for the process, per collision operator: a sweep checks many scenarios
/// and calibrates once.
fn calibrate(collision: quicksand_lbm::Collision, notes: &mut Vec<String>) -> Option<Throughput> {
    static DONE: std::sync::Mutex<Vec<(String, Throughput)>> = std::sync::Mutex::new(Vec::new());
    let key = format!("{collision:?}");
    let done =
        |d: &Vec<(String, Throughput)>| d.iter().find(|(k, _)| *k == key).map(|(_, t)| t.clone());
    if let Some(t) = DONE.lock().ok().and_then(|d| done(&d)) {
        return Some(t);
    }
    let t = calibrate_now(collision, notes)?;
    if let Ok(mut d) = DONE.lock() {
        d.push((key, t.clone()));
    }
    Some(t)
}

fn calibrate_now(
    collision: quicksand_lbm::Collision,
    notes: &mut Vec<String>,
) -> Option<Throughput> {
    use quicksand_lbm::{Dims, FaceBoundary, LatticeConfig, LatticeD3Q15};
    let start = Instant::now();
    let build = |n: usize, face: FaceBoundary| {
        LatticeD3Q15::new(&LatticeConfig {
            dims: Dims {
                nx: n,
                ny: n,
                nz: n,
            },
            faces: [face; 6],
            collision,
            tau: 0.8,
        })
    };
    let run = || -> Result<(f64, f64, f64), quicksand_lbm::LbmError> {
        let mut tiny = build(4, FaceBoundary::Periodic)?;
        let overhead = seconds_per_step(&mut tiny, 200);
        let n = CALIBRATION_N;
        let mut bulk = build(n, FaceBoundary::Periodic)?;
        let probe = seconds_per_step(&mut bulk, 2);
        let steps = ((0.45 * CALIBRATION_S / probe) as usize).clamp(2, 100_000);
        let bulk_step = seconds_per_step(&mut bulk, steps);
        let bulk_rate = (n * n * n) as f64 / (bulk_step - overhead).max(1e-9);
        let m = 32usize;
        let mut walled = build(m, FaceBoundary::NoSlip)?;
        let probe = seconds_per_step(&mut walled, 2);
        let steps = ((0.35 * CALIBRATION_S / probe) as usize).clamp(2, 100_000);
        let walled_step = seconds_per_step(&mut walled, steps);
        let inner = ((m - 2) * (m - 2) * (m - 2)) as f64;
        let boundary = (m * m * m) as f64 - inner;
        let left = (walled_step - overhead - inner / bulk_rate).max(1e-9);
        Ok((overhead, bulk_rate, (boundary / left).min(bulk_rate)))
    };
    match run() {
        Ok((overhead, bulk, boundary)) => Some(Throughput {
            mlups: bulk / 1e6,
            boundary_mlups: boundary / 1e6,
            step_overhead_s: overhead,
            threads: rayon::current_num_threads(),
            source: format!(
                "calibrated here in {:.1} s; boundary cells {:.1} MLUPS, {:.1} us per step \
                 (cache a longer measurement with `quicksand bench lbm --save`)",
                start.elapsed().as_secs_f64(),
                boundary / 1e6,
                overhead * 1e6
            ),
        }),
        Err(e) => {
            notes.push(format!("calibration failed: {e}"));
            None
        }
    }
}

/// This machine's physical memory (bytes) from `/proc/meminfo`, where there is one.
pub fn physical_memory_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Bytes in binary units, e.g. `1.5 GiB`.
pub fn bytes_text(b: u64) -> String {
    const UNITS: [&str; 5] = ["B", "KiB", "MiB", "GiB", "TiB"];
    let mut v = b as f64;
    let mut k = 0;
    while v >= 1024.0 && k + 1 < UNITS.len() {
        v /= 1024.0;
        k += 1;
    }
    if k == 0 {
        format!("{b} B")
    } else {
        format!("{v:.1} {}", UNITS[k])
    }
}

/// Seconds as `12 s`, `3.4 min`, `5.6 h` or `2.1 d`.
pub fn duration_text(s: f64) -> String {
    if s < 1.0 {
        format!("{s:.2} s")
    } else if s < 120.0 {
        format!("{s:.0} s")
    } else if s < 7200.0 {
        format!("{:.1} min", s / 60.0)
    } else if s < 172_800.0 {
        format!("{:.1} h", s / 3600.0)
    } else {
        format!("{:.1} d", s / 86_400.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(max_cycles: f64) -> ElementTestLoad {
        ElementTestLoad {
            grains: 1000.0,
            deposition_grain_steps: 6e7,
            time_step_s: 2.5e-6,
            period_s: 0.15,
            max_cycles,
            samples_per_cycle: 100,
        }
    }

    fn dem() -> DemThroughput {
        DemThroughput {
            seconds_per_grain_step: 2e-7,
            threads: rayon::current_num_threads(),
            source: "test".into(),
        }
    }

    /// The element test's cost is the preparation, the consolidation (a fixed number of
    /// periods) and `max_cycles` cycles, each part grains x steps x its cost per grain-step
    /// against the DEM calibration; no lattice.
    #[test]
    fn an_element_test_costs_preparation_consolidation_and_its_cycles() {
        let c = element_test_cost(&load(30.0), Some(dem()), Vec::new());
        let e = c.element_test.expect("the element test's parts");
        let per_cycle = 1000.0 * 0.15 / 2.5e-6;
        assert!((e.grain_steps_per_cycle / per_cycle - 1.0).abs() < 1e-12);
        let consolidation = ELEMENT_TEST_PRE_SHEAR_PERIODS * per_cycle;
        assert!((e.consolidation_grain_steps / consolidation - 1.0).abs() < 1e-12);
        let total = 6e7 + consolidation + 30.0 * per_cycle;
        assert!((c.grain_steps / total - 1.0).abs() < 1e-12);
        let wall = 6e7 * ELEMENT_TEST_DEPOSITION_OVER_CALIBRATION * 2e-7
            + (consolidation + 30.0 * per_cycle) * ELEMENT_TEST_SHEAR_OVER_CALIBRATION * 2e-7;
        assert!((c.wall_s.unwrap() / wall - 1.0).abs() < 1e-12);
        assert_eq!((c.steps, c.cell_updates, c.vtk_files), (0, 0.0, 0));
        // Ten more cycles cost ten cycles more, and nothing else changes.
        let d = element_test_cost(&load(40.0), Some(dem()), Vec::new());
        let extra = d.wall_s.unwrap() - c.wall_s.unwrap();
        assert!((extra / (10.0 * e.per_cycle_s.unwrap()) - 1.0).abs() < 1e-9);
        // Without a throughput: the grain-steps, no wall time.
        let n = element_test_cost(&load(30.0), None, Vec::new());
        assert_eq!(n.grain_steps, c.grain_steps);
        assert!(n.wall_s.is_none() && n.element_test.unwrap().per_cycle_s.is_none());
    }

    /// The DEM calibration measures a finite, positive rate in about its time.
    #[test]
    fn the_dem_calibration_measures_a_rate() {
        let mut notes = Vec::new();
        let t = calibrate_dem(&mut notes).expect("a DEM rate");
        assert!(notes.is_empty(), "{notes:?}");
        assert!(
            t.seconds_per_grain_step > 0.0 && t.seconds_per_grain_step < 1e-3,
            "{t:?}"
        );
    }
}
