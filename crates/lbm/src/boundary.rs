//! Boundary conditions, all placed half-way along the lattice links.
//!
//! - Periodic faces wrap a link exactly onto the opposite face (index arithmetic, no halo copy),
//!   so nothing accumulates at the seam.
//! - No-slip walls and solid obstacle cells use half-way bounce-back: the wall lies mid-link.
//! - Moving walls add Ladd's (1994, J. Fluid Mech. 271:285, Eq. 5) momentum correction
//!   `f_-i = f*_i - 6 w_i rho_0 (e_i . u_w)`, with the reference density rho_0 = 1.
//! - Pressure (constant-density) faces: the populations arriving through the face are set by a
//!   density-imposing closure after Zou and He (1997, Phys. Fluids 9:1591), bouncing back the
//!   non-equilibrium part, see `kernel::aa::close_pressure`. The density is imposed at the
//!   centres of the first fluid layer. (Anti-bounce-back, tried first, left a 2.8 % end effect on
//!   the flux of a pressure-driven channel at L/H = 4: it reflects the shear part of the
//!   non-equilibrium with the wrong sign.)

use serde::{Deserialize, Serialize};

/// The six faces of the box in the order x-, x+, y-, y+, z-, z+.
pub const FACE_NAMES: [&str; 6] = ["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"];

/// Boundary condition on one face of the lattice box, in lattice units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum FaceBoundary {
    /// Wraps onto the opposite face; must be set on both faces of an axis.
    #[default]
    Periodic,
    /// Resting no-slip wall (half-way bounce-back).
    NoSlip,
    /// Wall moving with velocity `velocity_lu` (lattice units, |u| << 1/sqrt(3)), half-way
    /// bounce-back with Ladd's moving-wall term. The wall keeps its position: a tangential
    /// velocity drives a shear flow, a normal one passes the mass flux rho_0 u_n of a piston
    /// (`Lattice::set_moving_wall_velocity_lu`).
    MovingWall {
        /// Wall velocity in lattice units (dx/dt).
        velocity_lu: [f64; 3],
    },
    /// Open boundary at constant density `density_lu` (lattice units; pressure = density / 3).
    Pressure {
        /// Imposed density in lattice units (the reference density is 1).
        density_lu: f64,
    },
}

/// Lattice extent in cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dims {
    /// Cells along x (the contiguous axis).
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// Cells along z.
    pub nz: usize,
}

impl Dims {
    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.nx * self.ny * self.nz
    }

    /// Number of x-rows (pencils), one per (y, z).
    pub fn rows(&self) -> usize {
        self.ny * self.nz
    }

    /// Linear index of cell (x, y, z): x fastest, then y, then z.
    #[inline(always)]
    pub fn index(&self, x: usize, y: usize, z: usize) -> usize {
        x + self.nx * (y + self.ny * z)
    }

    /// Coordinates of a linear index.
    #[inline]
    pub fn coords(&self, c: usize) -> (usize, usize, usize) {
        (
            c % self.nx,
            (c / self.nx) % self.ny,
            c / (self.nx * self.ny),
        )
    }

    /// Extent along axis `a`.
    #[inline(always)]
    pub fn extent(&self, a: usize) -> usize {
        [self.nx, self.ny, self.nz][a]
    }
}

/// Where a link from a fluid cell leads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Link {
    /// To the fluid cell with this linear index (possibly across a periodic seam).
    Fluid(usize),
    /// Into a wall or solid obstacle moving with this velocity (lattice units).
    Bounce([f64; 3]),
    /// Through an open boundary held at this density (lattice units).
    Open(f64),
}

/// Face precedence where a diagonal link leaves through an edge or corner shared by two faces:
/// a resting wall wins over a moving one, and any wall over an open boundary, so that corners of
/// a lid-driven box and the wall edges of a pressure-driven channel stay no-slip.
fn precedence(b: &FaceBoundary) -> u8 {
    match b {
        FaceBoundary::NoSlip => 3,
        FaceBoundary::MovingWall { .. } => 2,
        FaceBoundary::Pressure { .. } => 1,
        FaceBoundary::Periodic => 0,
    }
}

/// Classifies the link from cell (x, y, z) along lattice vector `d`.
///
/// `solid` tells whether an in-domain cell is a resting solid obstacle.
#[inline]
pub fn classify(
    dims: &Dims,
    faces: &[FaceBoundary; 6],
    pos: [usize; 3],
    d: [i32; 3],
    solid: impl Fn(usize) -> bool,
) -> Link {
    let mut n = [0usize; 3];
    let mut crossed: Option<&FaceBoundary> = None;
    for a in 0..3 {
        let ext = dims.extent(a) as i64;
        let mut c = pos[a] as i64 + d[a] as i64;
        if c < 0 || c >= ext {
            let face = &faces[2 * a + usize::from(c >= ext)];
            if matches!(face, FaceBoundary::Periodic) {
                c = c.rem_euclid(ext);
            } else if crossed.is_none_or(|f| precedence(face) > precedence(f)) {
                crossed = Some(face);
            }
        }
        n[a] = c.clamp(0, ext - 1) as usize;
    }
    match crossed {
        Some(FaceBoundary::NoSlip) => Link::Bounce([0.0; 3]),
        Some(FaceBoundary::MovingWall { velocity_lu }) => Link::Bounce(*velocity_lu),
        Some(FaceBoundary::Pressure { density_lu }) => Link::Open(*density_lu),
        Some(FaceBoundary::Periodic) => unreachable!("periodic faces never end a link"),
        None => {
            let c = dims.index(n[0], n[1], n[2]);
            if solid(c) {
                Link::Bounce([0.0; 3])
            } else {
                Link::Fluid(c)
            }
        }
    }
}
