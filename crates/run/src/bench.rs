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
//! scenario's collision operator) at `box_cells`^3.

use std::path::Path;
use std::time::Instant;

use quicksand_lbm::{Collision, D3Q15};
use quicksand_scenario::{Scenario, DEFAULT_SCENARIO};
use quicksand_sim::StepTimes;
use quicksand_soil::shaking::Phase;
use serde::Serialize;

use crate::control::RunControl;
use crate::deposition::deposition_phase;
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
    })
}
