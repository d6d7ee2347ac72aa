//! The grain file: one grain per line of a CSV file with a header naming the columns.
//!
//! Required columns `x,y,z,radius` (m); optional `density` (kg/m^3, else the scenario's
//! `grains.density_kg_m3`), `fixed` (0 or 1: a fixed grain does not respond to forces and moves
//! with its given velocity and spin, 0 by default), `vx,vy,vz` (m/s) and `wx,wy,wz` (rad/s), 0 by
//! default. Columns may come in any order; unknown columns are refused. Errors name the file, the
//! line (1-based, header = line 1) and the column.

use std::path::Path;

use thiserror::Error;

/// One grain as read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GrainRecord {
    /// Centre (m).
    pub position_m: [f64; 3],
    /// Radius (m), > 0.
    pub radius_m: f64,
    /// Density (kg/m^3), if given.
    pub density_kg_m3: Option<f64>,
    /// Fixed or prescribed (moves with its given velocity, ignoring forces).
    pub fixed: bool,
    /// Velocity (m/s).
    pub velocity_m_s: [f64; 3],
    /// Angular velocity (rad/s).
    pub angular_velocity_rad_s: [f64; 3],
}

/// A grain file that cannot be used.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("{path}:{line}: {message}")]
pub struct GrainFileError {
    /// The file.
    pub path: String,
    /// 1-based line (1 = header).
    pub line: usize,
    /// What is wrong and what is allowed.
    pub message: String,
}

const COLUMNS: [&str; 12] = [
    "x", "y", "z", "radius", "density", "fixed", "vx", "vy", "vz", "wx", "wy", "wz",
];

/// Reads a grain file.
pub fn read_grain_file(path: &Path) -> Result<Vec<GrainRecord>, GrainFileError> {
    let text = std::fs::read_to_string(path).map_err(|e| GrainFileError {
        path: path.display().to_string(),
        line: 0,
        message: format!("cannot read the grain file: {e}"),
    })?;
    parse_grains(&text, &path.display().to_string())
}

/// Parses grain-file text; `origin` names it in messages.
pub fn parse_grains(text: &str, origin: &str) -> Result<Vec<GrainRecord>, GrainFileError> {
    let err = |line: usize, message: String| GrainFileError {
        path: origin.to_string(),
        line,
        message,
    };
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .flexible(true)
        .from_reader(text.as_bytes());
    let header = reader
        .headers()
        .map_err(|e| err(1, format!("unreadable header: {e}")))?
        .clone();
    let mut index = [None; 12];
    for (k, name) in header.iter().enumerate() {
        match COLUMNS.iter().position(|c| *c == name) {
            Some(c) if index[c].is_some() => {
                return Err(err(1, format!("column `{name}` appears twice")))
            }
            Some(c) => index[c] = Some(k),
            None => {
                return Err(err(
                    1,
                    format!(
                        "unknown column `{name}`; allowed: {} (x,y,z,radius required)",
                        COLUMNS.join(",")
                    ),
                ))
            }
        }
    }
    for (c, name) in COLUMNS.iter().enumerate().take(4) {
        if index[c].is_none() {
            return Err(err(1, format!("missing required column `{name}`")));
        }
    }
    let mut out = Vec::new();
    for rec in reader.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line() as usize);
            err(line, format!("unreadable row: {e}"))
        })?;
        let line = rec.position().map_or(0, |p| p.line() as usize);
        if rec.len() != header.len() {
            return Err(err(
                line,
                format!("{} fields, the header has {}", rec.len(), header.len()),
            ));
        }
        let get = |c: usize, default: f64| -> Result<f64, GrainFileError> {
            match index[c] {
                None => Ok(default),
                Some(k) => {
                    let s = &rec[k];
                    let v: f64 = s.parse().map_err(|_| {
                        err(
                            line,
                            format!("column `{}`: `{s}` is not a number", COLUMNS[c]),
                        )
                    })?;
                    if v.is_finite() {
                        Ok(v)
                    } else {
                        Err(err(
                            line,
                            format!("column `{}`: must be finite", COLUMNS[c]),
                        ))
                    }
                }
            }
        };
        let radius = get(3, 0.0)?;
        if radius <= 0.0 {
            return Err(err(line, format!("radius = {radius}: must be > 0 (m)")));
        }
        let density = match index[4] {
            Some(_) => {
                let d = get(4, 0.0)?;
                if d <= 0.0 {
                    return Err(err(line, format!("density = {d}: must be > 0 (kg/m^3)")));
                }
                Some(d)
            }
            None => None,
        };
        let fixed = get(5, 0.0)?;
        if fixed != 0.0 && fixed != 1.0 {
            return Err(err(line, format!("fixed = {fixed}: must be 0 or 1")));
        }
        out.push(GrainRecord {
            position_m: [get(0, 0.0)?, get(1, 0.0)?, get(2, 0.0)?],
            radius_m: radius,
            density_kg_m3: density,
            fixed: fixed == 1.0,
            velocity_m_s: [get(6, 0.0)?, get(7, 0.0)?, get(8, 0.0)?],
            angular_velocity_rad_s: [get(9, 0.0)?, get(10, 0.0)?, get(11, 0.0)?],
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_columns_in_any_order_with_defaults() {
        let g = parse_grains(
            "radius,x,y,z,fixed,vx\n0.5,1,2,3,1,0.1\n0.25,4,5,6,0,0\n",
            "g.csv",
        )
        .unwrap();
        assert_eq!(g.len(), 2);
        assert_eq!(g[0].position_m, [1.0, 2.0, 3.0]);
        assert!(g[0].fixed && !g[1].fixed);
        assert_eq!(g[0].velocity_m_s, [0.1, 0.0, 0.0]);
        assert_eq!(g[1].density_kg_m3, None);
    }

    #[test]
    fn errors_name_the_line_and_column() {
        let e = parse_grains("x,y,z,radius\n0,0,0,1\n0,0,abc,1\n", "g.csv").unwrap_err();
        assert_eq!(e.line, 3, "{e}");
        assert!(
            e.to_string().contains("g.csv:3") && e.to_string().contains("`z`"),
            "{e}"
        );
        let e = parse_grains("x,y,z,radius\n0,0,0,-1\n", "g.csv").unwrap_err();
        assert!(e.line == 2 && e.message.contains("radius"), "{e}");
        let e = parse_grains("x,y,z\n0,0,0\n", "g.csv").unwrap_err();
        assert!(e.line == 1 && e.message.contains("radius"), "{e}");
        let e = parse_grains("x,y,z,radius,colour\n", "g.csv").unwrap_err();
        assert!(e.message.contains("colour"), "{e}");
        let e = parse_grains("x,y,z,radius\n0,0,0\n", "g.csv").unwrap_err();
        assert!(e.line == 2, "{e}");
    }
}
