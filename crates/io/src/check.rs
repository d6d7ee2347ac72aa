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

use std::ops::Range as Span;
use std::path::{Path, PathBuf};

use quicksand_units::DerivedFluid;
use serde::Serialize;
use toml_edit::{ImDocument, Item, TableLike, Value};

use crate::cost::{estimate_cost, Cost, GrainLoad, ThroughputChoice};
use crate::scenario::{FaceSpec, Obstacle, Scenario};
use crate::schema::{scenario_schema, Field, Kind, Presence};
use crate::IoError;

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

/// One derived quantity, in physical and (where it has one) lattice units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Quantity {
    /// What it is, with its symbol.
    pub name: String,
    /// Value in SI units.
    pub si: Option<f64>,
    /// SI unit ("-" when dimensionless).
    pub si_unit: &'static str,
    /// Value in lattice units (dx = dt = 1, fluid density 1).
    pub lattice: Option<f64>,
    /// Lattice unit.
    pub lattice_unit: &'static str,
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
}

impl CheckReport {
    /// `true` when the scenario can run.
    pub fn runnable(&self) -> bool {
        self.problems.is_empty() && self.scenario.is_some()
    }

    /// The scenario and its derived quantities, or an [`IoError::Invalid`] listing every
    /// problem.
    pub fn into_runnable(self) -> Result<(Scenario, DerivedFluid, Vec<Finding>), IoError> {
        match (self.problems.is_empty(), self.scenario, self.derived) {
            (true, Some(s), Some(d)) => Ok((s, d, self.warnings)),
            _ => Err(IoError::Invalid {
                path: self.file,
                problems: self.problems,
            }),
        }
    }
}

/// Reads `path` and checks it. Only an unreadable file is an `Err`; everything wrong inside the
/// file is in the report.
pub fn check_file(path: &Path, throughput: ThroughputChoice) -> Result<CheckReport, IoError> {
    let text = std::fs::read_to_string(path).map_err(|source| IoError::File {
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
                     the schema of crates/io/src/schema.rs)"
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
            Err(IoError::Value {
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

/// Where the default lattice throughput measurement is cached: `$QUICKSAND_BENCH_JSON` if set,
/// else `$XDG_CACHE_HOME/quicksand/bench-lbm.json`, else `$HOME/.cache/quicksand/bench-lbm.json`.
pub fn bench_cache_path() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("QUICKSAND_BENCH_JSON") {
        return Some(PathBuf::from(p));
    }
    let base = std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))?;
    Some(base.join("quicksand").join("bench-lbm.json"))
}

/// 1-based line and column, where known.
type LineCol = (Option<usize>, Option<usize>);

fn line_col(text: &str, offset: usize) -> LineCol {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let col = before
        .rsplit('\n')
        .next()
        .map(|l| l.chars().count() + 1)
        .unwrap_or(1);
    (Some(line), Some(col))
}

/// The position of a dotted key path (`fluid.tau`, `obstacle[1].radius_m`, `domain.x_min`) in
/// the document: the key itself if written, else the nearest enclosing table that is.
fn locate(doc: &ImDocument<&str>, text: &str, path: &str) -> LineCol {
    let mut best: Option<Span<usize>> = None;
    let mut table: Option<&dyn TableLike> = Some(doc.as_table());
    for part in path.split(['.', ' ', '/']).filter(|p| !p.is_empty()) {
        let (name, index) = match part.split_once('[') {
            Some((n, rest)) => (n, rest.trim_end_matches(']').parse::<usize>().ok()),
            None => (part, None),
        };
        let Some(t) = table else { break };
        let Some((key, item)) = t.get_key_value(name) else {
            break;
        };
        if let Some(s) = key.span().or_else(|| item.span()) {
            best = Some(s);
        }
        table = match (item, index) {
            (Item::ArrayOfTables(a), Some(i)) => a.get(i).map(|t| {
                if let Some(s) = t.span() {
                    best = Some(s);
                }
                t as &dyn TableLike
            }),
            (Item::Value(Value::Array(a)), Some(i)) => a
                .get(i)
                .and_then(|v| v.as_inline_table())
                .map(|t| t as &dyn TableLike),
            (item, None) => item.as_table_like(),
            _ => None,
        };
    }
    match best {
        Some(s) => line_col(text, s.start),
        None => (None, None),
    }
}

struct Walker<'a> {
    text: &'a str,
    origin: &'a str,
    problems: Vec<Finding>,
    /// Top-level keys not in the schema: refused, unless the reader accepts them (a section
    /// added to the reader before the schema), then a warning.
    unknown_sections: Vec<(String, Finding)>,
}

impl Walker<'_> {
    fn finding(
        &self,
        span: Option<Span<usize>>,
        key: &str,
        value: Option<String>,
        msg: String,
    ) -> Finding {
        let (line, column) = match span {
            Some(s) => line_col(self.text, s.start),
            None => (None, None),
        };
        Finding {
            file: self.origin.to_string(),
            line,
            column,
            key: key.to_string(),
            value,
            message: msg,
        }
    }

    fn problem(
        &mut self,
        span: Option<Span<usize>>,
        key: &str,
        value: Option<String>,
        msg: String,
    ) {
        let f = self.finding(span, key, value, msg);
        self.problems.push(f);
    }

    /// The value as written in the file.
    fn written(&self, item: &Item) -> Option<String> {
        let s = item.span()?;
        let t = self.text.get(s)?.trim();
        const MAX: usize = 60;
        Some(if t.chars().count() > MAX {
            format!("{}...", t.chars().take(MAX).collect::<String>())
        } else {
            t.to_string()
        })
    }

    fn table(
        &mut self,
        t: &dyn TableLike,
        fields: &[Field],
        prefix: &str,
        span: Option<Span<usize>>,
        tag: Option<&str>,
    ) {
        for (name, item) in t.iter() {
            if Some(name) == tag {
                continue;
            }
            let key_span = t.get_key_value(name).and_then(|(k, _)| k.span());
            let path = format!("{prefix}{name}");
            match fields.iter().find(|f| f.name == name) {
                Some(f) => self.item(item, f, &path, key_span.or_else(|| item.span())),
                None => {
                    let msg = unknown_key_message(name, fields, prefix);
                    let f = self.finding(key_span, &path, None, msg);
                    if prefix.is_empty() {
                        self.unknown_sections.push((name.to_string(), f));
                    } else {
                        self.problems.push(f);
                    }
                }
            }
        }
        let mut groups: Vec<&str> = Vec::new();
        for f in fields {
            match f.presence {
                Presence::Required if !t.contains_key(f.name) => {
                    let where_ = if prefix.is_empty() {
                        format!("add a [{}] section", f.name)
                    } else {
                        "add it".to_string()
                    };
                    let unit = if f.unit.is_empty() || f.unit == "-" {
                        String::new()
                    } else {
                        format!(" ({})", f.unit)
                    };
                    self.problem(
                        span.clone(),
                        &format!("{prefix}{}", f.name),
                        None,
                        format!("missing required key{unit}: {}; {where_}", f.doc),
                    );
                }
                Presence::OneOf(g) if !groups.contains(&g) => groups.push(g),
                _ => {}
            }
        }
        for g in groups {
            let members: Vec<&str> = fields
                .iter()
                .filter(|f| f.presence == Presence::OneOf(g))
                .map(|f| f.name)
                .collect();
            let given: Vec<&str> = members
                .iter()
                .copied()
                .filter(|m| t.contains_key(m))
                .collect();
            let list = members
                .iter()
                .map(|m| format!("{prefix}{m}"))
                .collect::<Vec<_>>()
                .join(", ");
            if given.len() != 1 {
                let (key, sp, msg) = if given.is_empty() {
                    (
                        format!("{prefix}{}", members[0]),
                        span.clone(),
                        format!("missing the {g}: give exactly one of {list}"),
                    )
                } else {
                    let second = given[1];
                    (
                        format!("{prefix}{second}"),
                        t.get_key_value(second).and_then(|(k, _)| k.span()),
                        format!(
                            "the {g} is given {} times ({}): give exactly one of {list}",
                            given.len(),
                            given.join(", ")
                        ),
                    )
                };
                self.problem(sp, &key, None, msg);
            }
        }
    }

    fn type_problem(&mut self, item: &Item, f: &Field, path: &str, span: Option<Span<usize>>) {
        let found = match item {
            Item::Value(Value::Float(_)) if matches!(f.kind, Kind::Integer { .. }) => {
                "a float; write a whole number without a decimal point or exponent".to_string()
            }
            other => format!("{} {}", article(other.type_name()), other.type_name()),
        };
        let unit = if f.unit.is_empty() || f.unit == "-" {
            String::new()
        } else {
            format!(" in {}", f.unit)
        };
        let value = self.written(item);
        self.problem(
            span,
            path,
            value,
            format!("expected {}{unit}, found {found}", f.kind.describe()),
        );
    }

    fn number(item: &Item) -> Option<f64> {
        item.as_float()
            .or_else(|| item.as_integer().map(|i| i as f64))
    }

    fn item(&mut self, item: &Item, f: &Field, path: &str, span: Option<Span<usize>>) {
        let out_of_range = |unit: &str, allowed: String| {
            let unit = if unit.is_empty() || unit == "-" {
                String::new()
            } else {
                format!(" ({unit})")
            };
            format!("must be {allowed}{unit}: {}", f.doc)
        };
        match &f.kind {
            Kind::Integer { min } => match item.as_integer() {
                Some(v) if v >= 0 && v as u64 >= *min => {}
                Some(_) => {
                    let v = self.written(item);
                    self.problem(span, path, v, out_of_range(f.unit, format!(">= {min}")));
                }
                None => self.type_problem(item, f, path, span),
            },
            Kind::Number(r) => match Self::number(item) {
                Some(v) if r.allows(v) => {}
                Some(_) => {
                    let v = self.written(item);
                    self.problem(span, path, v, out_of_range(f.unit, r.describe()));
                }
                None => self.type_problem(item, f, path, span),
            },
            Kind::Vector3(r) => {
                let nums: Option<Vec<f64>> = item.as_array().and_then(|a| {
                    a.iter()
                        .map(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
                        .collect()
                });
                match nums {
                    Some(v) if v.len() == 3 => {
                        if !v.iter().all(|&x| r.allows(x)) {
                            let w = self.written(item);
                            let allowed = format!("three numbers, each {}", r.describe());
                            self.problem(span, path, w, out_of_range(f.unit, allowed));
                        }
                    }
                    _ => self.type_problem(item, f, path, span),
                }
            }
            Kind::NumberList(r) => {
                let nums: Option<Vec<f64>> = item.as_array().and_then(|a| {
                    a.iter()
                        .map(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
                        .collect()
                });
                match nums {
                    Some(v) => {
                        if !v.iter().all(|&x| r.allows(x)) {
                            let w = self.written(item);
                            let allowed = format!("numbers, each {}", r.describe());
                            self.problem(span, path, w, out_of_range(f.unit, allowed));
                        }
                    }
                    None => self.type_problem(item, f, path, span),
                }
            }
            Kind::Integer3 { min } => {
                let ints: Option<Vec<i64>> = item
                    .as_array()
                    .and_then(|a| a.iter().map(|v| v.as_integer()).collect());
                match ints {
                    Some(v) if v.len() == 3 => {
                        if !v.iter().all(|&x| x >= 0 && x as u64 >= *min) {
                            let w = self.written(item);
                            let allowed = format!("three whole numbers, each >= {min}");
                            self.problem(span, path, w, out_of_range(f.unit, allowed));
                        }
                    }
                    _ => self.type_problem(item, f, path, span),
                }
            }
            Kind::Table(fields) => match item.as_table_like() {
                Some(t) => self.table(t, fields, &format!("{path}."), span, None),
                None => self.type_problem(item, f, path, span),
            },
            Kind::Text => {
                if item.as_str().is_none() {
                    self.type_problem(item, f, path, span)
                }
            }
            Kind::Boolean => {
                if item.as_bool().is_none() {
                    self.type_problem(item, f, path, span)
                }
            }
            Kind::Choice(choices) => match item.as_str() {
                Some(v) if choices.contains(&v) => {}
                Some(v) => {
                    let w = self.written(item);
                    let allowed = f.kind.allowed();
                    let msg = match nearest(v, choices) {
                        Some(n) => format!("must be one of {allowed}; did you mean \"{n}\"?"),
                        None => format!("must be one of {allowed}"),
                    };
                    self.problem(span, path, w, msg);
                }
                None => self.type_problem(item, f, path, span),
            },
            Kind::Tagged { .. } => match item.as_table_like() {
                Some(t) => self.tagged(t, &f.kind, path, span),
                None => self.type_problem(item, f, path, span),
            },
            Kind::TableArray(inner) => {
                let tables: Option<Vec<&dyn TableLike>> = match item {
                    Item::ArrayOfTables(a) => Some(a.iter().map(|t| t as &dyn TableLike).collect()),
                    Item::Value(Value::Array(a)) => a
                        .iter()
                        .map(|v| v.as_inline_table().map(|t| t as &dyn TableLike))
                        .collect(),
                    _ => None,
                };
                match tables {
                    Some(ts) => {
                        for (i, t) in ts.into_iter().enumerate() {
                            let p = format!("{path}[{i}]");
                            match inner.as_ref() {
                                Kind::Table(fields) => {
                                    self.table(t, fields, &format!("{p}."), span.clone(), None)
                                }
                                k => self.tagged(t, k, &p, span.clone()),
                            }
                        }
                    }
                    None => self.type_problem(item, f, path, span),
                }
            }
        }
    }

    fn tagged(&mut self, t: &dyn TableLike, kind: &Kind, path: &str, span: Option<Span<usize>>) {
        let Kind::Tagged { tag, variants } = kind else {
            return;
        };
        let names: Vec<&str> = variants.iter().map(|v| v.name).collect();
        let list = names
            .iter()
            .map(|n| format!("\"{n}\""))
            .collect::<Vec<_>>()
            .join(", ");
        let tag_path = format!("{path}.{tag}");
        let Some((key, item)) = t.get_key_value(tag) else {
            self.problem(
                span,
                &tag_path,
                None,
                format!("missing `{tag}`: one of {list}"),
            );
            return;
        };
        let key_span = key.span();
        let Some(value) = item.as_str() else {
            let w = self.written(item);
            self.problem(
                key_span,
                &tag_path,
                w,
                format!("expected a string, one of {list}"),
            );
            return;
        };
        match variants.iter().find(|v| v.name == value) {
            Some(v) => self.table(t, &v.fields, &format!("{path}."), span, Some(tag)),
            None => {
                let hint = nearest(value, &names)
                    .map(|n| format!("did you mean \"{n}\"? "))
                    .unwrap_or_default();
                self.problem(
                    key_span,
                    &tag_path,
                    Some(format!("\"{value}\"")),
                    format!("unknown {tag}; {hint}allowed: {list}"),
                );
            }
        }
    }
}

fn article(word: &str) -> &'static str {
    if word.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    }
}

/// The closest of `candidates` to `name`: one that contains it (a unit suffix left out), or
/// within an edit distance of about a third of its length.
pub fn nearest<'a>(name: &str, candidates: &[&'a str]) -> Option<&'a str> {
    let lower = name.to_lowercase();
    if lower.len() >= 3 {
        if let Some(c) = candidates.iter().find(|c| c.starts_with(&lower)) {
            return Some(c);
        }
    }
    let (best, d) = candidates
        .iter()
        .map(|c| (*c, strsim::damerau_levenshtein(&lower, c)))
        .min_by_key(|&(_, d)| d)?;
    let limit = (name.len().max(best.len()) / 3).max(2);
    if d <= limit {
        return Some(best);
    }
    if lower.len() >= 4 {
        return candidates.iter().find(|c| c.contains(&lower)).copied();
    }
    None
}

fn unknown_key_message(name: &str, fields: &[Field], prefix: &str) -> String {
    let names: Vec<&str> = fields.iter().map(|f| f.name).collect();
    let table = if prefix.is_empty() {
        "at the top level".to_string()
    } else {
        format!("in [{}]", prefix.trim_end_matches('.'))
    };
    let mut msg = format!("unknown key {table}");
    if let Some(n) = nearest(name, &names) {
        msg.push_str(&format!("; did you mean `{prefix}{n}`?"));
    } else if let Some(elsewhere) = crate::schema::key_rows()
        .iter()
        .find(|r| r.path.rsplit(['.', ']']).next() == Some(name))
    {
        msg.push_str(&format!("; `{}` is a key of its own table", elsewhere.path));
    }
    if names.is_empty() {
        msg.push_str(" (this table takes no other keys)");
    } else {
        msg.push_str(&format!(" (allowed: {})", names.join(", ")));
    }
    msg
}

/// The rules that span keys, checked on the parsed scenario.
struct Rules<'a> {
    origin: &'a str,
    at: &'a dyn Fn(&str) -> LineCol,
    problems: Vec<Finding>,
    warnings: Vec<Finding>,
    /// The grains, for the wall-time estimate.
    grain_load: Option<GrainLoad>,
}

impl Rules<'_> {
    fn finding(&self, key: &str, value: Option<String>, message: String) -> Finding {
        let (line, column) = (self.at)(key);
        Finding {
            file: self.origin.to_string(),
            line,
            column,
            key: key.to_string(),
            value,
            message,
        }
    }

    fn problem(&mut self, key: &str, value: Option<String>, message: String) {
        let f = self.finding(key, value, message);
        self.problems.push(f);
    }

    fn warn(&mut self, key: &str, message: String) {
        let f = self.finding(key, None, message);
        self.warnings.push(f);
    }

    /// Reads the grains of a coupled scenario (grain file relative to the scenario's folder)
    /// and checks what the coupling would refuse (a centre outside the box, a radius below
    /// the momentum exchange's 2 lattice spacings); returns the grain rows of the derived
    /// table: count, smallest radius, DEM critical step, the DEM step and sub-steps used.
    fn grains(&mut self, s: &Scenario, d: &DerivedFluid) -> Vec<Quantity> {
        let Some(gs) = &s.grains else {
            return Vec::new();
        };
        if let Some(dep) = &s.deposit {
            let Ok(sampler) = dep.gradation.sampler() else {
                self.problem(
                    "deposit.gradation",
                    None,
                    "not a valid grain-size distribution".into(),
                );
                return Vec::new();
            };
            let r_min = 0.5 * sampler.diameter_range_m().0;
            let mut rows = vec![crate::cost::quantity(
                "grains to prepare ([deposit])",
                Some(dep.grains as f64),
                "-",
                None,
                "",
            )];
            rows.extend(dem_rows(gs, d, r_min, gs.density_kg_m3));
            self.grain_load = deposit_load(s, self.origin, gs, d, r_min);
            return rows;
        }
        let base = Path::new(self.origin)
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        let records = match s.grain_records(&base) {
            Ok(r) => r,
            Err(e) => {
                self.problem("grains.file", gs.file.clone(), e.to_string());
                return Vec::new();
            }
        };
        let u = d.units;
        let len = s.domain.cells.map(|n| n as f64 * u.dx_m);
        for (i, r) in records.iter().enumerate() {
            if (0..3).any(|a| !(0.0..=len[a]).contains(&r.position_m[a])) {
                self.problem(
                    "grains",
                    Some(format!("grain {i} at {:?} m", r.position_m)),
                    format!("every grain centre must lie inside the box [0, {len:?}] m"),
                );
                return Vec::new();
            }
        }
        let Some(r_min) = records.iter().map(|r| r.radius_m).reduce(f64::min) else {
            return vec![crate::cost::quantity("grains", Some(0.0), "-", None, "")];
        };
        self.overlaps(s, &records, len);
        let method_needs_cells = !matches!(
            s.coupling.as_ref().map(|c| c.method),
            Some(crate::coupled_scenario::CouplingMethodSpec::PartiallySaturatedCells)
        );
        if method_needs_cells && r_min / u.dx_m < 2.0 {
            self.problem(
                "grains",
                Some(format!(
                    "smallest radius {r_min:e} m = {:.2} dx",
                    r_min / u.dx_m
                )),
                "the momentum exchange needs at least 2 lattice spacings per grain radius: \
                 refine fluid.dx_m or use coupling.method = \"partially_saturated_cells\""
                    .into(),
            );
        }
        let rho_min = records
            .iter()
            .filter_map(|r| r.density_kg_m3)
            .fold(gs.density_kg_m3, f64::min);
        let mut rows = vec![crate::cost::quantity(
            "grains",
            Some(records.len() as f64),
            "-",
            None,
            "",
        )];
        rows.extend(dem_rows(gs, d, r_min, rho_min));
        self.grain_load = Some(GrainLoad {
            grains: records.len() as f64,
            surface_cells: records
                .iter()
                .map(|r| 4.0 * std::f64::consts::PI * (r.radius_m / u.dx_m).powi(2))
                .sum(),
            sub_steps: dem_sub_steps(gs, d, r_min, rho_min).1,
            deposition_grain_steps: None,
        });
        rows
    }

    /// Refuses grains that overlap each other, or a wall face, by more than
    /// [`MAX_START_OVERLAP`] of the smaller diameter at the start (contacts of a settled deposit
    /// overlap by well under 1 %; more means grains placed on top of each other, whose contact
    /// force would blow them apart in the first steps). Pairs come from a cell hash with the
    /// periodic images of periodic faces; the first few are reported.
    fn overlaps(
        &mut self,
        s: &Scenario,
        records: &[crate::grain_file::GrainRecord],
        len: [f64; 3],
    ) {
        let periodic = [
            matches!(s.domain.x_min, FaceSpec::Periodic),
            matches!(s.domain.y_min, FaceSpec::Periodic),
            matches!(s.domain.z_min, FaceSpec::Periodic),
        ];
        let r_max = records.iter().map(|r| r.radius_m).fold(0.0, f64::max);
        if !r_max.is_finite() || r_max <= 0.0 {
            return;
        }
        let cell = 2.0 * r_max;
        let n = len.map(|l| ((l / cell).floor() as i64).max(1));
        let index = |p: [f64; 3]| -> [i64; 3] {
            let mut c = [0i64; 3];
            for a in 0..3 {
                c[a] = ((p[a] / len[a] * n[a] as f64).floor() as i64).clamp(0, n[a] - 1);
            }
            c
        };
        let mut cells: std::collections::HashMap<[i64; 3], Vec<usize>> =
            std::collections::HashMap::new();
        for (i, r) in records.iter().enumerate() {
            cells.entry(index(r.position_m)).or_default().push(i);
        }
        let mut found = Vec::new();
        for (i, a) in records.iter().enumerate() {
            let c = index(a.position_m);
            for dz in -1..=1i64 {
                for dy in -1..=1i64 {
                    for dx in -1..=1i64 {
                        let mut k = [c[0] + dx, c[1] + dy, c[2] + dz];
                        let mut outside = false;
                        for ax in 0..3 {
                            if k[ax] < 0 || k[ax] >= n[ax] {
                                if periodic[ax] {
                                    k[ax] = k[ax].rem_euclid(n[ax]);
                                } else {
                                    outside = true;
                                }
                            }
                        }
                        if outside {
                            continue;
                        }
                        let Some(list) = cells.get(&k) else { continue };
                        for &j in list.iter().filter(|&&j| j > i) {
                            let b = &records[j];
                            let mut d2 = 0.0;
                            for ax in 0..3 {
                                let mut d = b.position_m[ax] - a.position_m[ax];
                                if periodic[ax] {
                                    d -= len[ax] * (d / len[ax]).round();
                                }
                                d2 += d * d;
                            }
                            let overlap = a.radius_m + b.radius_m - d2.sqrt();
                            let allowed = MAX_START_OVERLAP * 2.0 * a.radius_m.min(b.radius_m);
                            if overlap > allowed {
                                found.push(format!(
                                    "grains {i} and {j} overlap by {overlap:.3e} m ({:.1} % of \
                                     the smaller diameter)",
                                    100.0 * overlap / (2.0 * a.radius_m.min(b.radius_m))
                                ));
                            }
                        }
                    }
                }
            }
            // Wall faces: the grain may not reach through a non-periodic face.
            for ax in 0..3 {
                if periodic[ax] {
                    continue;
                }
                let allowed = MAX_START_OVERLAP * 2.0 * a.radius_m;
                let low = a.radius_m - a.position_m[ax];
                let high = a.position_m[ax] + a.radius_m - len[ax];
                for (overlap, face) in [(low, "min"), (high, "max")] {
                    if overlap > allowed {
                        found.push(format!(
                            "grain {i} reaches {overlap:.3e} m through the {}_{face} wall",
                            ["x", "y", "z"][ax]
                        ));
                    }
                }
            }
        }
        found.sort();
        found.dedup();
        if !found.is_empty() {
            let shown = found.len().min(5);
            self.problem(
                "grains",
                Some(found[..shown].join("; ")),
                format!(
                    "{} overlap(s) at the start beyond {} % of a diameter (the first {shown} \
                     shown): move or shrink the grains, or prepare them with [deposit]",
                    found.len(),
                    100.0 * MAX_START_OVERLAP
                ),
            );
        }
    }

    /// The rows and checks of a shaking run (`[deposit]`, `[shaking]`, `[centrifuge]`): the
    /// deposit (estimated before it is prepared), the column's stiffness and drainage numbers
    /// (`quicksand_soil::column`), the phases, and the centrifuge scaling; warnings where the
    /// deposit cannot liquefy (K_f / (n M) < 1, drainage faster than loading, Ma > 0.1).
    fn soil(&mut self, s: &Scenario, d: &DerivedFluid) -> Vec<Quantity> {
        use crate::cost::quantity;
        let mut rows = Vec::new();
        let g_level = match s.centrifuge_scaling(self.origin) {
            Ok(c) => c,
            Err(e) => {
                self.problem("centrifuge.g_level", None, e.to_string());
                return rows;
            }
        };
        if let (Some(c), Some(gs)) = (g_level, &s.grains) {
            let g = gs.gravity_m_s2.iter().map(|v| v * v).sum::<f64>().sqrt();
            let model = c.model_gravity_m_s2();
            if (g / model - 1.0).abs() > 0.01 {
                self.problem(
                    "grains.gravity_m_s2",
                    Some(format!("{:?}", gs.gravity_m_s2)),
                    format!(
                        "a {}-g centrifuge model has gravity {model} m/s^2: set \
                         grains.gravity_m_s2 = [0.0, 0.0, -{model}]",
                        c.g_level
                    ),
                );
            }
            rows.push(quantity(
                "centrifuge g-level N",
                Some(c.g_level),
                "-",
                None,
                "",
            ));
        }
        if s.deposit.is_some() && s.grains.is_none() {
            self.problem(
                "deposit",
                None,
                "a [deposit] needs a [grains] section for the grain material".into(),
            );
            return rows;
        }
        let Some(sh) = &s.shaking else {
            return rows;
        };
        if s.grains.is_none() {
            self.problem(
                "shaking",
                None,
                "a shaking run needs a [grains] section and a [deposit] or grains.file".into(),
            );
            return rows;
        }
        if !matches!(s.domain.z_min, FaceSpec::NoSlip) {
            self.problem(
                "domain.z_min",
                None,
                "a shaking run stands on a rigid base: domain.z_min = { kind = \"no_slip\" }"
                    .into(),
            );
        }
        let base = Path::new(self.origin)
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        let u = d.units;
        let excitation = match s.excitation(self.origin, &base) {
            Ok(e) => e,
            Err(e) => {
                self.problem("shaking.excitation", None, e.to_string());
                return rows;
            }
        };
        let stats = match s.expected_deposit_stats(self.origin, &base, u.dx_m) {
            Ok(st) => st,
            Err(e) => {
                self.problem("deposit", None, e.to_string());
                return rows;
            }
        };
        let top = s.domain.cells[2] as f64 * u.dx_m;
        if stats.top_m >= top {
            self.problem(
                "domain.cells",
                Some(format!("{:?}", s.domain.cells)),
                format!(
                    "the deposit reaches {:.4e} m (estimated), the lattice only {top:.4e} m: \
                     raise nz so that water covers it",
                    stats.top_m
                ),
            );
        }
        let column =
            match crate::run_shaking::column_for(s, self.origin, &u, &stats, top, &excitation) {
                Ok(c) => c,
                Err(e) => {
                    self.problem("shaking", None, e.to_string());
                    return rows;
                }
            };
        let sched = match quicksand_soil::shaking::Schedule::from_durations(
            u.dt_s,
            sh.rest_s,
            excitation.duration_s(),
            0.0,
        ) {
            Ok(x) => x,
            Err(e) => {
                self.problem("shaking.rest_s", None, e.to_string());
                return rows;
            }
        };
        let steps = s.run.steps.div_ceil(2) * 2;
        let need = sched.rest_steps + sched.shaking_steps;
        if steps < need && !s.run.deposition_only() {
            self.problem(
                "run.steps",
                Some(s.run.steps.to_string()),
                format!(
                    "a shaking run needs at least {need} steps: {} of rest and {} of shaking; \
                     steps beyond are the dissipation phase",
                    sched.rest_steps, sched.shaking_steps
                ),
            );
        }
        let cs = u.dx_m / u.dt_s / 3f64.sqrt();
        let v_peak = match excitation.prepared() {
            Ok(p) => crate::run_shaking::peak_velocity_m_s(&p, excitation.duration_s()),
            Err(_) => 0.0,
        };
        let period = crate::run_shaking::dominant_period_s(&excitation);
        let estimated = if s.deposit.is_some() {
            " (estimated)"
        } else {
            ""
        };
        let name = |n: &str| format!("{n}{estimated}");
        rows.extend([
            quantity(
                &name("deposit porosity n"),
                Some(stats.porosity),
                "-",
                None,
                "",
            ),
            quantity(
                &name("deposit coordination"),
                Some(stats.coordination),
                "-",
                None,
                "",
            ),
            quantity(
                &name("deposit thickness H"),
                Some(stats.surface_height_m - stats.base_level_m),
                "m",
                Some((stats.surface_height_m - stats.base_level_m) / u.dx_m),
                "dx",
            ),
            quantity(
                "sigma'_v at mid-depth",
                Some(column.mid_vertical_effective_stress_pa),
                "Pa",
                None,
                "",
            ),
            quantity(
                "skeleton constrained modulus M (Hertz-Mindlin)",
                Some(column.constrained_modulus_pa),
                "Pa",
                None,
                "",
            ),
            quantity(
                "K_f / (n M)",
                Some(column.fluid_to_skeleton_stiffness),
                "-",
                None,
                "",
            ),
            quantity(
                "shear-wave speed V_s",
                Some(column.shear_wave_speed_m_s),
                "m/s",
                Some(column.shear_wave_speed_m_s / cs / 3f64.sqrt()),
                "dx/dt",
            ),
            quantity(
                "fundamental frequency V_s / (4 H)",
                Some(column.fundamental_frequency_hz),
                "Hz",
                None,
                "",
            ),
            quantity(
                "loading period",
                Some(period),
                "s",
                Some(period / u.dt_s),
                "dt",
            ),
            quantity(
                "Kozeny-Carman permeability",
                Some(column.permeability_m2),
                "m^2",
                Some(column.permeability_m2 / (u.dx_m * u.dx_m)),
                "dx^2",
            ),
            quantity(
                "drainage time H^2 / c_v",
                Some(column.drainage_time_s),
                "s",
                Some(column.drainage_time_s / u.dt_s),
                "dt",
            ),
            quantity(
                "drainage time / loading period",
                Some(column.drainage_to_loading),
                "-",
                None,
                "",
            ),
            quantity(
                "acoustic period of the column",
                Some(column.acoustic_period_s),
                "s",
                Some(column.acoustic_period_s / u.dt_s),
                "dt",
            ),
            quantity(
                "base velocity Mach number",
                Some(v_peak / cs),
                "-",
                None,
                "",
            ),
            quantity("rest steps", Some(sched.rest_steps as f64), "-", None, ""),
            quantity(
                "shaking steps",
                Some(sched.shaking_steps as f64),
                "-",
                None,
                "",
            ),
            quantity(
                "dissipation steps",
                Some(steps.saturating_sub(need) as f64),
                "-",
                None,
                "",
            ),
        ]);
        if let Some(c) = g_level {
            rows.push(quantity(
                "prototype thickness N H",
                Some(c.length_to_prototype_m(stats.surface_height_m - stats.base_level_m)),
                "m",
                None,
                "",
            ));
            rows.push(quantity(
                "prototype duration of the run",
                Some(c.time_to_prototype_s(steps as f64 * u.dt_s)),
                "s",
                None,
                "",
            ));
        }
        if column.fluid_to_skeleton_stiffness < 1.0 {
            self.warn(
                "fluid.sound_speed_m_s",
                format!(
                    "K_f / (n M) = {:.2} < 1: the lattice fluid is softer than the skeleton and \
                     little pore pressure can build up; raise the sound speed or soften the \
                     grains (scaling.md, item 3)",
                    column.fluid_to_skeleton_stiffness
                ),
            );
        }
        if column.drainage_to_loading < 1.0 {
            self.warn(
                "fluid.kinematic_viscosity_m2_s",
                format!(
                    "the deposit drains in {:.2} loading periods: faster than it is loaded, so \
                     it cannot liquefy; raise the viscosity (scaling.md, item 4)",
                    column.drainage_to_loading
                ),
            );
        }
        if v_peak / cs > 0.1 {
            self.warn(
                "shaking.excitation",
                format!(
                    "the base velocity reaches Mach {:.3} of the lattice fluid: compressibility \
                     errors grow as Ma^2",
                    v_peak / cs
                ),
            );
        }
        rows
    }

    fn faces(s: &Scenario) -> [(&'static str, FaceSpec); 6] {
        let d = &s.domain;
        [
            ("x_min", d.x_min),
            ("x_max", d.x_max),
            ("y_min", d.y_min),
            ("y_max", d.y_max),
            ("z_min", d.z_min),
            ("z_max", d.z_max),
        ]
    }

    fn cross_key(&mut self, s: &Scenario) {
        if s.run.deposition_only() && s.deposit.is_none() {
            self.problem(
                "run.stop_after",
                Some("\"deposition\"".into()),
                "there is no [deposit] to prepare: add one, or remove run.stop_after".into(),
            );
        }
        let faces = Self::faces(s);
        for a in 0..3 {
            let (lo, hi) = (faces[2 * a], faces[2 * a + 1]);
            let lp = matches!(lo.1, FaceSpec::Periodic);
            let hp = matches!(hi.1, FaceSpec::Periodic);
            if lp != hp {
                let (p, other) = if lp { (lo, hi) } else { (hi, lo) };
                self.problem(
                    &format!("domain.{}", p.0),
                    Some("periodic".into()),
                    format!(
                        "periodic faces come in pairs, but domain.{} is not periodic: make both \
                         periodic or neither (a face left out is periodic)",
                        other.0
                    ),
                );
            }
        }
        for (k, (name, face)) in faces.iter().enumerate() {
            if let FaceSpec::MovingWall { velocity_m_s } = face {
                let normal = velocity_m_s[k / 2];
                if normal != 0.0 {
                    self.problem(
                        &format!("domain.{name}.velocity_m_s"),
                        Some(format!("{velocity_m_s:?}")),
                        format!(
                            "a moving wall moves in its own plane: the {} component (normal to \
                             the face) must be 0; a normal component would add or remove fluid \
                             without moving the wall",
                            ["x", "y", "z"][k / 2]
                        ),
                    );
                }
            }
        }
        for (k, o) in s.obstacle.iter().enumerate() {
            if let Obstacle::Box { min_m, max_m } = o {
                if (0..3).any(|a| max_m[a] < min_m[a]) {
                    self.problem(
                        &format!("obstacle[{k}].max_m"),
                        Some(format!("{max_m:?}")),
                        format!("must be >= min_m = {min_m:?} along every axis"),
                    );
                }
            }
        }
        let deposition_only = s.run.deposition_only() && s.deposit.is_some();
        if s.run.csv_every_steps > s.run.steps && !deposition_only {
            self.warn(
                "run.csv_every_steps",
                format!(
                    "larger than run.steps = {}: fluid_summary.csv gets only the first and last \
                     records",
                    s.run.steps
                ),
            );
        }
        if s.run.vtk_every_steps > s.run.steps && !deposition_only {
            self.warn(
                "run.vtk_every_steps",
                format!(
                    "larger than run.steps = {}: only the final state is written",
                    s.run.steps
                ),
            );
        }
    }

    fn with_derived(&mut self, s: &Scenario, d: &DerivedFluid, g: &crate::cost::Geometry) {
        let u = d.units;
        if g.cells_total.is_none() {
            self.problem(
                "domain.cells",
                Some(format!("{:?}", s.domain.cells)),
                "at most 2^32 cells per lattice (4.3e9); coarsen dx_m or shrink the box".into(),
            );
            return;
        }
        if let (Some(need), Some(have)) = (g.memory_bytes, crate::cost::physical_memory_bytes()) {
            if need > have {
                self.problem(
                    "domain.cells",
                    Some(format!("{:?}", s.domain.cells)),
                    format!(
                        "needs about {} of memory, this machine has {}",
                        crate::cost::bytes_text(need),
                        crate::cost::bytes_text(have)
                    ),
                );
            } else if need > have / 2 {
                self.warn(
                    "domain.cells",
                    format!(
                        "needs about {} of this machine's {} of memory",
                        crate::cost::bytes_text(need),
                        crate::cost::bytes_text(have)
                    ),
                );
            }
        }
        if g.fluid_cells == Some(0) {
            self.problem(
                "obstacle",
                None,
                "the obstacles cover every cell: there is no fluid".into(),
            );
        }
        for (k, covered) in g.cells_per_obstacle.iter().enumerate() {
            if *covered == 0 {
                self.warn(
                    &format!("obstacle[{k}]"),
                    "covers no cell centre of the domain, so it has no effect".into(),
                );
            }
        }
        for (k, o) in s.obstacle.iter().enumerate() {
            if let Obstacle::Sphere { radius_m, .. } = o {
                let cells = 2.0 * radius_m / u.dx_m;
                if cells < crate::cost::MIN_CELLS_PER_DIAMETER {
                    self.warn(
                        &format!("obstacle[{k}].radius_m"),
                        format!(
                            "{cells:.1} cells across the diameter; below {} the staircase \
                             sphere's drag and the permeability are off by several per cent",
                            crate::cost::MIN_CELLS_PER_DIAMETER
                        ),
                    );
                }
            }
        }
        let sound = d.sound_speed_m_s;
        for (name, face) in Self::faces(s) {
            match face {
                FaceSpec::MovingWall { velocity_m_s } => {
                    let speed = velocity_m_s.iter().map(|v| v * v).sum::<f64>().sqrt();
                    if speed > s.fluid.max_velocity_m_s {
                        self.warn(
                            "fluid.max_velocity_m_s",
                            format!(
                                "{} m/s is below the speed of domain.{name} ({speed:.3e} m/s): the \
                                 Mach number {:.3} of the wall is what counts",
                                s.fluid.max_velocity_m_s,
                                speed / sound
                            ),
                        );
                    }
                }
                FaceSpec::Pressure { excess_pressure_pa } => {
                    let rel = u.density_lu_for_pressure(excess_pressure_pa) - 1.0;
                    if rel <= -1.0 {
                        self.problem(
                            &format!("domain.{name}.excess_pressure_pa"),
                            Some(excess_pressure_pa.to_string()),
                            format!(
                                "gives a non-positive lattice density; it must be above -{:.4e} \
                                 Pa (-rho c_s^2)",
                                d.bulk_modulus_pa
                            ),
                        );
                    } else if rel.abs() > crate::cost::PRESSURE_DENSITY_WARN {
                        self.warn(
                            &format!("domain.{name}.excess_pressure_pa"),
                            format!(
                                "changes the lattice density by {:.1} %: compressibility errors \
                                 of that order (raise the sound speed or lower the pressure)",
                                100.0 * rel
                            ),
                        );
                    }
                }
                _ => {}
            }
        }
        let force = s.fluid.body_force_n_m3.iter().any(|&f| f != 0.0);
        let faces = Self::faces(s);
        let wall = faces
            .iter()
            .any(|(_, f)| matches!(f, FaceSpec::MovingWall { .. }));
        let pressures: Vec<f64> = faces
            .iter()
            .filter_map(|(_, f)| match f {
                FaceSpec::Pressure { excess_pressure_pa } => Some(*excess_pressure_pa),
                _ => None,
            })
            .collect();
        let drop = pressures.iter().any(|p| *p != pressures[0]);
        // Grains (moving, spinning or sinking) drive the fluid themselves.
        if !force && !wall && !drop && s.grains.is_none() {
            self.warn(
                "fluid.body_force_n_m3",
                "nothing drives the flow (no body force, moving wall or pressure difference): \
                 the fluid stays at rest"
                    .into(),
            );
        }
        if let Some(ratio) = g.simulated_over_viscous.filter(|_| s.grains.is_none()) {
            if ratio < crate::cost::STEADY_RATIO_WARN {
                self.warn(
                    "run.steps",
                    format!(
                        "the run covers {:.1e} s, {:.1} % of the viscous time L^2/nu = {:.3e} s \
                         across the {:.3e} m the flow must diffuse over: the flow will be far \
                         from steady",
                        g.simulated_s,
                        100.0 * ratio,
                        g.viscous_time_s.unwrap_or(f64::NAN),
                        g.viscous_length_m.unwrap_or(f64::NAN)
                    ),
                );
            }
        }
    }
}

/// Largest overlap of two grains, or of a grain and a wall, allowed at the start, as a fraction
/// of the smaller diameter (-): 5 %, five to fifty times the overlap of a settled deposit's
/// contacts (0.1-1 %, docs/soil.md), far below grains placed into each other.
pub const MAX_START_OVERLAP: f64 = 0.05;

/// The DEM rows of the derived table for the smallest grain radius `r_min` (m) and the lightest
/// grain density `rho_min` (kg/m^3): smallest radius, Rayleigh time, the DEM step used and the
/// sub-steps per coupled step.
/// (Rayleigh time of the smallest grain (s), DEM sub-steps per coupled step) of a coupled run.
fn dem_sub_steps(
    gs: &crate::coupled_scenario::GrainsSection,
    d: &DerivedFluid,
    r_min: f64,
    rho_min: f64,
) -> (f64, f64) {
    let t_r = quicksand_dem::Material {
        density_kg_m3: rho_min,
        youngs_modulus_pa: gs.youngs_modulus_pa,
        poisson_ratio: gs.poisson_ratio,
    }
    .rayleigh_time_s(r_min);
    let interval = 2.0 * d.units.dt_s;
    let dt = gs.time_step_s.unwrap_or(0.2 * t_r).min(interval);
    (t_r, (interval / dt * (1.0 - 1e-12)).ceil().max(1.0))
}

/// The grains of a run with `[deposit]`, for the wall-time estimate: the diameters it will
/// draw (same seed), a rough base of about 0.7 L_x L_y / d^2 grains, and a deposition of
/// [`crate::cost::SETTLING_OVER_FREE_FALL`] free-fall times of the generation cloud at the
/// deposition's DEM step.
fn deposit_load(
    s: &Scenario,
    origin: &str,
    gs: &crate::coupled_scenario::GrainsSection,
    d: &DerivedFluid,
    r_min: f64,
) -> Option<GrainLoad> {
    let spec = s.deposit_spec(origin).ok()?;
    let sampler = spec.gradation.sampler().ok()?;
    let mut rng = quicksand_dem::rng::SplitMix64::new(spec.seed);
    let diameters = sampler.sample_diameters_m(spec.grain_count, &mut rng);
    let dx = d.units.dx_m;
    let area = spec.length_x_m * spec.length_y_m;
    let (base_n, base_d) = match spec.base {
        quicksand_soil::deposit::Base::Rough { diameter_m, .. } => {
            ((0.7 * area / (diameter_m * diameter_m)).floor(), diameter_m)
        }
        quicksand_soil::deposit::Base::Wall => (0.0, 0.0),
    };
    let surface = |dm: f64| std::f64::consts::PI * (dm / dx).powi(2);
    let v_solid: f64 = diameters
        .iter()
        .map(|dm| std::f64::consts::PI / 6.0 * dm.powi(3))
        .sum();
    let height = v_solid / (area * spec.generation_solid_fraction);
    let g = spec.settling_gravity_m_s2();
    let settle_s = (crate::cost::SETTLING_OVER_FREE_FALL * (2.0 * height / g).sqrt())
        .min(spec.criteria.max_time_s);
    let (t_r, sub_steps) = dem_sub_steps(gs, d, r_min, gs.density_kg_m3);
    let grains = diameters.len() as f64 + base_n;
    Some(GrainLoad {
        grains,
        surface_cells: diameters.iter().map(|&dm| surface(dm)).sum::<f64>()
            + base_n * surface(base_d),
        sub_steps,
        deposition_grain_steps: Some(grains * settle_s / (spec.time_step_fraction * t_r)),
    })
}

fn dem_rows(
    gs: &crate::coupled_scenario::GrainsSection,
    d: &DerivedFluid,
    r_min: f64,
    rho_min: f64,
) -> Vec<Quantity> {
    let u = d.units;
    let (t_r, sub_steps) = dem_sub_steps(gs, d, r_min, rho_min);
    let interval = 2.0 * u.dt_s;
    vec![
        crate::cost::quantity(
            "smallest grain radius",
            Some(r_min),
            "m",
            Some(r_min / u.dx_m),
            "dx",
        ),
        crate::cost::quantity(
            "DEM Rayleigh time (smallest grain)",
            Some(t_r),
            "s",
            Some(t_r / u.dt_s),
            "dt",
        ),
        crate::cost::quantity(
            "DEM time step used",
            Some(interval / sub_steps),
            "s",
            Some(interval / sub_steps / u.dt_s),
            "dt",
        ),
        crate::cost::quantity(
            "DEM sub-steps per coupled step (2 dt)",
            Some(sub_steps),
            "-",
            None,
            "",
        ),
    ]
}
