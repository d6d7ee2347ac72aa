//! `quicksand check`: validate a whole scenario without running it.
//!
//! [`check_text`] reports every problem at once, each with the file, line, key, value and what
//! is allowed; then, for a valid scenario, the derived quantities in physical and lattice units,
//! the warnings and a cost estimate. It allocates no lattice: `quicksand run` calls it first and
//! refuses an invalid scenario before touching memory or the file system.
//!
//! The order is: parse the TOML (syntax errors carry their line), walk the document against
//! [`crate::schema`] (unknown keys with the nearest valid key, wrong types, missing keys, values
//! out of range, the exactly-one-of groups), then, when that is clean, read it into
//! [`Scenario`] and check the rules that span keys (periodic pairs, wall motion, obstacles, the
//! derived tau and Mach number, the lattice size against memory).

use std::path::Path;

use quicksand_units::DerivedFluid;
use serde::Serialize;
use toml_edit::ImDocument;

pub use crate::cost::{bench_cache_path, Quantity};
use crate::cost::{estimate_cost, Cost, ThroughputChoice};
use crate::schema::scenario_schema;
use crate::sections::element_test::ElementTestScenario;
use crate::Scenario;
use crate::ScenarioError;

mod element_test;
mod keys;
pub(crate) mod locate;
mod rules;
pub mod sweep;

pub use element_test::MIN_CELL_DIAMETERS;

pub use keys::nearest;
pub use rules::MAX_START_OVERLAP;

use keys::Walker;
use locate::{line_col, locate};
use rules::Rules;

/// One problem or warning, located in the scenario file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Finding {
    /// The scenario file (or `<embedded default>`).
    pub file: String,
    /// 1-based line, where the TOML parser gives a position.
    pub line: Option<usize>,
    /// 1-based column (characters), with `line`.
    pub column: Option<usize>,
    /// The key, as a dotted path (`fluid.tau`, `obstacle[0].radius_m`); empty for the file.
    pub key: String,
    /// The value as written, where there is one.
    pub value: Option<String>,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl std::fmt::Display for Finding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
            if let Some(c) = self.column {
                write!(f, ":{c}")?;
            }
        }
        if !self.key.is_empty() {
            write!(f, ": {}", self.key)?;
        }
        if let Some(v) = &self.value {
            write!(f, " = {v}")?;
        }
        write!(f, ": {}", self.message)
    }
}

/// Everything `quicksand check` finds out about a scenario.
#[derive(Debug, Clone, Serialize)]
pub struct CheckReport {
    /// The scenario file.
    pub file: String,
    /// Problems that make the scenario invalid (empty when runnable).
    pub problems: Vec<Finding>,
    /// Doubtful but runnable choices.
    pub warnings: Vec<Finding>,
    /// Derived quantities (empty when the scenario is invalid).
    pub quantities: Vec<Quantity>,
    /// Cost estimate (absent when the scenario is invalid).
    pub cost: Option<Cost>,
    /// The scenario as read, when it is valid.
    #[serde(skip)]
    pub scenario: Option<Scenario>,
    /// Derived fluid quantities, when the scenario is valid.
    #[serde(skip)]
    pub derived: Option<DerivedFluid>,
    /// The element-test scenario as read, when the document is a valid one (then `scenario`
    /// and `derived` are absent).
    #[serde(skip)]
    pub element_test: Option<ElementTestScenario>,
}

impl CheckReport {
    /// `true` when the scenario can run.
    pub fn runnable(&self) -> bool {
        self.problems.is_empty() && (self.scenario.is_some() || self.element_test.is_some())
    }

    /// The scenario and its derived quantities, or an [`ScenarioError::Invalid`] listing every
    /// problem.
    pub fn into_runnable(self) -> Result<(Scenario, DerivedFluid, Vec<Finding>), ScenarioError> {
        match (self.problems.is_empty(), self.scenario, self.derived) {
            (true, Some(s), Some(d)) => Ok((s, d, self.warnings)),
            _ => Err(ScenarioError::Invalid {
                path: self.file,
                problems: self.problems,
            }),
        }
    }
}

/// Reads `path` and checks it. Only an unreadable file is an `Err`; everything wrong inside the
/// file is in the report.
pub fn check_file(path: &Path, throughput: ThroughputChoice) -> Result<CheckReport, ScenarioError> {
    let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::File {
        action: "cannot read scenario",
        path: path.to_path_buf(),
        source,
    })?;
    Ok(check_text(&text, &path.display().to_string(), throughput))
}

/// Checks scenario text; `origin` names the file in messages.
pub fn check_text(text: &str, origin: &str, throughput: ThroughputChoice) -> CheckReport {
    let mut report = CheckReport {
        file: origin.to_string(),
        problems: Vec::new(),
        warnings: Vec::new(),
        quantities: Vec::new(),
        cost: None,
        scenario: None,
        derived: None,
        element_test: None,
    };
    let doc = match ImDocument::parse(text) {
        Ok(d) => d,
        Err(e) => {
            let (line, column) = match e.span() {
                Some(s) => line_col(text, s.start),
                None => (None, None),
            };
            report.problems.push(Finding {
                file: origin.to_string(),
                line,
                column,
                key: String::new(),
                value: None,
                message: format!("not valid TOML: {}", e.message().trim_end()),
            });
            return report;
        }
    };
    if let Some((key, _)) = doc.as_table().get_key_value(crate::sweep::SWEEP_SECTION) {
        let (line, column) = match key.span() {
            Some(s) => line_col(text, s.start),
            None => (None, None),
        };
        report.problems.push(Finding {
            file: origin.to_string(),
            line,
            column,
            key: crate::sweep::SWEEP_SECTION.into(),
            value: None,
            message: "a [sweep] section makes this file a sweep of scenarios: check it with \
                      `check::sweep::check_sweep_text` (as `quicksand check` and `quicksand run` \
                      do)"
            .into(),
        });
        return report;
    }
    if doc.as_table().contains_key("element_test") {
        element_test::check_element_test(&doc, text, origin, &mut report, throughput);
        return report;
    }
    let mut w = Walker {
        text,
        origin,
        problems: Vec::new(),
        unknown_sections: Vec::new(),
    };
    let schema = scenario_schema();
    w.table(doc.as_table(), &schema, "", None, None);
    let parsed = Scenario::parse(text, origin);
    for (name, finding) in std::mem::take(&mut w.unknown_sections) {
        if parsed.is_ok() {
            report.warnings.push(Finding {
                message: format!(
                    "section [{name}] is read but not checked by `quicksand check` (it is not in \
                     the schema of crates/scenario/src/schema)"
                ),
                ..finding
            });
        } else {
            w.problems.push(finding);
        }
    }
    if !w.problems.is_empty() {
        report.problems = w.problems;
        return report;
    }
    let scenario = match parsed {
        Ok(s) => s,
        Err(e) => {
            // The schema walk accepted what the reader refuses: report the reader's message.
            report.problems.push(Finding {
                file: origin.to_string(),
                line: None,
                column: None,
                key: String::new(),
                value: None,
                message: e.to_string(),
            });
            return report;
        }
    };
    let at = |key: &str| locate(&doc, text, key);
    let mut rules = Rules {
        origin,
        at: &at,
        problems: Vec::new(),
        warnings: Vec::new(),
        grain_load: None,
    };
    rules.cross_key(&scenario);
    if rules.problems.is_empty() {
        match scenario.derive(origin) {
            Ok((derived, warnings)) => {
                for wn in warnings {
                    rules.warn(&wn.key, wn.message);
                }
                let geometry = crate::cost::geometry(&scenario, &derived);
                rules.with_derived(&scenario, &derived, &geometry);
                let grains = rules.grains(&scenario, &derived);
                let soil = rules.soil(&scenario, &derived);
                if rules.problems.is_empty() {
                    report.quantities = crate::cost::quantities(&scenario, &derived, &geometry);
                    report.quantities.extend(grains);
                    report.quantities.extend(soil);
                    report.cost = Some(estimate_cost(
                        &scenario,
                        &geometry,
                        throughput,
                        rules.grain_load.as_ref(),
                    ));
                    report.derived = Some(derived);
                }
            }
            Err(ScenarioError::Value {
                key,
                value,
                allowed,
                ..
            }) => rules.problem(&key, Some(value), allowed),
            Err(e) => rules.problem("", None, e.to_string()),
        }
    }
    report.problems = rules.problems;
    report.warnings.extend(rules.warnings);
    if report.problems.is_empty() {
        report.scenario = Some(scenario);
    } else {
        report.derived = None;
    }
    report
}
