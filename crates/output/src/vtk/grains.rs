//! VTK XML output of the grains for ParaView: one UnstructuredGrid file (`.vtu`) per snapshot,
//! grains as points with one vertex cell each, and a `.pvd` collection for a time series.
//!
//! Point data (SI units, in the array names): `id` (stable grain id), `radius_m`,
//! `velocity_m_s`, `angular_velocity_rad_s`, `force_n` (contact force of the last force
//! evaluation, gravity excluded) and `coordination` (touching contacts with grains and walls).
//! Grains are written in id order, so point k of every snapshot is the same grain. Written as
//! ASCII (`format="ascii"`), which ParaView and vtkio read; precision is the shortest decimal
//! that round-trips each f64.
//!
//! Optionally the contact network of the same state goes into a second `.vtu` beside it
//! ([`contacts_vtu_string`], [`write_contacts_series_step`]): one line cell per touching contact,
//! from the centre of grain `a` to the centre of the minimum image of grain `b` (or to the
//! contact point on a wall), so lines across periodic boundaries keep their true length. Each
//! line has its own two points. Cell data (SI units): `id_a` (grain id, the smaller one for a
//! pair), `id_b` (partner grain id, -1 for a wall), `wall` (wall index, -1 for a pair),
//! `overlap_m`, `force_magnitude_n` (|F|), `normal_force_n` (F . n, positive in compression,
//! with n from `a` to `b`), and the vectors `normal_force_vector_n` and `tangential_force_n`,
//! the normal and tangential parts of the force F that `b` (or the wall) exerts on `a`.
//! Contacts are sorted by (`id_a`, `id_b`, `wall`), grain pairs before wall contacts, so the
//! file does not depend on the internal grain order.

use std::fmt::Write as _;
use std::path::Path;

use quicksand_dem::measure::contact_counts;
use quicksand_dem::System;
use quicksand_soil::deposit::DepositGrain;

use super::PvdSeries;
use crate::atomic::write_atomic;
use crate::OutputError;

fn push_vectors(out: &mut String, name: &str, v: impl Iterator<Item = [f64; 3]>) {
    let _ = writeln!(
        out,
        "        <DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"3\" format=\"ascii\">"
    );
    for a in v {
        let _ = writeln!(out, "          {:?} {:?} {:?}", a[0], a[1], a[2]);
    }
    out.push_str("        </DataArray>\n");
}

/// A `.vtu` document of `n` points, one vertex cell each: `point_data` writes the
/// `<DataArray>`s of the point data, `positions` gives the points in the same order.
fn points_vtu(
    n: usize,
    point_data: impl FnOnce(&mut String),
    positions: impl Iterator<Item = [f64; 3]>,
) -> String {
    let mut s = String::with_capacity(256 + n * 400);
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n",
    );
    s.push_str("  <UnstructuredGrid>\n");
    let _ = writeln!(
        s,
        "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">"
    );
    s.push_str("      <PointData Scalars=\"radius_m\" Vectors=\"velocity_m_s\">\n");
    point_data(&mut s);
    s.push_str("      </PointData>\n");
    s.push_str("      <Points>\n");
    push_vectors(&mut s, "position_m", positions);
    s.push_str("      </Points>\n");
    s.push_str("      <Cells>\n");
    s.push_str("        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    for k in 0..n {
        let _ = writeln!(s, "          {k}");
    }
    s.push_str("        </DataArray>\n");
    s.push_str("        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    for k in 0..n {
        let _ = writeln!(s, "          {}", k + 1);
    }
    s.push_str("        </DataArray>\n");
    s.push_str("        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
    for _ in 0..n {
        s.push_str("          1\n");
    }
    s.push_str("        </DataArray>\n");
    s.push_str("      </Cells>\n");
    s.push_str("    </Piece>\n");
    s.push_str("  </UnstructuredGrid>\n");
    s.push_str("</VTKFile>\n");
    s
}

fn push_scalars(out: &mut String, ty: &str, name: &str, v: impl Iterator<Item = String>) {
    let _ = writeln!(
        out,
        "        <DataArray type=\"{ty}\" Name=\"{name}\" format=\"ascii\">"
    );
    for x in v {
        let _ = writeln!(out, "          {x}");
    }
    out.push_str("        </DataArray>\n");
}

/// The `.vtu` document of the current state of `sys`.
pub fn vtu_string(sys: &System) -> String {
    let p = sys.particles();
    let counts = contact_counts(sys);
    let order = p.index_of_id();
    points_vtu(
        p.len(),
        |s| {
            push_scalars(
                s,
                "UInt32",
                "id",
                order.iter().map(|&i| p.id[i].to_string()),
            );
            push_scalars(
                s,
                "Float64",
                "radius_m",
                order.iter().map(|&i| format!("{:?}", p.radius_m[i])),
            );
            push_vectors(
                s,
                "velocity_m_s",
                order.iter().map(|&i| p.velocity_m_s[i].to_array()),
            );
            push_vectors(
                s,
                "angular_velocity_rad_s",
                order
                    .iter()
                    .map(|&i| p.angular_velocity_rad_s[i].to_array()),
            );
            push_vectors(s, "force_n", order.iter().map(|&i| p.force_n[i].to_array()));
            push_scalars(
                s,
                "UInt32",
                "coordination",
                order.iter().map(|&i| counts[i].to_string()),
            );
        },
        order.iter().map(|&i| p.position_m[i].to_array()),
    )
}

/// The `.vtu` document of a prepared deposit (`deposit.vtu`): point data `id` (row of
/// deposit.csv, from 0), `radius_m`, `velocity_m_s`, `angular_velocity_rad_s` and `fixed` (1
/// for a glued base grain).
pub fn deposit_vtu_string(grains: &[DepositGrain]) -> String {
    points_vtu(
        grains.len(),
        |s| {
            push_scalars(s, "UInt32", "id", (0..grains.len()).map(|k| k.to_string()));
            push_scalars(
                s,
                "Float64",
                "radius_m",
                grains.iter().map(|g| format!("{:?}", g.radius_m)),
            );
            push_vectors(
                s,
                "velocity_m_s",
                grains.iter().map(|g| g.velocity_m_s.to_array()),
            );
            push_vectors(
                s,
                "angular_velocity_rad_s",
                grains.iter().map(|g| g.angular_velocity_rad_s.to_array()),
            );
            push_scalars(
                s,
                "UInt8",
                "fixed",
                grains.iter().map(|g| u8::from(g.fixed).to_string()),
            );
        },
        grains.iter().map(|g| g.position_m.to_array()),
    )
}

/// Writes [`deposit_vtu_string`] to `path`, atomically.
pub fn write_deposit_vtu(path: &Path, grains: &[DepositGrain]) -> Result<(), OutputError> {
    write_atomic(path, deposit_vtu_string(grains).as_bytes())
}

/// One row of the contact network, oriented from grain `a` (the smaller id of a pair).
struct ContactRow {
    id_a: u32,
    /// Partner grain id, or `None` for a wall.
    id_b: Option<u32>,
    wall: Option<usize>,
    start: [f64; 3],
    end: [f64; 3],
    overlap_m: f64,
    /// Force on `a` (N).
    force_n: [f64; 3],
    /// Unit normal from `a` towards the partner.
    normal: [f64; 3],
}

fn contact_rows(sys: &System) -> Vec<ContactRow> {
    let p = sys.particles();
    let mut rows = Vec::new();
    sys.for_each_contact(|c| {
        let (mut a, mut f, mut n, mut branch) = (c.i, c.force_on_i_n, c.normal, c.branch_m);
        let id_b = c.j.map(|j| {
            if p.id[j] < p.id[c.i] {
                a = j;
                f = -f;
                n = -n;
                branch = -branch;
                p.id[c.i]
            } else {
                p.id[j]
            }
        });
        let x = p.position_m[a];
        rows.push(ContactRow {
            id_a: p.id[a],
            id_b,
            wall: c.wall,
            start: x.to_array(),
            end: (x + branch).to_array(),
            overlap_m: c.overlap_m,
            force_n: f.to_array(),
            normal: n.to_array(),
        });
    });
    rows.sort_by_key(|r| (r.id_a, r.id_b.is_none(), r.id_b, r.wall));
    rows
}

/// The `.vtu` document of the contact network of `sys` (module doc: layout and arrays).
pub fn contacts_vtu_string(sys: &System) -> String {
    let rows = contact_rows(sys);
    let m = rows.len();
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let normal_part = |r: &ContactRow| {
        let fn_ = dot(r.force_n, r.normal);
        [fn_ * r.normal[0], fn_ * r.normal[1], fn_ * r.normal[2]]
    };
    let mut s = String::with_capacity(512 + m * 600);
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n",
    );
    s.push_str("  <UnstructuredGrid>\n");
    let _ = writeln!(
        s,
        "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{m}\">",
        2 * m
    );
    s.push_str("      <CellData Scalars=\"force_magnitude_n\" Vectors=\"tangential_force_n\">\n");
    let ints = |s: &mut String, name: &str, v: &mut dyn Iterator<Item = i64>| {
        let _ = writeln!(
            s,
            "        <DataArray type=\"Int64\" Name=\"{name}\" format=\"ascii\">"
        );
        for x in v {
            let _ = writeln!(s, "          {x}");
        }
        s.push_str("        </DataArray>\n");
    };
    let floats = |s: &mut String, name: &str, v: &mut dyn Iterator<Item = f64>| {
        let _ = writeln!(
            s,
            "        <DataArray type=\"Float64\" Name=\"{name}\" format=\"ascii\">"
        );
        for x in v {
            let _ = writeln!(s, "          {x:?}");
        }
        s.push_str("        </DataArray>\n");
    };
    ints(&mut s, "id_a", &mut rows.iter().map(|r| i64::from(r.id_a)));
    ints(
        &mut s,
        "id_b",
        &mut rows.iter().map(|r| r.id_b.map_or(-1, i64::from)),
    );
    ints(
        &mut s,
        "wall",
        &mut rows.iter().map(|r| r.wall.map_or(-1, |w| w as i64)),
    );
    floats(&mut s, "overlap_m", &mut rows.iter().map(|r| r.overlap_m));
    floats(
        &mut s,
        "force_magnitude_n",
        &mut rows.iter().map(|r| dot(r.force_n, r.force_n).sqrt()),
    );
    floats(
        &mut s,
        "normal_force_n",
        &mut rows.iter().map(|r| -dot(r.force_n, r.normal)),
    );
    push_vectors(
        &mut s,
        "normal_force_vector_n",
        rows.iter().map(normal_part),
    );
    push_vectors(
        &mut s,
        "tangential_force_n",
        rows.iter().map(|r| {
            let q = normal_part(r);
            [
                r.force_n[0] - q[0],
                r.force_n[1] - q[1],
                r.force_n[2] - q[2],
            ]
        }),
    );
    s.push_str("      </CellData>\n");
    s.push_str("      <Points>\n");
    push_vectors(
        &mut s,
        "position_m",
        rows.iter().flat_map(|r| [r.start, r.end]),
    );
    s.push_str("      </Points>\n");
    s.push_str("      <Cells>\n");
    ints(&mut s, "connectivity", &mut (0..2 * m as i64));
    ints(&mut s, "offsets", &mut (1..=m as i64).map(|k| 2 * k));
    s.push_str("        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
    for _ in 0..m {
        s.push_str("          3\n");
    }
    s.push_str("        </DataArray>\n");
    s.push_str("      </Cells>\n");
    s.push_str("    </Piece>\n");
    s.push_str("  </UnstructuredGrid>\n");
    s.push_str("</VTKFile>\n");
    s
}

/// Writes the contact network of `sys` to `path` (a `.vtu` file), atomically.
pub fn write_contacts_vtu(path: &Path, sys: &System) -> Result<(), OutputError> {
    write_atomic(path, contacts_vtu_string(sys).as_bytes())
}

/// Writes the contact network of snapshot `index`, `<dir>/<stem>_contacts_<index:06>.vtu`,
/// and records it in `series` (its own `.pvd`, beside the grains' one).
pub fn write_contacts_series_step(
    dir: &Path,
    stem: &str,
    index: usize,
    sys: &System,
    series: &mut PvdSeries,
) -> Result<(), OutputError> {
    let name = format!("{stem}_contacts_{index:06}.vtu");
    write_contacts_vtu(&dir.join(&name), sys)?;
    series.push(sys.time_s(), &name)
}

/// Writes the current state of `sys` to `path` (a `.vtu` file), atomically.
pub fn write_vtu(path: &Path, sys: &System) -> Result<(), OutputError> {
    write_atomic(path, vtu_string(sys).as_bytes())
}

/// Writes snapshot `index` of a series, `<dir>/<stem>_<index:06>.vtu`, and records it in
/// `series` (which rewrites its `.pvd`, so the collection is valid after every call).
pub fn write_series_step(
    dir: &Path,
    stem: &str,
    index: usize,
    sys: &System,
    series: &mut PvdSeries,
) -> Result<(), OutputError> {
    let name = format!("{stem}_{index:06}.vtu");
    write_vtu(&dir.join(&name), sys)?;
    series.push(sys.time_s(), &name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use quicksand_dem::{ContactLaw, DVec3, DemConfig, Material, PairContactLaw, ParticleSpec};

    fn small_system() -> System {
        let specs: Vec<ParticleSpec> = (0..5)
            .map(|k| {
                let mut s = ParticleSpec::at_rest(
                    1e-3,
                    0,
                    DVec3::new(2e-3 * k as f64 + 1e-3, 5e-3, 1.5e-3),
                );
                s.velocity_m_s = DVec3::new(0.1 * k as f64, 0.0, -0.2);
                s
            })
            .collect();
        let mut sys = System::new(
            DemConfig::new(2e-2, 2e-2, 1e-6, 1e-4),
            vec![Material {
                density_kg_m3: 2650.0,
                youngs_modulus_pa: 1e8,
                poisson_ratio: 0.3,
            }],
            &[PairContactLaw {
                material_a: 0,
                material_b: 0,
                law: ContactLaw::hertz_mindlin(0.5, 0.5),
            }],
            &specs,
            vec![quicksand_dem::Wall::fixed(DVec3::ZERO, DVec3::Z, 0)],
        )
        .expect("valid set-up");
        sys.run(10);
        sys
    }

    #[test]
    fn vtu_parses_with_vtkio() {
        let sys = small_system();
        let dir = std::env::temp_dir().join(format!("quicksand_vtk_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut series = PvdSeries::new(dir.join("grains.pvd"));
        write_series_step(&dir, "grains", 0, &sys, &mut series).unwrap();
        let vtk = vtkio::Vtk::import(dir.join("grains_000000.vtu")).expect("vtkio parses the file");
        let vtkio::model::DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
            panic!("not an unstructured grid");
        };
        let vtkio::model::Piece::Inline(piece) = &pieces[0] else {
            panic!("piece not inline");
        };
        assert_eq!(piece.points.len(), 3 * sys.particles().len());
        let names: Vec<String> = piece
            .data
            .point
            .iter()
            .map(|a| match a {
                vtkio::model::Attribute::DataArray(d) => d.name.clone(),
                vtkio::model::Attribute::Field { name, .. } => name.clone(),
            })
            .collect();
        for want in [
            "id",
            "radius_m",
            "velocity_m_s",
            "angular_velocity_rad_s",
            "force_n",
            "coordination",
        ] {
            assert!(
                names.iter().any(|n| n == want),
                "missing {want} in {names:?}"
            );
        }
        let pvd = std::fs::read_to_string(dir.join("grains.pvd")).unwrap();
        assert!(pvd.contains("grains_000000.vtu"));
        std::fs::remove_dir_all(&dir).ok();
    }

    /// Grains touching across the periodic x boundary, in the middle and on the base wall.
    fn contact_system() -> System {
        let r = 1e-3;
        let l = 2e-2;
        let at = |x: f64, y: f64, z: f64, vx: f64| {
            let mut s = ParticleSpec::at_rest(r, 0, DVec3::new(x, y, z));
            s.velocity_m_s = DVec3::new(vx, vx, -0.05);
            s
        };
        let specs = vec![
            at(0.6e-3, 5e-3, 5e-3, -0.05),
            at(l - 1.3995e-3, 5e-3, 5e-3, 0.05),
            at(1e-2, 1e-2, 5e-3, 0.02),
            at(1e-2 + 1.9995e-3, 1e-2, 5e-3, 0.0),
            at(1.5e-2, 1.5e-2, 0.9995e-3, 0.1),
        ];
        let mut cfg = DemConfig::new(l, l, 1e-6, 1e-4);
        cfg.gravity_m_s2 = DVec3::new(0.0, -2.0, -9.81);
        let mut sys = System::new(
            cfg,
            vec![Material {
                density_kg_m3: 2650.0,
                youngs_modulus_pa: 1e8,
                poisson_ratio: 0.3,
            }],
            &[PairContactLaw {
                material_a: 0,
                material_b: 0,
                law: ContactLaw::hertz_mindlin(0.5, 0.5),
            }],
            &specs,
            vec![quicksand_dem::Wall::fixed(DVec3::ZERO, DVec3::Z, 0)],
        )
        .expect("valid set-up");
        sys.run(20);
        sys
    }

    fn cell_array(piece: &vtkio::model::UnstructuredGridPiece, name: &str) -> Vec<f64> {
        piece
            .data
            .cell
            .iter()
            .find_map(|a| match a {
                vtkio::model::Attribute::DataArray(d) if d.name == name => {
                    d.data.clone().cast_into::<f64>()
                }
                _ => None,
            })
            .unwrap_or_else(|| panic!("no cell array {name}"))
    }

    #[test]
    fn contact_network_round_trips_through_vtkio() {
        let sys = contact_system();
        let mut expected = Vec::new();
        sys.for_each_contact(|c| expected.push(c));
        assert_eq!(
            expected.len(),
            3,
            "periodic pair, middle pair, wall contact"
        );
        let dir = std::env::temp_dir().join(format!("quicksand_vtkc_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut series = PvdSeries::new(dir.join("grains_contacts.pvd"));
        write_contacts_series_step(&dir, "grains", 3, &sys, &mut series).unwrap();
        let vtk = vtkio::Vtk::import(dir.join("grains_contacts_000003.vtu"))
            .expect("vtkio parses the contact file");
        let vtkio::model::DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
            panic!("not an unstructured grid");
        };
        let vtkio::model::Piece::Inline(piece) = &pieces[0] else {
            panic!("piece not inline");
        };
        assert_eq!(piece.cells.types.len(), 3);
        assert!(piece
            .cells
            .types
            .iter()
            .all(|t| *t == vtkio::model::CellType::Line));
        let pts: Vec<f64> = piece.points.clone().cast_into().unwrap();
        assert_eq!(pts.len(), 3 * 2 * 3);
        let mag = cell_array(piece, "force_magnitude_n");
        let fnrm = cell_array(piece, "normal_force_n");
        let ft = cell_array(piece, "tangential_force_n");
        let fv = cell_array(piece, "normal_force_vector_n");
        let id_b = cell_array(piece, "id_b");
        let wall = cell_array(piece, "wall");
        let overlap = cell_array(piece, "overlap_m");
        for k in 0..3 {
            let a = DVec3::from_slice(&pts[6 * k..6 * k + 3]);
            let b = DVec3::from_slice(&pts[6 * k + 3..6 * k + 6]);
            let t = DVec3::from_slice(&ft[3 * k..3 * k + 3]);
            let nv = DVec3::from_slice(&fv[3 * k..3 * k + 3]);
            // The line is the branch vector: its length is r_a + r_b - overlap (pairs) or
            // r - overlap (wall), also across the periodic boundary.
            let want_len = if wall[k] >= 0.0 { 1e-3 } else { 2e-3 } - overlap[k];
            assert!(((b - a).length() - want_len).abs() < 1e-12);
            assert!(((nv + t).length() - mag[k]).abs() <= 1e-12 * mag[k]);
            assert!((nv.length() - fnrm[k].abs()).abs() <= 1e-12 * mag[k]);
            assert!(fnrm[k] > 0.0, "compressive contacts");
            assert!(t.length() > 0.0, "sliding history gives a tangential force");
            assert_eq!(id_b[k] < 0.0, wall[k] >= 0.0);
            let mut found = false;
            for c in &expected {
                if (c.force_on_i_n.length() - mag[k]).abs() <= 1e-12 * mag[k]
                    && (c.overlap_m - overlap[k]).abs() < 1e-15
                {
                    found = true;
                }
            }
            assert!(found, "contact {k} matches one of the system's contacts");
        }
        let pvd = std::fs::read_to_string(dir.join("grains_contacts.pvd")).unwrap();
        assert!(pvd.contains("grains_contacts_000003.vtu"));
        std::fs::remove_dir_all(&dir).ok();
    }
}
