//! `quicksand bench coupled`: the coupled step on a dense saturated packing, against the fluid
//! step of the same lattice measured in the same run.
//!
//! The packing is the grain benchmark's settled bed (`quicksand_dem::bench::settled_packing`,
//! Hertz-Mindlin, radii 0.45-0.55 mm, periodic in x and y on a base wall, solid fraction about
//! 0.6), saturated with water at 10 lattice spacings per mean diameter, with no-slip walls at the
//! base and just above the top grain. The fluid-only figure runs the same lattice with the grains
//! frozen as resting obstacles (so the same cells are fluid), without mapping, exchange or DEM.

use std::time::Instant;

use glam::DVec3;
use quicksand_dem::bench::{settled_packing, BenchLaw};
use quicksand_dem::System;
use quicksand_lbm::{Collision, Dims, FaceBoundary, LatticeConfig, LatticeD3Q15};
use quicksand_units::LatticeUnits;
use serde::Serialize;

use crate::{CoupledError, CoupledModel, CoupledSettings};

/// Options of the coupled benchmark.
#[derive(Debug, Clone, Copy)]
pub struct CoupledBenchOptions {
    /// Grains (>= 100). Default 2000 (the size).
    pub particles: usize,
    /// Fluid time steps timed (rounded up to even). Default 200.
    pub steps: u64,
    /// Relaxation time. Default 0.52: with water at dx = 0.1 mm it gives dt = 6.7e-5 s, a few
    /// DEM sub-steps per fluid step, as in a liquefaction run whose fluid step is set by the
    /// Mach number rather than by viscosity.
    pub tau: f64,
    /// Grain surface rule of the momentum exchange. Default half-way.
    pub surface: quicksand_lbm::BodySurface,
}

impl Default for CoupledBenchOptions {
    fn default() -> Self {
        Self {
            particles: 2000,
            steps: 200,
            tau: 0.52,
            surface: quicksand_lbm::BodySurface::HalfWay,
        }
    }
}

/// What `quicksand bench coupled` reports.
#[derive(Debug, Clone, Serialize)]
pub struct CoupledBenchReport {
    /// Always `"coupled"`.
    pub kind: &'static str,
    /// Grains.
    pub particles: usize,
    /// Lattice extent.
    pub cells: [usize; 3],
    /// Solid fraction of the lattice.
    pub solid_fraction: f64,
    /// Worker threads.
    pub threads: usize,
    /// Fluid steps timed.
    pub steps: u64,
    /// DEM sub-steps per coupled step (two fluid steps).
    pub dem_sub_steps: usize,
    /// Coupled: million cell updates per second over all cells.
    pub mlups: f64,
    /// Fluid alone on the same lattice, grains frozen as obstacles (MLUPS, all cells).
    pub fluid_only_mlups: f64,
    /// `mlups / fluid_only_mlups`.
    pub ratio: f64,
    /// Grain-steps (DEM sub-steps times grains) per second of the coupled run.
    pub grain_steps_per_s: f64,
    /// Wall time of the coupled run by part of [`CoupledModel::step`] (s): the fluid steps with
    /// their moving-body links, the coupling outside them (mapping, covering, loads) and the DEM
    /// sub-steps.
    pub coupled_parts_s: crate::coupled::StepTimes,
    /// FNV-1a hash of the grains' positions and velocities (their bits, by id) after the
    /// timed steps: equal between runs whose grains ended bit for bit alike (e.g. on one rank
    /// and on several, `run_coupled_bench_on_ranks`).
    pub grains_checksum: String,
}

/// What `mpirun -np N quicksand bench coupled` reports (rank 0).
#[derive(Debug, Clone, Serialize)]
pub struct RanksBenchReport {
    /// Always `"coupled_ranks"`.
    pub kind: &'static str,
    /// Ranks.
    pub ranks: usize,
    /// Worker threads per rank.
    pub threads: usize,
    /// Grains.
    pub particles: usize,
    /// Lattice extent.
    pub cells: [usize; 3],
    /// Fluid steps timed.
    pub steps: u64,
    /// Coupled step on the slabs: million cell updates per second over all cells.
    pub mlups: f64,
    /// Each rank's stepping time (s), in rank order.
    pub rank_s: Vec<f64>,
    /// As [`CoupledBenchReport::grains_checksum`].
    pub grains_checksum: String,
}

/// FNV-1a over the bits of every grain's position and velocity, in id order.
pub fn grains_checksum(grains: &System) -> String {
    let p = grains.particles();
    let idx = p.index_of_id();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &i in &idx {
        for v in [p.position_m[i], p.velocity_m_s[i]] {
            for x in v.to_array() {
                for b in x.to_bits().to_le_bytes() {
                    h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
                }
            }
        }
    }
    format!("{h:016x}")
}

/// The benchmark's coupled step on the ranks of `comm`: the model built alike on every rank,
/// one coupled step whole (the warm-up of [`run_coupled_bench`]), then cut into slabs
/// ([`crate::CoupledSlab`]) and `steps` fluid steps timed on them. The report on rank 0, `None`
/// elsewhere. Collective.
pub fn run_coupled_bench_on_ranks(
    comm: &dyn quicksand_parallel::Comm,
    opts: &CoupledBenchOptions,
) -> Result<Option<RanksBenchReport>, CoupledError> {
    let mut model = bench_model(opts)?;
    let pairs = opts.steps.div_ceil(2).max(1);
    model.step()?;
    let mut part = crate::CoupledSlab::new(&model, comm.size(), comm.rank())?;
    let dims = model.lattice().dims();
    let particles = model.grains().particles().len();
    drop(model);
    let t0 = Instant::now();
    for _ in 0..pairs {
        part.step(comm)?;
    }
    let mine = t0.elapsed().as_secs_f64();
    let times = comm
        .gather(0, &[mine])
        .map_err(quicksand_parallel::ParallelError::from)?;
    Ok(times.map(|t| {
        let rank_s: Vec<f64> = t.into_iter().flatten().collect();
        let slowest = rank_s.iter().copied().fold(0.0, f64::max);
        RanksBenchReport {
            kind: "coupled_ranks",
            ranks: comm.size(),
            threads: rayon::current_num_threads(),
            particles,
            cells: [dims.nx, dims.ny, dims.nz],
            steps: 2 * pairs,
            mlups: dims.cells() as f64 * (2 * pairs) as f64 / slowest / 1e6,
            rank_s,
            grains_checksum: grains_checksum(part.grains()),
        }
    }))
}

/// Builds the benchmark's coupled model.
pub fn bench_model(opts: &CoupledBenchOptions) -> Result<CoupledModel, CoupledError> {
    let grains = settled_packing(opts.particles, BenchLaw::HertzMindlin)?;
    saturated_bed(
        grains,
        0.1e-3,
        opts.tau,
        2,
        CoupledSettings {
            surface: opts.surface,
            ..CoupledSettings::default()
        },
    )
}

/// Saturates a settled bed of grains (periodic in x and y on a base wall at z = 0) with water
/// at 20 C: lattice spacing `dx_m`, relaxation time `tau`, the box periodic in x and y with
/// no-slip walls at the base and `margin_cells` above the highest grain top, coupled with
/// `settings`.
pub fn saturated_bed(
    grains: System,
    dx_m: f64,
    tau: f64,
    margin_cells: usize,
    settings: CoupledSettings,
) -> Result<CoupledModel, CoupledError> {
    let nu = 1.0e-6;
    let units = LatticeUnits {
        dx_m,
        dt_s: (tau - 0.5) / 3.0 * dx_m * dx_m / nu,
        density_kg_m3: 1000.0,
    };
    let bx = grains.periodic_box();
    let p = grains.particles();
    let top = (0..p.len())
        .map(|i| p.position_m[i].z + p.radius_m[i])
        .fold(0.0, f64::max);
    let n = |l: f64| (l / dx_m).round() as usize;
    let dims = Dims {
        nx: n(bx.length_x_m),
        ny: n(bx.length_y_m),
        nz: n(top) + margin_cells,
    };
    let mut faces = [FaceBoundary::Periodic; 6];
    faces[4] = FaceBoundary::NoSlip;
    faces[5] = FaceBoundary::NoSlip;
    let lattice = LatticeD3Q15::new(&LatticeConfig {
        dims,
        faces,
        collision: Collision::default(),
        tau,
    })
    .map_err(|e| CoupledError::Fluid(e.into()))?;
    CoupledModel::new(lattice, units, DVec3::ZERO, grains, settings)
}

/// Runs the benchmark in the current rayon pool.
pub fn run_coupled_bench(opts: &CoupledBenchOptions) -> Result<CoupledBenchReport, CoupledError> {
    let mut model = bench_model(opts)?;
    let pairs = opts.steps.div_ceil(2).max(1);
    let dims = model.lattice().dims();
    let cells = dims.cells() as f64;
    // Warm-up: one pair builds the plan and the exchange buffers.
    model.step()?;
    let before = model.step_times();
    let t0 = Instant::now();
    for _ in 0..pairs {
        model.step()?;
    }
    let coupled_s = t0.elapsed().as_secs_f64();
    let after = model.step_times();
    let coupled_parts_s = crate::coupled::StepTimes {
        fluid_s: after.fluid_s - before.fluid_s,
        coupling_s: after.coupling_s - before.coupling_s,
        grains_s: after.grains_s - before.grains_s,
    };
    // The same lattice with the grains' cells as resting obstacles.
    let mut fluid = LatticeD3Q15::new(&LatticeConfig {
        dims,
        faces: *model.lattice().faces(),
        collision: model.lattice().collision(),
        tau: opts.tau,
    })
    .map_err(|e| CoupledError::Fluid(e.into()))?;
    for c in 0..dims.cells() {
        if model.lattice().is_solid(c) {
            let (x, y, z) = dims.coords(c);
            fluid
                .set_solid(x, y, z, true)
                .map_err(|e| CoupledError::Fluid(e.into()))?;
        }
    }
    fluid.step();
    fluid.step();
    let t1 = Instant::now();
    for _ in 0..2 * pairs {
        fluid.step();
    }
    let fluid_s = t1.elapsed().as_secs_f64();
    let steps = 2 * pairs;
    let mlups = cells * steps as f64 / coupled_s / 1e6;
    let fluid_only_mlups = cells * steps as f64 / fluid_s / 1e6;
    let np = model.grains().particles().len();
    Ok(CoupledBenchReport {
        kind: "coupled",
        particles: np,
        cells: [dims.nx, dims.ny, dims.nz],
        solid_fraction: 1.0 - model.lattice().fluid_cells() as f64 / cells,
        threads: rayon::current_num_threads(),
        steps,
        dem_sub_steps: model.sub_steps(),
        mlups,
        fluid_only_mlups,
        ratio: mlups / fluid_only_mlups,
        grain_steps_per_s: (np * model.sub_steps()) as f64 * pairs as f64 / coupled_s,
        coupled_parts_s,
        grains_checksum: grains_checksum(model.grains()),
    })
}
