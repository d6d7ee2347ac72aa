//! `quicksand check` of a sweep: the `[sweep]` section itself ([`Sweep::parse`]), then every
//! combination's document checked as a scenario of its own ([`check_text`]: an ordinary
//! scenario, or an element test when the file has `[element_test]`), its findings located in
//! the sweep file (a swept key's at its line in `[sweep.values]`, the others at their own line)
//! and merged across runs, so that a problem of every run is reported once and one of some runs
//! names them; and the cost of each run and of the whole sweep. An element test's cost is an
//! upper bound (its `max_cycles` sheared; `crate::cost::estimate_element_test_cost`): their
//! runs are counted in [`SweepReport::element_test_runs`] so that the total can say so.

use std::path::Path;

use serde::Serialize;
use toml_edit::ImDocument;

use super::locate::locate;
use super::{check_text, CheckReport, Finding};
use crate::cost::ThroughputChoice;
use crate::sections::element_test::ElementTestScenario;
use crate::sweep::{Combination, Sweep, SweepMode};
use crate::{Scenario, ScenarioError};

/// The checked document of one run of a sweep, by kind.
#[derive(Debug, Clone)]
pub enum RunDocument {
    /// An ordinary scenario (fluid, coupled, deposition or the soil column).
    Scenario(Box<Scenario>),
    /// An element test (`[element_test]`).
    ElementTest(Box<ElementTestScenario>),
}

impl RunDocument {
    /// The ordinary scenario, when the run is one.
    pub fn scenario(&self) -> Option<&Scenario> {
        match self {
            RunDocument::Scenario(s) => Some(s),
            RunDocument::ElementTest(_) => None,
        }
    }

    /// The element test, when the run is one.
    pub fn element_test(&self) -> Option<&ElementTestScenario> {
        match self {
            RunDocument::Scenario(_) => None,
            RunDocument::ElementTest(t) => Some(t),
        }
    }
}

/// Most run folders named in one merged finding before "and N more".
const NAMED_RUNS: usize = 3;

/// One run of a checked sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepRun {
    /// Its index, folder and values.
    #[serde(flatten)]
    pub combination: Combination,
    /// Its check, as of a scenario of its own (findings as the run's document gives them).
    pub report: CheckReport,
}

/// Everything `quicksand check` finds out about a sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepReport {
    /// The sweep file.
    pub file: String,
    /// How the lists combine (absent when the section could not be read).
    pub mode: Option<SweepMode>,
    /// The swept key paths, in order.
    pub keys: Vec<String>,
    /// Problems of the section and of the runs, located in the sweep file; a problem of some
    /// runs only starts with the runs' folders.
    pub problems: Vec<Finding>,
    /// Warnings, located and merged the same way.
    pub warnings: Vec<Finding>,
    /// Every run with its own check.
    pub runs: Vec<SweepRun>,
    /// Expected wall time of all runs together (s), when every run has an estimate.
    pub total_wall_s: Option<f64>,
    /// Lattice-cell updates of all runs together.
    pub total_cell_updates: f64,
    /// DEM grain-steps of all runs together.
    pub total_grain_steps: f64,
    /// Runs that are element tests, whose costs in the totals are upper bounds (each at its
    /// `max_cycles`).
    pub element_test_runs: usize,
}

impl SweepReport {
    /// `true` when every run can run.
    pub fn runnable(&self) -> bool {
        self.problems.is_empty() && self.runs.iter().all(|r| r.report.runnable())
    }

    /// Every run with its checked document, or an [`ScenarioError::Invalid`] listing every
    /// problem.
    pub fn into_runnable(self) -> Result<Vec<(Combination, RunDocument)>, ScenarioError> {
        if !self.runnable() {
            return Err(ScenarioError::Invalid {
                path: self.file,
                problems: self.problems,
            });
        }
        Ok(self
            .runs
            .into_iter()
            .filter_map(|r| {
                let doc = match (r.report.scenario, r.report.element_test) {
                    (Some(s), _) => RunDocument::Scenario(Box::new(s)),
                    (None, Some(t)) => RunDocument::ElementTest(Box::new(t)),
                    (None, None) => return None,
                };
                Some((r.combination, doc))
            })
            .collect())
    }
}

/// Reads `path` and checks it as a sweep. Only an unreadable file is an `Err`.
pub fn check_sweep_file(
    path: &Path,
    throughput: ThroughputChoice,
) -> Result<SweepReport, ScenarioError> {
    let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::File {
        action: "cannot read scenario",
        path: path.to_path_buf(),
        source,
    })?;
    Ok(check_sweep_text(
        &text,
        &path.display().to_string(),
        throughput,
    ))
}

/// Checks sweep text (a scenario with a `[sweep]` section); `origin` names the file in
/// messages and is the folder relative file names are read from, as for one scenario. A text
/// without `[sweep]` is reported as a problem.
pub fn check_sweep_text(text: &str, origin: &str, throughput: ThroughputChoice) -> SweepReport {
    let mut report = SweepReport {
        file: origin.to_string(),
        mode: None,
        keys: Vec::new(),
        problems: Vec::new(),
        warnings: Vec::new(),
        runs: Vec::new(),
        total_wall_s: None,
        total_cell_updates: 0.0,
        total_grain_steps: 0.0,
        element_test_runs: 0,
    };
    let combinations = match Sweep::parse(text, origin) {
        Ok(Some(sweep)) => {
            report.mode = Some(sweep.mode);
            report.keys = sweep.keys.iter().map(|k| k.path.clone()).collect();
            let lines: Vec<(String, Option<usize>, Option<usize>)> = sweep
                .keys
                .iter()
                .map(|k| (k.path.clone(), k.line, k.column))
                .collect();
            match sweep.combinations(origin) {
                Ok(c) => Some((c, lines)),
                Err(p) => {
                    report.problems = p;
                    None
                }
            }
        }
        Ok(None) => {
            report.problems.push(Finding {
                file: origin.to_string(),
                line: None,
                column: None,
                key: crate::sweep::SWEEP_SECTION.into(),
                value: None,
                message: "not a sweep: the file has no [sweep] section (check it as a scenario)"
                    .into(),
            });
            None
        }
        Err(p) => {
            report.problems = p;
            None
        }
    };
    let Some((combinations, lines)) = combinations else {
        return report;
    };
    let Ok(doc) = ImDocument::parse(text) else {
        return report;
    };
    let relocate = |f: &Finding| -> Finding {
        let swept = lines.iter().find(|(p, _, _)| {
            f.key == *p
                || f.key.starts_with(&format!("{p}."))
                || f.key.starts_with(&format!("{p}["))
        });
        let (line, column) = match swept {
            Some((_, l, c)) => (*l, *c),
            None if f.key.is_empty() => (None, None),
            None => locate(&doc, text, &f.key),
        };
        Finding {
            line,
            column,
            ..f.clone()
        }
    };
    let mut problems: Vec<(Finding, Vec<usize>)> = Vec::new();
    let mut warnings: Vec<(Finding, Vec<usize>)> = Vec::new();
    let mut wall = Some(0.0);
    for c in combinations {
        let r = check_text(&c.text, origin, throughput);
        if r.element_test.is_some() {
            report.element_test_runs += 1;
        }
        for f in &r.problems {
            merge(&mut problems, relocate(f), c.index);
        }
        for f in &r.warnings {
            merge(&mut warnings, relocate(f), c.index);
        }
        match &r.cost {
            Some(cost) => {
                report.total_cell_updates += cost.cell_updates;
                report.total_grain_steps += cost.grain_steps;
                wall = wall.zip(cost.wall_s).map(|(a, b)| a + b);
            }
            None => wall = None,
        }
        report.runs.push(SweepRun {
            combination: c,
            report: r,
        });
    }
    report.total_wall_s = wall;
    let folders: Vec<&str> = report
        .runs
        .iter()
        .map(|r| r.combination.folder.as_str())
        .collect();
    report.problems.extend(named(problems, &folders));
    report.warnings.extend(named(warnings, &folders));
    report
}

/// Adds `f` of run `run` to `list`, or the run to the same finding already there.
fn merge(list: &mut Vec<(Finding, Vec<usize>)>, f: Finding, run: usize) {
    match list.iter_mut().find(|(g, _)| *g == f) {
        Some((_, runs)) => runs.push(run),
        None => list.push((f, vec![run])),
    }
}

/// The merged findings, each of fewer than all runs prefixed with the runs' folders.
fn named(list: Vec<(Finding, Vec<usize>)>, folders: &[&str]) -> Vec<Finding> {
    list.into_iter()
        .map(|(f, runs)| {
            if runs.len() == folders.len() {
                return f;
            }
            let mut names: Vec<&str> = runs
                .iter()
                .take(NAMED_RUNS)
                .filter_map(|&i| folders.get(i).copied())
                .collect();
            let more = runs.len().saturating_sub(NAMED_RUNS);
            let more = if more > 0 {
                format!(" and {more} more")
            } else {
                String::new()
            };
            names.dedup();
            Finding {
                message: format!("in {}{more}: {}", names.join(", "), f.message),
                ..f
            }
        })
        .collect()
}
