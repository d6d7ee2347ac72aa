//! `quicksand check`: validate a scenario and print what it derives and costs.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use quicksand_scenario::check::sweep::{check_sweep_text, SweepReport};
use quicksand_scenario::check::{check_file, check_text, CheckReport, Finding, Quantity};
use quicksand_scenario::cost::{bytes_text, duration_text, ThroughputChoice};
use quicksand_scenario::sweep::is_sweep;
use quicksand_scenario::DEFAULT_SCENARIO;

/// Exit status of a scenario with problems.
pub const EXIT_INVALID: u8 = 2;
/// Exit status of a runnable scenario with warnings under `--strict`.
pub const EXIT_WARNINGS: u8 = 1;

pub struct CheckArgs {
    pub scenario: Option<PathBuf>,
    pub strict: bool,
    pub json: Option<PathBuf>,
    pub no_calibrate: bool,
    pub ranks: Option<usize>,
    pub reference: bool,
}

pub fn check(a: CheckArgs) -> Result<ExitCode> {
    if a.reference {
        print!("{}", quicksand_scenario::schema::reference_markdown());
        return Ok(ExitCode::SUCCESS);
    }
    let choice = if a.no_calibrate {
        ThroughputChoice::CachedOnly
    } else {
        ThroughputChoice::CachedOrCalibrate
    };
    if let Some(p) = &a.scenario {
        let text = std::fs::read_to_string(p)
            .with_context(|| format!("cannot read scenario {}", p.display()))?;
        if is_sweep(&text) {
            return check_sweep(&a, &text, choice);
        }
    }
    let report = match &a.scenario {
        Some(p) => check_file(p, choice)?,
        None => check_text(DEFAULT_SCENARIO, "<embedded default>", choice),
    };
    if let Some(p) = &a.json {
        std::fs::write(p, serde_json::to_string_pretty(&report)?)
            .with_context(|| format!("cannot write {}", p.display()))?;
    }
    print_findings(&report);
    if report.runnable() {
        let mut out = std::io::stdout().lock();
        // A closed pipe (`quicksand check s.toml | head`) is not an error of the scenario.
        let _ = print_report(&mut out, &report);
        if let Some(n) = a.ranks {
            let _ = print_ranks(&mut out, &report, n);
        }
    }
    Ok(exit_code(&report, a.strict))
}

/// The run on `ranks` MPI ranks: the slabs `quicksand_parallel::SlabPartition` would cut (by
/// whole planes, every plane counted alike: the run weighs them by the kernel's work on the
/// lattice as built, `quicksand_parallel::fluid::plane_work`), each rank's memory and the halo
/// traffic per step pair.
fn print_ranks(out: &mut dyn Write, r: &CheckReport, ranks: usize) -> std::io::Result<()> {
    use quicksand_scenario::cost::{
        bytes_text, FLAG_BYTES_PER_CELL, POPULATION_BYTES_PER_CELL, VTK_TRANSIENT_BYTES_PER_CELL,
    };
    writeln!(out, "on {ranks} ranks (z-slabs, docs/parallel.md)")?;
    if r.element_test.is_some() {
        writeln!(
            out,
            "  runs on one rank only: element tests are not decomposed yet"
        )?;
        return Ok(());
    }
    let Some(sc) = r.scenario.as_ref() else {
        return Ok(());
    };
    if sc.run.deposition_only() && sc.deposit.is_some() {
        writeln!(
            out,
            "  runs on one rank only: a grains-only deposition is not decomposed"
        )?;
        return Ok(());
    }
    // Grains re-mapped every step pair need a third halo plane; they are replicated.
    let (halo, grains) = match sc.grains.is_some() {
        true => (quicksand_parallel::slabs::MOVING_BODY_HALO_PLANES, true),
        false => (quicksand_parallel::HALO_PLANES, false),
    };
    let [nx, ny, nz] = sc.domain.cells;
    let plane = (nx * ny) as u64;
    let periodic = matches!(
        sc.domain.z_min,
        quicksand_scenario::sections::fluid::FaceSpec::Periodic
    );
    let weight = vec![nx * ny; nz];
    let partition =
        match quicksand_parallel::SlabPartition::balanced_with_halo(&weight, ranks, periodic, halo)
        {
            Ok(p) => p,
            Err(e) => return writeln!(out, "  not possible: {e}"),
        };
    let per_cell = POPULATION_BYTES_PER_CELL + FLAG_BYTES_PER_CELL + 4;
    let whole = plane * nz as u64 * per_cell;
    for k in 0..ranks {
        let owned = partition.owned(k);
        let (below, above) = partition.neighbours(k);
        let shared = usize::from(below.is_some()) + usize::from(above.is_some());
        let halos = partition.halo() * shared;
        let stepped = (owned.len() + halos) as u64 * plane;
        // The seal planes outside the halos are held, not stepped.
        let held = stepped + (quicksand_parallel::slabs::SEAL_PLANES * shared) as u64 * plane;
        writeln!(
            out,
            "  rank {k:<3} z-planes {:>5}..{:<5} +{halos} halo planes  {} stepped cells, {} of slab",
            owned.start,
            owned.end,
            stepped,
            bytes_text(held * per_cell)
        )?;
    }
    let halo_bytes = halo as u64 * plane * POPULATION_BYTES_PER_CELL;
    writeln!(
        out,
        "  {:<38} {} each way per shared side",
        "halo traffic per step pair",
        bytes_text(halo_bytes)
    )?;
    writeln!(
        out,
        "  {:<38} {} (every rank builds the whole lattice before cutting its slab; rank 0 \
         keeps it for the outputs, +{} while writing VTK)",
        "memory per rank besides the slab",
        bytes_text(whole),
        bytes_text(plane * nz as u64 * VTK_TRANSIENT_BYTES_PER_CELL)
    )?;
    if grains {
        writeln!(
            out,
            "  {:<38} every rank holds and steps all of them",
            "grains (replicated)"
        )?;
        writeln!(
            out,
            "  the run cuts where the kernel's work balances: fluid cells and their links into \
             grains (three per fluid cell in a deposit at 6 cells per diameter) on the grains \
             as mapped; this estimate counts every plane alike"
        )?;
    }
    if sc.deposit.is_some() {
        writeln!(
            out,
            "  {:<38} prepared by rank 0 alone, read by the others from the output folder",
            "deposit"
        )?;
    }
    Ok(())
}

fn exit_code(r: &CheckReport, strict: bool) -> ExitCode {
    if !r.runnable() {
        ExitCode::from(EXIT_INVALID)
    } else if strict && !r.warnings.is_empty() {
        ExitCode::from(EXIT_WARNINGS)
    } else {
        ExitCode::SUCCESS
    }
}

/// `quicksand check` of a sweep: the section and every run's document, each run's cost and
/// the total.
fn check_sweep(a: &CheckArgs, text: &str, choice: ThroughputChoice) -> Result<ExitCode> {
    let path = a.scenario.clone().unwrap_or_default();
    let report = check_sweep_text(text, &path.display().to_string(), choice);
    if let Some(p) = &a.json {
        std::fs::write(p, serde_json::to_string_pretty(&report)?)
            .with_context(|| format!("cannot write {}", p.display()))?;
    }
    let runnable = report.runnable();
    print_verdict(&report.file, &report.problems, &report.warnings, runnable);
    if runnable {
        let mut out = std::io::stdout().lock();
        let _ = print_sweep(&mut out, &report);
    }
    Ok(if !runnable {
        ExitCode::from(EXIT_INVALID)
    } else if a.strict && !report.warnings.is_empty() {
        ExitCode::from(EXIT_WARNINGS)
    } else {
        ExitCode::SUCCESS
    })
}

fn print_sweep(out: &mut dyn Write, r: &SweepReport) -> std::io::Result<()> {
    writeln!(
        out,
        "sweep of {} runs ({} over {})",
        r.runs.len(),
        r.mode.map_or("grid", |m| m.name()),
        r.keys.join(", ")
    )?;
    let wall = |w: Option<f64>| w.map_or_else(|| "unknown".to_string(), duration_text);
    let width = r
        .runs
        .iter()
        .map(|x| x.combination.folder.len())
        .max()
        .unwrap_or(0)
        .max(6);
    writeln!(
        out,
        "  {:<width$} {:>12} {:>12} {:>15} {:>12}",
        "run", "fluid steps", "cell updates", "DEM grain-steps", "wall time"
    )?;
    for run in &r.runs {
        let Some(c) = &run.report.cost else {
            continue;
        };
        writeln!(
            out,
            "  {:<width$} {:>12} {:>12.3e} {:>15.3e} {:>12}",
            run.combination.folder,
            c.steps,
            c.cell_updates,
            c.grain_steps,
            wall(c.wall_s)
        )?;
    }
    writeln!(
        out,
        "  {:<width$} {:>12} {:>12.3e} {:>15.3e} {:>12}",
        "total",
        "",
        r.total_cell_updates,
        r.total_grain_steps,
        wall(r.total_wall_s)
    )?;
    if r.element_test_runs > 0 {
        writeln!(
            out,
            "  note: {} of the runs {} element test{} (DEM only): {} wall time{} {} upper \
             bound{}, at max_cycles; a test stops at liquefaction, often well before",
            r.element_test_runs,
            if r.element_test_runs == 1 {
                "is an"
            } else {
                "are"
            },
            if r.element_test_runs == 1 { "" } else { "s" },
            if r.element_test_runs == 1 {
                "its"
            } else {
                "their"
            },
            if r.element_test_runs == 1 { "" } else { "s" },
            if r.element_test_runs == 1 {
                "is an"
            } else {
                "are"
            },
            if r.element_test_runs == 1 { "" } else { "s" },
        )?;
    }
    if r.total_wall_s.is_none() && r.element_test_runs == r.runs.len() {
        writeln!(
            out,
            "  note: no wall-time estimate without the DEM calibration (check without \
             --no-calibrate)"
        )?;
    } else if r.total_wall_s.is_none() {
        writeln!(
            out,
            "  note: no wall-time estimate without a lattice throughput (run `quicksand bench \
             lbm --save`, or check without --no-calibrate)"
        )?;
    }
    if let Some(c) = r.runs.first().and_then(|x| x.report.cost.as_ref()) {
        if let Some(t) = c
            .element_test
            .as_ref()
            .and_then(|e| e.dem_throughput.as_ref())
        {
            writeln!(
                out,
                "  DEM rate {:.3e} s per grain-step on {} thread{}, {}",
                t.seconds_per_grain_step,
                t.threads,
                if t.threads == 1 { "" } else { "s" },
                t.source
            )?;
        }
        if let Some(t) = &c.throughput {
            writeln!(
                out,
                "  throughput {:.1} MLUPS on {} thread{}, {}",
                t.mlups,
                t.threads,
                if t.threads == 1 { "" } else { "s" },
                t.source
            )?;
        }
        for n in &c.notes {
            writeln!(out, "  note: {n}")?;
        }
    }
    Ok(())
}

/// Problems and warnings on stderr, one per line, then a one-line verdict.
pub fn print_findings(r: &CheckReport) {
    print_verdict(&r.file, &r.problems, &r.warnings, r.runnable());
}

fn print_verdict(file: &str, problems: &[Finding], warnings: &[Finding], runnable: bool) {
    for p in problems {
        tracing::error!("{p}");
    }
    for w in warnings {
        tracing::warn!("{w}");
    }
    let n = problems.len();
    let verdict = if n > 0 || !runnable {
        format!(
            "{file}: not runnable, {n} problem{}",
            if n == 1 { "" } else { "s" }
        )
    } else {
        format!(
            "{file}: runnable, {} warning{}",
            warnings.len(),
            if warnings.len() == 1 { "" } else { "s" }
        )
    };
    if n > 0 || !runnable {
        tracing::error!("{verdict}");
    } else {
        tracing::info!("{verdict}");
    }
}

/// Five significant digits: plain between 1e-3 and 1e6, else scientific.
pub fn number(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let a = x.abs();
    if (1e-3..1e6).contains(&a) {
        let decimals = (4 - a.log10().floor() as i32).max(0) as usize;
        let t = format!("{x:.decimals$}");
        if t.contains('.') {
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            t
        }
    } else {
        format!("{x:.4e}")
    }
}

fn value(v: Option<f64>, unit: &str) -> String {
    match v {
        Some(x) if unit.is_empty() || unit == "-" => number(x),
        Some(x) => format!("{} {unit}", number(x)),
        None => String::new(),
    }
}

/// Rows of the derived-quantity table: name, physical value, lattice value.
pub fn quantity_rows(qs: &[Quantity]) -> Vec<[String; 3]> {
    qs.iter()
        .map(|q| {
            let lattice = match (q.lattice, q.lattice_unit) {
                (Some(x), "cells") => format!("{x:.0} cells"),
                (l, u) => value(l, u),
            };
            [q.name.clone(), value(q.si, q.si_unit), lattice]
        })
        .collect()
}

fn print_report(out: &mut dyn Write, r: &CheckReport) -> std::io::Result<()> {
    writeln!(out, "{:<40} {:<24} lattice", "derived quantity", "physical")?;
    for [n, s, l] in quantity_rows(&r.quantities) {
        writeln!(out, "  {n:<38} {s:<24} {l}")?;
    }
    if let Some(c) = &r.cost {
        writeln!(out, "cost")?;
        if let Some(e) = &c.element_test {
            print_element_test_cost(out, e)?;
        } else {
            writeln!(out, "  {:<38} {}", "fluid steps", c.steps)?;
            writeln!(out, "  {:<38} {:.3e}", "cell updates", c.cell_updates)?;
        }
        if c.grain_steps > 0.0 {
            let label = if c.element_test.is_some() {
                "DEM grain-steps, at most"
            } else {
                "DEM grain-steps"
            };
            writeln!(out, "  {:<38} {:.3e}", label, c.grain_steps)?;
        }
        if let Some(m) = c.memory_bytes {
            writeln!(out, "  {:<38} {}", "peak memory (estimate)", bytes_text(m))?;
        }
        if let (Some(b), Some(_)) = (c.output_bytes, &c.element_test) {
            writeln!(
                out,
                "  {:<38} {}",
                "output on disk (estimate)",
                bytes_text(b)
            )?;
        } else if let Some(b) = c.output_bytes {
            writeln!(
                out,
                "  {:<38} {} ({} VTK file{})",
                "output on disk (estimate)",
                bytes_text(b),
                c.vtk_files,
                if c.vtk_files == 1 { "" } else { "s" }
            )?;
        }
        let dem = c
            .element_test
            .as_ref()
            .and_then(|e| e.dem_throughput.as_ref());
        match (&c.throughput, c.wall_s, dem) {
            (None, Some(w), Some(t)) => {
                writeln!(
                    out,
                    "  {:<38} {:.3e} s per grain-step on {} thread{}, {}",
                    "DEM rate",
                    t.seconds_per_grain_step,
                    t.threads,
                    if t.threads == 1 { "" } else { "s" },
                    t.source
                )?;
                writeln!(
                    out,
                    "  {:<38} {}",
                    "expected wall time, at most",
                    duration_text(w)
                )?;
            }
            (None, None, _) if c.element_test.is_some() => writeln!(
                out,
                "  {:<38} unknown: the DEM is calibrated only without --no-calibrate",
                "expected wall time"
            )?,
            (Some(t), Some(w), _) => {
                writeln!(
                    out,
                    "  {:<38} {:.1} MLUPS on {} thread{}, {}",
                    "throughput",
                    t.mlups,
                    t.threads,
                    if t.threads == 1 { "" } else { "s" },
                    t.source
                )?;
                writeln!(out, "  {:<38} {}", "expected wall time", duration_text(w))?;
                if let Some(p) = c
                    .wall_parts
                    .filter(|p| p.fluid_s < w && c.element_test.is_none())
                {
                    let parts = [
                        ("fluid", p.fluid_s),
                        ("grain surfaces", p.grain_surfaces_s),
                        ("DEM", p.dem_s),
                        ("deposition", p.deposition_s),
                    ];
                    let text: Vec<String> = parts
                        .iter()
                        .filter(|(_, t)| *t > 0.0)
                        .map(|(n, t)| format!("{n} {}", duration_text(*t)))
                        .collect();
                    writeln!(out, "  {:<38} {}", "  of which", text.join(", "))?;
                }
            }
            _ => writeln!(
                out,
                "  {:<38} unknown: no cached benchmark (run `quicksand bench lbm --save`)",
                "expected wall time"
            )?,
        }
        for n in &c.notes {
            writeln!(out, "  note: {n}")?;
        }
    }
    Ok(())
}

/// The element test's parts of the cost: the grains, the DEM step, and the grain-steps and
/// wall time of the preparation, the consolidation with the probe, and a cycle.
fn print_element_test_cost(
    out: &mut dyn Write,
    e: &quicksand_scenario::cost::ElementTestCost,
) -> std::io::Result<()> {
    let wall = |w: Option<f64>| w.map_or_else(String::new, |w| format!(", {}", duration_text(w)));
    writeln!(
        out,
        "  {:<38} {:.3e} ({:.0} grains){}",
        "DEM grain-steps, preparation",
        e.preparation_grain_steps,
        e.grains,
        wall(e.preparation_s)
    )?;
    writeln!(
        out,
        "  {:<38} {:.3e}{}",
        "  consolidation and probe",
        e.consolidation_grain_steps,
        wall(e.consolidation_s)
    )?;
    writeln!(
        out,
        "  {:<38} {:.3e}{}, at most {} cycles",
        "  each loading cycle",
        e.grain_steps_per_cycle,
        wall(e.per_cycle_s),
        e.max_cycles
    )
}
