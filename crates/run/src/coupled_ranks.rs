//! A coupled run (`[grains]`, the soil job with `[deposit]` and `[shaking]` included) on several
//! ranks: the lattice cut into z-slabs, the grains replicated on every rank
//! (`quicksand_sim::CoupledSlab`), and the files of the run on one rank, bit for bit.
//!
//! The deposit is prepared by rank 0 alone (the DEM is not decomposed; the other ranks wait and
//! then read its `deposit.csv`, so the output folder must be on a file system every rank sees).
//! The shaking job's layer records are taken on every rank alike: each rank sums the lattice
//! planes it owns, rank 0 combines the sums in the whole lattice's plane order and sends the
//! layer values back (`quicksand_soil::shaken_model::SlabOnRanks`), so that every rank keeps
//! the same records and meets the stop criterion at the same step.
//!
//! As the fluid run on ranks ([`crate::fluid_ranks`]): every rank builds the whole model (and
//! restores it from the checkpoint when resuming) and takes its part of it; rank 0 keeps the
//! whole model as the image the outputs and checkpoints are written from, restored from the
//! state the ranks gather whenever a record or a checkpoint is due; the stop flag, the timer
//! and the record schedule are agreed on every step, and every phase that can fail on one rank
//! ends in [`agree`].

use std::path::Path;
use std::sync::atomic::Ordering;
use std::time::Instant;

use quicksand_output::checkpoint::State;
use quicksand_parallel::Comm;
use quicksand_scenario::Scenario;
use quicksand_sim::{CoupledError, CoupledSlab, FLUID_STEPS_PER_COUPLING};
use quicksand_soil::shaken_model::SlabOnRanks;

use crate::checkpoints::{interrupted, list_checkpoints, write_state};
use crate::control::{Progress, RunControl, WallClock};
use crate::coupled::{
    coupled_checkpoint, prepare, restore, write_coupled_inputs, CoupledReport, Prepared,
    TimeBreakdown,
};
use crate::fluid_ranks::{agree, log_balance};
use crate::reporters::{due, CoupledSummaryCsv, FieldsVtk, GrainsCsv, Reporters};
use crate::shaking::ShakingRun;
use crate::RunError;

/// Runs the coupled scenario `scenario` (grain files relative to `base_dir`) on the ranks of
/// `comm` into `out`; rank 0 writes the files and gets the report, the other ranks `None`.
/// Collective.
pub fn run_coupled_on_ranks(
    comm: &dyn Comm,
    scenario: &Scenario,
    origin: &str,
    base_dir: &Path,
    out: &Path,
    progress: Progress<'_>,
    control: RunControl<'_>,
) -> Result<Option<CoupledReport>, RunError> {
    let root = comm.rank() == 0;
    let coupled = |step: u64| {
        move |source: CoupledError| RunError::Coupled {
            origin: origin.to_string(),
            step,
            source: Box::new(source),
        }
    };
    let fail = |e: quicksand_parallel::CommError| RunError::Parallel {
        origin: origin.to_string(),
        source: e.into(),
    };
    let cleaned = match control.resume && root {
        true => quicksand_output::atomic::remove_temporaries(out).map_err(RunError::from),
        false => Ok(0),
    };
    agree(comm, cleaned)?;
    // Rank 0 prepares the deposit (the DEM is not decomposed), the others then read it.
    let prepared = match root {
        true => Ok(agree(
            comm,
            prepare(scenario, origin, base_dir, out, &control, true),
        )?),
        false => {
            agree(comm, Ok(()))?;
            prepare(scenario, origin, base_dir, out, &control, false)
        }
    };
    let setup = (|| {
        let Prepared {
            scenario,
            files,
            deposition,
            own_deposit,
        } = prepared?;
        let built = scenario.build_coupled(origin, base_dir)?;
        let mut model = built.model;
        let mut job = match &scenario.shaking {
            Some(_) => Some(ShakingRun::new(
                &scenario, origin, base_dir, &model, deposition,
            )?),
            None => None,
        };
        let resolved = toml::to_string_pretty(&scenario).map_err(|source| RunError::Resolve {
            origin: origin.to_string(),
            source,
        })?;
        let fluid_cells = model.lattice().fluid_cells();
        let start = match control.resume {
            true => match coupled_checkpoint(out, &resolved, own_deposit)? {
                Some(latest) => restore(latest, &mut model, job.as_mut())?,
                None => 0,
            },
            false => 0,
        };
        let part = CoupledSlab::new(&model, comm.size(), comm.rank()).map_err(coupled(start))?;
        let inputs = (
            built.derived,
            built.dem_critical_step_s,
            built.warnings,
            fluid_cells,
        );
        Ok((scenario, files, job, resolved, model, start, part, inputs))
    })();
    let (scenario, mut files, mut job, resolved, model, start, mut part, inputs) =
        agree(comm, setup)?;
    let (derived, dem_critical, warnings, fluid_cells) = inputs;
    let units = derived.units;
    let scenario = &scenario;
    // Only rank 0 keeps the whole model and a template of its state.
    let template = root.then(|| model.snapshot());
    let mut model = root.then_some(model);
    let pair = FLUID_STEPS_PER_COUPLING;
    let mut total = scenario.run.steps.div_ceil(pair) * pair;
    if let Some(j) = &job {
        agree(comm, j.check_length(origin, total))?;
        // A run resumed from the checkpoint of the step its stop criterion ended it at.
        if j.stop_met() {
            total = total.min(start);
        }
    }
    let every = (scenario.run.csv_every_steps, scenario.run.vtk_every_steps);
    let mut reporters = model.as_ref().map(|_| {
        let mut r = Reporters::new(pair);
        r.add(CoupledSummaryCsv::new(out, every.0, &scenario.probe, units))
            .add(GrainsCsv::new(out, every.0))
            .add(FieldsVtk::new(out, every.1, pair, units, true));
        r
    });
    let opened = match (&model, &mut reporters) {
        (Some(m), Some(r)) => write_coupled_inputs(
            scenario,
            &derived,
            dem_critical,
            &warnings,
            m,
            fluid_cells,
            job.as_ref(),
            &resolved,
            out,
            &mut files,
        )
        .and_then(|()| r.start(m, start, &mut files)),
        _ => Ok(()),
    };
    agree(comm, opened)?;
    let checkpoint_every = scenario.run.checkpoint_every_steps;
    let mut wall = WallClock::new(scenario.run.checkpoint_every_minutes);
    let (mut stepping_s, mut output_s) = (0.0, 0.0);
    let mut step = start;
    while step < total {
        let ts = Instant::now();
        match job.as_mut() {
            Some(j) => {
                let mut shaken = SlabOnRanks {
                    part: &mut part,
                    comm,
                };
                j.step(&mut shaken).map_err(RunError::soil(origin, ""))?;
            }
            None => part.step(comm).map_err(coupled(step))?,
        }
        stepping_s += ts.elapsed().as_secs_f64();
        let to = Instant::now();
        step += pair;
        // shaking.stop_at_dissipated_fraction reached (on every rank alike: each keeps the same
        // layer records): this step is the last.
        if job.as_ref().is_some_and(|j| j.stop_met()) {
            total = step;
        }
        let asked = control.stop.is_some_and(|s| s.load(Ordering::Relaxed));
        let record = reporters.as_ref().is_some_and(|r| r.any_due(step, total));
        let mut not = [!asked, !(root && wall.due()), !record].map(u64::from);
        comm.all_min(&mut not).map_err(fail)?;
        let [stop, timer, record] = not.map(|v| v == 0);
        let checkpoint = stop || timer || due(checkpoint_every, step, pair);
        if record || checkpoint {
            let snap = part
                .gather_snapshot(comm, 0, template.as_ref())
                .map_err(coupled(step))?;
            let written = match (snap, &mut model, &mut reporters) {
                (Some(snap), Some(m), Some(r)) => {
                    m.restore(&snap).map_err(coupled(step)).and_then(|()| {
                        if record {
                            r.after_step(m, step, total, &mut files)?;
                        }
                        if checkpoint {
                            write_state(out, &resolved, step, || match &job {
                                Some(j) => State::Shaking(Box::new(m.snapshot()), j.encode_state()),
                                None => State::Coupled(Box::new(m.snapshot())),
                            })?;
                        }
                        Ok(())
                    })
                }
                _ => Ok(()),
            };
            agree(comm, written)?;
        }
        output_s += to.elapsed().as_secs_f64();
        if root {
            progress(step, total);
        }
        if stop && step < total {
            return Err(interrupted(out, step));
        }
    }
    log_balance(comm, part.slab(), stepping_s).map_err(fail)?;
    let finished = match (model, reporters) {
        (Some(m), Some(mut r)) => r.finish(&mut files).and_then(|()| {
            let shaking = match job.as_mut() {
                Some(j) => Some(j.finish(out, &mut files, step)?),
                None => None,
            };
            list_checkpoints(out, &mut files);
            files.push("summary.json".to_string());
            let t = part.step_times();
            let report = CoupledReport {
                time_breakdown_s: TimeBreakdown {
                    fluid_s: t.fluid_s,
                    coupling_s: t.coupling_s,
                    grains_s: t.grains_s,
                    output_s: output_s
                        + (stepping_s - t.fluid_s - t.coupling_s - t.grains_s).max(0.0),
                },
                final_state: m.fluid_summary(),
                grains: m.grains().particles().len(),
                dem_sub_steps: m.sub_steps(),
                wall_s: stepping_s + output_s,
                mlups: m.lattice().dims().cells() as f64 * (total - start) as f64
                    / stepping_s.max(1e-12)
                    / 1e6,
                shaking,
                files,
            };
            let b = &report.time_breakdown_s;
            tracing::info!(
                "time on rank 0: fluid {:.1} s, coupling {:.1} s, grains {:.1} s, output {:.1} s",
                b.fluid_s,
                b.coupling_s,
                b.grains_s,
                b.output_s
            );
            let json = serde_json::to_string_pretty(&report).expect("plain data serialises");
            quicksand_output::atomic::write_atomic(&out.join("summary.json"), json.as_bytes())?;
            Ok(Some(report))
        }),
        _ => Ok(None),
    };
    agree(comm, finished)
}
