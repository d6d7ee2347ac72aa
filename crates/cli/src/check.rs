//! `quicksand check`: validate a scenario and print what it derives and costs.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use quicksand_scenario::check::{check_file, check_text, CheckReport, Quantity};
use quicksand_scenario::cost::{bytes_text, duration_text, ThroughputChoice};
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
    }
    Ok(exit_code(&report, a.strict))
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

/// Problems and warnings on stderr, one per line, then a one-line verdict.
pub fn print_findings(r: &CheckReport) {
    for p in &r.problems {
        tracing::error!("{p}");
    }
    for w in &r.warnings {
        tracing::warn!("{w}");
    }
    let n = r.problems.len();
    let verdict = if n > 0 {
        format!(
            "{}: not runnable, {n} problem{}",
            r.file,
            if n == 1 { "" } else { "s" }
        )
    } else {
        format!(
            "{}: runnable, {} warning{}",
            r.file,
            r.warnings.len(),
            if r.warnings.len() == 1 { "" } else { "s" }
        )
    };
    if n > 0 {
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
        writeln!(out, "  {:<38} {}", "fluid steps", c.steps)?;
        writeln!(out, "  {:<38} {:.3e}", "cell updates", c.cell_updates)?;
        if c.grain_steps > 0.0 {
            writeln!(out, "  {:<38} {:.3e}", "DEM grain-steps", c.grain_steps)?;
        }
        if let Some(m) = c.memory_bytes {
            writeln!(out, "  {:<38} {}", "peak memory (estimate)", bytes_text(m))?;
        }
        if let Some(b) = c.output_bytes {
            writeln!(
                out,
                "  {:<38} {} ({} VTK file{})",
                "output on disk (estimate)",
                bytes_text(b),
                c.vtk_files,
                if c.vtk_files == 1 { "" } else { "s" }
            )?;
        }
        match (&c.throughput, c.wall_s) {
            (Some(t), Some(w)) => {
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
                if let Some(p) = c.wall_parts.filter(|p| p.fluid_s < w) {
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
