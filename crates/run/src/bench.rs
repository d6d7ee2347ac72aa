//! `quicksand bench coupled --case column`: the coupled step where users run it, the default
//! main job's soil column (issue 20), against the fluid kernel on an empty periodic box measured
//! in the same run.
//!
//! The column is the embedded default scenario as `quicksand run` builds it: its deposit
//! prepared (400 grains at 6 lattice cells per diameter), saturated, rested, then shaken at its
//! base (0.3 g model-scale sine at 50 g). The benchmark steps the shaking job through its rest
//! phase untimed and times `steps` fluid steps of shaking, with everything a run's step does
//! (mapping, both fluid steps with their grain links, loads, DEM sub-steps, the layer records of
//! the job), and no output files. The empty box is `quicksand bench lbm`'s case (D3Q15, f64, the
//! scenario's collision operator) at `box_cells`^3. On several ranks
//! ([`run_column_bench_on_ranks`]) the column's lattice is cut into z-slabs and the grains
//! replicated, as `mpirun -np N quicksand run` of the main job does.

use std::path::Path;
use std::time::Instant;

use quicksand_lbm::{Collision, D3Q15};
use quicksand_scenario::{Scenario, DEFAULT_SCENARIO};
use quicksand_sim::StepTimes;
use quicksand_soil::shaking::Phase;
use serde::Serialize;

use quicksand_parallel::Comm;
use quicksand_sim::CoupledSlab;
use quicksand_soil::shaken_model::SlabOnRanks;

use crate::control::RunControl;
use crate::coupled::prepare;
use crate::deposition::deposition_phase;
use crate::fluid_ranks::agree;
use crate::shaking::ShakingRun;
use crate::RunError;

/// What `quicksand bench coupled --case column` reports.
#[derive(Debug, Clone, Serialize)]
pub struct ColumnBenchReport {
    /// Always `"coupled_column"`.
    pub kind: &'static str,
    /// Lattice extent of the column.
    pub cells: [usize; 3],
    /// Fluid cells of the column after the grains were mapped.
    pub fluid_cells: usize,
    /// Grains.
    pub grains: usize,
    /// Smallest grain diameter in lattice spacings.
    pub smallest_diameter_cells: f64,
    /// Worker threads.
    pub threads: usize,
    /// Fluid steps timed (shaking).
    pub steps: u64,
    /// DEM sub-steps per coupled step (two fluid steps).
    pub dem_sub_steps: usize,
    /// The column's coupled step: million cell updates per second over all its cells.
    pub mlups: f64,
    /// Wall time of the timed steps by part of the coupled step (s); the shaking job's own work
    /// (base motion, layer records) is the rest of `timed_s`.
    pub parts_s: StepTimes,
    /// Wall time of the timed steps (s).
    pub timed_s: f64,
    /// The empty periodic box of `quicksand bench lbm` in the same run (MLUPS, median of its
    /// repetitions).
    pub empty_box_mlups: f64,
    /// Edge of the empty box (cells).
    pub empty_box_cells: usize,
    /// `mlups / empty_box_mlups` (issue 20's target: at least 0.5).
    pub ratio: f64,
    /// Checksum of the grains' final positions and velocities
    /// (`quicksand_sim::bench::grains_checksum`), which the benchmark on several ranks
    /// ([`run_column_bench_on_ranks`]) prints too.
    pub grains_checksum: String,
}

/// What `mpirun -np N quicksand bench coupled --case column` reports (rank 0).
#[derive(Debug, Clone, Serialize)]
pub struct ColumnRanksBenchReport {
    /// Always `"coupled_column_ranks"`.
    pub kind: &'static str,
    /// Ranks.
    pub ranks: usize,
    /// Worker threads per rank.
    pub threads: usize,
    /// Lattice extent of the column.
    pub cells: [usize; 3],
    /// Grains.
    pub grains: usize,
    /// Fluid steps timed (shaking).
    pub steps: u64,
    /// The column's coupled step on the slabs: million cell updates per second over all its
    /// cells, by the slowest rank's time.
    pub mlups: f64,
    /// Each rank's wall time of the timed steps (s), in rank order.
    pub rank_s: Vec<f64>,
    /// Each rank's time in the parts of the coupled step during the timed steps (s).
    pub rank_parts_s: Vec<StepTimes>,
    /// As [`ColumnBenchReport::grains_checksum`].
    pub grains_checksum: String,
}

/// Prepares the default column in `work_dir` (which must exist; the deposition writes its
/// files there), times `steps` fluid steps of shaking, then the empty `box_cells`^3 box, on the
/// current rayon pool.
pub fn run_column_bench(
    steps: u64,
    box_cells: usize,
    work_dir: &Path,
) -> Result<ColumnBenchReport, RunError> {
    let origin = "<embedded default>";
    let mut scenario = Scenario::parse(DEFAULT_SCENARIO, origin)?;
    let control = RunControl {
        resume: false,
        stop: None,
        settling: None,
    };
    let mut files = Vec::new();
    let deposition = deposition_phase(&mut scenario, origin, work_dir, &mut files, &control)?
        .map(|r| serde_json::to_value(r).expect("plain data serialises"));
    let built = scenario.build_coupled(origin, work_dir)?;
    let mut model = built.model;
    let dx_m = built.derived.units.dx_m;
    let mut job = ShakingRun::new(&scenario, origin, work_dir, &model, deposition)?;
    let soil = |source| RunError::Soil {
        origin: origin.to_string(),
        context: "bench: ".into(),
        source: Box::new(source),
    };
    while job.step(&mut model).map_err(soil)? == Phase::Rest {}
    let pairs = steps.div_ceil(2).max(1);
    let before = model.step_times();
    let t0 = Instant::now();
    for _ in 0..pairs {
        job.step(&mut model).map_err(soil)?;
    }
    let timed_s = t0.elapsed().as_secs_f64();
    let after = model.step_times();
    let dims = model.lattice().dims();
    let p = model.grains().particles();
    let smallest = p.radius_m.iter().fold(f64::INFINITY, |a, &r| a.min(r));
    let collision: Collision = model.lattice().collision();
    let empty =
        quicksand_lbm::bench::run::<f64, D3Q15, 15>(box_cells, 20, 5, collision).map_err(|e| {
            RunError::Fluid {
                origin: origin.to_string(),
                source: e.into(),
            }
        })?;
    let mlups = dims.cells() as f64 * (2 * pairs) as f64 / timed_s / 1e6;
    Ok(ColumnBenchReport {
        kind: "coupled_column",
        cells: [dims.nx, dims.ny, dims.nz],
        fluid_cells: model.lattice().fluid_cells(),
        grains: p.len(),
        smallest_diameter_cells: 2.0 * smallest / dx_m,
        threads: empty.threads,
        steps: 2 * pairs,
        dem_sub_steps: model.sub_steps(),
        mlups,
        parts_s: StepTimes {
            fluid_s: after.fluid_s - before.fluid_s,
            coupling_s: after.coupling_s - before.coupling_s,
            grains_s: after.grains_s - before.grains_s,
        },
        timed_s,
        empty_box_mlups: empty.mlups,
        empty_box_cells: box_cells,
        ratio: mlups / empty.mlups,
        grains_checksum: quicksand_sim::bench::grains_checksum(model.grains()),
    })
}

/// [`run_column_bench`] on the ranks of `comm`, without the empty box: rank 0 prepares the
/// deposit in `work_dir` (which every rank must see), every rank builds the column and takes
/// its slab (`quicksand_sim::CoupledSlab`, the grains replicated), the rest phase runs untimed
/// on the slabs and `steps` fluid steps of shaking are timed. The report on rank 0, `None`
/// elsewhere. Collective.
pub fn run_column_bench_on_ranks(
    comm: &dyn Comm,
    steps: u64,
    work_dir: &Path,
) -> Result<Option<ColumnRanksBenchReport>, RunError> {
    let origin = "<embedded default>";
    let scenario = Scenario::parse(DEFAULT_SCENARIO, origin)?;
    let control = RunControl {
        resume: false,
        stop: None,
        settling: None,
    };
    let prepared = match comm.rank() == 0 {
        true => Ok(agree(
            comm,
            prepare(&scenario, origin, work_dir, work_dir, &control, true),
        )?),
        false => {
            agree(comm, Ok(()))?;
            prepare(&scenario, origin, work_dir, work_dir, &control, false)
        }
    };
    let setup = (|| {
        let p = prepared?;
        let built = p.scenario.build_coupled(origin, work_dir)?;
        let job = ShakingRun::new(&p.scenario, origin, work_dir, &built.model, p.deposition)?;
        let part = CoupledSlab::new(&built.model, comm.size(), comm.rank()).map_err(|e| {
            RunError::Coupled {
                origin: origin.to_string(),
                step: 0,
                source: Box::new(e),
            }
        })?;
        let dims = built.model.lattice().dims();
        Ok((job, part, [dims.nx, dims.ny, dims.nz]))
    })();
    let (mut job, mut part, cells) = agree(comm, setup)?;
    let soil = |source| RunError::Soil {
        origin: origin.to_string(),
        context: "bench: ".into(),
        source: Box::new(source),
    };
    let mut shaken = SlabOnRanks {
        part: &mut part,
        comm,
    };
    while job.step(&mut shaken).map_err(soil)? == Phase::Rest {}
    let pairs = steps.div_ceil(2).max(1);
    let before = shaken.part.step_times();
    let t0 = Instant::now();
    for _ in 0..pairs {
        job.step(&mut shaken).map_err(soil)?;
    }
    let mine = t0.elapsed().as_secs_f64();
    let after = shaken.part.step_times();
    let parts = [
        mine,
        after.fluid_s - before.fluid_s,
        after.coupling_s - before.coupling_s,
        after.grains_s - before.grains_s,
    ];
    let gathered = comm.gather(0, &parts).map_err(|e| RunError::Parallel {
        origin: origin.to_string(),
        source: e.into(),
    })?;
    Ok(gathered.map(|all| {
        let rank_s: Vec<f64> = all.iter().map(|p| p[0]).collect();
        let slowest = rank_s.iter().copied().fold(0.0, f64::max);
        ColumnRanksBenchReport {
            kind: "coupled_column_ranks",
            ranks: comm.size(),
            threads: rayon::current_num_threads(),
            cells,
            grains: part.grains().particles().len(),
            steps: 2 * pairs,
            mlups: cells.iter().product::<usize>() as f64 * (2 * pairs) as f64
                / slowest.max(f64::MIN_POSITIVE)
                / 1e6,
            rank_s,
            rank_parts_s: all
                .iter()
                .map(|p| StepTimes {
                    fluid_s: p[1],
                    coupling_s: p[2],
                    grains_s: p[3],
                })
                .collect(),
            grains_checksum: quicksand_sim::bench::grains_checksum(part.grains()),
        }
    }))
}
