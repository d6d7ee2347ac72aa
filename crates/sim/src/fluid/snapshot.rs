//! Exact snapshot of a fluid-only model, and its checkpoint encoding (the lattice, then the
//! initial mass; `docs/checkpoints.md`).

use std::io::{self, Read, Write};

use quicksand_codec::{DecodeError, Decoder, Encoder, Snapshot};
use quicksand_lbm::LatticeSnapshot;

use super::{FluidModel, SimError};

/// Everything a [`FluidModel`] carries from one step to the next. Its units, guard interval
/// and Mach limit come from the scenario; restore into a model built from it.
#[derive(Debug, Clone, PartialEq)]
pub struct FluidSnapshot {
    /// The fluid (lattice units).
    pub lattice: LatticeSnapshot<f64>,
    /// Total fluid mass at construction (lattice units), the reference of the mass change.
    pub initial_mass: f64,
}

impl FluidModel {
    /// Copies out the complete state.
    pub fn snapshot(&self) -> FluidSnapshot {
        FluidSnapshot {
            lattice: self.lattice.snapshot(),
            initial_mass: self.initial_mass,
        }
    }

    /// Replaces the lattice's state by `lattice` (e.g. gathered from the ranks of a
    /// decomposed run), keeping the initial mass. On error the model is unchanged.
    pub fn restore_lattice(&mut self, lattice: &LatticeSnapshot<f64>) -> Result<(), SimError> {
        self.lattice.restore(lattice)?;
        Ok(())
    }

    /// Replaces the state by `snap`, taken from a model built from the same scenario. On error
    /// the model is unchanged.
    pub fn restore(&mut self, snap: &FluidSnapshot) -> Result<(), SimError> {
        self.lattice.restore(&snap.lattice)?;
        self.initial_mass = snap.initial_mass;
        Ok(())
    }
}

/// The lattice, then the initial mass (f64).
impl Snapshot for FluidSnapshot {
    fn encode<W: Write>(&self, e: &mut Encoder<W>) -> io::Result<()> {
        self.lattice.encode(e)?;
        e.f64(self.initial_mass)
    }

    fn decode<R: Read>(d: &mut Decoder<R>) -> Result<Self, DecodeError> {
        Ok(FluidSnapshot {
            lattice: LatticeSnapshot::decode(d)?,
            initial_mass: d.f64()?,
        })
    }
}
