//! Runs split over several ranks: the communication interface, the decomposition of the
//! lattice into slabs and the fluid stepped slab by slab (issue 23).
//!
//! - [`comm`]: what a decomposed run needs of its transport ([`Comm`]): neighbour shifts,
//!   gathers, broadcasts and minimum reductions. [`comm::SingleRank`] for one process,
//!   [`comm::LocalRanks`] for ranks as threads of one process (the tests of the decomposition
//!   run without MPI), and with the cargo feature `mpi` the MPI processes of `mpirun`
//!   (`comm::mpi::MpiComm`, rsmpi over the system's OpenMPI).
//! - [`slabs`]: the lattice cut into slabs of whole z-planes, one per rank, balanced by fluid
//!   cells.
//! - [`fluid`]: one rank's slab of the lattice with its halo planes ([`FluidSlab`]): stepped
//!   on its own, its halos exchanged after every step pair, the stability guard and the
//!   gathering of the whole lattice for outputs and checkpoints done together by all ranks.
//!
//! The arithmetic of every cell is that of the undivided lattice, and every reduction either
//! gathers per-cell values to one rank or is order-independent (minima), so a decomposed run
//! gives bit for bit the results of the undivided one on any number of ranks.

pub mod comm;
pub mod error;
pub mod fluid;
pub mod slabs;

pub use comm::{Comm, CommError, LocalRanks, SingleRank};
pub use error::ParallelError;
pub use fluid::FluidSlab;
pub use slabs::{SlabPartition, HALO_PLANES};
