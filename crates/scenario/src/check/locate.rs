//! Where a key stands in the scenario text: 1-based line and column from a byte offset or a
//! dotted key path, for every finding.

use std::ops::Range as Span;

use toml_edit::{ImDocument, Item, TableLike, Value};

/// 1-based line and column, where known.
pub(crate) type LineCol = (Option<usize>, Option<usize>);

pub(crate) fn line_col(text: &str, offset: usize) -> LineCol {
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
pub(super) fn locate(doc: &ImDocument<&str>, text: &str, path: &str) -> LineCol {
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
