//! PNG plots of a cyclic simple shear test's records (`quicksand_soil::element_test`), in the
//! style of the shaking run's plots: the stress paths, the shear stress-strain loops and the
//! pore-pressure ratio against the cycles.

use std::path::{Path, PathBuf};

use plotters::prelude::*;
use quicksand_soil::element_test::ShearSample;

use super::{dashed_hline, pieces, plottable, range, render, ticks, title, Area, Drawn};
use super::{FONT, HEIGHT_PX, LABELS, WIDTH_PX};
use crate::OutputError;

/// The files [`write_cyclic_simple_shear_plots`] writes, in order.
pub const CYCLIC_SIMPLE_SHEAR_PLOT_FILES: [&str; 3] = [
    "stress_path.png",
    "shear_stress_strain.png",
    "pore_pressure_ratio.png",
];

const LINE: RGBColor = RGBColor(31, 119, 180);

/// Writes [`CYCLIC_SIMPLE_SHEAR_PLOT_FILES`] into `dir` from the test's `samples`, with the r_u
/// limit `pore_pressure_ratio_limit` dashed; returns the paths. Fails with
/// [`OutputError::Plot`] when there are no records.
pub fn write_cyclic_simple_shear_plots(
    samples: &[ShearSample],
    pore_pressure_ratio_limit: f64,
    dir: &Path,
) -> Result<Vec<PathBuf>, OutputError> {
    if samples.is_empty() {
        return Err(OutputError::Plot {
            path: dir.to_path_buf(),
            message: "the test has no records".into(),
        });
    }
    std::fs::create_dir_all(dir).map_err(|source| OutputError::File {
        action: "cannot create folder",
        path: dir.to_path_buf(),
        source,
    })?;
    let kpa = |v: f64| v / 1e3;
    let mut written = Vec::with_capacity(CYCLIC_SIMPLE_SHEAR_PLOT_FILES.len());
    for name in CYCLIC_SIMPLE_SHEAR_PLOT_FILES {
        let path = dir.join(name);
        render(&path, WIDTH_PX, HEIGHT_PX, |root| match name {
            "stress_path.png" => {
                let body = title(root, "Effective stress paths (constant volume)")?;
                let (w, _) = body.dim_in_pixel();
                let (left, right) = body.split_horizontally(w / 2);
                panel(
                    &left,
                    "σ'v - τ",
                    "σ'v (kPa)",
                    "τ (kPa)",
                    samples
                        .iter()
                        .map(|s| (kpa(s.vertical_stress_pa), kpa(s.shear_stress_pa))),
                    &[],
                )?;
                panel(
                    &right,
                    "p' - q (contact stress of the specimen)",
                    "p' (kPa)",
                    "q (kPa)",
                    samples
                        .iter()
                        .map(|s| (kpa(s.mean_stress_pa), kpa(s.deviatoric_stress_pa))),
                    &[],
                )
            }
            "shear_stress_strain.png" => {
                let body = title(root, "Shear stress-strain loops")?;
                panel(
                    &body,
                    "",
                    "γ (%)",
                    "τ (kPa)",
                    samples
                        .iter()
                        .map(|s| (100.0 * s.shear_strain, kpa(s.shear_stress_pa))),
                    &[],
                )
            }
            _ => {
                let body = title(root, "Pore-pressure ratio r_u = 1 - σ'v / σ'v0")?;
                panel(
                    &body,
                    "",
                    "cycles N",
                    "r_u (-)",
                    samples.iter().map(|s| (s.cycles, s.pore_pressure_ratio)),
                    &[pore_pressure_ratio_limit],
                )
            }
        })?;
        written.push(path);
    }
    Ok(written)
}

/// One x-y panel of `points`, with dashed horizontal lines at `dashed`.
fn panel(
    area: &Area<'_>,
    caption: &str,
    x_desc: &str,
    y_desc: &str,
    points: impl Iterator<Item = (f64, f64)>,
    dashed: &[f64],
) -> Drawn {
    let pts: Vec<(f64, f64)> = points.collect();
    let x_range = range(pts.iter().filter(|p| plottable(p.1)).map(|p| p.0), &[]);
    let y_range = range(pts.iter().filter(|p| plottable(p.0)).map(|p| p.1), dashed);
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(78);
    if !caption.is_empty() {
        builder.caption(caption, (FONT, 17));
    }
    let mut chart = builder.build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)?;
    let (fx, fy) = (ticks(x_range, LABELS), ticks(y_range, LABELS));
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_labels(LABELS)
        .y_labels(LABELS)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .draw()?;
    for &y in dashed {
        dashed_hline(&mut chart, x_range, y, RGBColor(60, 60, 60))?;
    }
    // One-pixel lines: the paths turn back sharply (the stress path near zero effective
    // stress), and a wider stroke's mitred corners would spike far off the data.
    for piece in pieces(pts, y_range) {
        if piece.len() == 1 {
            chart.draw_series(piece.iter().map(|&p| Circle::new(p, 2, LINE.filled())))?;
        } else {
            chart.draw_series(LineSeries::new(piece, LINE.stroke_width(1)))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_three_pngs_and_refuses_no_records() {
        let dir = tempfile::tempdir().unwrap();
        let samples: Vec<ShearSample> = (0..200)
            .map(|k| {
                let n = k as f64 / 50.0;
                let w = 2.0 * std::f64::consts::PI * n;
                ShearSample {
                    time_s: 0.1 * n,
                    cycles: n,
                    target_shear_stress_pa: 200.0 * w.sin(),
                    shear_stress_pa: 200.0 * w.sin(),
                    shear_strain: 1e-3 * (1.0 + n) * w.sin(),
                    double_amplitude_strain: 2e-3 * (1.0 + n),
                    vertical_stress_pa: 2000.0 * (1.0 - 0.2 * n),
                    pore_pressure_ratio: 0.2 * n,
                    pore_pressure_pa: 400.0 * n,
                    total_vertical_stress_change_pa: 0.0,
                    mean_stress_pa: 1500.0 * (1.0 - 0.2 * n),
                    deviatoric_stress_pa: 600.0,
                }
            })
            .collect();
        let files = write_cyclic_simple_shear_plots(&samples, 0.95, dir.path()).unwrap();
        assert_eq!(files.len(), 3);
        for f in files {
            let bytes = std::fs::read(f).unwrap();
            assert_eq!(&bytes[1..4], b"PNG");
        }
        assert!(write_cyclic_simple_shear_plots(&[], 0.95, dir.path()).is_err());
    }
}
