//! quicksand-dem: discrete element method for spherical grains.
//!
//! Polydisperse spheres in a box periodic in x and y, with planar walls and fixed or
//! prescribed-motion grains; linear spring-dashpot and Hertz-Mindlin contact laws with
//! Cundall-Strack friction history and optional rolling resistance; linked cells plus a Verlet
//! list; velocity-Verlet integration; soil-mechanics measurements. SI units throughout.
//! Parallel with rayon inside the caller's pool; results are bitwise independent of the thread
//! count.
//!
//! # Modelling choices
//!
//! - **Normal force**: linear spring k_n delta, or Hertz (4/3) E* sqrt(R*) delta^(3/2).
//! - **Normal damping**: for the linear spring a linear dashpot with zeta(e) from the closed form
//!   (tension allowed, so the closed-form duration and restitution hold exactly); for Hertz the
//!   Tsuji-type nonlinear dashpot 2 beta sqrt(m* k(delta)) with k = 2 E* sqrt(R* delta), the
//!   force clamped at zero, and beta(e) from Thornton, Cummins & Cleary (2013), the relation
//!   fitted for exactly that no-tension model.
//! - **Tangential force**: Cundall-Strack spring on the accumulated tangential displacement
//!   (rotated into the current tangent plane keeping its length), k_t constant (linear) or
//!   Mindlin's 8 G* sqrt(R* delta); Coulomb limit mu F_n; a dashpot with the normal damping
//!   ratio that acts only while the contact sticks, so sliding transmits exactly mu F_n.
//! - **Rolling resistance** (optional): elastic-plastic spring-dashpot of Ai et al. (2011).
//! - **Local damping** (optional, off by default): Cundall's non-viscous damping.
//! - **Integration**: velocity Verlet for translation and angular velocity; no orientation is
//!   tracked (spheres). The closing half kick of one step and the opening one of the next share
//!   one pass over the grains.
//! - **Time step**: refused above `time_step_safety` (default 0.2) times the critical step, the
//!   smaller of 2 sqrt(m*/k) for the stiffest linear law with m* = m_min / 2 and the Rayleigh
//!   time of the smallest grain for Hertz.
//! - **Neighbour search**: grains are re-sorted by cell (z slowest) at every list rebuild;
//!   half Verlet list in CSR form, history aligned to the list and carried over by stable id.
//! - **Determinism**: grains are grouped into chunks of whole cell layers (independent of the
//!   thread count); a chunk's pairs reach only itself and the next chunk, so even and odd
//!   chunks are processed in two parallel phases without atomics, each chunk serially.

// Negated comparisons are deliberate: `!(x > 0.0)` also rejects NaN. Index loops run over
// several structure-of-arrays fields at once.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

pub mod bench;
pub mod boundary;
pub mod contact;
pub mod error;
pub mod material;
pub mod measure;
pub mod neighbour;
pub mod particles;
pub mod rng;
pub mod system;

/// The vector type of the public API (glam 0.30), re-exported so callers need no glam dependency.
pub use glam;
pub use glam::DVec3;

pub use boundary::{Wall, WallMotion};
pub use contact::{ContactLaw, DampingModel, NormalModel, RollingModel, TangentialModel};
pub use error::DemError;
pub use material::Material;
pub use neighbour::{brute_force_pairs, NeighbourList, PeriodicBox};
pub use particles::{Motion, ParticleSpec, Particles};
pub use system::{ContactInfo, DemConfig, PairContactLaw, System, SystemSnapshot};
