//! The pore-fluid solver: lattice Boltzmann method on D3Q15 (the seed paper's lattice, Eqs. 1-6)
//! and D3Q19, with BGK and TRT collision, Guo forcing and half-way boundaries.
//!
//! Everything here is in lattice units (dx = dt = 1, reference density 1, c_s^2 = 1/3); the
//! conversion from SI lives in `quicksand-units`. The hot path is [`Lattice::step`], the in-place
//! AA-pattern kernel of [`kernel::aa`]; [`kernel::reference::ReferenceLattice`] is its plain oracle.

// Population index loops mirror the equations (sum over i of f_i e_i); iterators would hide that.
#![allow(clippy::needless_range_loop)]

pub mod bench;
pub mod body;
pub mod boundary;
pub mod collision;
pub mod error;
pub mod guard;
pub mod kernel;
pub mod lattice;
pub mod psm;
pub mod real;
pub mod stencil;
pub mod storage;

pub use body::{BodyLoad, BodyMotion, BodySurface, Periods, NO_BODY};
pub use boundary::{Dims, FaceBoundary, Link, FACE_NAMES};
pub use collision::{Collision, Relaxation, MAGIC_POISEUILLE};
pub use error::LbmError;
pub use lattice::{
    equilibrium, moments, CellMoments, CoverMass, CoverTotals, Lattice, LatticeConfig,
    LatticeSnapshot, SimdLevel, COVER_TERM,
};
pub use psm::PartialCells;
pub use real::Real;
pub use stencil::{Stencil, D3Q15, D3Q19};

/// D3Q15 lattice in double precision, the default fluid solver.
pub type LatticeD3Q15 = Lattice<f64, D3Q15, 15>;
