//! Neighbour search: linked cells feeding a Verlet list with a skin, and the brute-force oracle.
//!
//! The list is a half list in compressed-row (CSR) form: row `i` holds the partners `j > i`
//! whose centre distance (minimum image) is below `r_i + r_j + skin`. Grains are sorted by cell
//! with the z layer slowest, so a partner lies in the same cell layer as `i` or in the next one;
//! the force kernel relies on this to update forces without atomics. When z is periodic, a pair
//! across the z boundary (top cell layer with bottom cell layer) is listed in the row of the
//! grain in the top layer (its partner then has the smaller index), so that it too belongs to
//! "this layer and the next one", the bottom layer following the top one.

use glam::DVec3;

/// Periodic box lengths (m): x and y are always periodic, z is periodic when `length_z_m` is
/// finite and open when it is `f64::INFINITY`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodicBox {
    /// Box length along x (m).
    pub length_x_m: f64,
    /// Box length along y (m).
    pub length_y_m: f64,
    /// Box length along z (m); `f64::INFINITY` for an open z (no images, no wrap).
    pub length_z_m: f64,
}

impl PeriodicBox {
    /// `true` when z is periodic.
    #[inline]
    pub fn periodic_z(&self) -> bool {
        self.length_z_m.is_finite()
    }

    /// Minimum-image separation `b - a` (m). Valid when both points lie within one box length of
    /// the box (positions are wrapped at each list rebuild and move less than the skin between).
    /// With an open z, `0.5 * length_z_m` is infinite and the z test never fires.
    #[inline(always)]
    pub fn separation(&self, a: DVec3, b: DVec3) -> DVec3 {
        let mut d = b - a;
        let (lx, ly, lz) = (self.length_x_m, self.length_y_m, self.length_z_m);
        if d.x > 0.5 * lx {
            d.x -= lx;
        } else if d.x < -0.5 * lx {
            d.x += lx;
        }
        if d.y > 0.5 * ly {
            d.y -= ly;
        } else if d.y < -0.5 * ly {
            d.y += ly;
        }
        if d.z > 0.5 * lz {
            d.z -= lz;
        } else if d.z < -0.5 * lz {
            d.z += lz;
        }
        d
    }

    /// Wraps x, y (and z when periodic) into [0, L).
    #[inline]
    pub fn wrap(&self, p: DVec3) -> DVec3 {
        let wrap1 = |x: f64, l: f64| {
            let w = x - l * (x / l).floor();
            if w >= l {
                w - l
            } else {
                w
            }
        };
        DVec3::new(
            wrap1(p.x, self.length_x_m),
            wrap1(p.y, self.length_y_m),
            if self.periodic_z() {
                wrap1(p.z, self.length_z_m)
            } else {
                p.z
            },
        )
    }
}

/// The cell grid of one rebuild.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct CellGrid {
    pub nx: usize,
    pub ny: usize,
    pub nz: usize,
    pub inv_cx: f64,
    pub inv_cy: f64,
    pub inv_cz: f64,
    pub z0: f64,
    /// z periodic: neighbour cells wrap in z (then `nz >= 3`, checked by `System::new`).
    pub periodic_z: bool,
}

impl CellGrid {
    /// Cells at least `range_m` wide, covering x, y of the box and z of `z_min..=z_max` (open
    /// z) or of the box (periodic z, the bounds then unused).
    ///
    /// An open z gets at most `max_layers` cell layers (>= 2): where the grains spread over
    /// more (grains flung far apart by a run that blew up), the layers grow taller than
    /// `range_m` instead, which keeps every contact within neighbouring cells and the grid's
    /// memory bounded by the caller's cap.
    pub fn new(bx: &PeriodicBox, range_m: f64, z_min: f64, z_max: f64, max_layers: usize) -> Self {
        let nx = ((bx.length_x_m / range_m).floor() as usize).max(1);
        let ny = ((bx.length_y_m / range_m).floor() as usize).max(1);
        let (nz, inv_cz, z0) = if bx.periodic_z() {
            let nz = ((bx.length_z_m / range_m).floor() as usize).max(1);
            (nz, nz as f64 / bx.length_z_m, 0.0)
        } else {
            let layers = ((z_max - z_min) / range_m).floor() + 1.0;
            let cap = max_layers.max(2);
            if layers <= cap as f64 {
                ((layers as usize).max(1), 1.0 / range_m, z_min)
            } else {
                // Height (z_max - z_min) / (cap - 1) >= range_m, so z_max falls in the last layer.
                (cap, (cap - 1) as f64 / (z_max - z_min), z_min)
            }
        };
        Self {
            nx,
            ny,
            nz,
            inv_cx: nx as f64 / bx.length_x_m,
            inv_cy: ny as f64 / bx.length_y_m,
            inv_cz,
            z0,
            periodic_z: bx.periodic_z(),
        }
    }

    pub fn count(&self) -> usize {
        self.nx * self.ny * self.nz
    }

    /// Cell coordinates of a wrapped position.
    #[inline]
    pub fn coords(&self, p: DVec3) -> (usize, usize, usize) {
        let cx = ((p.x * self.inv_cx) as usize).min(self.nx - 1);
        let cy = ((p.y * self.inv_cy) as usize).min(self.ny - 1);
        let cz = (((p.z - self.z0) * self.inv_cz).max(0.0) as usize).min(self.nz - 1);
        (cx, cy, cz)
    }

    /// Cell key with z slowest.
    #[inline]
    pub fn key(&self, c: (usize, usize, usize)) -> usize {
        (c.2 * self.ny + c.1) * self.nx + c.0
    }

    /// The distinct neighbour cells (periodic in x, y, and in z when the grid is) of cell `c`,
    /// written into `out`.
    pub fn neighbours(&self, c: (usize, usize, usize), out: &mut Vec<usize>) {
        out.clear();
        let unique = self.nx >= 3 && self.ny >= 3;
        for dz in -1i64..=1 {
            let mut z = c.2 as i64 + dz;
            if self.periodic_z {
                z = z.rem_euclid(self.nz as i64);
            } else if z < 0 || z >= self.nz as i64 {
                continue;
            }
            for dy in -1i64..=1 {
                let y = (c.1 as i64 + dy).rem_euclid(self.ny as i64) as usize;
                for dx in -1i64..=1 {
                    let x = (c.0 as i64 + dx).rem_euclid(self.nx as i64) as usize;
                    let k = self.key((x, y, z as usize));
                    // With three or more cells along x and y the 27 cells are distinct; fewer
                    // cells wrap onto each other and need deduplication.
                    if unique || !out.contains(&k) {
                        out.push(k);
                    }
                }
            }
        }
    }
}

/// The Verlet list with per-contact history aligned to its entries.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct NeighbourList {
    /// Row offsets, length n + 1.
    pub row_start: Vec<u32>,
    /// Partner index of each entry.
    pub partner: Vec<u32>,
    /// Tangential spring displacement of each entry (m), the Cundall-Strack history:
    /// displacement of `j`'s contact point relative to `i`'s.
    pub tangential_m: Vec<DVec3>,
    /// Rolling spring moment on `i` of each entry (N m); empty when no law has rolling
    /// resistance.
    pub rolling_n_m: Vec<DVec3>,
    /// First particle index of each chunk (z-layer group), plus n at the end.
    pub chunk_start: Vec<usize>,
    /// Positions at the last build (m), for the half-skin displacement criterion.
    pub reference_position_m: Vec<DVec3>,
    /// Number of builds so far.
    pub builds: u64,
}

impl NeighbourList {
    /// Number of entries.
    pub fn len(&self) -> usize {
        self.partner.len()
    }

    /// `true` when the list is empty.
    pub fn is_empty(&self) -> bool {
        self.partner.is_empty()
    }

    /// Entries of row `i`.
    #[inline]
    pub fn row(&self, i: usize) -> std::ops::Range<usize> {
        self.row_start[i] as usize..self.row_start[i + 1] as usize
    }
}

/// All pairs (by id, smaller id first, sorted) whose minimum-image centre distance is below
/// `r_a + r_b + extra_m`: the O(n^2) oracle of the neighbour search.
pub fn brute_force_pairs(
    bx: &PeriodicBox,
    position_m: &[DVec3],
    radius_m: &[f64],
    id: &[u32],
    extra_m: f64,
) -> Vec<(u32, u32)> {
    let n = position_m.len();
    let mut out = Vec::new();
    for a in 0..n {
        for b in a + 1..n {
            let d = bx.separation(position_m[a], position_m[b]);
            let r = radius_m[a] + radius_m[b] + extra_m;
            if d.length_squared() < r * r {
                let (p, q) = (id[a].min(id[b]), id[a].max(id[b]));
                out.push((p, q));
            }
        }
    }
    out.sort_unstable();
    out
}
