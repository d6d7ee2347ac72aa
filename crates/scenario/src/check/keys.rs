//! The key rules: the document walked against the schema, reporting unknown keys (with the
//! nearest valid one), wrong types, missing keys, values out of range and the exactly-one-of
//! groups.

use std::ops::Range as Span;

use toml_edit::{Item, TableLike, Value};

use super::locate::line_col;
use super::Finding;
use crate::schema::{Field, Kind, Presence};

pub(super) struct Walker<'a> {
    pub(super) text: &'a str,
    pub(super) origin: &'a str,
    pub(super) problems: Vec<Finding>,
    /// Top-level keys not in the schema: refused, unless the reader accepts them (a section
    /// added to the reader before the schema), then a warning.
    pub(super) unknown_sections: Vec<(String, Finding)>,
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

    pub(super) fn table(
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
