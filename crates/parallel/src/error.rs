//! The errors of a decomposed run.

use quicksand_lbm::LbmError;
use thiserror::Error;

use crate::comm::CommError;

/// Why a decomposed run cannot go on.
#[derive(Debug, Error)]
pub enum ParallelError {
    /// The fluid solver refused a parameter or became unstable.
    #[error(transparent)]
    Lattice(#[from] LbmError),
    /// Communication between ranks failed.
    #[error(transparent)]
    Comm(#[from] CommError),
    /// The lattice has too few z-planes for the number of ranks.
    #[error(
        "{ranks} ranks cannot split {planes} z-planes: each rank needs at least {min} \
         (at most {most} ranks for this lattice)"
    )]
    TooFewPlanes {
        /// z-planes of the lattice.
        planes: usize,
        /// Ranks asked for.
        ranks: usize,
        /// Planes each rank needs.
        min: usize,
        /// The most ranks the lattice allows.
        most: usize,
    },
    /// A partition made for another lattice.
    #[error(
        "the slab partition does not cut this lattice's {planes} z-planes (periodic: {periodic})"
    )]
    PartitionMismatch {
        /// z-planes of the lattice.
        planes: usize,
        /// Whether its z axis is periodic.
        periodic: bool,
    },
    /// The model holds what is not decomposed yet.
    #[error("{what} do not run on several ranks yet")]
    NotDecomposed {
        /// What is not decomposed.
        what: &'static str,
    },
}
