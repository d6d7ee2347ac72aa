//! VTK XML output for ParaView: fluid fields as image data (`.vti`) and time series (`.pvd`).
//!
//! XML formats only: ParaView mis-reads legacy little-endian `.vtk` files. The lattice's fields
//! are in [`fluid`], grains and their contact network in [`grains`].

pub mod fluid;
pub mod grains;

use std::path::{Path, PathBuf};

use vtkio::model::{
    Attribute, Attributes, ByteOrder, DataArray, DataSet, ElementType, Extent, ImageDataPiece,
    Piece, Version, Vtk,
};

use crate::atomic::write_atomic;
use crate::OutputError;

/// A cell field on a regular grid: `components` values per cell, x fastest.
#[derive(Debug, Clone)]
pub struct CellField {
    /// Name shown in ParaView, with its unit, e.g. `velocity_m_s`.
    pub name: String,
    /// 1 for scalars, 3 for vectors.
    pub components: u32,
    /// `components * nx * ny * nz` values.
    pub data: Vec<f64>,
}

/// Writes a `.vti` image-data file with one value per lattice cell (VTK cell data).
///
/// `origin_m` is the position of the lower corner of cell (0, 0, 0), `spacing_m` the cell size.
pub fn write_image(
    path: &Path,
    cells: [usize; 3],
    origin_m: [f64; 3],
    spacing_m: f64,
    fields: Vec<CellField>,
) -> Result<(), OutputError> {
    let extent = Extent::Ranges([
        0..=cells[0] as i32,
        0..=cells[1] as i32,
        0..=cells[2] as i32,
    ]);
    let cell = fields
        .into_iter()
        .map(|f| {
            Attribute::DataArray(DataArray {
                name: f.name,
                elem: if f.components == 1 {
                    ElementType::Scalars {
                        num_comp: 1,
                        lookup_table: None,
                    }
                } else {
                    ElementType::Vectors
                },
                data: f.data.into(),
            })
        })
        .collect();
    let vtk = Vtk {
        version: Version::new_xml(1, 0),
        title: String::new(),
        byte_order: ByteOrder::LittleEndian,
        file_path: None,
        data: DataSet::ImageData {
            extent: extent.clone(),
            origin: origin_m.map(|v| v as f32),
            spacing: [spacing_m as f32; 3],
            meta: None,
            pieces: vec![Piece::Inline(Box::new(ImageDataPiece {
                extent,
                data: Attributes {
                    point: Vec::new(),
                    cell,
                },
            }))],
        },
    };
    let mut buf = Vec::new();
    vtk.write_xml(&mut buf).map_err(|source| OutputError::Vtk {
        path: path.to_path_buf(),
        source,
    })?;
    write_atomic(path, &buf)
}

/// A ParaView collection (`.pvd`) listing files with their times; rewritten atomically after
/// every entry so that it always lists only complete files.
#[derive(Debug, Clone)]
pub struct PvdSeries {
    path: PathBuf,
    entries: Vec<(f64, String)>,
}

impl PvdSeries {
    /// A new, empty series written to `path`.
    pub fn new(path: impl Into<PathBuf>) -> Self {
        Self {
            path: path.into(),
            entries: Vec::new(),
        }
    }

    /// Adds `file` (relative to the `.pvd`'s folder) at time `time_s` and rewrites the series.
    pub fn push(&mut self, time_s: f64, file: &str) -> Result<(), OutputError> {
        self.entries.push((time_s, file.to_string()));
        let mut s = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>\n",
        );
        for (t, f) in &self.entries {
            let f = f
                .replace('&', "&amp;")
                .replace('"', "&quot;")
                .replace('<', "&lt;");
            s.push_str(&format!(
                "    <DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{f}\"/>\n"
            ));
        }
        s.push_str("  </Collection>\n</VTKFile>\n");
        write_atomic(&self.path, s.as_bytes())
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// `true` if no file has been added.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn image_round_trips_through_vtkio() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.vti");
        let n = 2 * 3 * 4;
        write_image(
            &path,
            [2, 3, 4],
            [0.0; 3],
            0.5,
            vec![
                CellField {
                    name: "density".into(),
                    components: 1,
                    data: (0..n).map(|v| v as f64).collect(),
                },
                CellField {
                    name: "velocity_m_s".into(),
                    components: 3,
                    data: vec![1.0; 3 * n],
                },
            ],
        )
        .unwrap();
        let back = Vtk::import(&path).unwrap();
        match back.data {
            DataSet::ImageData { pieces, .. } => {
                let Piece::Inline(p) = &pieces[0] else {
                    panic!("inline piece expected")
                };
                assert_eq!(p.data.cell.len(), 2);
                let Attribute::DataArray(a) = &p.data.cell[0] else {
                    panic!("data array expected")
                };
                assert_eq!(a.data.len(), n);
            }
            other => panic!("unexpected data set {other:?}"),
        }
        let mut pvd = PvdSeries::new(dir.path().join("s.pvd"));
        pvd.push(0.1, "f.vti").unwrap();
        let text = std::fs::read_to_string(dir.path().join("s.pvd")).unwrap();
        assert!(text.contains("file=\"f.vti\""));
    }
}
