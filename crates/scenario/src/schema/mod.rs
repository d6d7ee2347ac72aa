//! The scenario schema as data: every key with its type, unit, default and allowed range.
//!
//! `quicksand check` walks a scenario against this schema to report every problem at once (serde
//! stops at the first), and `docs/scenario.md` is generated from it ([`reference_markdown`]). A
//! test serialises a fully populated [`crate::scenario::Scenario`] and requires every key it
//! produces to be listed here, and another parses a document containing every key listed here,
//! so the schema, the reader and the reference cannot drift apart.

use std::fmt::Write as _;

mod element_test;
mod fluid;
mod grains;
mod soil;

pub use element_test::element_test_schema;

/// What values a numeric key accepts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// Any finite number.
    Finite,
    /// A finite number > 0.
    Positive,
    /// A finite number >= 0.
    NonNegative,
    /// A finite number strictly above the bound.
    Above(f64),
    /// A finite number strictly between the two bounds.
    Between(f64, f64),
}

impl Range {
    /// `true` if `v` is allowed.
    pub fn allows(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Range::Finite => true,
                Range::Positive => v > 0.0,
                Range::NonNegative => v >= 0.0,
                Range::Above(b) => v > b,
                Range::Between(lo, hi) => v > lo && v < hi,
            }
    }

    /// The range in words, as printed in messages and the reference.
    pub fn describe(self) -> String {
        match self {
            Range::Finite => "any finite number".into(),
            Range::Positive => "> 0".into(),
            Range::NonNegative => ">= 0".into(),
            Range::Above(b) => format!("> {b}"),
            Range::Between(lo, hi) => format!("> {lo} and < {hi}"),
        }
    }
}

/// The type of a key's value.
#[derive(Debug, Clone)]
pub enum Kind {
    /// A whole number >= `min`.
    Integer {
        /// Smallest allowed value.
        min: u64,
    },
    /// A number (TOML integer or float).
    Number(Range),
    /// Three numbers `[x, y, z]`, each in the range.
    Vector3(Range),
    /// Any number of numbers `[a, b, ..]`, each in the range.
    NumberList(Range),
    /// Three whole numbers `[nx, ny, nz]`, each >= `min`.
    Integer3 {
        /// Smallest allowed value of each.
        min: u64,
    },
    /// A table (section or inline table) of named keys.
    Table(Vec<Field>),
    /// A table whose `tag` key (a string) selects which other keys it takes.
    Tagged {
        /// The selecting key, e.g. `kind`.
        tag: &'static str,
        /// The possible values of the tag.
        variants: Vec<Variant>,
    },
    /// An array of tables (`[[obstacle]]`), each of the inner kind.
    TableArray(Box<Kind>),
    /// A string (e.g. a file path).
    Text,
    /// `true` or `false`.
    Boolean,
    /// One of a fixed list of strings.
    Choice(&'static [&'static str]),
}

impl Kind {
    /// The type in words.
    pub fn describe(&self) -> String {
        match self {
            Kind::Integer { .. } => "integer".into(),
            Kind::Number(_) => "number".into(),
            Kind::Vector3(_) => "array of 3 numbers".into(),
            Kind::NumberList(_) => "array of numbers".into(),
            Kind::Integer3 { .. } => "array of 3 integers".into(),
            Kind::Table(_) => "table".into(),
            Kind::Tagged { tag, .. } => format!("table selected by `{tag}`"),
            Kind::TableArray(_) => "array of tables".into(),
            Kind::Text => "string".into(),
            Kind::Boolean => "boolean".into(),
            Kind::Choice(_) => "string".into(),
        }
    }

    /// The allowed range in words, for leaves.
    pub fn allowed(&self) -> String {
        match self {
            Kind::Integer { min } | Kind::Integer3 { min } => format!(">= {min}"),
            Kind::Number(r) | Kind::Vector3(r) | Kind::NumberList(r) => r.describe(),
            Kind::Tagged { variants, .. } => variants
                .iter()
                .map(|v| format!("\"{}\"", v.name))
                .collect::<Vec<_>>()
                .join(", "),
            Kind::Table(_) | Kind::TableArray(_) | Kind::Text => String::new(),
            Kind::Boolean => "true, false".into(),
            Kind::Choice(c) => c
                .iter()
                .map(|v| format!("\"{v}\""))
                .collect::<Vec<_>>()
                .join(", "),
        }
    }
}

/// One value of a tagged table's tag, and the keys it takes.
#[derive(Debug, Clone)]
pub struct Variant {
    /// The tag's value, e.g. `no_slip`.
    pub name: &'static str,
    /// What it means.
    pub doc: &'static str,
    /// The other keys of the table.
    pub fields: Vec<Field>,
}

/// Whether a key must be given.
#[derive(Debug, Clone, PartialEq)]
pub enum Presence {
    /// Must be given.
    Required,
    /// May be left out; the text is the default (as shown in the reference).
    Default(&'static str),
    /// Exactly one key of the named group must be given.
    OneOf(&'static str),
}

/// One key.
#[derive(Debug, Clone)]
pub struct Field {
    /// The key's name inside its table.
    pub name: &'static str,
    /// Its type.
    pub kind: Kind,
    /// SI unit ("-" for dimensionless, "" for tables).
    pub unit: &'static str,
    /// Required, defaulted or one of a group.
    pub presence: Presence,
    /// What it means (and, for defaults, why the default is what it is).
    pub doc: &'static str,
}

fn field(
    name: &'static str,
    kind: Kind,
    unit: &'static str,
    presence: Presence,
    doc: &'static str,
) -> Field {
    Field {
        name,
        kind,
        unit,
        presence,
        doc,
    }
}

/// The group of `fluid.dx_m` and `fluid.cells_per_length`.
pub const GROUP_RESOLUTION: &str = "resolution";
/// The group of `fluid.tau`, `fluid.dt_s` and `fluid.sound_speed_m_s`.
pub const GROUP_TIME: &str = "time scale";

fn face(which: &'static str) -> Field {
    Field {
        name: which,
        kind: Kind::Tagged {
            tag: "kind",
            variants: vec![
                Variant {
                    name: "periodic",
                    doc: "wraps onto the opposite face; set both faces of an axis",
                    fields: vec![],
                },
                Variant {
                    name: "no_slip",
                    doc: "resting wall (half-way bounce-back)",
                    fields: vec![],
                },
                Variant {
                    name: "moving_wall",
                    doc: "wall moving in its own plane (bounce-back with Ladd's correction)",
                    fields: vec![field(
                        "velocity_m_s",
                        Kind::Vector3(Range::Finite),
                        "m/s",
                        Presence::Required,
                        "wall velocity; the component normal to the face must be 0",
                    )],
                },
                Variant {
                    name: "pressure",
                    doc: "open face at a fixed pressure (a drained surface)",
                    fields: vec![field(
                        "excess_pressure_pa",
                        Kind::Number(Range::Finite),
                        "Pa",
                        Presence::Required,
                        "pressure above the reference pressure; 0 keeps the reference",
                    )],
                },
            ],
        },
        unit: "",
        presence: Presence::Default("{ kind = \"periodic\" }"),
        doc: "boundary of the face; default periodic, the usual choice for the lateral faces \
              of a deposit",
    }
}

/// The whole scenario schema: the top-level sections, in the order of the reference.
pub fn scenario_schema() -> Vec<Field> {
    vec![
        fluid::run(),
        fluid::domain(),
        fluid::fluid(),
        fluid::obstacle(),
        grains::grains(),
        grains::grain(),
        grains::coupling(),
        soil::deposit(),
        soil::shaking(),
        soil::centrifuge(),
        grains::probe(),
    ]
}

/// `[sweep]`: the keys a sweep varies (`crate::sweep`). Not a section of the scenario itself:
/// each run's document is written without it.
pub fn sweep_section() -> Field {
    field(
        crate::sweep::SWEEP_SECTION,
        Kind::Table(vec![
            field(
                "mode",
                Kind::Choice(&["grid", "zip"]),
                "",
                Presence::Default("\"grid\""),
                "grid: every combination of the value lists, the first key varying slowest; \
                 zip: the i-th values of all lists together (the lists of one length)",
            ),
            field(
                "values",
                Kind::Table(vec![]),
                "",
                Presence::Required,
                "the swept keys: each key a dotted path of this document (quoted, \
                 `\"deposit.seed\"`, or as nested keys; an array of tables by index, \
                 `\"obstacle[0].radius_m\"`), each value the list of values it takes, of the \
                 key's own type and range",
            ),
        ]),
        "",
        Presence::Default("none"),
        "a sweep: the scenario is run once per combination of the listed values, each run in \
         its own folder of the output folder (docs/user-guide.md, \"Sweeps\")",
    )
}

/// One part of a dotted key path: a key name and, inside an array of tables, an index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KeyPart {
    /// The key's name.
    pub name: String,
    /// The table of an array of tables (`obstacle[1]`: 1), 0-based.
    pub index: Option<usize>,
}

/// Splits a dotted path (`fluid.tau`, `obstacle[1].radius_m`) into its parts; an empty part or
/// a malformed index is an error (in words).
pub fn parse_key_path(path: &str) -> Result<Vec<KeyPart>, String> {
    let mut parts = Vec::new();
    for raw in path.split('.') {
        let (name, index) = match raw.split_once('[') {
            Some((n, rest)) => match rest.strip_suffix(']').map(str::parse::<usize>) {
                Some(Ok(i)) => (n, Some(i)),
                _ => {
                    return Err(format!(
                        "`{raw}` in `{path}`: write an index of an array of tables as \
                         `name[0]`"
                    ))
                }
            },
            None => (raw, None),
        };
        if name.is_empty() {
            return Err(format!(
                "`{path}` has an empty part: write a dotted key path such as `fluid.tau`"
            ));
        }
        parts.push(KeyPart {
            name: name.to_string(),
            index,
        });
    }
    Ok(parts)
}

/// The schema's field at `parts`, or why there is none (with the nearest valid path). Inside a
/// table selected by a tag (`kind`), the tag and the keys of every variant are known here; which
/// variant is chosen is checked with the whole document.
pub fn find_key(parts: &[KeyPart]) -> Result<Field, String> {
    find_key_in(&scenario_schema(), parts)
}

/// [`find_key`] in the document schema `root` (e.g. [`element_test_schema`] for an
/// element-test scenario).
pub fn find_key_in(root: &[Field], parts: &[KeyPart]) -> Result<Field, String> {
    let mut fields = root.to_vec();
    let mut done = String::new();
    for (i, part) in parts.iter().enumerate() {
        let last = i + 1 == parts.len();
        let Some(f) = fields.iter().find(|f| f.name == part.name).cloned() else {
            return Err(unknown_path(root, &done, &part.name, &fields));
        };
        let here = format!("{done}{}", part.name);
        let kind = match (&f.kind, part.index) {
            (Kind::TableArray(inner), Some(_)) => inner.as_ref().clone(),
            (Kind::TableArray(_), None) if !last => {
                return Err(format!(
                    "`{here}` is an array of tables: name one of them by its index, e.g. \
                     `{here}[0]`"
                ))
            }
            (_, Some(_)) => {
                return Err(format!(
                    "`{here}` is not an array of tables and takes no index"
                ))
            }
            (k, None) => k.clone(),
        };
        if last {
            return Ok(f);
        }
        fields = match kind {
            Kind::Table(inner) => inner,
            Kind::Tagged { tag, variants } => {
                let mut all = vec![field(tag, Kind::Text, "", Presence::Required, "")];
                for v in variants {
                    for vf in v.fields {
                        if !all.iter().any(|a| a.name == vf.name) {
                            all.push(vf);
                        }
                    }
                }
                all
            }
            other => {
                return Err(format!(
                    "`{here}` is a key of its own ({}), with no keys inside",
                    other.describe()
                ))
            }
        };
        done = match part.index {
            Some(j) => format!("{here}[{j}]."),
            None => format!("{here}."),
        };
    }
    Err("an empty key path".into())
}

/// The message of an unknown key `name` after the path `done`: the key of that name elsewhere
/// in the document schema `root`, else the nearest at this level.
fn unknown_path(root: &[Field], done: &str, name: &str, fields: &[Field]) -> String {
    let table = if done.is_empty() {
        "at the top level of the scenario".to_string()
    } else {
        format!("in [{}]", done.trim_end_matches('.'))
    };
    let mut msg = format!("`{done}{name}` is not a key of the scenario: no `{name}` {table}");
    let mut rows = Vec::new();
    flatten(root, "", None, &mut rows);
    let elsewhere: Vec<String> = rows
        .into_iter()
        .filter(|r| r.path.rsplit(['.', ']']).next() == Some(name))
        .map(|r| r.path.replace("[]", "[0]"))
        .collect();
    let names: Vec<&str> = fields.iter().map(|f| f.name).collect();
    if !elsewhere.is_empty() {
        let list: Vec<String> = elsewhere.iter().map(|p| format!("`{p}`")).collect();
        msg.push_str(&format!("; did you mean {}?", list.join(" or ")));
    } else if let Some(n) = crate::check::nearest(name, &names) {
        msg.push_str(&format!("; did you mean `{done}{n}`?"));
    } else if !names.is_empty() {
        msg.push_str(&format!(" (allowed: {})", names.join(", ")));
    }
    msg
}

/// One row of the flattened reference: a key path with what it accepts.
#[derive(Debug, Clone)]
pub struct KeyRow {
    /// Dotted path, e.g. `fluid.collision.magic`; `[]` marks an array of tables.
    pub path: String,
    /// Only when the enclosing tag has this value, e.g. `kind = "moving_wall"`.
    pub when: Option<String>,
    /// Type in words.
    pub kind: String,
    /// Unit.
    pub unit: &'static str,
    /// Default, "required" or "one of ...".
    pub default: String,
    /// Allowed values.
    pub allowed: String,
    /// Meaning.
    pub doc: &'static str,
}

/// Every key path of the schema, in document order.
pub fn key_rows() -> Vec<KeyRow> {
    let mut rows = Vec::new();
    let schema = scenario_schema();
    flatten(&schema, "", None, &mut rows);
    rows
}

fn presence_text(f: &Field, siblings: &[Field]) -> String {
    match &f.presence {
        Presence::Required => "required".into(),
        Presence::Default(d) => d.to_string(),
        Presence::OneOf(g) => {
            let names: Vec<&str> = siblings
                .iter()
                .filter(|s| s.presence == Presence::OneOf(g))
                .map(|s| s.name)
                .collect();
            format!("exactly one of {}", names.join(", "))
        }
    }
}

fn flatten(fields: &[Field], prefix: &str, when: Option<String>, rows: &mut Vec<KeyRow>) {
    for f in fields {
        let path = format!("{prefix}{}", f.name);
        rows.push(KeyRow {
            path: path.clone(),
            when: when.clone(),
            kind: f.kind.describe(),
            unit: f.unit,
            default: presence_text(f, fields),
            allowed: f.kind.allowed(),
            doc: f.doc,
        });
        flatten_kind(&f.kind, &path, when.clone(), rows);
    }
}

fn flatten_kind(kind: &Kind, path: &str, when: Option<String>, rows: &mut Vec<KeyRow>) {
    match kind {
        Kind::Table(inner) => flatten(inner, &format!("{path}."), when, rows),
        Kind::Tagged { tag, variants } => {
            for v in variants {
                let w = format!("{tag} = \"{}\"", v.name);
                flatten(&v.fields, &format!("{path}."), Some(w), rows);
            }
        }
        Kind::TableArray(inner) => flatten_kind(inner, &format!("{path}[]"), when, rows),
        _ => {}
    }
}

/// The scenario reference page (`docs/scenario.md`), generated from the schema.
pub fn reference_markdown() -> String {
    let mut s = String::new();
    s.push_str(
        "# Scenario reference\n\n\
         <!-- Generated from crates/scenario/src/schema by `quicksand check --reference`; a test \
         fails when this file differs from the schema. -->\n\n\
         A scenario is one TOML file. Every quantity is in SI units with the unit in the key's \
         name; unknown keys are refused (with the nearest valid key suggested). \
         `quicksand check FILE` validates a file and prints what it derives.\n\n\
         Rules across keys:\n\n\
         - exactly one of `fluid.dx_m` and `fluid.cells_per_length`;\n\
         - exactly one of `fluid.tau`, `fluid.dt_s` and `fluid.sound_speed_m_s`;\n\
         - the derived tau must be > 0.5 and the Mach number `max_velocity_m_s / c_s` at most \
         0.3 (warned above 0.1; with BGK, tau below 0.51 is warned);\n\
         - a periodic face needs the opposite face periodic too;\n\
         - a moving wall moves in its own plane (the normal velocity component is 0);\n\
         - a box obstacle has `max_m >= min_m` along every axis.\n\n",
    );
    let mut schema = scenario_schema();
    schema.push(sweep_section());
    for section in &schema {
        let header = match section.kind {
            Kind::TableArray(_) => format!("[[{}]]", section.name),
            _ => format!("[{}]", section.name),
        };
        let _ = writeln!(s, "## `{header}`\n\n{}.\n", capitalise(section.doc));
        key_table(&mut s, section);
    }
    s.push_str(
        "## Element tests\n\n\
         A scenario with an `[element_test]` section is a DEM-only laboratory test of the \
         prepared sand: it has `[element_test]`, `[grains]` (the material; its gravity acts \
         during the deposition only) and `[deposit]` (the preparation; the cell's lateral size \
         is `element_test.cell_length_m`, and a submerged deposition uses water's density, \
         1000 kg/m^3), and no `[run]`, `[domain]` or `[fluid]`.\n\n",
    );
    key_table(&mut s, &element_test::element_test());
    s
}

/// The reference table of one section's keys.
fn key_table(s: &mut String, section: &Field) {
    let _ = writeln!(
        s,
        "| key | when | type | unit | default | allowed | meaning |\n|---|---|---|---|---|---|---|"
    );
    let mut rows = Vec::new();
    flatten_kind(&section.kind, section.name, None, &mut rows);
    for r in rows {
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} | {} | {} | {} |",
            r.path,
            r.when
                .as_deref()
                .map(|w| format!("`{w}`"))
                .unwrap_or_default(),
            r.kind,
            r.unit,
            if r.default.starts_with('{') || r.default.starts_with('[') {
                format!("`{}`", r.default)
            } else {
                r.default
            },
            r.allowed.replace('|', "/"),
            r.doc
        );
    }
    s.push('\n');
}

fn capitalise(t: &str) -> String {
    let mut c = t.chars();
    match c.next() {
        Some(f) => f.to_uppercase().chain(c).collect(),
        None => String::new(),
    }
}
