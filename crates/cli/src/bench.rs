//! `quicksand bench`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Subcommand, ValueEnum};
use quicksand_lbm::bench::LbmBenchReport;
use quicksand_lbm::{Collision, D3Q15, D3Q19};

#[derive(Subcommand)]
pub enum BenchCommand {
    /// Fluid step on an N^3 periodic box (MLUPS).
    Lbm {
        /// Cells per edge.
        #[arg(long, default_value_t = 128)]
        n: usize,
        /// Threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Storage precision.
        #[arg(long, value_enum, default_value_t = Precision::F64)]
        precision: Precision,
        /// Velocity set.
        #[arg(long, value_enum, default_value_t = LatticeKind::D3q15)]
        lattice: LatticeKind,
        /// Collision operator.
        #[arg(long, value_enum, default_value_t = CollisionKind::Trt)]
        collision: CollisionKind,
        /// Timed steps per repetition.
        #[arg(long, default_value_t = 20)]
        steps: usize,
        /// Timed repetitions (the median is reported).
        #[arg(long, default_value_t = 5)]
        reps: usize,
        /// Also write the result as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Also write the JSON result where `quicksand check` looks for a measured throughput
        /// (`$QUICKSAND_BENCH_JSON`, else `$XDG_CACHE_HOME/quicksand/bench-lbm.json`, else
        /// `~/.cache/quicksand/bench-lbm.json`). Only D3Q15 f64 results are used.
        #[arg(long)]
        save: bool,
    },
    /// Grain step on a settled, dense, frictional packing (particle-steps per second).
    Dem {
        /// Number of grains.
        #[arg(long, default_value_t = 32_000)]
        particles: usize,
        /// Threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Contact law.
        #[arg(long, value_enum, default_value_t = DemLaw::Linear)]
        law: DemLaw,
        /// Timed steps (default: about 1e8 / particles; 2000 with --lammps-chute).
        #[arg(long)]
        steps: Option<usize>,
        /// Run LAMMPS' granular chute benchmark instead of the settled bed, from its data file
        /// (`data.chute` of the LAMMPS sources, also in the peers' `dem/lammps/`): the same
        /// spheres, contact law and time step as `in.chute`, linear law only, so that the two
        /// codes do the same work.
        #[arg(long, value_name = "DATA_FILE", conflicts_with = "particles")]
        lammps_chute: Option<PathBuf>,
        /// Also write the result as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Coupled fluid-grain step (MLUPS over all cells): on a dense saturated packing against the
    /// fluid step of the same lattice in the same run, or (`--case column`) on the default main
    /// job's shaken soil column against the empty periodic box of `bench lbm`.
    Coupled {
        /// Which coupled problem.
        #[arg(long, value_enum, default_value_t = CoupledCase::PackedBed)]
        case: CoupledCase,
        /// Number of grains (packed bed only).
        #[arg(long, default_value_t = 2000)]
        particles: usize,
        /// Threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Timed fluid steps.
        #[arg(long, default_value_t = 200)]
        steps: u64,
        /// Relaxation time (sets the fluid time step and so the DEM sub-steps; packed bed only).
        #[arg(long, default_value_t = 0.52)]
        tau: f64,
        /// Edge of the empty periodic box the column is compared with (cells; column only).
        #[arg(long, default_value_t = 128)]
        box_cells: usize,
        /// Grain surface rule (`coupling.surface`; packed bed only, the column runs the default
        /// scenario's).
        #[arg(long, value_enum, default_value_t = Surface::HalfWay)]
        surface: Surface,
        /// Also write the result as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
    },
}

/// `--case` of `bench coupled`.
#[derive(Clone, Copy, ValueEnum)]
pub enum CoupledCase {
    /// The settled bed of 2,000 grains at 10 cells per diameter (`quicksand_sim::bench`).
    PackedBed,
    /// The default main job's soil column, prepared, saturated and shaken, at 6 cells per
    /// diameter (`quicksand_run::bench`).
    Column,
}

/// `--surface` of `bench coupled`.
#[derive(Clone, Copy, ValueEnum)]
pub enum Surface {
    /// Half-way bounce-back.
    HalfWay,
    /// Central linear interpolation at each link's wall distance.
    Interpolated,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum DemLaw {
    /// Linear spring-dashpot with tangential history.
    Linear,
    /// Hertz-Mindlin.
    HertzMindlin,
}

/// `bench dem --json` record: the DEM report with its kind.
#[derive(serde::Serialize)]
struct DemJson<'a> {
    kind: &'static str,
    #[serde(flatten)]
    report: &'a quicksand_dem::bench::BenchReport,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum Precision {
    F64,
    F32,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum LatticeKind {
    D3q15,
    D3q19,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum CollisionKind {
    Bgk,
    Trt,
}

fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        b = b.num_threads(t);
    }
    b.build().context("cannot start the thread pool")
}

pub fn bench(what: BenchCommand, comm: &dyn quicksand_parallel::Comm) -> Result<ExitCode> {
    match what {
        BenchCommand::Lbm {
            n,
            threads,
            precision,
            lattice,
            collision,
            steps,
            reps,
            json,
            save,
        } => {
            let collision = match collision {
                CollisionKind::Bgk => Collision::Bgk,
                CollisionKind::Trt => Collision::default(),
            };
            let reps = reps.max(1);
            let r: LbmBenchReport = pool(threads)?.install(|| {
                use quicksand_lbm::bench::run;
                match (precision, lattice) {
                    (Precision::F64, LatticeKind::D3q15) => {
                        run::<f64, D3Q15, 15>(n, steps, reps, collision)
                    }
                    (Precision::F32, LatticeKind::D3q15) => {
                        run::<f32, D3Q15, 15>(n, steps, reps, collision)
                    }
                    (Precision::F64, LatticeKind::D3q19) => {
                        run::<f64, D3Q19, 19>(n, steps, reps, collision)
                    }
                    (Precision::F32, LatticeKind::D3q19) => {
                        run::<f32, D3Q19, 19>(n, steps, reps, collision)
                    }
                }
            })?;
            println!(
                "lbm {} {} {} {}^3 periodic, {} threads, {}: {:.1} MLUPS (median of {}: {:?})",
                r.lattice,
                r.precision,
                r.collision,
                n,
                r.threads,
                r.simd,
                r.mlups,
                r.mlups_reps.len(),
                r.mlups_reps
                    .iter()
                    .map(|v| (v * 10.0).round() / 10.0)
                    .collect::<Vec<_>>()
            );
            let text = serde_json::to_string_pretty(&r)?;
            if let Some(p) = json {
                std::fs::write(&p, &text)
                    .with_context(|| format!("cannot write {}", p.display()))?;
            }
            if save {
                let p = quicksand_scenario::check::bench_cache_path()
                    .context("no cache folder: set QUICKSAND_BENCH_JSON or HOME")?;
                if let Some(dir) = p.parent() {
                    std::fs::create_dir_all(dir)
                        .with_context(|| format!("cannot create {}", dir.display()))?;
                }
                std::fs::write(&p, &text)
                    .with_context(|| format!("cannot write {}", p.display()))?;
                println!("saved for `quicksand check` in {}", p.display());
            }
            Ok(ExitCode::SUCCESS)
        }
        BenchCommand::Dem {
            particles,
            threads,
            law,
            steps,
            lammps_chute,
            json,
        } => {
            use quicksand_dem::bench::{
                parse_lammps_sphere_data, run_bench, run_chute_bench, BenchLaw, BenchOptions,
            };
            let threads = threads.unwrap_or_else(rayon::current_num_threads);
            let r = if let Some(path) = lammps_chute {
                if !matches!(law, DemLaw::Linear) {
                    anyhow::bail!(
                        "--lammps-chute runs LAMMPS' gran/hooke/history law; --law must be linear"
                    );
                }
                let text = std::fs::read_to_string(&path)
                    .with_context(|| format!("cannot read {}", path.display()))?;
                let data = parse_lammps_sphere_data(&text)
                    .with_context(|| format!("in {}", path.display()))?;
                run_chute_bench(&data, threads, steps.unwrap_or(2000))?
            } else {
                let opts = BenchOptions {
                    particles,
                    threads,
                    law: match law {
                        DemLaw::Linear => BenchLaw::Linear,
                        DemLaw::HertzMindlin => BenchLaw::HertzMindlin,
                    },
                    steps,
                };
                run_bench(&opts)?
            };
            println!(
                "dem {} {} {} grains, {:.2} contacts/grain, {:.2} list entries/grain, {} threads, {} steps: {:.2} M particle-steps/s",
                r.case,
                r.law,
                r.particles,
                r.contacts_per_particle,
                r.list_entries_per_particle,
                r.threads,
                r.steps,
                r.particle_steps_per_s / 1e6
            );
            if let Some(p) = json {
                let rec = DemJson {
                    kind: "dem",
                    report: &r,
                };
                std::fs::write(&p, serde_json::to_string_pretty(&rec)?)
                    .with_context(|| format!("cannot write {}", p.display()))?;
            }
            Ok(ExitCode::SUCCESS)
        }
        BenchCommand::Coupled {
            case: CoupledCase::Column,
            threads,
            steps,
            box_cells,
            json,
            ..
        } => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads.unwrap_or_else(rayon::current_num_threads))
                .build()
                .context("cannot build the thread pool")?;
            // Rank 0's process id names the folder the deposit is prepared in, which every
            // rank reads.
            let mut id = vec![f64::from(std::process::id())];
            comm.broadcast(0, &mut id)?;
            let work = std::env::temp_dir().join(format!("quicksand-bench-column-{}", id[0]));
            if comm.rank() == 0 {
                std::fs::create_dir_all(&work)
                    .with_context(|| format!("cannot create {}", work.display()))?;
            }
            if comm.size() > 1 {
                // Each rank's share of the node's cores (`Ranks::share_cores`).
                let r = quicksand_run::bench::run_column_bench_on_ranks(comm, steps, &work);
                if comm.rank() == 0 {
                    let _ = std::fs::remove_dir_all(&work);
                }
                if let Some(r) = r? {
                    println!(
                        "coupled column {}x{}x{} cells, {} grains, {} ranks x {} threads, {} \
                         fluid steps shaking on z-slabs: {:.1} MLUPS; rank stepping times \
                         {:.2?} s (fluid steps {:.2?} s); grains checksum {}",
                        r.cells[0],
                        r.cells[1],
                        r.cells[2],
                        r.grains,
                        r.ranks,
                        r.threads,
                        r.steps,
                        r.mlups,
                        r.rank_s,
                        r.rank_parts_s.iter().map(|p| p.fluid_s).collect::<Vec<_>>(),
                        r.grains_checksum
                    );
                    if let Some(p) = json {
                        std::fs::write(&p, serde_json::to_string_pretty(&r)?)
                            .with_context(|| format!("cannot write {}", p.display()))?;
                    }
                }
                return Ok(ExitCode::SUCCESS);
            }
            let r =
                pool.install(|| quicksand_run::bench::run_column_bench(steps, box_cells, &work));
            let _ = std::fs::remove_dir_all(&work);
            let r = r?;
            let p = r.parts_s;
            let total = r.timed_s.max(f64::MIN_POSITIVE);
            println!(
                "coupled column {}x{}x{} cells ({} fluid), {} grains ({:.1} cells per smallest \
                 diameter), {} threads, {} fluid steps shaking, {} DEM sub-steps per 2 fluid \
                 steps: {:.1} MLUPS, empty {}^3 box {:.1} MLUPS ({:.2}x); {:.0} % fluid steps, \
                 {:.0} % coupling, {:.0} % DEM, {:.0} % shaking job; grains checksum {}",
                r.cells[0],
                r.cells[1],
                r.cells[2],
                r.fluid_cells,
                r.grains,
                r.smallest_diameter_cells,
                r.threads,
                r.steps,
                r.dem_sub_steps,
                r.mlups,
                r.empty_box_cells,
                r.empty_box_mlups,
                r.ratio,
                100.0 * p.fluid_s / total,
                100.0 * p.coupling_s / total,
                100.0 * p.grains_s / total,
                100.0 * (total - p.fluid_s - p.coupling_s - p.grains_s).max(0.0) / total,
                r.grains_checksum,
            );
            if let Some(p) = json {
                std::fs::write(&p, serde_json::to_string_pretty(&r)?)
                    .with_context(|| format!("cannot write {}", p.display()))?;
            }
            Ok(ExitCode::SUCCESS)
        }
        BenchCommand::Coupled {
            case: CoupledCase::PackedBed,
            particles,
            threads,
            steps,
            tau,
            surface,
            json,
            ..
        } => {
            use quicksand_sim::bench::{run_coupled_bench, CoupledBenchOptions};
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads.unwrap_or_else(rayon::current_num_threads))
                .build()
                .context("cannot build the thread pool")?;
            let opts = CoupledBenchOptions {
                particles,
                steps,
                tau,
                surface: match surface {
                    Surface::HalfWay => quicksand_lbm::BodySurface::HalfWay,
                    Surface::Interpolated => quicksand_lbm::BodySurface::Interpolated,
                },
            };
            if comm.size() > 1 {
                let r = quicksand_sim::bench::run_coupled_bench_on_ranks(comm, &opts)?;
                if let Some(r) = r {
                    println!(
                        "coupled {} grains, {}x{}x{} cells, {} ranks x {} threads, {} fluid \
                         steps on z-slabs: {:.1} MLUPS; rank stepping times {:.2?} s; grains \
                         checksum {}",
                        r.particles,
                        r.cells[0],
                        r.cells[1],
                        r.cells[2],
                        r.ranks,
                        r.threads,
                        r.steps,
                        r.mlups,
                        r.rank_s,
                        r.grains_checksum
                    );
                    if let Some(p) = json {
                        std::fs::write(&p, serde_json::to_string_pretty(&r)?)
                            .with_context(|| format!("cannot write {}", p.display()))?;
                    }
                }
                return Ok(ExitCode::SUCCESS);
            }
            let r = pool.install(|| run_coupled_bench(&opts))?;
            let parts = r.coupled_parts_s;
            let total = (parts.fluid_s + parts.coupling_s + parts.grains_s).max(f64::MIN_POSITIVE);
            println!(
                "coupled {} grains, {}x{}x{} cells (solid fraction {:.3}), {} threads, {} fluid \
                 steps, {} DEM sub-steps per 2 fluid steps: {:.1} MLUPS coupled, {:.1} MLUPS \
                 fluid only ({:.2}x), {:.2} M grain-steps/s; coupled time {:.0} % fluid steps, \
                 {:.0} % coupling, {:.0} % DEM; grains checksum {}",
                r.particles,
                r.cells[0],
                r.cells[1],
                r.cells[2],
                r.solid_fraction,
                r.threads,
                r.steps,
                r.dem_sub_steps,
                r.mlups,
                r.fluid_only_mlups,
                r.ratio,
                r.grain_steps_per_s / 1e6,
                100.0 * r.coupled_parts_s.fluid_s / total,
                100.0 * r.coupled_parts_s.coupling_s / total,
                100.0 * r.coupled_parts_s.grains_s / total,
                r.grains_checksum,
            );
            if let Some(p) = json {
                std::fs::write(&p, serde_json::to_string_pretty(&r)?)
                    .with_context(|| format!("cannot write {}", p.display()))?;
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}
