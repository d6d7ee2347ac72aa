//! The fluid run on several ranks (`mpirun -np N quicksand run`, issue 23): the lattice cut
//! into z-slabs (`quicksand_parallel::FluidSlab`), every rank stepping its own, and the same
//! files as the run on one rank, bit for bit.
//!
//! Every rank builds the whole model from the scenario (and restores it from the checkpoint
//! when resuming), cuts its slab out of it and, except rank 0, drops the rest. Rank 0 keeps
//! the whole lattice as the image the outputs are written from: when a record or a checkpoint
//! is due, the ranks gather their planes there and rank 0 writes the files with the one-rank
//! run's own reporters and checkpoint code. So outputs, checkpoints and `--resume` are those of
//! the one-rank run, and a checkpoint written on N ranks resumes on any number.
//!
//! Every decision that could differ between ranks is agreed on: the stop flag and the
//! wall-clock checkpoint timer each step (a minimum over the ranks), and every phase that can
//! fail on one rank only (setup, the files rank 0 writes) ends with [`agree`], so that all
//! ranks stop together and rank 0 reports the first rank's error.

use std::path::Path;
use std::sync::atomic::Ordering;
use std::time::Instant;

use quicksand_output::checkpoint::State;
use quicksand_parallel::{Comm, FluidSlab, ParallelError};
use quicksand_scenario::Scenario;

use crate::checkpoints::{interrupted, write_state};
use crate::control::{Progress, RunControl, WallClock};
use crate::fluid::{finish_run, fluid_reporters, resume_fluid, write_inputs, RunReport};
use crate::RunError;

/// Runs the fluid scenario `scenario` on the ranks of `comm` into `out` (which every rank
/// sees); rank 0 writes the files and gets the report, the other ranks `None`. Collective.
pub fn run_fluid_on_ranks(
    comm: &dyn Comm,
    scenario: &Scenario,
    origin: &str,
    out: &Path,
    progress: Progress<'_>,
    control: RunControl<'_>,
) -> Result<Option<RunReport>, RunError> {
    let root = comm.rank() == 0;
    let par = |source: ParallelError| match source {
        ParallelError::Lattice(e) => RunError::Fluid {
            origin: origin.to_string(),
            source: quicksand_sim::SimError::Fluid(e),
        },
        source => RunError::Parallel {
            origin: origin.to_string(),
            source,
        },
    };
    let setup = (|| {
        let mut built = scenario.build(origin)?;
        let resolved = toml::to_string_pretty(scenario).map_err(|source| RunError::Resolve {
            origin: origin.to_string(),
            source,
        })?;
        let start = if control.resume {
            if root {
                quicksand_output::atomic::remove_temporaries(out)?;
            }
            resume_fluid(&mut built.model, out, &resolved)?
        } else {
            0
        };
        let mut global = built.model.lattice().snapshot();
        let partition = FluidSlab::partition(&global, comm.size()).map_err(par)?;
        let slab = FluidSlab::new(&global, &partition, comm.rank()).map_err(par)?;
        global.populations = Vec::new();
        Ok((built, resolved, start, global, partition, slab))
    })();
    let (built, resolved, start, template, partition, mut slab) = agree(comm, setup)?;
    let guard_every = built.model.guard_every();
    let mach_limit = built.model.mach_limit();
    // Only rank 0 keeps the whole model.
    let mut built = root.then_some(built);
    let mut files = Vec::new();
    let mut reporters = built.as_ref().map(|b| fluid_reporters(scenario, b, out));
    let opened = match (&built, &mut reporters) {
        (Some(b), Some(r)) => write_inputs(scenario, b, &resolved, out, &mut files)
            .and_then(|()| r.start(&b.model, start, &mut files)),
        _ => Ok(()),
    };
    agree(comm, opened)?;
    let total = scenario.run.steps;
    let checkpoint_every = scenario.run.checkpoint_every_steps;
    let mut wall = WallClock::new(scenario.run.checkpoint_every_minutes);
    let mut stepping_s = 0.0;
    for step in start + 1..=total {
        let ts = Instant::now();
        slab.step(comm).map_err(par)?;
        if step % guard_every == 0 {
            slab.check_stability(comm, mach_limit).map_err(par)?;
        }
        stepping_s += ts.elapsed().as_secs_f64();
        // One reduction a step: the stop flag (any rank's), and rank 0's timer and records.
        let asked = control.stop.is_some_and(|s| s.load(Ordering::Relaxed));
        let due = reporters.as_ref().is_some_and(|r| r.any_due(step, total));
        let mut not = [!asked, !(root && wall.due()), !due].map(u64::from);
        comm.all_min(&mut not).map_err(|e| par(e.into()))?;
        let [stop, timer, record] = not.map(|v| v == 0);
        let checkpoint = stop || timer || (checkpoint_every > 0 && step % checkpoint_every == 0);
        if record || checkpoint {
            let gathered = slab
                .gather(comm, 0, &partition, root.then_some(&template))
                .map_err(par)?;
            let written = match (gathered, &mut built, &mut reporters) {
                (Some(snap), Some(b), Some(r)) => b
                    .model
                    .restore_lattice(&snap)
                    .map_err(|source| RunError::Fluid {
                        origin: origin.to_string(),
                        source,
                    })
                    .and_then(|()| {
                        if record {
                            r.after_step(&b.model, step, total, &mut files)?;
                        }
                        if checkpoint {
                            write_state(out, &resolved, step, || {
                                State::Fluid(Box::new(b.model.snapshot()))
                            })?;
                        }
                        Ok(())
                    }),
                _ => Ok(()),
            };
            agree(comm, written)?;
        }
        if root {
            progress(step, total);
        }
        if stop && step < total {
            return Err(interrupted(out, step));
        }
    }
    log_balance(comm, &slab, stepping_s).map_err(|e| par(e.into()))?;
    let finished = match (built, reporters) {
        (Some(b), Some(mut r)) => r.finish(&mut files).and_then(|()| {
            finish_run(scenario, &b.model, out, files, stepping_s, total - start).map(Some)
        }),
        _ => Ok(None),
    };
    agree(comm, finished)
}

/// Logs (rank 0) each rank's planes, fluid cells and stepping time, the load balance of the
/// run. Collective.
pub(crate) fn log_balance(
    comm: &dyn Comm,
    slab: &FluidSlab,
    stepping_s: f64,
) -> Result<(), quicksand_parallel::CommError> {
    let owned = slab.owned();
    let mine = [
        owned.start as f64,
        owned.end as f64,
        slab.owned_fluid_cells() as f64,
        slab.lattice().dims().nz as f64,
        stepping_s,
        slab.exchange_s(),
    ];
    if let Some(all) = comm.gather(0, &mine)? {
        let slowest = all.iter().map(|r| r[4]).fold(0.0, f64::max);
        for (r, v) in all.iter().enumerate() {
            tracing::info!(
                "rank {r}: z-planes {}..{} ({} with halo and seal planes), {} fluid cells, \
                 stepping {:.2} s ({:.0} % of the slowest), of it halo exchanges {:.2} s",
                v[0],
                v[1],
                v[3],
                v[2],
                v[4],
                100.0 * v[4] / slowest.max(1e-300),
                v[5]
            );
        }
    }
    Ok(())
}

/// Ends a phase that may have failed on some ranks only: if any rank failed, every rank
/// returns an error, its own where it has one, else [`RunError::OnRank`] with the message of
/// the lowest rank that failed. Collective.
pub fn agree<T>(comm: &dyn Comm, result: Result<T, RunError>) -> Result<T, RunError> {
    let comm_error = |e: quicksand_parallel::CommError| RunError::Parallel {
        origin: String::new(),
        source: e.into(),
    };
    let mut first = [if result.is_err() {
        comm.rank() as u64
    } else {
        u64::MAX
    }];
    comm.all_min(&mut first).map_err(comm_error)?;
    if first[0] == u64::MAX {
        return result;
    }
    let rank = first[0] as usize;
    let mut message: Vec<f64> = match &result {
        Err(e) if comm.rank() == rank => e.to_string().bytes().map(f64::from).collect(),
        _ => Vec::new(),
    };
    comm.broadcast(rank, &mut message).map_err(comm_error)?;
    match result {
        Err(e) => Err(e),
        Ok(_) => Err(RunError::OnRank {
            rank,
            message: String::from_utf8_lossy(&message.iter().map(|&b| b as u8).collect::<Vec<_>>())
                .into_owned(),
        }),
    }
}
