//! The PNG figure of a sweep of element tests: the cyclic stress ratio CSR against the number of
//! cycles to liquefaction N_L on a logarithmic N axis, each run a point (the scatter over seeds
//! at one CSR shows as points side by side) and each fitted curve CSR = a N^-b a line over the
//! runs' range of N, in the style of [`crate::plots`] (the same canvas, embedded font and
//! palette).

use std::path::Path;

use plotters::prelude::*;

use crate::plots::{palette, plottable, range, render, ticks, title, Area, Drawn, FONT, LABELS};
use crate::OutputError;

/// Width of the figure (px).
pub const WIDTH_PX: u32 = 1000;
/// Height of the figure (px).
pub const HEIGHT_PX: u32 = 700;
/// Width of the legend column (px): wide enough for the fitted law.
const LEGEND_PX: u32 = 300;
/// Points along each fitted curve.
const CURVE_POINTS: usize = 120;

/// One set of runs: its points and, when fitted, the curve through them.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveSeries {
    /// Legend label, e.g. `N_L by r_u`.
    pub label: String,
    /// `(N_L, CSR)` of each run (cycles, -); non-finite and non-positive N are left out.
    pub points: Vec<(f64, f64)>,
    /// The fitted `(a, b)` of CSR = a N^-b, if any.
    pub fit: Option<(f64, f64)>,
}

/// Writes the CSR-N_L figure of `series` to `path` (atomically). Fails with
/// [`OutputError::Plot`] when no series has a point to draw.
pub fn write_csr_n_plot(path: &Path, series: &[CurveSeries]) -> Result<(), OutputError> {
    let usable = |&(n, c): &(f64, f64)| plottable(n) && plottable(c) && n > 0.0;
    let ns: Vec<f64> = series
        .iter()
        .flat_map(|s| s.points.iter().filter(|p| usable(p)).map(|p| p.0))
        .collect();
    if ns.is_empty() {
        return Err(OutputError::Plot {
            path: path.to_path_buf(),
            message: "no run has a finite number of cycles to liquefaction".into(),
        });
    }
    let lo = ns.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = ns.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // A decade either side of a single N, else a fifth of the span in log space.
    let pad = if hi > lo { (hi / lo).powf(0.2) } else { 10.0 };
    let x_range = (lo / pad, hi * pad);
    // The curves over the runs' span of N (the whole axis for a single N), so that the axis
    // scales to the data rather than to the curve's far ends.
    let span = if hi > lo { (lo, hi) } else { x_range };
    let curves: Vec<Vec<(f64, f64)>> = series
        .iter()
        .map(|s| match s.fit {
            Some((a, b)) => (0..CURVE_POINTS)
                .map(|i| {
                    let t = i as f64 / (CURVE_POINTS - 1) as f64;
                    let n = span.0 * (span.1 / span.0).powf(t);
                    (n, a * n.powf(-b))
                })
                .filter(|p| plottable(p.1))
                .collect(),
            None => Vec::new(),
        })
        .collect();
    let y_range = range(
        series
            .iter()
            .flat_map(|s| s.points.iter().filter(|p| usable(p)).map(|p| p.1))
            .chain(curves.iter().flatten().map(|p| p.1)),
        &[],
    );
    render(path, WIDTH_PX, HEIGHT_PX, |root| {
        draw(root, series, &curves, x_range, y_range)
    })
}

/// The values `m 10^k` (m of `mantissas`) within `(lo, hi)`; the labelled ones (mantissas 1, 2,
/// 5) thinned to the decades when there would be more than [`LABELS`], and the range's ends
/// when fewer than two fall inside.
fn log_ticks((lo, hi): (f64, f64), mantissas: &[f64]) -> Vec<f64> {
    if !(lo > 0.0 && hi > lo && lo.is_finite() && hi.is_finite()) {
        return Vec::new();
    }
    let mut v = Vec::new();
    for k in lo.log10().floor() as i32..=hi.log10().ceil() as i32 {
        for m in mantissas {
            let x = m * 10f64.powi(k);
            if x >= lo && x <= hi {
                v.push(x);
            }
        }
    }
    if mantissas.len() > 3 {
        return v;
    }
    if v.len() > LABELS {
        v.retain(|x| (x.log10() - x.log10().round()).abs() < 1e-9);
    }
    if v.len() < 2 {
        v = vec![lo, hi];
    }
    v
}

/// A tick label of the log axis: three significant digits, no trailing zeros.
fn log_tick(v: &f64) -> String {
    if !v.is_finite() || *v <= 0.0 {
        return String::new();
    }
    let digits = (2 - v.log10().floor() as i32).max(0) as usize;
    let t = format!("{v:.digits$}");
    if t.contains('.') {
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        t
    }
}

fn draw(
    root: &Area<'_>,
    series: &[CurveSeries],
    curves: &[Vec<(f64, f64)>],
    x_range: (f64, f64),
    y_range: (f64, f64),
) -> Drawn {
    let body = title(
        root,
        "Cyclic resistance: CSR against cycles to liquefaction N_L",
    )?;
    let (w, _) = body.dim_in_pixel();
    let (plot, key) = body.split_horizontally(w.saturating_sub(LEGEND_PX));
    let mut chart = ChartBuilder::on(&plot)
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(78)
        .build_cartesian_2d(
            (x_range.0..x_range.1)
                .log_scale()
                .with_key_points(log_ticks(x_range, &[1.0, 2.0, 5.0]))
                .with_light_points(log_ticks(
                    x_range,
                    &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0],
                )),
            y_range.0..y_range.1,
        )?;
    let fy = ticks(y_range, LABELS);
    chart
        .configure_mesh()
        .x_desc("cycles to liquefaction N_L (log scale)")
        .y_desc("cyclic stress ratio CSR = τ_cyc / σ'v0 (-)")
        .x_labels(LABELS)
        .y_labels(LABELS)
        .x_label_formatter(&log_tick)
        .y_label_formatter(&fy)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .draw()?;
    let n = series.len();
    let mut entries = Vec::new();
    for (i, (s, curve)) in series.iter().zip(curves).enumerate() {
        let colour = palette(i, n);
        let points: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|&(x, y)| plottable(x) && plottable(y) && x > 0.0)
            .collect();
        chart.draw_series(points.iter().map(|&p| Circle::new(p, 5, colour.filled())))?;
        entries.push((format!("{} ({} runs)", s.label, points.len()), colour));
        if let (Some((a, b)), false) = (s.fit, curve.is_empty()) {
            chart.draw_series(LineSeries::new(
                curve.iter().copied(),
                colour.stroke_width(2),
            ))?;
            entries.push((format!("fit: CSR = {a:.3} N^-{b:.3}"), colour));
        }
    }
    crate::plots::legend(&key, "runs and fits", &entries)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_figure_is_written_with_points_and_curves_and_refused_without_points() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("csr_n.png");
        let (a, b) = (0.45, 0.34);
        let points: Vec<(f64, f64)> = [2.0f64, 2.4, 6.0, 7.5, 30.0]
            .iter()
            .map(|&n| (n, a * n.powf(-b)))
            .collect();
        let series = [
            CurveSeries {
                label: "N_L by r_u".into(),
                points: points.clone(),
                fit: Some((a, b)),
            },
            CurveSeries {
                label: "N_L by strain".into(),
                points: vec![(3.0, 0.3), (f64::NAN, 0.2), (-1.0, 0.1)],
                fit: None,
            },
        ];
        write_csr_n_plot(&path, &series).unwrap();
        let png = std::fs::read(&path).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        let decoder = png::Decoder::new(png.as_slice());
        let info = decoder.read_info().unwrap();
        assert_eq!(
            (info.info().width, info.info().height),
            (WIDTH_PX, HEIGHT_PX)
        );
        let one = [CurveSeries {
            label: "one".into(),
            points: vec![(5.0, 0.2)],
            fit: None,
        }];
        write_csr_n_plot(&path, &one).unwrap();
        let none = [CurveSeries {
            label: "none".into(),
            points: vec![(f64::INFINITY, 0.2)],
            fit: Some((0.4, 0.3)),
        }];
        let e = write_csr_n_plot(&path, &none).unwrap_err().to_string();
        assert!(e.contains("no run has a finite number"), "{e}");
    }

    #[test]
    fn log_ticks_run_one_two_five_and_thin_to_decades() {
        assert_eq!(
            log_ticks((1.5, 60.0), &[1.0, 2.0, 5.0]),
            [2.0, 5.0, 10.0, 20.0, 50.0]
        );
        let wide = log_ticks((0.5, 2e5), &[1.0, 2.0, 5.0]);
        assert_eq!(wide.len(), 6);
        assert!((wide[0] - 1.0).abs() < 1e-12 && (wide[5] - 1e5).abs() < 1e-6);
        assert_eq!(log_ticks((3.0, 4.0), &[1.0, 2.0, 5.0]), [3.0, 4.0]);
        assert!(log_ticks((0.0, 4.0), &[1.0]).is_empty());
    }

    #[test]
    fn log_ticks_read_plainly() {
        assert_eq!(log_tick(&1.0), "1");
        assert_eq!(log_tick(&20.0), "20");
        assert_eq!(log_tick(&0.5), "0.5");
        assert_eq!(log_tick(&1234.0), "1234");
        assert_eq!(log_tick(&0.0), "");
    }
}
