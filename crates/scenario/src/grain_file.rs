//! The grain file: one grain per line of a CSV file with a header naming the columns, in the
//! format of soil's deposit files and read by the same reader
//! ([`quicksand_soil::deposit_csv`], whose documentation gives the details).
//!
//! Required columns `x,y,z,radius` (m); optional `density` (kg/m^3, else the scenario's
//! `grains.density_kg_m3`), `fixed` (0/1 or true/false: a fixed grain does not respond to
//! forces and moves with its given velocity and spin, 0 by default), `vx,vy,vz` (m/s) and
//! `wx,wy,wz` (rad/s), 0 by default. Columns may come in any order; unknown columns are refused.
//! Errors name the file, the line (1-based, header = line 1) and the column.

use std::path::Path;

use quicksand_soil::deposit_csv::read_deposit_csv;
use quicksand_soil::SoilError;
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
    let grains = read_deposit_csv(text.as_bytes()).map_err(|e| {
        let (line, message) = match e {
            SoilError::Parse { line, message, .. } => (line, message),
            other => (0, other.to_string()),
        };
        GrainFileError {
            path: origin.to_string(),
            line,
            message,
        }
    })?;
    Ok(grains
        .iter()
        .map(|g| GrainRecord {
            position_m: g.position_m.to_array(),
            radius_m: g.radius_m,
            density_kg_m3: g.density_kg_m3,
            fixed: g.fixed,
            velocity_m_s: g.velocity_m_s.to_array(),
            angular_velocity_rad_s: g.angular_velocity_rad_s.to_array(),
        })
        .collect())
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
