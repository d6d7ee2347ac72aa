//! The fluid field of a lattice as VTK image data (`.vti`), in SI units.

use std::path::Path;

use quicksand_lbm::LatticeD3Q15;
use quicksand_units::LatticeUnits;

use super::{write_image, CellField};
use crate::OutputError;

/// Writes density, excess pressure, velocity and the solid flag of every cell.
pub fn write_fluid_vti(
    path: &Path,
    lat: &LatticeD3Q15,
    units: &LatticeUnits,
) -> Result<(), OutputError> {
    let d = lat.dims();
    let m = lat.all_moments();
    let rho = units.density_kg_m3;
    let density: Vec<f64> = m.iter().map(|c| c.density * rho).collect();
    let pressure: Vec<f64> = (0..d.cells())
        .map(|c| {
            if lat.is_solid(c) {
                0.0
            } else {
                units.pressure_pa((m[c].density - 1.0) / 3.0)
            }
        })
        .collect();
    let velocity: Vec<f64> = m
        .iter()
        .flat_map(|c| c.velocity.map(|v| units.velocity_m_s(v)))
        .collect();
    let solid: Vec<f64> = lat.flags().iter().map(|&f| f as f64).collect();
    write_image(
        path,
        [d.nx, d.ny, d.nz],
        [0.0; 3],
        units.dx_m,
        vec![
            CellField {
                name: "density_kg_m3".into(),
                components: 1,
                data: density,
            },
            CellField {
                name: "excess_pressure_pa".into(),
                components: 1,
                data: pressure,
            },
            CellField {
                name: "velocity_m_s".into(),
                components: 3,
                data: velocity,
            },
            CellField {
                name: "solid".into(),
                components: 1,
                data: solid,
            },
        ],
    )
}
