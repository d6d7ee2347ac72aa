//! A fluid-only model: lattice, unit conversion, body force and the stability guard.

use quicksand_lbm::{guard, LatticeD3Q15, LbmError};
use quicksand_units::LatticeUnits;
use serde::Serialize;
use thiserror::Error;

mod snapshot;

pub use snapshot::FluidSnapshot;

/// Errors while running a model.
#[derive(Debug, Error)]
pub enum SimError {
    /// The fluid solver refused a parameter or became unstable.
    #[error(transparent)]
    Fluid(#[from] LbmError),
}

/// Domain-wide fluid measurements at one time, SI units.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct FluidSummary {
    /// Fluid time steps taken.
    pub step: u64,
    /// Simulated time (s).
    pub time_s: f64,
    /// Superficial mean velocity: fluid momentum over the whole box volume, solids included,
    /// divided by the fluid density (m/s).
    pub superficial_velocity_m_s: [f64; 3],
    /// Mean pressure of the fluid cells relative to the reference density (Pa).
    pub mean_excess_pressure_pa: f64,
    /// Largest fluid speed (m/s).
    pub max_speed_m_s: f64,
    /// Largest Mach number u / c_s.
    pub max_mach: f64,
    /// Total fluid mass relative to its initial value, minus one.
    pub relative_mass_change: f64,
}

/// The pore fluid alone, advanced in fluid time steps.
pub struct FluidModel {
    lattice: LatticeD3Q15,
    units: LatticeUnits,
    guard_every: u64,
    mach_limit: f64,
    initial_mass: f64,
}

impl FluidModel {
    /// Wraps a prepared lattice. `guard_every` (steps, >= 1) sets how often the stability guard
    /// scans the lattice; `mach_limit` is the largest accepted Mach number.
    pub fn new(
        lattice: LatticeD3Q15,
        units: LatticeUnits,
        guard_every: u64,
        mach_limit: f64,
    ) -> Self {
        let initial_mass = lattice.total_mass();
        Self {
            lattice,
            units,
            guard_every: guard_every.max(1),
            mach_limit,
            initial_mass,
        }
    }

    /// Gives the lattice back (e.g. to join it to grains in a coupled model).
    pub fn into_lattice(self) -> LatticeD3Q15 {
        self.lattice
    }

    /// The lattice (read-only).
    pub fn lattice(&self) -> &LatticeD3Q15 {
        &self.lattice
    }

    /// The unit conversion.
    pub fn units(&self) -> &LatticeUnits {
        &self.units
    }

    /// Steps between two scans of the stability guard (>= 1).
    pub fn guard_every(&self) -> u64 {
        self.guard_every
    }

    /// Largest Mach number the guard accepts.
    pub fn mach_limit(&self) -> f64 {
        self.mach_limit
    }

    /// Sets the body-force density (N/m^3), e.g. a pressure gradient driving flow through pores.
    pub fn set_body_force_n_m3(&mut self, f: [f64; 3]) {
        let lu = f.map(|v| self.units.force_density_lu(v));
        self.lattice.set_body_force(lu);
    }

    /// Advances one fluid step, running the stability guard every `guard_every` steps.
    pub fn step(&mut self) -> Result<(), SimError> {
        self.lattice.step();
        if self.lattice.steps() % self.guard_every == 0 {
            guard::check(&self.lattice, self.mach_limit)?;
        }
        Ok(())
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.lattice.steps() as f64 * self.units.dt_s
    }

    /// Domain-wide measurements.
    pub fn summary(&self) -> FluidSummary {
        fluid_summary(&self.lattice, &self.units, self.initial_mass)
    }
}

/// Domain-wide measurements of a lattice (SI): superficial velocity, mean excess pressure of the
/// fluid cells, largest speed and Mach number, and the mass relative to `initial_mass`.
pub fn fluid_summary(
    lattice: &LatticeD3Q15,
    units: &LatticeUnits,
    initial_mass: f64,
) -> FluidSummary {
    let moments = lattice.all_moments();
    let cells = moments.len() as f64;
    let mut mom = [0.0; 3];
    let (mut p_sum, mut n_fluid, mut umax) = (0.0, 0usize, 0.0f64);
    for (c, m) in moments.iter().enumerate() {
        if lattice.is_solid(c) {
            continue;
        }
        n_fluid += 1;
        for (a, v) in mom.iter_mut().enumerate() {
            *v += m.density * m.velocity[a];
        }
        p_sum += (m.density - 1.0) / 3.0;
        umax = umax.max(m.velocity.iter().map(|v| v * v).sum::<f64>().sqrt());
    }
    FluidSummary {
        step: lattice.steps(),
        time_s: lattice.steps() as f64 * units.dt_s,
        superficial_velocity_m_s: mom.map(|v| units.velocity_m_s(v / cells)),
        mean_excess_pressure_pa: units.pressure_pa(p_sum / n_fluid.max(1) as f64),
        max_speed_m_s: units.velocity_m_s(umax),
        max_mach: umax * 3f64.sqrt(),
        relative_mass_change: lattice.total_mass() / initial_mass - 1.0,
    }
}
