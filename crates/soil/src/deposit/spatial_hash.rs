//! A uniform-grid hash of sphere centres, periodic in x and y, and the minimum image of a
//! periodic distance.

use std::collections::HashMap;

use glam::DVec3;

/// Uniform-grid hash of sphere centres, periodic in x and y, for overlap queries.
pub(super) struct SpatialHash {
    cell_m: f64,
    nx: i64,
    ny: i64,
    lx: f64,
    ly: f64,
    cells: HashMap<(i64, i64, i64), Vec<usize>>,
}

impl SpatialHash {
    pub(super) fn new(lx: f64, ly: f64, cell_m: f64) -> Self {
        let nx = ((lx / cell_m).floor() as i64).max(1);
        let ny = ((ly / cell_m).floor() as i64).max(1);
        Self {
            cell_m,
            nx,
            ny,
            lx,
            ly,
            cells: HashMap::new(),
        }
    }

    fn key(&self, p: DVec3) -> (i64, i64, i64) {
        let ix = ((p.x.rem_euclid(self.lx) / self.lx * self.nx as f64) as i64).min(self.nx - 1);
        let iy = ((p.y.rem_euclid(self.ly) / self.ly * self.ny as f64) as i64).min(self.ny - 1);
        let iz = (p.z / self.cell_m).floor() as i64;
        (ix, iy, iz)
    }

    pub(super) fn insert(&mut self, p: DVec3, index: usize) {
        let k = self.key(p);
        self.cells.entry(k).or_default().push(index);
    }

    fn axis_cells(i: i64, n: i64) -> Vec<i64> {
        if n <= 3 {
            (0..n).collect()
        } else {
            vec![(i - 1).rem_euclid(n), i, (i + 1).rem_euclid(n)]
        }
    }

    /// Calls `f` with every stored index in the 27 cells around `p`.
    pub(super) fn for_near(&self, p: DVec3, mut f: impl FnMut(usize) -> bool) -> bool {
        let (ix, iy, iz) = self.key(p);
        for x in Self::axis_cells(ix, self.nx) {
            for y in Self::axis_cells(iy, self.ny) {
                for z in iz - 1..=iz + 1 {
                    if let Some(v) = self.cells.get(&(x, y, z)) {
                        for &j in v {
                            if !f(j) {
                                return false;
                            }
                        }
                    }
                }
            }
        }
        true
    }
}

pub(super) fn min_image(d: DVec3, lx: f64, ly: f64) -> DVec3 {
    DVec3::new(
        d.x - lx * (d.x / lx).round(),
        d.y - ly * (d.y / ly).round(),
        d.z,
    )
}
