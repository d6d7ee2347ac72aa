//! The combined outputs of a finished sweep:
//!
//! - `sweep_results.csv`: one row per run, in index order: `index`, `folder`, the swept values
//!   (as TOML text), then every number of the run's `summary.json` under its flattened key
//!   (`final_state.superficial_velocity_m_s[0]`, `shaking.settlement_m`; prefixed `summary.`
//!   where it would repeat a column before it); the columns are the union over the runs in the
//!   order they first appear, a run without one leaves it empty;
//! - `sweep_summary.json`: the runs and swept keys, and, when the rows carry a CSR column
//!   ([`CSR_KEY`]) and a cycles-to-liquefaction column ([`N_RU_KEY`], [`N_STRAIN_KEY`]), per
//!   criterion the fit CSR = a N_L^-b ([`fit_power_law`]) and the scatter of N_L at each CSR;
//! - `csr_n_liquefaction.png`: CSR against N_L on a log N axis, the runs' points and the
//!   fitted curves, when a curve was fitted.
//!
//! A column is found by its flattened key or, when no key is exactly that, by the one key whose
//! last part it is (`element_test.csr`).

use std::path::Path;

use quicksand_output::atomic::write_atomic;
use quicksand_output::sweep_plot::{write_csr_n_plot, CurveSeries};
use quicksand_scenario::sweep::Combination;
use serde::Serialize;
use serde_json::{Number, Value};

use super::fit::{fit_power_law, scatter_by_csr, PowerLawFit, Scatter};
use crate::RunError;

/// The combined table.
pub const RESULTS_FILE: &str = "sweep_results.csv";
/// The summary with the fits.
pub const SUMMARY_FILE: &str = "sweep_summary.json";
/// The CSR-N_L figure.
pub const CURVE_PLOT_FILE: &str = "csr_n_liquefaction.png";
/// The summary key of the cyclic stress ratio tau_cyc / sigma'_v0 (-).
pub const CSR_KEY: &str = "csr";
/// The summary key of the cycles to liquefaction by the r_u criterion.
pub const N_RU_KEY: &str = "n_cycles_liquefaction_ru";
/// The summary key of the cycles to liquefaction by the strain criterion.
pub const N_STRAIN_KEY: &str = "n_cycles_liquefaction_strain";

/// One criterion's curve.
#[derive(Debug, Clone, Serialize)]
pub struct Curve {
    /// `r_u` or `strain`.
    pub criterion: &'static str,
    /// The column of N_L in `sweep_results.csv`.
    pub n_column: String,
    /// CSR = a N_L^-b over the runs that liquefied, `None` with fewer than two distinct N_L.
    pub fit: Option<PowerLawFit>,
    /// N_L at each CSR.
    pub scatter: Vec<Scatter>,
}

/// What `sweep_summary.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct SweepSummary {
    /// Runs in the sweep.
    pub runs: usize,
    /// The swept key paths.
    pub keys: Vec<String>,
    /// Columns of `sweep_results.csv`.
    pub columns: Vec<String>,
    /// The column of the CSR, when the runs report one.
    pub csr_column: Option<String>,
    /// The CSR-N_L curves, one per criterion the runs report.
    pub curves: Vec<Curve>,
}

/// Every number of a JSON value under its flattened key: objects by `.`, arrays by `[i]`;
/// strings, booleans and nulls are left out.
pub fn flatten_numbers(v: &Value, prefix: &str, out: &mut Vec<(String, Number)>) {
    match v {
        Value::Number(n) => out.push((prefix.to_string(), n.clone())),
        Value::Object(m) => {
            for (k, x) in m {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten_numbers(x, &key, out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                flatten_numbers(x, &format!("{prefix}[{i}]"), out);
            }
        }
        _ => {}
    }
}

/// The column named `name`, or the one column whose last part it is.
fn find_column(columns: &[String], name: &str) -> Option<String> {
    if columns.iter().any(|c| c == name) {
        return Some(name.to_string());
    }
    let ends: Vec<&String> = columns
        .iter()
        .filter(|c| c.rsplit('.').next() == Some(name))
        .collect();
    match ends.as_slice() {
        [one] => Some((*one).clone()),
        _ => None,
    }
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Reads each run's `summary.json` in `out` and writes the combined files (module docs);
/// returns their names and the summary.
pub fn combine(
    out: &Path,
    runs: &[Combination],
    keys: &[String],
) -> Result<(Vec<String>, SweepSummary), RunError> {
    let mut rows: Vec<Vec<(String, Number)>> = Vec::with_capacity(runs.len());
    for run in runs {
        let path = out.join(&run.folder).join("summary.json");
        let text = std::fs::read_to_string(&path).map_err(|source| RunError::File {
            action: "cannot read",
            path: path.clone(),
            source,
        })?;
        let v: Value = serde_json::from_str(&text).map_err(|e| RunError::File {
            action: "cannot read",
            path: path.clone(),
            source: std::io::Error::new(std::io::ErrorKind::InvalidData, e),
        })?;
        let mut row = Vec::new();
        flatten_numbers(&v, "", &mut row);
        rows.push(row);
    }
    let mut columns: Vec<String> = Vec::new();
    for row in &rows {
        for (k, _) in row {
            if !columns.contains(k) {
                columns.push(k.clone());
            }
        }
    }
    let mut csv = String::from("index,folder");
    for k in keys {
        csv.push(',');
        csv.push_str(&csv_field(k));
    }
    for k in &columns {
        csv.push(',');
        if keys.contains(k) || k == "index" || k == "folder" {
            csv.push_str("summary.");
        }
        csv.push_str(&csv_field(k));
    }
    csv.push('\n');
    let value = |row: &[(String, Number)], col: &str| {
        row.iter().find(|(k, _)| k == col).map(|(_, n)| n.clone())
    };
    for (run, row) in runs.iter().zip(&rows) {
        csv.push_str(&format!("{},{}", run.index, csv_field(&run.folder)));
        for (_, v) in &run.values {
            csv.push(',');
            csv.push_str(&csv_field(v));
        }
        for c in &columns {
            csv.push(',');
            if let Some(n) = value(row, c) {
                csv.push_str(&n.to_string());
            }
        }
        csv.push('\n');
    }
    write_atomic(&out.join(RESULTS_FILE), csv.as_bytes())?;
    let mut files = vec![RESULTS_FILE.to_string()];
    let number = |row: &[(String, Number)], col: &str| value(row, col).and_then(|n| n.as_f64());
    let csr_column = find_column(&columns, CSR_KEY);
    let mut curves = Vec::new();
    if let Some(csr) = &csr_column {
        for (criterion, key) in [("r_u", N_RU_KEY), ("strain", N_STRAIN_KEY)] {
            let Some(n_column) = find_column(&columns, key) else {
                continue;
            };
            let pairs: Vec<(f64, Option<f64>)> = rows
                .iter()
                .filter_map(|r| Some((number(r, csr)?, number(r, &n_column))))
                .collect();
            let points: Vec<(f64, f64)> =
                pairs.iter().filter_map(|&(c, n)| Some((n?, c))).collect();
            curves.push(Curve {
                criterion,
                fit: fit_power_law(&points),
                scatter: scatter_by_csr(&pairs),
                n_column,
            });
        }
    }
    let summary = SweepSummary {
        runs: runs.len(),
        keys: keys.to_vec(),
        columns,
        csr_column,
        curves,
    };
    let json = serde_json::to_string_pretty(&summary).expect("plain data serialises");
    write_atomic(&out.join(SUMMARY_FILE), json.as_bytes())?;
    files.push(SUMMARY_FILE.to_string());
    if summary.curves.iter().any(|c| c.fit.is_some()) {
        let series: Vec<CurveSeries> = summary
            .curves
            .iter()
            .map(|c| CurveSeries {
                label: format!("N_L by {}", c.criterion),
                points: rows
                    .iter()
                    .filter_map(|r| {
                        let csr = summary.csr_column.as_deref()?;
                        Some((number(r, &c.n_column)?, number(r, csr)?))
                    })
                    .collect(),
                fit: c.fit.map(|f| (f.a, f.b)),
            })
            .collect();
        write_csr_n_plot(&out.join(CURVE_PLOT_FILE), &series)?;
        files.push(CURVE_PLOT_FILE.to_string());
    }
    Ok((files, summary))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(index: usize, csr: f64, seed: u64) -> Combination {
        Combination {
            index,
            folder: format!("run_{index:03}_csr={csr}_seed={seed}"),
            values: vec![
                ("element_test.csr".into(), csr.to_string()),
                ("deposit.seed".into(), seed.to_string()),
            ],
            text: String::new(),
        }
    }

    #[test]
    fn runs_combine_into_one_table_a_fit_and_a_plot() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (0.5, 0.3);
        let mut runs = Vec::new();
        for (i, (csr, seed)) in [(0.1, 1), (0.1, 2), (0.2, 1), (0.2, 2), (0.4, 1)]
            .into_iter()
            .enumerate()
        {
            let c = run(i, csr, seed);
            std::fs::create_dir_all(dir.path().join(&c.folder)).unwrap();
            let n_l: f64 = (csr / a).powf(-1.0 / b) * if seed == 1 { 1.1 } else { 0.9 };
            let strain = if csr == 0.4 {
                Value::Null
            } else {
                Value::from(n_l * 1.2)
            };
            let summary = serde_json::json!({
                "element_test": { "csr": csr, "n_cycles_liquefaction_ru": n_l,
                                  "n_cycles_liquefaction_strain": strain, "kind": "text" },
                "history": [1, 2],
                "wall_s": 1.5,
            });
            std::fs::write(
                dir.path().join(&c.folder).join("summary.json"),
                summary.to_string(),
            )
            .unwrap();
            runs.push(c);
        }
        let keys = vec!["element_test.csr".to_string(), "deposit.seed".to_string()];
        let (files, s) = combine(dir.path(), &runs, &keys).unwrap();
        assert_eq!(files, [RESULTS_FILE, SUMMARY_FILE, CURVE_PLOT_FILE]);
        let csv = std::fs::read_to_string(dir.path().join(RESULTS_FILE)).unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(
            lines[0],
            "index,folder,element_test.csr,deposit.seed,summary.element_test.csr,\
             element_test.n_cycles_liquefaction_ru,element_test.n_cycles_liquefaction_strain,\
             history[0],history[1],wall_s"
        );
        assert_eq!(lines.len(), 6);
        assert!(lines[5].starts_with("4,run_004_csr=0.4_seed=1,0.4,1,0.4,"));
        assert!(lines[5].ends_with(",,1,2,1.5"), "{}", lines[5]);
        assert_eq!(s.csr_column.as_deref(), Some("element_test.csr"));
        let ru = &s.curves[0];
        let fit = ru.fit.unwrap();
        assert_eq!((ru.criterion, fit.points), ("r_u", 5));
        assert!(
            (fit.b - b).abs() < 0.05 && (fit.a / a - 1.0).abs() < 0.1,
            "{fit:?}"
        );
        assert_eq!(ru.scatter.len(), 3);
        assert_eq!(s.curves[1].fit.unwrap().points, 4);
        let json: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.path().join(SUMMARY_FILE)).unwrap())
                .unwrap();
        assert!(json["curves"][0]["fit"]["b"].as_f64().is_some());
        let png = std::fs::read(dir.path().join(CURVE_PLOT_FILE)).unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }

    #[test]
    fn runs_without_a_csr_get_the_table_and_no_curve() {
        let dir = tempfile::tempdir().unwrap();
        let c = run(0, 0.1, 1);
        std::fs::create_dir_all(dir.path().join(&c.folder)).unwrap();
        std::fs::write(
            dir.path().join(&c.folder).join("summary.json"),
            r#"{"a": {"b": 2}, "files": ["x"]}"#,
        )
        .unwrap();
        let (files, s) = combine(dir.path(), &[c], &[]).unwrap();
        assert_eq!(files, [RESULTS_FILE, SUMMARY_FILE]);
        assert!(s.curves.is_empty() && s.csr_column.is_none());
        assert!(!dir.path().join(CURVE_PLOT_FILE).exists());
    }
}
