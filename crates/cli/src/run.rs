//! `quicksand run`: check, then run, with a progress bar on a terminal and periodic log lines
//! otherwise; the log is also written to `run.log` in the output folder. SIGINT and SIGTERM
//! stop the run after the current step with a checkpoint (a second signal exits at once);
//! `--resume DIR` continues it.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use quicksand_run::coupled::run_coupled_with;
use quicksand_run::deposition::run_deposition;
use quicksand_run::element_test::run_element_test;
use quicksand_run::fluid::run_fluid_with;
use quicksand_run::RunError;
use quicksand_run::{RunControl, Settling};
use quicksand_scenario::check::{check_file, check_text, CheckReport};
use quicksand_scenario::cost::{duration_text, ThroughputChoice};
use quicksand_scenario::DEFAULT_SCENARIO;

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

pub fn run(mut a: RunArgs) -> Result<ExitCode> {
    if let Some(dir) = &a.resume {
        if !dir.is_dir() {
            bail!("cannot resume: {} is not a run folder", dir.display());
        }
        a.out = dir.clone();
        a.scenario.get_or_insert_with(|| dir.join("scenario.toml"));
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
        return run_element_test_scenario(&a, report);
    }
    let quantities = report.quantities.clone();
    let cost = report.cost.clone();
    let (sc, _derived, warnings) = report.into_runnable()?;
    let out = &a.out;
    let resume = a.resume.is_some();
    if out.exists() && !a.force && !resume {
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
    .with_context(|| format!("cannot write {}", log_path.display()))?;
    handle_signals()?;
    tracing::info!("quicksand {}: running {origin}", env!("CARGO_PKG_VERSION"));
    tracing::info!(
        "lattice {} x {} x {} cells, D3Q15 {}",
        sc.domain.cells[0],
        sc.domain.cells[1],
        sc.domain.cells[2],
        sc.fluid.collision.name()
    );
    for [n, s, l] in quantity_rows(&quantities) {
        tracing::info!("  {n:<38} {s:<24} {l}");
    }
    for w in &warnings {
        tracing::warn!("{w}");
    }
    if let Some(w) = cost.as_ref().and_then(|c| c.wall_s) {
        tracing::info!(
            "expected wall time {} (from the cached benchmark)",
            duration_text(w)
        );
    }
    let bars = log::bar_possible(a.verbosity);
    // A deposition shows a spinner (its length is not known ahead); the step bar starts with
    // the first fluid step, and rates count from there (a resumed run starts part-way).
    let spinner = std::cell::RefCell::new(None::<indicatif::ProgressBar>);
    let settling = |st: &Settling| {
        if !bars {
            return;
        }
        let mut sp = spinner.borrow_mut();
        let b = sp.get_or_insert_with(|| log::start_spinner("deposition"));
        b.set_message(format!(
            "{:.4} s settled, kinetic energy ratio {:.1e} (to {:.0e}), unbalanced force {:.1e} \
             (to {:.0e})",
            st.settled_s,
            st.kinetic_energy_ratio[0],
            st.kinetic_energy_ratio[1],
            st.unbalanced_force_ratio[0],
            st.unbalanced_force_ratio[1]
        ));
    };
    let mut bar = None::<indicatif::ProgressBar>;
    let mut first = None::<(Instant, u64)>;
    let mut last = Instant::now();
    let mut last_bar = Instant::now();
    let cells = sc.domain.cells.iter().product::<usize>() as f64;
    let every = a.progress_every_s.max(0.0);
    let mut progress = |done: u64, total: u64| {
        let (t0, d0) = *first.get_or_insert_with(|| (Instant::now(), done));
        if bars && bar.is_none() {
            log::finish_bar();
            bar = Some(log::start_bar(total));
        }
        let rate = || (done - d0) as f64 / t0.elapsed().as_secs_f64().max(1e-9);
        if let Some(b) = &bar {
            b.set_position(done);
            // The rate twice a second: formatting it every step would cost more than tiny steps.
            if last_bar.elapsed().as_secs_f64() >= 0.5 {
                last_bar = Instant::now();
                let rate = rate();
                b.set_message(format!(
                    "{rate:.0} steps/s, {:.1} MLUPS",
                    rate * cells / 1e6
                ));
            }
        }
        if last.elapsed().as_secs_f64() < every || done == total || done == d0 {
            return;
        }
        last = Instant::now();
        let rate = rate();
        tracing::info!(
            target: PROGRESS,
            "step {done}/{total} ({:.0} %), {rate:.0} steps/s, {:.1} MLUPS, ETA {}",
            100.0 * done as f64 / total as f64,
            rate * cells / 1e6,
            duration_text((total - done) as f64 / rate)
        );
    };
    let control = RunControl {
        resume,
        stop: Some(&STOP),
        settling: Some(&settling),
    };
    if sc.run.deposition_only() && sc.deposit.is_some() {
        let report = match finished(run_deposition(&sc, &origin, out, control))? {
            Ok(r) => r,
            Err(code) => return Ok(code),
        };
        tracing::info!(
            "done: deposit of {} grains in deposit.csv (reuse it as grains.file); results in {}",
            report.grains,
            out.display()
        );
        return Ok(ExitCode::SUCCESS);
    }
    if sc.grains.is_some() {
        let base = a
            .scenario
            .as_ref()
            .and_then(|p| p.parent().map(|d| d.to_path_buf()))
            .unwrap_or_default();
        let report = match finished(run_coupled_with(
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
        tracing::info!("results in {}", out.display());
        return Ok(ExitCode::SUCCESS);
    }
    let report = match finished(run_fluid_with(&sc, &origin, out, &mut progress, control))? {
        Ok(r) => r,
        Err(code) => return Ok(code),
    };
    let s = &report.final_state;
    tracing::info!(
        "done: {} steps, {:.3e} s simulated, {:.1} s wall, {:.1} MLUPS",
        s.step,
        s.time_s,
        report.wall_s,
        report.mlups
    );
    tracing::info!(
        "superficial velocity {:.4e} {:.4e} {:.4e} m/s, max Mach {:.4}, mass change {:.1e}",
        s.superficial_velocity_m_s[0],
        s.superficial_velocity_m_s[1],
        s.superficial_velocity_m_s[2],
        s.max_mach,
        s.relative_mass_change
    );
    if let Some(k) = report.darcy_permeability_m2 {
        tracing::info!("Darcy permeability {k:.4e} m^2");
    }
    tracing::info!("results in {}", out.display());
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
    tracing::info!("results in {}", out.display());
    Ok(ExitCode::SUCCESS)
}

/// The report of a finished run, or the exit status of one a signal interrupted (its message
/// logged); other errors pass.
fn finished<T>(result: Result<T, RunError>) -> Result<std::result::Result<T, ExitCode>> {
    log::finish_bar();
    match result {
        Err(e @ RunError::Interrupted { .. }) => {
            tracing::warn!("{e}");
            Ok(Err(ExitCode::from(EXIT_INTERRUPTED)))
        }
        r => Ok(Ok(r?)),
    }
}
