//! `quicksand run`: check, then run, with a progress bar on a terminal and periodic log lines
//! otherwise; the log is also written to `run.log` in the output folder. SIGINT and SIGTERM
//! stop the run after the current step with a checkpoint (a second signal exits at once);
//! `--resume DIR` continues it. A scenario with `[sweep]` runs every combination, each in its
//! own folder of the output folder (`quicksand_run::sweep`), and resumes as a whole.

use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use quicksand_parallel::Comm;
use quicksand_run::coupled_ranks::run_coupled_on_ranks;
use quicksand_run::element_test::{run_element_test, ElementTestReport};
use quicksand_run::fluid_ranks::run_fluid_on_ranks;
use quicksand_run::job::{run_scenario, Finished};
use quicksand_run::sweep::{run_sweep, same_sweep, SweepEvent, SWEEP_FILE};
use quicksand_run::RunError;
use quicksand_run::{RunControl, Settling};
use quicksand_scenario::check::sweep::check_sweep_text;
use quicksand_scenario::check::{check_file, check_text, CheckReport, Finding, Quantity};
use quicksand_scenario::cost::{duration_text, ThroughputChoice};
use quicksand_scenario::sweep::is_sweep;
use quicksand_scenario::{Scenario, DEFAULT_SCENARIO};

use crate::check::quantity_rows;
use crate::log::{self, Verbosity, PROGRESS};

/// Seconds between progress lines when stderr is not a terminal: often enough to see that a
/// CI job is alive, rare enough that a day-long run logs under 10,000 lines.
pub const DEFAULT_PROGRESS_EVERY_S: f64 = 10.0;

pub struct RunArgs {
    pub scenario: Option<PathBuf>,
    pub out: PathBuf,
    pub force: bool,
    pub verbosity: Verbosity,
    pub progress_every_s: f64,
    pub resume: Option<PathBuf>,
}

/// Raised by SIGINT or SIGTERM; the run loop polls it after every step.
static STOP: AtomicBool = AtomicBool::new(false);

/// Exit status of a run stopped by a signal (128 + SIGINT, the shell's convention).
const EXIT_INTERRUPTED: u8 = 130;

fn handle_signals() -> Result<()> {
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        // Registered first, so that it sees the flag the first signal raised.
        signal_hook::flag::register_conditional_shutdown(sig, i32::from(EXIT_INTERRUPTED), &STOP)
            .context("cannot install the signal handler")?;
        signal_hook::flag::register(sig, &STOP).context("cannot install the signal handler")?;
    }
    Ok(())
}

/// What a run shows while it goes: a progress bar on a terminal (a spinner during a
/// deposition), else a progress line every `every_s`; started anew for each run of a sweep.
struct Watch {
    bars: bool,
    every_s: f64,
    cells: f64,
    bar: Option<indicatif::ProgressBar>,
    spinner: Option<indicatif::ProgressBar>,
    first: Option<(Instant, u64)>,
    last: Instant,
    last_bar: Instant,
}

impl Watch {
    fn new(bars: bool, every_s: f64, cells: f64) -> Self {
        Self {
            bars,
            every_s: every_s.max(0.0),
            cells,
            bar: None,
            spinner: None,
            first: None,
            last: Instant::now(),
            last_bar: Instant::now(),
        }
    }

    /// For the next run of a sweep, of `cells` lattice cells.
    fn restart(&mut self, cells: f64) {
        log::finish_bar();
        *self = Self::new(self.bars, self.every_s, cells);
    }

    fn settling(&mut self, st: &Settling) {
        if !self.bars {
            return;
        }
        let b = self
            .spinner
            .get_or_insert_with(|| log::start_spinner("deposition"));
        b.set_message(format!(
            "{:.4} s settled, kinetic energy ratio {:.1e} (to {:.0e}), unbalanced force {:.1e} \
             (to {:.0e})",
            st.settled_s,
            st.kinetic_energy_ratio[0],
            st.kinetic_energy_ratio[1],
            st.unbalanced_force_ratio[0],
            st.unbalanced_force_ratio[1]
        ));
    }

    fn progress(&mut self, done: u64, total: u64) {
        let (t0, d0) = *self.first.get_or_insert_with(|| (Instant::now(), done));
        if self.bars && self.bar.is_none() {
            log::finish_bar();
            self.bar = Some(log::start_bar(total));
        }
        let rate = || done.saturating_sub(d0) as f64 / t0.elapsed().as_secs_f64().max(1e-9);
        if let Some(b) = &self.bar {
            b.set_position(done);
            // The rate twice a second: formatting it every step would cost more than tiny steps.
            if self.last_bar.elapsed().as_secs_f64() >= 0.5 {
                self.last_bar = Instant::now();
                let rate = rate();
                b.set_message(match self.cells > 0.0 {
                    true => format!("{rate:.0} steps/s, {:.1} MLUPS", rate * self.cells / 1e6),
                    false => format!("{rate:.1} records/s"),
                });
            }
        }
        if self.last.elapsed().as_secs_f64() < self.every_s || done == total || done == d0 {
            return;
        }
        self.last = Instant::now();
        let rate = rate();
        if self.cells > 0.0 {
            tracing::info!(
                target: PROGRESS,
                "step {done}/{total} ({:.0} %), {rate:.0} steps/s, {:.1} MLUPS, ETA {}",
                100.0 * done as f64 / total as f64,
                rate * self.cells / 1e6,
                duration_text(total.saturating_sub(done) as f64 / rate)
            );
        } else {
            // An element test (no lattice): records, and `total` only the most it may take.
            tracing::info!(
                target: PROGRESS,
                "record {done} of at most {total}, {rate:.1} records/s"
            );
        }
    }
}

fn cells(sc: &Scenario) -> f64 {
    sc.domain.cells.iter().product::<usize>() as f64
}

/// Creates (or, with `force` or `resume`, reuses) the output folder and opens its `run.log`.
fn open_output(out: &Path, force: bool, resume: bool) -> Result<()> {
    if out.exists() && !force && !resume {
        bail!(
            "output folder {} exists: choose another with --out, or pass --force to write into it",
            out.display()
        );
    }
    if out.exists() && !out.is_dir() {
        bail!("output path {} exists and is not a folder", out.display());
    }
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create output folder {}", out.display()))?;
    let log_path = out.join("run.log");
    if resume {
        log::append_file(&log_path)
    } else {
        log::open_file(&log_path)
    }
    .with_context(|| format!("cannot write {}", log_path.display()))
}

/// The folder relative file names of the scenario are read from: the scenario file's.
fn base_dir(scenario: Option<&PathBuf>) -> PathBuf {
    scenario
        .and_then(|p| p.parent().map(|d| d.to_path_buf()))
        .unwrap_or_default()
}

pub fn run(mut a: RunArgs, comm: &dyn Comm) -> Result<ExitCode> {
    if let Some(dir) = &a.resume {
        if !dir.is_dir() {
            bail!("cannot resume: {} is not a run folder", dir.display());
        }
        a.out = dir.clone();
        let saved_sweep = dir.join(SWEEP_FILE);
        let saved = if saved_sweep.is_file() {
            saved_sweep
        } else {
            dir.join("scenario.toml")
        };
        a.scenario.get_or_insert(saved);
    }
    if let Some(p) = &a.scenario {
        let text = std::fs::read_to_string(p)
            .with_context(|| format!("cannot read scenario {}", p.display()))?;
        if is_sweep(&text) {
            if comm.size() > 1 {
                bail!(
                    "{}: a sweep runs its runs one after another on one rank; start it without \
                     mpirun",
                    p.display()
                );
            }
            return run_sweep_file(a, &text);
        }
    }
    // The same checks as `quicksand check`, before touching the file system or allocating the
    // lattice. Only a cached benchmark is used for the estimate: no calibration delays a run.
    let report = match &a.scenario {
        Some(p) => check_file(p, ThroughputChoice::CachedOnly)?,
        None => check_text(
            DEFAULT_SCENARIO,
            "<embedded default>",
            ThroughputChoice::CachedOnly,
        ),
    };
    let origin = report.file.clone();
    if report.runnable() && report.element_test.is_some() {
        if comm.size() > 1 {
            bail!("{origin}: element tests run on one rank; start it without mpirun");
        }
        return run_element_test_scenario(&a, report);
    }
    let quantities = report.quantities.clone();
    let cost = report.cost.clone();
    let (sc, _derived, warnings) = report.into_runnable()?;
    if comm.size() > 1 {
        return run_on_ranks(&a, comm, &sc, &origin, &quantities, &warnings);
    }
    let out = &a.out;
    let resume = a.resume.is_some();
    if resume && out.join(SWEEP_FILE).is_file() {
        bail!(
            "cannot resume: {} holds a sweep; resume it without a scenario file, or with the \
             sweep file",
            out.display()
        );
    }
    open_output(out, a.force, resume)?;
    handle_signals()?;
    tracing::info!("quicksand {}: running {origin}", env!("CARGO_PKG_VERSION"));
    log_scenario(&sc, &quantities, &warnings);
    if let Some(w) = cost.as_ref().and_then(|c| c.wall_s) {
        tracing::info!(
            "expected wall time {} (from the cached benchmark)",
            duration_text(w)
        );
    }
    let watch = RefCell::new(Watch::new(
        log::bar_possible(a.verbosity),
        a.progress_every_s,
        cells(&sc),
    ));
    let settling = |st: &Settling| watch.borrow_mut().settling(st);
    let mut progress = |done: u64, total: u64| watch.borrow_mut().progress(done, total);
    let control = RunControl {
        resume,
        stop: Some(&STOP),
        settling: Some(&settling),
    };
    let base = base_dir(a.scenario.as_ref());
    let report = match finished(run_scenario(
        &sc,
        &origin,
        &base,
        out,
        &mut progress,
        control,
    ))? {
        Ok(r) => r,
        Err(code) => return Ok(code),
    };
    log_finished(&report);
    tracing::info!("results in {}", out.display());
    Ok(ExitCode::SUCCESS)
}

/// `quicksand run` on several ranks (`mpirun -np N`): a fluid scenario or a coupled one (the
/// soil job included), its lattice cut into slabs (`quicksand_run::fluid_ranks`,
/// `quicksand_run::coupled_ranks`); rank 0 writes the files, the log and the progress.
fn run_on_ranks(
    a: &RunArgs,
    comm: &dyn Comm,
    sc: &Scenario,
    origin: &str,
    quantities: &[Quantity],
    warnings: &[Finding],
) -> Result<ExitCode> {
    if sc.run.deposition_only() && sc.deposit.is_some() {
        bail!(
            "{origin}: run.stop_after = \"deposition\" is a grains-only run, which is not \
             decomposed: start it without mpirun (a soil job with its deposit does run on \
             several ranks)"
        );
    }
    let root = comm.rank() == 0;
    let resume = a.resume.is_some();
    let opened = if root {
        open_output(&a.out, a.force, resume)
    } else {
        Ok(())
    };
    if !comm.all_true(opened.is_ok())? {
        opened?;
        bail!("rank 0 could not open the output folder");
    }
    handle_signals()?;
    tracing::info!(
        "quicksand {}: running {origin} on {} ranks",
        env!("CARGO_PKG_VERSION"),
        comm.size()
    );
    log_scenario(sc, quantities, warnings);
    let watch = RefCell::new(Watch::new(
        log::bar_possible(a.verbosity) && root,
        a.progress_every_s,
        cells(sc),
    ));
    let mut progress = |done: u64, total: u64| watch.borrow_mut().progress(done, total);
    let control = RunControl {
        resume,
        stop: Some(&STOP),
        settling: None,
    };
    let report = if sc.grains.is_some() {
        let base = base_dir(a.scenario.as_ref());
        finished(
            run_coupled_on_ranks(comm, sc, origin, &base, &a.out, &mut progress, control)
                .map(|r| r.map(|r| Finished::Coupled(Box::new(r)))),
        )?
    } else {
        finished(
            run_fluid_on_ranks(comm, sc, origin, &a.out, &mut progress, control)
                .map(|r| r.map(Finished::Fluid)),
        )?
    };
    match report {
        Ok(Some(report)) => {
            log_finished(&report);
            tracing::info!("results in {}", a.out.display());
        }
        Ok(None) => {}
        Err(code) => return Ok(code),
    }
    Ok(ExitCode::SUCCESS)
}

fn log_scenario(sc: &Scenario, quantities: &[Quantity], warnings: &[Finding]) {
    tracing::info!(
        "lattice {} x {} x {} cells, D3Q15 {}",
        sc.domain.cells[0],
        sc.domain.cells[1],
        sc.domain.cells[2],
        sc.fluid.collision.name()
    );
    for [n, s, l] in quantity_rows(quantities) {
        tracing::info!("  {n:<38} {s:<24} {l}");
    }
    for w in warnings {
        tracing::warn!("{w}");
    }
}

/// The lines a finished run logs, by kind.
fn log_finished(report: &Finished) {
    match report {
        Finished::Deposition(r) => tracing::info!(
            "done: deposit of {} grains in deposit.csv (reuse it as grains.file)",
            r.grains
        ),
        Finished::Coupled(report) => {
            let s = &report.final_state;
            tracing::info!(
                "done: {} fluid steps, {} grains ({} DEM sub-steps per 2 fluid steps), {:.3e} s \
                 simulated, {:.1} s wall, {:.1} MLUPS while stepping",
                s.step,
                report.grains,
                report.dem_sub_steps,
                s.time_s,
                report.wall_s,
                report.mlups
            );
            tracing::info!(
                "superficial velocity {:.4e} {:.4e} {:.4e} m/s, mass change {:.1e}",
                s.superficial_velocity_m_s[0],
                s.superficial_velocity_m_s[1],
                s.superficial_velocity_m_s[2],
                s.relative_mass_change
            );
        }
        Finished::Fluid(report) => {
            let s = &report.final_state;
            tracing::info!(
                "done: {} steps, {:.3e} s simulated, {:.1} s wall, {:.1} MLUPS",
                s.step,
                s.time_s,
                report.wall_s,
                report.mlups
            );
            tracing::info!(
                "superficial velocity {:.4e} {:.4e} {:.4e} m/s, max Mach {:.4}, mass change \
                 {:.1e}",
                s.superficial_velocity_m_s[0],
                s.superficial_velocity_m_s[1],
                s.superficial_velocity_m_s[2],
                s.max_mach,
                s.relative_mass_change
            );
            if let Some(k) = report.darcy_permeability_m2 {
                tracing::info!("Darcy permeability {k:.4e} m^2");
            }
        }
        Finished::ElementTest(r) => log_element_test(r),
    }
}

/// The line a finished element test logs: its N_L by both criteria.
fn log_element_test(r: &ElementTestReport) {
    let s = &r.summary;
    let cycles = |n: Option<f64>| n.map_or("not reached".to_string(), |n| format!("{n:.2}"));
    tracing::info!(
        "done: CSR {}, sigma'_v0 {:.1} Pa, porosity {:.3}: N_L {} by r_u >= {}, {} by \
         double-amplitude strain >= {}; {} records in {:.1} s wall",
        s.csr,
        s.sigma_v0_pa,
        s.porosity,
        cycles(s.n_cycles_liquefaction_ru),
        s.pore_pressure_ratio_limit,
        cycles(s.n_cycles_liquefaction_strain),
        s.double_amplitude_strain_limit,
        r.records,
        r.wall_s
    );
}

/// `quicksand run` of a sweep: every run checked first (all refused at once when one is
/// invalid), then run one after another into their folders of the output folder.
fn run_sweep_file(a: RunArgs, text: &str) -> Result<ExitCode> {
    let path = a.scenario.clone().unwrap_or_default();
    let report = check_sweep_text(
        text,
        &path.display().to_string(),
        ThroughputChoice::CachedOnly,
    );
    let origin = report.file.clone();
    let keys = report.keys.clone();
    let mode = report.mode;
    let total_wall = report.total_wall_s;
    let warnings = report.warnings.clone();
    let runs = report.into_runnable()?;
    let out = &a.out;
    let resume = a.resume.is_some();
    if resume && !out.join(SWEEP_FILE).is_file() {
        bail!(
            "cannot resume: {} is not the folder of a sweep (it has no {SWEEP_FILE})",
            out.display()
        );
    }
    if resume {
        let combinations: Vec<_> = runs.iter().map(|(c, _)| c.clone()).collect();
        same_sweep(out, &combinations, &origin)?;
    }
    open_output(out, a.force, resume)?;
    handle_signals()?;
    tracing::info!(
        "quicksand {}: running the sweep {origin}: {} runs ({} over {})",
        env!("CARGO_PKG_VERSION"),
        runs.len(),
        mode.map_or("grid", |m| m.name()),
        keys.join(", ")
    );
    for w in &warnings {
        tracing::warn!("{w}");
    }
    if let Some(w) = total_wall {
        tracing::info!(
            "expected wall time of all runs {} (from the cached benchmark)",
            duration_text(w)
        );
    }
    let total = runs.len();
    let watch = RefCell::new(Watch::new(
        log::bar_possible(a.verbosity),
        a.progress_every_s,
        0.0,
    ));
    let settling = |st: &Settling| watch.borrow_mut().settling(st);
    let mut progress = |done: u64, total: u64| watch.borrow_mut().progress(done, total);
    let control = RunControl {
        resume,
        stop: Some(&STOP),
        settling: Some(&settling),
    };
    // An element test has no lattice: its progress is over records, not cells.
    let cells_of: Vec<f64> = runs
        .iter()
        .map(|(_, d)| d.scenario().map_or(0.0, cells))
        .collect();
    let mut events = |e: SweepEvent<'_>| match e {
        SweepEvent::Skipped { run } => {
            tracing::info!(
                "run {}/{total} {}: finished before, skipped",
                run.index + 1,
                run.folder
            )
        }
        SweepEvent::Starting { run, resumed } => {
            watch.borrow_mut().restart(cells_of[run.index]);
            let values: Vec<String> = run
                .values
                .iter()
                .map(|(k, v)| format!("{k} = {v}"))
                .collect();
            tracing::info!(
                "run {}/{total} {}: {} ({})",
                run.index + 1,
                run.folder,
                if resumed {
                    "resuming from its checkpoint"
                } else {
                    "starting"
                },
                values.join(", ")
            );
        }
        SweepEvent::Finished { run, report } => {
            log::finish_bar();
            tracing::info!("run {}/{total} {} finished:", run.index + 1, run.folder);
            log_finished(report);
        }
    };
    let base = base_dir(a.scenario.as_ref());
    let outcome = match finished(run_sweep(
        text,
        &origin,
        &runs,
        &keys,
        &base,
        out,
        &mut progress,
        control,
        &mut events,
    ))? {
        Ok(r) => r,
        Err(code) => return Ok(code),
    };
    for c in &outcome.summary.curves {
        match &c.fit {
            Some(f) => tracing::info!(
                "CSR = {:.4} N_L^{:.4} by {} ({} runs{})",
                f.a,
                -f.b,
                c.criterion,
                f.points,
                f.r_squared
                    .map(|r| format!(", R^2 {r:.3}"))
                    .unwrap_or_default()
            ),
            None => tracing::info!(
                "no CSR-N_L fit by {}: fewer than two distinct N_L",
                c.criterion
            ),
        }
    }
    tracing::info!(
        "done: {} runs ({} finished before); {} in {}",
        outcome.runs,
        outcome.skipped,
        outcome.files.join(", "),
        out.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// Runs the element test of a checked element-test scenario: the output folder and the log as
/// for every run, a progress bar over the records.
fn run_element_test_scenario(a: &RunArgs, report: CheckReport) -> Result<ExitCode> {
    let origin = report.file.clone();
    let Some(scenario) = report.element_test else {
        bail!("{origin}: not an element-test scenario");
    };
    let out = &a.out;
    if a.resume.is_some() {
        return Err(RunError::NotResumable {
            origin,
            what: "an element test",
        }
        .into());
    }
    if out.exists() && !a.force {
        bail!(
            "output folder {} exists: choose another with --out, or pass --force to write into it",
            out.display()
        );
    }
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create output folder {}", out.display()))?;
    let log_path = out.join("run.log");
    log::open_file(&log_path).with_context(|| format!("cannot write {}", log_path.display()))?;
    handle_signals()?;
    tracing::info!(
        "quicksand {}: running {origin} (element test, DEM only)",
        env!("CARGO_PKG_VERSION")
    );
    for w in &report.warnings {
        tracing::warn!("{w}");
    }
    let bars = log::bar_possible(a.verbosity);
    let mut bar = None::<indicatif::ProgressBar>;
    let mut last = Instant::now();
    let every = a.progress_every_s.max(0.0);
    let mut progress = |done: u64, total: u64| {
        if bars {
            bar.get_or_insert_with(|| log::start_bar(total))
                .set_position(done);
        } else if last.elapsed().as_secs_f64() >= every {
            last = Instant::now();
            tracing::info!(target: PROGRESS, "record {done} of at most {total}");
        }
    };
    let control = RunControl {
        resume: false,
        stop: Some(&STOP),
        settling: None,
    };
    let r = match finished(run_element_test(
        &scenario,
        &origin,
        out,
        &mut progress,
        control,
    )) {
        Ok(Ok(r)) => r,
        Ok(Err(code)) => return Ok(code),
        Err(e) => {
            if let Some(RunError::Stopped { .. }) = e.downcast_ref::<RunError>() {
                tracing::warn!("{e}");
                return Ok(ExitCode::from(EXIT_INTERRUPTED));
            }
            return Err(e);
        }
    };
    log_element_test(&r);
    tracing::info!("results in {}", out.display());
    Ok(ExitCode::SUCCESS)
}

/// The report of a finished run, or the exit status of one a signal interrupted (its message
/// logged); other errors pass.
fn finished<T>(result: Result<T, RunError>) -> Result<std::result::Result<T, ExitCode>> {
    log::finish_bar();
    match result {
        Err(e @ (RunError::Interrupted { .. } | RunError::SweepStopped { .. })) => {
            tracing::warn!("{e}");
            Ok(Err(ExitCode::from(EXIT_INTERRUPTED)))
        }
        r => Ok(Ok(r?)),
    }
}
