//! A sweep: one scenario file whose `[sweep]` section lists values for some of its keys, run
//! once per combination.
//!
//! ```toml
//! [sweep]
//! mode = "grid"                               # every combination (default), or "zip"
//! [sweep.values]
//! "shaking.motion.amplitude_g" = [0.1, 0.3]   # a key of the document by its dotted path
//! "deposit.seed" = [1, 2, 3]
//! ```
//!
//! A swept key is written as its dotted path, quoted (`"deposit.seed"`) or as nested TOML keys
//! (`deposit.seed = [...]`, the same path); an array of tables takes an index
//! (`"obstacle[0].radius_m"`, quoted: TOML has no unquoted brackets in keys). Each value list
//! holds the values that key takes, of the key's own type (an array key such as
//! `fluid.body_force_n_m3` takes a list of arrays). `grid` runs every combination, the first
//! key varying slowest; `zip` runs the i-th values of every list together, so the lists must
//! be of one length.
//!
//! [`Sweep::parse`] reads the section and checks its paths against the schema;
//! [`Sweep::combinations`] writes each combination's document: the file without `[sweep]`,
//! with that combination's values set. Each document is then a scenario of its own, checked and
//! run as one (`crate::check::sweep`): an ordinary scenario, or an element test when the file
//! has `[element_test]` (then the swept keys are those of the element-test schema, e.g.
//! `"element_test.csr"` and `"deposit.seed"`).

use serde::Serialize;
use toml_edit::{ImDocument, TableLike};

use crate::check::locate::line_col;
use crate::check::{nearest, Finding};
use crate::schema::{element_test_schema, find_key_in, parse_key_path, scenario_schema, KeyPart};

/// The top-level section that makes a document an element test (its swept keys are checked
/// against the element-test schema).
pub const ELEMENT_TEST_SECTION: &str = "element_test";
/// The name of the sweep section.
pub const SWEEP_SECTION: &str = "sweep";
/// Most runs a sweep may have: beyond this a grid is almost certainly a mistake (10 keys of 3
/// values already make 59,049).
pub const MAX_RUNS: usize = 10_000;
/// Longest a value's text may be in a run folder's name (characters); a longer one is cut.
const MAX_NAME_VALUE: usize = 24;

/// How the value lists combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SweepMode {
    /// Every combination of the lists (their Cartesian product), the first key varying slowest.
    Grid,
    /// The i-th value of every list together; the lists have one length.
    Zip,
}

impl SweepMode {
    /// The name as written in `[sweep] mode`.
    pub fn name(self) -> &'static str {
        match self {
            SweepMode::Grid => "grid",
            SweepMode::Zip => "zip",
        }
    }
}

/// One swept key and its values.
#[derive(Debug, Clone)]
pub struct SweptKey {
    /// Dotted path, e.g. `shaking.motion.amplitude_g` or `obstacle[0].radius_m`.
    pub path: String,
    /// The path's parts.
    parts: Vec<KeyPart>,
    /// The values, in the order given.
    pub values: Vec<toml::Value>,
    /// 1-based line and column of the key in `[sweep.values]`.
    pub line: Option<usize>,
    /// 1-based column, with `line`.
    pub column: Option<usize>,
    /// The short name in run folder names: the last part of the path, or the whole path when
    /// another swept key ends the same way.
    pub short: String,
}

/// A `[sweep]` section and the document it varies.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// How the lists combine.
    pub mode: SweepMode,
    /// The swept keys, in the order of the file.
    pub keys: Vec<SweptKey>,
    /// The document without `[sweep]`.
    base: toml::Table,
}

/// One run of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Combination {
    /// 0-based position in the sweep.
    pub index: usize,
    /// Name of the run's folder inside the sweep's output folder, e.g.
    /// `run_001_amplitude_g=0.3_seed=2`: the index, then each swept key's short name and value.
    pub folder: String,
    /// Each swept key's path and its value as TOML text, in the order of the keys.
    pub values: Vec<(String, String)>,
    /// The run's scenario document (TOML).
    #[serde(skip)]
    pub text: String,
}

/// Whether `text` is a sweep: valid TOML with a top-level `[sweep]`.
pub fn is_sweep(text: &str) -> bool {
    ImDocument::parse(text).is_ok_and(|d| d.as_table().contains_key(SWEEP_SECTION))
}

/// A swept key as found: its raw key parts and the span of the key in the text.
type Found = (Vec<String>, Option<std::ops::Range<usize>>);

struct Reader<'a> {
    text: &'a str,
    origin: &'a str,
    problems: Vec<Finding>,
}

impl Reader<'_> {
    fn problem(&mut self, span: Option<std::ops::Range<usize>>, key: &str, message: String) {
        let (line, column) = span.map_or((None, None), |s| line_col(self.text, s.start));
        self.problems.push(Finding {
            file: self.origin.to_string(),
            line,
            column,
            key: key.to_string(),
            value: None,
            message,
        });
    }

    /// The arrays under `table`: their raw key parts and the span of the key, in document
    /// order.
    fn lists(&mut self, table: &dyn TableLike, raw: &[String], out: &mut Vec<Found>) {
        for (name, item) in table.iter() {
            let span = table.get_key_value(name).and_then(|(k, _)| k.span());
            let mut parts = raw.to_vec();
            parts.push(name.to_string());
            if item.is_array() {
                out.push((parts, span));
            } else if let Some(t) = item.as_table_like() {
                self.lists(t, &parts, out);
            } else {
                let path = parts.join(".");
                self.problem(
                    span,
                    &format!("sweep.values.{path}"),
                    format!(
                        "expected an array of the values `{path}` takes, e.g. \
                         \"{path}\" = [1.0, 2.0]; found {}",
                        item.type_name()
                    ),
                );
            }
        }
    }
}

impl Sweep {
    /// Reads the `[sweep]` section of `text` (`origin` names the file in findings): `Ok(None)`
    /// when there is none, else the sweep or every problem of the section (unknown keys, paths
    /// not in the schema, empty or repeated lists, zip lists of unequal length, more than
    /// [`MAX_RUNS`] runs). The values themselves are checked per combination.
    pub fn parse(text: &str, origin: &str) -> Result<Option<Sweep>, Vec<Finding>> {
        let mut r = Reader {
            text,
            origin,
            problems: Vec::new(),
        };
        let Ok(doc) = ImDocument::parse(text) else {
            return Ok(None);
        };
        let Some((sweep_key, sweep)) = doc.as_table().get_key_value(SWEEP_SECTION) else {
            return Ok(None);
        };
        let Some(section) = sweep.as_table_like() else {
            r.problem(
                sweep_key.span(),
                SWEEP_SECTION,
                "expected a [sweep] table with `mode` and [sweep.values]".into(),
            );
            return Err(r.problems);
        };
        let mut mode = SweepMode::Grid;
        let mut found = Vec::new();
        for (name, item) in section.iter() {
            let span = section.get_key_value(name).and_then(|(k, _)| k.span());
            match name {
                "mode" => match item.as_str() {
                    Some("grid") => mode = SweepMode::Grid,
                    Some("zip") => mode = SweepMode::Zip,
                    _ => r.problem(
                        span,
                        "sweep.mode",
                        "must be \"grid\" (every combination) or \"zip\" (the lists side by \
                         side)"
                            .into(),
                    ),
                },
                "values" => match item.as_table_like() {
                    Some(t) => r.lists(t, &[], &mut found),
                    None => r.problem(
                        span,
                        "sweep.values",
                        "expected a table of key paths and value lists, e.g. [sweep.values] \
                         \"deposit.seed\" = [1, 2]"
                            .into(),
                    ),
                },
                other => {
                    let hint = match nearest(other, &["mode", "values"]) {
                        Some(n) => format!("did you mean `sweep.{n}`? "),
                        None => String::new(),
                    };
                    r.problem(
                        span,
                        &format!("sweep.{other}"),
                        format!(
                            "unknown key in [sweep]; {hint}[sweep] takes `mode` and \
                             [sweep.values], where the swept keys go (e.g. [sweep.values] \
                             \"{other}\" = [...])"
                        ),
                    );
                }
            }
        }
        // The values as the TOML reader gives them, by the same raw key parts.
        let whole: toml::Table = match toml::from_str(text) {
            Ok(t) => t,
            Err(e) => {
                r.problem(None, "", format!("not valid TOML: {}", e.message()));
                return Err(r.problems);
            }
        };
        // The swept paths are keys of the document's own kind: an element test's
        // (`[element_test]`, `[grains]`, `[deposit]`) or an ordinary scenario's.
        let schema = match whole.contains_key(ELEMENT_TEST_SECTION) {
            true => element_test_schema(),
            false => scenario_schema(),
        };
        let mut keys: Vec<SweptKey> = Vec::new();
        for (raw, span) in found {
            let path = raw.join(".");
            let key = format!("sweep.values.{path}");
            let parts =
                match parse_key_path(&path).and_then(|p| find_key_in(&schema, &p).map(|_| p)) {
                    Ok(p) => p,
                    Err(msg) => {
                        r.problem(span, &key, msg);
                        continue;
                    }
                };
            if let Some(first) = keys.iter().find(|k| k.path == path) {
                let msg = format!(
                    "`{path}` is swept twice (first on line {})",
                    first.line.unwrap_or(0)
                );
                r.problem(span, &key, msg);
                continue;
            }
            let values = lookup(&whole, &raw).and_then(|v| v.as_array().cloned());
            let Some(values) = values else {
                r.problem(span, &key, "expected an array of values".into());
                continue;
            };
            if values.is_empty() {
                r.problem(
                    span,
                    &key,
                    format!("the list is empty: give the values `{path}` takes"),
                );
                continue;
            }
            if let Some(i) = (1..values.len()).find(|&i| values[..i].contains(&values[i])) {
                r.problem(
                    span,
                    &key,
                    format!("the value {} is given twice", values[i]),
                );
                continue;
            }
            let (line, column) = span.map_or((None, None), |s| line_col(text, s.start));
            keys.push(SweptKey {
                short: parts.last().map(|p| p.name.clone()).unwrap_or_default(),
                path,
                parts,
                values,
                line,
                column,
            });
        }
        if keys.is_empty() && r.problems.is_empty() {
            r.problem(
                sweep_key.span(),
                SWEEP_SECTION,
                "the sweep has no values: list the swept keys under [sweep.values], e.g. \
                 \"deposit.seed\" = [1, 2]"
                    .into(),
            );
        }
        if mode == SweepMode::Zip {
            if let Some(first) = keys.first() {
                for k in &keys[1..] {
                    if k.values.len() != first.values.len() {
                        let msg = format!(
                            "mode = \"zip\" runs the lists side by side, so they need one \
                             length: `{}` has {} values, `{}` {}",
                            k.path,
                            k.values.len(),
                            first.path,
                            first.values.len()
                        );
                        r.problems.push(Finding {
                            file: origin.to_string(),
                            line: k.line,
                            column: k.column,
                            key: format!("sweep.values.{}", k.path),
                            value: None,
                            message: msg,
                        });
                    }
                }
            }
        }
        let runs = run_count(mode, &keys);
        if runs > MAX_RUNS {
            r.problem(
                sweep_key.span(),
                SWEEP_SECTION,
                format!(
                    "the grid has {runs} runs, more than {MAX_RUNS}: sweep fewer keys or values"
                ),
            );
        }
        if !r.problems.is_empty() {
            return Err(r.problems);
        }
        let shorts: Vec<String> = keys.iter().map(|k| k.short.clone()).collect();
        for k in &mut keys {
            if shorts.iter().filter(|s| **s == k.short).count() > 1 {
                k.short = k.path.clone();
            }
        }
        let mut base = whole;
        base.remove(SWEEP_SECTION);
        Ok(Some(Sweep { mode, keys, base }))
    }

    /// Number of runs.
    pub fn len(&self) -> usize {
        run_count(self.mode, &self.keys)
    }

    /// `true` when the sweep has no runs (never, for a parsed sweep).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Every combination in run order, each with its document, or the findings of the values
    /// that cannot be set (an index past the end of an array of tables, a key inside a value
    /// that is not a table), located at their swept key.
    pub fn combinations(&self, origin: &str) -> Result<Vec<Combination>, Vec<Finding>> {
        let n = self.len();
        let width = n.saturating_sub(1).to_string().len().max(3);
        let mut out = Vec::with_capacity(n);
        let mut problems = Vec::new();
        for index in 0..n {
            let picks = self.picks(index);
            let mut doc = self.base.clone();
            let mut folder = format!("run_{index:0width$}");
            let mut values = Vec::with_capacity(self.keys.len());
            for (k, &j) in self.keys.iter().zip(&picks) {
                let v = &k.values[j];
                if let Err(message) = set(&mut doc, &k.parts, v.clone()) {
                    let f = Finding {
                        file: origin.to_string(),
                        line: k.line,
                        column: k.column,
                        key: format!("sweep.values.{}", k.path),
                        value: Some(v.to_string()),
                        message,
                    };
                    if !problems.contains(&f) {
                        problems.push(f);
                    }
                }
                folder.push_str(&format!("_{}={}", name_part(&k.short), value_name(v)));
                values.push((k.path.clone(), v.to_string()));
            }
            let text = match toml::to_string(&doc) {
                Ok(t) => t,
                Err(e) => {
                    problems.push(Finding {
                        file: origin.to_string(),
                        line: None,
                        column: None,
                        key: String::new(),
                        value: None,
                        message: format!("cannot write the document of {folder}: {e}"),
                    });
                    continue;
                }
            };
            out.push(Combination {
                index,
                folder,
                values,
                text,
            });
        }
        if problems.is_empty() {
            Ok(out)
        } else {
            Err(problems)
        }
    }

    /// The index into each key's values of run `index`.
    fn picks(&self, index: usize) -> Vec<usize> {
        match self.mode {
            SweepMode::Zip => vec![index; self.keys.len()],
            SweepMode::Grid => {
                let mut rest = index;
                let mut picks = vec![0; self.keys.len()];
                for (p, k) in picks.iter_mut().zip(&self.keys).rev() {
                    *p = rest % k.values.len();
                    rest /= k.values.len();
                }
                picks
            }
        }
    }
}

fn run_count(mode: SweepMode, keys: &[SweptKey]) -> usize {
    match mode {
        _ if keys.is_empty() => 0,
        SweepMode::Zip => keys[0].values.len(),
        SweepMode::Grid => keys
            .iter()
            .try_fold(1usize, |n, k| n.checked_mul(k.values.len()))
            .unwrap_or(usize::MAX),
    }
}

/// `[sweep.values]`'s entry at raw key parts `raw` in the parsed document.
fn lookup<'t>(whole: &'t toml::Table, raw: &[String]) -> Option<&'t toml::Value> {
    let mut v = whole.get(SWEEP_SECTION)?.get("values")?;
    for k in raw {
        v = v.get(k)?;
    }
    Some(v)
}

/// Sets `value` at `parts` in `doc`, creating missing tables on the way.
fn set(doc: &mut toml::Table, parts: &[KeyPart], value: toml::Value) -> Result<(), String> {
    let mut table = doc;
    let mut done = String::new();
    for (i, part) in parts.iter().enumerate() {
        let last = i + 1 == parts.len();
        let here = format!("{done}{}", part.name);
        let slot = match part.index {
            None if last => {
                table.insert(part.name.clone(), value);
                return Ok(());
            }
            None => table
                .entry(part.name.clone())
                .or_insert_with(|| toml::Value::Table(toml::Table::new())),
            Some(j) => {
                let Some(toml::Value::Array(items)) = table.get_mut(&part.name) else {
                    return Err(format!(
                        "the scenario has no [[{here}]] tables, so `{here}[{j}]` cannot be set"
                    ));
                };
                let len = items.len();
                let Some(item) = items.get_mut(j) else {
                    return Err(format!(
                        "the scenario has {len} [[{here}]] table{}, so `{here}[{j}]` does not \
                         exist (indices start at 0)",
                        if len == 1 { "" } else { "s" }
                    ));
                };
                if last {
                    *item = value;
                    return Ok(());
                }
                item
            }
        };
        table = match slot {
            toml::Value::Table(t) => t,
            other => {
                return Err(format!(
                    "`{here}` is {} in the scenario, not a table, so no key inside it can be \
                     set",
                    other.type_str()
                ))
            }
        };
        done = match part.index {
            Some(j) => format!("{here}[{j}]."),
            None => format!("{here}."),
        };
    }
    Ok(())
}

/// `name` with every run of characters other than letters, digits, `.`, `+`, `-` and `_`
/// replaced by one `-`.
fn name_part(name: &str) -> String {
    let mut s = String::with_capacity(name.len());
    let mut replaced = false;
    for c in name.chars() {
        if c.is_ascii_alphanumeric() || matches!(c, '.' | '+' | '-' | '_') {
            s.push(c);
            replaced = false;
        } else if !replaced {
            s.push('-');
            replaced = true;
        }
    }
    s
}

/// A value as it stands in a run folder's name: a string without quotes and with `_` as `-` (`_`
/// separates the keys), an array's items joined by `+`, at most [`MAX_NAME_VALUE`] characters.
fn value_name(v: &toml::Value) -> String {
    let raw = match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(x) => format!("{x:?}"),
        toml::Value::Array(a) => a.iter().map(value_name).collect::<Vec<_>>().join("+"),
        other => other.to_string(),
    };
    let mut s = name_part(&raw.replace('_', "-"));
    if s.chars().count() > MAX_NAME_VALUE {
        s = s.chars().take(MAX_NAME_VALUE).collect();
    }
    if s.is_empty() {
        "-".into()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = "[run]\nsteps = 10\n[domain]\ncells = [4, 4, 4]\n";

    fn sweep(extra: &str) -> Result<Option<Sweep>, Vec<Finding>> {
        Sweep::parse(&format!("{BASE}{extra}"), "s.toml")
    }

    #[test]
    fn a_grid_varies_the_first_key_slowest_and_names_its_folders() {
        let s =
            sweep("[sweep.values]\n\"run.steps\" = [10, 20]\nrun.csv_every_steps = [1, 2, 5]\n")
                .unwrap()
                .unwrap();
        let c = s.combinations("s.toml").unwrap();
        let names: Vec<&str> = c.iter().map(|c| c.folder.as_str()).collect();
        assert_eq!(
            names,
            [
                "run_000_steps=10_csv_every_steps=1",
                "run_001_steps=10_csv_every_steps=2",
                "run_002_steps=10_csv_every_steps=5",
                "run_003_steps=20_csv_every_steps=1",
                "run_004_steps=20_csv_every_steps=2",
                "run_005_steps=20_csv_every_steps=5",
            ]
        );
        let doc: toml::Table = toml::from_str(&c[4].text).unwrap();
        assert_eq!(doc["run"]["steps"].as_integer(), Some(20));
        assert_eq!(doc["run"]["csv_every_steps"].as_integer(), Some(2));
        assert!(doc.get("sweep").is_none());
        assert_eq!(c[4].values[1], ("run.csv_every_steps".into(), "2".into()));
    }

    #[test]
    fn zip_pairs_the_lists_and_needs_one_length() {
        let s = sweep(
            "[sweep]\nmode = \"zip\"\n[sweep.values]\n\"run.steps\" = [10, 20]\n\
             \"fluid.tau\" = [0.6, 0.8]\n",
        )
        .unwrap()
        .unwrap();
        let c = s.combinations("s.toml").unwrap();
        assert_eq!(c.len(), 2);
        assert_eq!(c[1].folder, "run_001_steps=20_tau=0.8");
        let e = sweep(
            "[sweep]\nmode = \"zip\"\n[sweep.values]\n\"run.steps\" = [10, 20]\n\
             \"fluid.tau\" = [0.6]\n",
        )
        .unwrap_err();
        assert!(e[0].message.contains("one length"), "{e:?}");
        assert_eq!(e[0].line, Some(9));
    }

    #[test]
    fn bad_paths_and_lists_are_refused_with_their_line() {
        let e = sweep(
            "[sweep]\nmod = \"grid\"\n[sweep.values]\nseed = [1, 2]\n\"fluid.tau\" = 0.6\n\
             \"obstacle.radius_m\" = [1e-4]\n\"run.steps\" = []\n\"run.csv_every_steps\" = [1, 1]\n",
        )
        .unwrap_err();
        let text: Vec<String> = e.iter().map(|f| f.to_string()).collect();
        let has = |a: &str, b: &str| text.iter().any(|t| t.contains(a) && t.contains(b));
        assert!(has("s.toml:6:1: sweep.mod:", "`sweep.mode`"), "{text:?}");
        assert!(
            has(":8:1: sweep.values.seed:", "`deposit.seed`"),
            "{text:?}"
        );
        assert!(
            has(":9:1: sweep.values.fluid.tau:", "expected an array"),
            "{text:?}"
        );
        assert!(has(":10:1:", "`obstacle[0]`"), "{text:?}");
        assert!(has(":11:1:", "empty"), "{text:?}");
        assert!(has(":12:1:", "given twice"), "{text:?}");
        assert_eq!(e.len(), 6, "{text:?}");
    }

    #[test]
    fn indexed_paths_set_one_table_of_an_array_and_a_missing_one_is_reported() {
        let doc = format!(
            "{BASE}[[obstacle]]\nshape = \"sphere\"\ncenter_m = [0.0, 0.0, 0.0]\nradius_m = 1.0\n\
             [sweep.values]\n\"obstacle[0].radius_m\" = [2.0, 3.0]\n"
        );
        let s = Sweep::parse(&doc, "s.toml").unwrap().unwrap();
        let c = s.combinations("s.toml").unwrap();
        let t: toml::Table = toml::from_str(&c[1].text).unwrap();
        assert_eq!(t["obstacle"][0]["radius_m"].as_float(), Some(3.0));
        let doc = doc.replace("obstacle[0]", "obstacle[1]");
        let e = Sweep::parse(&doc, "s.toml")
            .unwrap()
            .unwrap()
            .combinations("s.toml")
            .unwrap_err();
        assert!(e[0].message.contains("has 1 [[obstacle]] table"), "{e:?}");
    }

    #[test]
    fn a_file_without_sweep_is_none_and_folder_names_are_plain() {
        assert!(sweep("").unwrap().is_none());
        assert!(!is_sweep(BASE) && is_sweep(&format!("{BASE}[sweep]\n")));
        assert_eq!(
            value_name(&toml::Value::String("a b/c_d".into())),
            "a-b-c-d"
        );
        let v: toml::Value =
            toml::from_str::<toml::Table>("v = [0.0, -1.5, 2e-5]").unwrap()["v"].clone();
        assert_eq!(value_name(&v), "0.0+-1.5+2e-5");
    }
}
