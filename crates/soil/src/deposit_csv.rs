//! Grain CSV files, one format for the deposit files written here and for a scenario's
//! `grains.file` (which `quicksand-scenario` reads through [`read_deposit_csv`]): one grain per row,
//! comma-separated, with a header naming the columns.
//!
//! Required columns `x,y,z,radius` (m); optional `density` (kg/m^3), `fixed` (0/1, also as
//! `1.0`, or true/false in any case: a fixed grain does not respond to forces and moves with
//! its given velocity and spin), `vx,vy,vz` (m/s) and `wx,wy,wz` (rad/s), 0 (not fixed) by
//! default. Columns may come in any order, their names in any case; unknown or repeated ones
//! are refused. Blank lines and lines whose first non-blank character is `#` are skipped
//! anywhere; the header is the first other line. A cell may be enclosed in double quotes
//! (without a comma inside), a leading UTF-8 byte-order mark is ignored and lines may end in
//! CRLF. Numbers are written in Rust's shortest round-trip form, so a saved deposit reloads bit
//! for bit. Errors carry the 1-based line number (the header's included; 0 for the whole file)
//! and name the column at fault.

use std::io::{BufRead, Write};

use glam::DVec3;

use crate::deposit::DepositGrain;
use crate::SoilError;

const WHAT: &str = "deposit CSV";

/// Every column the format knows, in the order the writer uses.
pub const COLUMNS: [&str; 12] = [
    "x", "y", "z", "radius", "density", "fixed", "vx", "vy", "vz", "wx", "wy", "wz",
];

fn io_error(line: usize, source: std::io::Error) -> SoilError {
    SoilError::Io {
        what: WHAT,
        line,
        source,
    }
}

/// Writes the grains. The `density` column is written when every grain has one; a deposit in
/// which only some grains have a density is refused (the column would need empty cells).
pub fn write_deposit_csv(mut w: impl Write, grains: &[DepositGrain]) -> Result<(), SoilError> {
    let with_density = !grains.is_empty() && grains.iter().all(|g| g.density_kg_m3.is_some());
    if !with_density && grains.iter().any(|g| g.density_kg_m3.is_some()) {
        return Err(SoilError::InvalidRequest(
            "either every grain or no grain may carry its own density".into(),
        ));
    }
    let header: Vec<&str> = COLUMNS
        .iter()
        .copied()
        .filter(|c| with_density || *c != "density")
        .collect();
    writeln!(w, "{}", header.join(",")).map_err(|e| io_error(1, e))?;
    for (k, g) in grains.iter().enumerate() {
        let p = g.position_m;
        let v = g.velocity_m_s;
        let o = g.angular_velocity_rad_s;
        let mut row = format!("{},{},{},{}", p.x, p.y, p.z, g.radius_m);
        if let (true, Some(d)) = (with_density, g.density_kg_m3) {
            row.push_str(&format!(",{d}"));
        }
        row.push_str(&format!(
            ",{},{},{},{},{},{},{}",
            u8::from(g.fixed),
            v.x,
            v.y,
            v.z,
            o.x,
            o.y,
            o.z
        ));
        writeln!(w, "{row}").map_err(|e| io_error(k + 2, e))?;
    }
    Ok(())
}

/// Reads grains written by [`write_deposit_csv`] or by hand, in the format of the module
/// documentation. Every value must be finite, radii > 0 and densities > 0; unknown or repeated
/// columns are refused (a misspelt column would otherwise be ignored silently).
pub fn read_deposit_csv(r: impl BufRead) -> Result<Vec<DepositGrain>, SoilError> {
    let mut columns: Option<Vec<usize>> = None;
    let mut out = Vec::new();
    for (k, line) in r.lines().enumerate() {
        let n = k + 1;
        let line = line.map_err(|e| io_error(n, e))?;
        let t = if k == 0 {
            line.trim_start_matches('\u{feff}')
        } else {
            &line
        }
        .trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let cells: Vec<&str> = t.split(',').map(cell).collect();
        let Some(cols) = &columns else {
            columns = Some(parse_header(&cells, n)?);
            continue;
        };
        if cells.len() != cols.len() {
            return Err(parse_error(
                n,
                format!("{} fields, the header has {}", cells.len(), cols.len()),
            ));
        }
        let mut vals = [f64::NAN; 12];
        let mut present = [false; 12];
        for (cell, &c) in cells.iter().zip(cols) {
            present[c] = true;
            vals[c] = if COLUMNS[c] == "fixed" {
                fixed_value(cell).ok_or_else(|| {
                    parse_error(
                        n,
                        format!("column `fixed`: `{cell}` must be 0, 1, true or false"),
                    )
                })?
            } else {
                let v: f64 = cell.parse().map_err(|_| {
                    parse_error(
                        n,
                        format!("column `{}`: `{cell}` is not a number", COLUMNS[c]),
                    )
                })?;
                if !v.is_finite() {
                    return Err(parse_error(
                        n,
                        format!("column `{}`: must be finite, got `{cell}`", COLUMNS[c]),
                    ));
                }
                v
            };
        }
        let get = |c: usize| if present[c] { vals[c] } else { 0.0 };
        if !(vals[3] > 0.0) {
            return Err(parse_error(
                n,
                format!("column `radius`: {} must be > 0 (m)", vals[3]),
            ));
        }
        if present[4] && !(vals[4] > 0.0) {
            return Err(parse_error(
                n,
                format!("column `density`: {} must be > 0 (kg/m^3)", vals[4]),
            ));
        }
        out.push(DepositGrain {
            position_m: DVec3::new(vals[0], vals[1], vals[2]),
            radius_m: vals[3],
            density_kg_m3: present[4].then_some(vals[4]),
            fixed: get(5) != 0.0,
            velocity_m_s: DVec3::new(get(6), get(7), get(8)),
            angular_velocity_rad_s: DVec3::new(get(9), get(10), get(11)),
        });
    }
    if columns.is_none() {
        return Err(parse_error(0, "empty file: no header line".into()));
    }
    Ok(out)
}

fn parse_error(line: usize, message: String) -> SoilError {
    SoilError::Parse {
        what: WHAT,
        line,
        message,
    }
}

/// A cell without its surrounding blanks and double quotes.
fn cell(text: &str) -> &str {
    let t = text.trim();
    t.strip_prefix('"')
        .and_then(|u| u.strip_suffix('"'))
        .map_or(t, str::trim)
}

/// The value of a `fixed` cell: 1 or 0 for `true` or `false` (any case), else the number
/// when it is 0 or 1 (`1.0` included).
fn fixed_value(cell: &str) -> Option<f64> {
    match cell.to_ascii_lowercase().as_str() {
        "true" => Some(1.0),
        "false" => Some(0.0),
        _ => cell.parse::<f64>().ok().filter(|v| *v == 0.0 || *v == 1.0),
    }
}

fn parse_header(cells: &[&str], line: usize) -> Result<Vec<usize>, SoilError> {
    let mut cols = Vec::with_capacity(cells.len());
    for c in cells {
        let name = c.to_ascii_lowercase();
        let Some(k) = COLUMNS.iter().position(|&x| x == name) else {
            return Err(parse_error(
                line,
                format!(
                    "unknown column `{c}`; allowed: {} (x,y,z,radius required), and the \
                     header must come first",
                    COLUMNS.join(",")
                ),
            ));
        };
        if cols.contains(&k) {
            return Err(parse_error(line, format!("column `{c}` appears twice")));
        }
        cols.push(k);
    }
    for req in ["x", "y", "z", "radius"] {
        if !cells.iter().any(|c| c.eq_ignore_ascii_case(req)) {
            return Err(parse_error(
                line,
                format!("missing required column `{req}`"),
            ));
        }
    }
    Ok(cols)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn grains() -> Vec<DepositGrain> {
        let mut a = DepositGrain::at_rest(DVec3::new(0.1, 0.2, 0.3), 1.0e-3 / 3.0);
        a.velocity_m_s = DVec3::new(1e-9, -2.5, std::f64::consts::PI);
        a.angular_velocity_rad_s = DVec3::new(0.0, 7.0, -1e300);
        let mut b = DepositGrain::at_rest(DVec3::new(1.0, 2.0, 5e-4), 5e-4);
        b.fixed = true;
        vec![a, b]
    }

    #[test]
    fn round_trip_is_exact() {
        let g = grains();
        let mut buf = Vec::new();
        write_deposit_csv(&mut buf, &g).unwrap();
        let text = String::from_utf8(buf.clone()).unwrap();
        assert!(text.starts_with("x,y,z,radius,fixed,vx,vy,vz,wx,wy,wz\n"));
        assert_eq!(read_deposit_csv(&buf[..]).unwrap(), g);
        let mut g2 = g.clone();
        for x in &mut g2 {
            x.density_kg_m3 = Some(2650.0);
        }
        let mut buf = Vec::new();
        write_deposit_csv(&mut buf, &g2).unwrap();
        assert_eq!(read_deposit_csv(&buf[..]).unwrap(), g2);
        g2[0].density_kg_m3 = None;
        assert!(write_deposit_csv(Vec::new(), &g2).is_err());
    }

    #[test]
    fn minimal_columns_any_order_comments_and_crlf() {
        let text = "# a deposit\r\nradius, Z, y, x\r\n\r\n0.5e-3, 3, 2, 1\r\n";
        let g = read_deposit_csv(text.as_bytes()).unwrap();
        assert_eq!(g.len(), 1);
        assert_eq!(g[0].position_m, DVec3::new(1.0, 2.0, 3.0));
        assert_eq!(g[0].radius_m, 0.5e-3);
        assert!(!g[0].fixed && g[0].density_kg_m3.is_none());
    }

    /// What either former reader accepted reads the same: `fixed` as 0/1, `1.0` or
    /// true/false, quoted cells, a byte-order mark, indented comments, names in any case.
    #[test]
    fn the_union_of_the_former_readers_dialects_is_accepted() {
        let text = "\u{feff}# grains\n  # indented comment\nX,y,z,Radius,fixed\n\
                    1,2,3,0.5,1.0\n\"4\", \" 5 \",6,0.25,TRUE\n7,8,9,0.125,false\n\n0,0,1,1,0\n";
        let g = read_deposit_csv(text.as_bytes()).unwrap();
        assert_eq!(g.len(), 4);
        assert_eq!(g[1].position_m, DVec3::new(4.0, 5.0, 6.0));
        let fixed: Vec<bool> = g.iter().map(|g| g.fixed).collect();
        assert_eq!(fixed, [true, true, false, false]);
    }

    fn message_of(text: &str) -> (usize, String) {
        match read_deposit_csv(text.as_bytes()) {
            Err(SoilError::Parse { line, message, .. }) => (line, message),
            other => panic!("expected a parse error, got {other:?}"),
        }
    }

    #[test]
    fn errors_name_the_column() {
        let cases = [
            (
                "x,y,z,radius\n0,0,abc,1\n",
                2,
                "column `z`: `abc` is not a number",
            ),
            (
                "x,y,z,radius\n0,0,inf,1\n",
                2,
                "column `z`: must be finite, got `inf`",
            ),
            (
                "x,y,z,radius\n0,0,0,-1\n",
                2,
                "column `radius`: -1 must be > 0 (m)",
            ),
            (
                "x,y,z,radius,density\n0,0,0,1,0\n",
                2,
                "column `density`: 0 must be > 0",
            ),
            (
                "x,y,z,radius,fixed\n0,0,0,1,2\n",
                2,
                "column `fixed`: `2` must be 0, 1",
            ),
            ("x,y,z,radius,colour\n", 1, "unknown column `colour`"),
            ("x,y,z\n", 1, "missing required column `radius`"),
            ("x,y,z,radius,Y\n", 1, "column `Y` appears twice"),
            ("x,y,z,radius\n0,0,0\n", 2, "3 fields, the header has 4"),
            ("# only a comment\n", 0, "empty file: no header line"),
        ];
        for (text, line, start) in cases {
            let (l, m) = message_of(text);
            assert!(l == line && m.starts_with(start), "{text:?}: line {l}: {m}");
        }
    }

    fn line_of(text: &str) -> usize {
        match read_deposit_csv(text.as_bytes()) {
            Err(SoilError::Parse { line, .. }) => line,
            other => panic!("expected a parse error, got {other:?}"),
        }
    }

    #[test]
    fn errors_name_the_line() {
        assert_eq!(line_of("x,y,z,radius\n1,2,3,0.1\n1,2,3\n"), 3);
        assert_eq!(line_of("x,y,z,radius\n1,2,3,0.1\n\n1,2,abc,0.1\n"), 4);
        assert_eq!(line_of("x,y,z,radius\n1,2,3,-0.1\n"), 2);
        assert_eq!(line_of("x,y,z,radius\n1,2,3,NaN\n"), 2);
        assert_eq!(line_of("x,y,z,radius,fixed\n1,2,3,0.1,yes\n"), 2);
        assert_eq!(line_of("x,y,z,radus\n"), 1);
        assert_eq!(line_of("x,y,z\n"), 1);
        assert_eq!(line_of("x,y,z,radius,x\n"), 1);
        assert_eq!(line_of(""), 0);
        assert_eq!(line_of("\n# x\n x,y,z,radius,density\n0,0,0,1,0\n"), 4);
    }

    proptest! {
        #[test]
        fn reader_never_panics(s in "\\PC{0,300}") {
            let _ = read_deposit_csv(s.as_bytes());
        }

        #[test]
        fn reader_never_panics_on_csv_like_text(
            rows in proptest::collection::vec("[-+0-9eE.,a-z ]{0,40}", 0..8)
        ) {
            let text = format!("x,y,z,radius,fixed\n{}", rows.join("\n"));
            let _ = read_deposit_csv(text.as_bytes());
        }
    }
}
