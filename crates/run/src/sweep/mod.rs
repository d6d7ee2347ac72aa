//! A sweep run: every combination of a scenario's `[sweep]` (`quicksand_scenario::sweep`) run
//! one after another, each in its own folder of the output folder, then the combined outputs
//! ([`results`]). The output folder holds:
//!
//! - `sweep.toml`: the sweep file as given, which `quicksand run --resume DIR` reads;
//! - `sweep.csv`: the index, one row per run: `index`, `folder` and the swept values (as TOML
//!   text), written before the first run;
//! - one folder per run (`run_000_amplitude_g=0.1_seed=1`), with the files of an ordinary run
//!   of that kind;
//! - `sweep_results.csv`, `sweep_summary.json` and, for element tests, the CSR-N_L figure
//!   ([`results`]), written once every run is finished.
//!
//! Resuming a sweep skips the runs that finished (their `summary.json`, the last file every
//! run writes, is there), resumes the one a signal interrupted from its newest checkpoint as an
//! ordinary resume does, and starts the others. Every run is deterministic: its document, seeds
//! included, is written out in full as its `scenario.toml`, so a run resumed or run again gives
//! the same files.
//!
//! A sweep of an element test (`[element_test]`) runs each combination with
//! [`crate::element_test::run_element_test`]. An element test writes no checkpoints: a stop
//! signal ends it after its current record, its partial `summary.json` is removed (the records
//! so far stay in its folder) and the sweep ends with [`RunError::SweepStopped`]; resuming the
//! sweep then starts that run again from its beginning, as it does a run killed outright
//! (which never wrote its `summary.json`).

pub mod fit;
pub mod results;

use std::path::Path;

use quicksand_output::atomic::write_atomic;
use quicksand_output::checkpoint::{CHECKPOINT_FILE, PREVIOUS_FILE};
use quicksand_scenario::check::sweep::RunDocument;
use quicksand_scenario::sweep::{Combination, Sweep};

use crate::control::{Progress, RunControl};
use crate::job::{run_document, Finished};
use crate::RunError;

pub use results::SweepSummary;

/// The sweep file as given.
pub const SWEEP_FILE: &str = "sweep.toml";
/// The index of the runs.
pub const INDEX_FILE: &str = "sweep.csv";
/// The file whose presence marks a run as finished.
pub const FINISHED_MARK: &str = "summary.json";

/// Where a run of a sweep stands, from the files in its folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunState {
    /// Its `summary.json` is written: skipped on resume.
    Finished,
    /// It has a checkpoint and no summary: resumed from the checkpoint.
    Interrupted,
    /// Nothing (or no checkpoint) yet: started from the beginning.
    New,
}

/// The state of the run whose folder is `dir`.
pub fn run_state(dir: &Path) -> RunState {
    if dir.join(FINISHED_MARK).is_file() {
        RunState::Finished
    } else if dir.join(CHECKPOINT_FILE).is_file() || dir.join(PREVIOUS_FILE).is_file() {
        RunState::Interrupted
    } else {
        RunState::New
    }
}

/// What a sweep tells its caller as it goes (for progress and log lines).
#[derive(Debug)]
pub enum SweepEvent<'a> {
    /// A run found finished and skipped.
    Skipped {
        /// The run.
        run: &'a Combination,
    },
    /// A run about to start or resume.
    Starting {
        /// The run.
        run: &'a Combination,
        /// Whether it resumes from a checkpoint.
        resumed: bool,
    },
    /// A run that finished.
    Finished {
        /// The run.
        run: &'a Combination,
        /// Its report.
        report: &'a Finished,
    },
}

/// What a finished sweep reports.
#[derive(Debug, Clone)]
pub struct SweepOutcome {
    /// Runs of the sweep.
    pub runs: usize,
    /// Runs skipped as finished before.
    pub skipped: usize,
    /// The combined files written, by name.
    pub files: Vec<String>,
    /// What `sweep_summary.json` holds.
    pub summary: SweepSummary,
}

/// The index file's text: `index,folder,<paths>` and one row per run.
pub fn index_text(runs: &[Combination], keys: &[String]) -> String {
    let field = |s: &str| {
        if s.contains([',', '"', '\n', '\r']) {
            format!("\"{}\"", s.replace('"', "\"\""))
        } else {
            s.to_string()
        }
    };
    let mut t = String::from("index,folder");
    for k in keys {
        t.push(',');
        t.push_str(&field(k));
    }
    t.push('\n');
    for r in runs {
        t.push_str(&format!("{},{}", r.index, field(&r.folder)));
        for (_, v) in &r.values {
            t.push(',');
            t.push_str(&field(v));
        }
        t.push('\n');
    }
    t
}

/// Runs the sweep `text` (the sweep file's text, from `origin`), whose checked runs are `runs`
/// with their swept key paths `keys`, into `out`, which must exist; relative file names in the
/// scenario are read from `base_dir`. With `control.resume` the folder must hold the same
/// sweep (every run's document the same); finished runs are skipped and an interrupted one
/// resumed. Without it every run starts from its beginning. `progress` is called through each
/// run's steps, `events` at each run's start and end. A stop request ends the sweep after
/// writing the current run's checkpoint, with [`RunError::Interrupted`] naming the sweep's
/// folder; during an element test, which has no checkpoints, with [`RunError::SweepStopped`]
/// (module docs).
#[allow(clippy::too_many_arguments)]
pub fn run_sweep(
    text: &str,
    origin: &str,
    runs: &[(Combination, RunDocument)],
    keys: &[String],
    base_dir: &Path,
    out: &Path,
    progress: Progress<'_>,
    control: RunControl<'_>,
    events: &mut dyn FnMut(SweepEvent<'_>),
) -> Result<SweepOutcome, RunError> {
    let combinations: Vec<Combination> = runs.iter().map(|(c, _)| c.clone()).collect();
    let index = index_text(&combinations, keys);
    if control.resume {
        same_sweep(out, &combinations, origin)?;
    } else {
        write_atomic(&out.join(SWEEP_FILE), text.as_bytes())?;
    }
    write_atomic(&out.join(INDEX_FILE), index.as_bytes())?;
    let mut skipped = 0;
    for (run, doc) in runs {
        let dir = out.join(&run.folder);
        // A new sweep runs every run from its start, whatever an earlier one left (`--force`).
        let state = match control.resume {
            true => run_state(&dir),
            false => RunState::New,
        };
        if state == RunState::Finished {
            skipped += 1;
            events(SweepEvent::Skipped { run });
            continue;
        }
        std::fs::create_dir_all(&dir).map_err(|source| RunError::File {
            action: "cannot create folder",
            path: dir.clone(),
            source,
        })?;
        let resumed = state == RunState::Interrupted;
        events(SweepEvent::Starting { run, resumed });
        let sub = RunControl {
            resume: resumed,
            ..control
        };
        let report = match run_document(doc, origin, base_dir, &dir, &mut *progress, sub) {
            Ok(r) => r,
            Err(RunError::Interrupted {
                step,
                when,
                checkpoint,
                ..
            }) => {
                return Err(RunError::Interrupted {
                    step,
                    when: format!("in {} {when}", run.folder),
                    checkpoint,
                    folder: out.to_path_buf(),
                })
            }
            Err(RunError::Stopped { when, .. }) => {
                // Not a finished run: without its mark the resumed sweep starts it again.
                let mark = dir.join(FINISHED_MARK);
                if mark.is_file() {
                    std::fs::remove_file(&mark).map_err(|source| RunError::File {
                        action: "cannot remove the partial summary",
                        path: mark,
                        source,
                    })?;
                }
                return Err(RunError::SweepStopped {
                    run: run.folder.clone(),
                    when,
                    folder: out.to_path_buf(),
                });
            }
            Err(source) => {
                return Err(RunError::SweepRun {
                    folder: run.folder.clone(),
                    source: Box::new(source),
                })
            }
        };
        events(SweepEvent::Finished {
            run,
            report: &report,
        });
    }
    let (mut files, summary) = results::combine(out, &combinations, keys)?;
    files.insert(0, INDEX_FILE.to_string());
    files.insert(0, SWEEP_FILE.to_string());
    Ok(SweepOutcome {
        runs: runs.len(),
        skipped,
        files,
        summary,
    })
}

/// Refuses to resume `out` unless its `sweep.toml` gives the same runs as `runs` (the same
/// folders, values and documents), with [`RunError::SweepMismatch`]; `origin` is the sweep file
/// `runs` come from. [`run_sweep`] checks this itself; a caller can ask before writing anything.
pub fn same_sweep(out: &Path, runs: &[Combination], origin: &str) -> Result<(), RunError> {
    let path = out.join(SWEEP_FILE);
    let saved = std::fs::read_to_string(&path).map_err(|source| RunError::File {
        action: "cannot resume the sweep: cannot read",
        path: path.clone(),
        source,
    })?;
    let saved_runs = Sweep::parse(&saved, &path.display().to_string())
        .ok()
        .flatten()
        .and_then(|s| s.combinations(origin).ok());
    if saved_runs.as_deref() != Some(runs) {
        return Err(RunError::SweepMismatch {
            origin: origin.to_string(),
            saved: path,
        });
    }
    Ok(())
}
