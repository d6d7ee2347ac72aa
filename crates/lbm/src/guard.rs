//! Stability guard: finds the first cell whose state is non-physical.

use rayon::prelude::*;

use crate::{Lattice, LbmError, Real, Stencil};

/// Largest Mach number u / c_s the guard accepts by default. Above about 0.3 the
/// compressibility error of the lattice fluid is of order Ma^2 ~ 10 % and the simulation is no
/// longer a model of a nearly incompressible pore fluid; the scenario checks refuse it too.
pub const DEFAULT_MACH_LIMIT: f64 = 0.3;

/// What the guard found wrong in one cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Instability {
    /// Density not finite or not positive.
    Density(f64),
    /// A velocity component not finite.
    Velocity(f64),
    /// Mach number above the limit.
    Mach(f64),
}

impl Instability {
    /// The error for cell `(x, y, z)` at step `step`, with `mach_limit` the limit checked.
    pub fn error(self, step: u64, [x, y, z]: [usize; 3], mach_limit: f64) -> LbmError {
        let (quantity, value, allowed) = match self {
            Instability::Density(v) => ("density", v, "finite and > 0".to_string()),
            Instability::Velocity(v) => ("velocity", v, "finite".to_string()),
            Instability::Mach(v) => ("Mach number", v, format!("<= {mach_limit}")),
        };
        LbmError::Unstable {
            step,
            x,
            y,
            z,
            quantity,
            value,
            allowed,
        }
    }
}

/// The lowest-index fluid cell of `cells` (linear indices) whose state is non-physical, and
/// what is wrong with it; see [`check`].
pub fn first_unstable<T: Real, S: Stencil<Q>, const Q: usize>(
    lattice: &Lattice<T, S, Q>,
    cells: std::ops::Range<usize>,
    mach_limit: f64,
) -> Option<(usize, Instability)> {
    let cs = (1.0f64 / 3.0).sqrt();
    cells
        .into_par_iter()
        .filter(|&c| !lattice.is_solid(c))
        .find_map_first(|c| {
            let m = lattice.moments(c);
            if !m.density.is_finite() || m.density <= 0.0 {
                return Some((c, Instability::Density(m.density)));
            }
            if let Some(&v) = m.velocity.iter().find(|v| !v.is_finite()) {
                return Some((c, Instability::Velocity(v)));
            }
            let speed = m.velocity.iter().map(|v| v * v).sum::<f64>().sqrt();
            let mach = speed / cs;
            (mach > mach_limit).then_some((c, Instability::Mach(mach)))
        })
}

/// Checks every fluid cell for non-finite or non-positive density, non-finite velocity and a
/// Mach number above `mach_limit`. Reports the lowest-index offending cell, so the answer does not
/// depend on the number of threads.
pub fn check<T: Real, S: Stencil<Q>, const Q: usize>(
    lattice: &Lattice<T, S, Q>,
    mach_limit: f64,
) -> Result<(), LbmError> {
    match first_unstable(lattice, 0..lattice.dims().cells(), mach_limit) {
        None => Ok(()),
        Some((c, what)) => {
            let (x, y, z) = lattice.dims().coords(c);
            Err(what.error(lattice.steps(), [x, y, z], mach_limit))
        }
    }
}
