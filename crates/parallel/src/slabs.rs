//! The lattice cut into slabs of whole z-planes, one per rank.
//!
//! Slabs along z suit the soil column, the main job: it is tall (84 planes for 36 x 36 cells
//! in the default), the grains settle along z and the walls and pressure faces of the
//! permeameters are z faces. A slab cut leaves the x-rows, along which the kernel vectorises,
//! whole, so each cell's arithmetic is that of the undivided lattice.

use std::ops::Range;

use crate::ParallelError;

/// Halo planes a slab keeps on each side it shares with another rank.
///
/// Two: the AA pattern's odd step reads and writes the neighbour planes, so after a step pair
/// the outermost halo plane holds values computed from a missing neighbour, and the next one
/// in holds some of them; every plane further in is exact (`fluid` module docs). Exchanging
/// two whole planes after every pair keeps every owned plane exact.
pub const HALO_PLANES: usize = 2;

/// Which z-planes each rank owns.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SlabPartition {
    /// `cuts[r]..cuts[r + 1]`: the planes of rank r; `cuts[0] = 0`, the last `nz`.
    cuts: Vec<usize>,
    /// Whether z is periodic (the first and the last slab are then neighbours).
    periodic: bool,
}

impl SlabPartition {
    /// Cuts `weight.len()` planes into `ranks` slabs of about equal total weight (e.g. the
    /// fluid cells of each plane: the kernel's work), each at least [`HALO_PLANES`] planes.
    pub fn balanced(weight: &[usize], ranks: usize, periodic: bool) -> Result<Self, ParallelError> {
        let nz = weight.len();
        let ranks = ranks.max(1);
        if nz < ranks * HALO_PLANES {
            return Err(ParallelError::TooFewPlanes {
                planes: nz,
                ranks,
                min: HALO_PLANES,
                most: nz / HALO_PLANES,
            });
        }
        // Every plane counts at least 1, so that solid planes are shared out too.
        let mut cum = Vec::with_capacity(nz + 1);
        cum.push(0u128);
        for &w in weight {
            cum.push(cum[cum.len() - 1] + w.max(1) as u128);
        }
        let total = cum[nz];
        let mut cuts = vec![0usize; ranks + 1];
        cuts[ranks] = nz;
        for k in 1..ranks {
            let target = total * k as u128 / ranks as u128;
            // The plane boundary whose cumulative weight is nearest the target.
            let above = cum.partition_point(|&c| c < target).min(nz);
            let below = above.saturating_sub(1);
            let mut cut = if target - cum[below] <= cum[above] - target {
                below
            } else {
                above
            };
            cut = cut.max(cuts[k - 1] + HALO_PLANES);
            cut = cut.min(nz - (ranks - k) * HALO_PLANES);
            cuts[k] = cut;
        }
        Ok(Self { cuts, periodic })
    }

    /// Number of ranks.
    pub fn ranks(&self) -> usize {
        self.cuts.len() - 1
    }

    /// The planes rank `rank` owns.
    pub fn owned(&self, rank: usize) -> Range<usize> {
        self.cuts[rank]..self.cuts[rank + 1]
    }

    /// The ranks owning the slabs below and above `rank`'s (`None` at a non-periodic end).
    pub fn neighbours(&self, rank: usize) -> (Option<usize>, Option<usize>) {
        let n = self.ranks();
        let below = if rank > 0 {
            Some(rank - 1)
        } else {
            self.periodic.then_some(n - 1)
        };
        let above = if rank + 1 < n {
            Some(rank + 1)
        } else {
            self.periodic.then_some(0)
        };
        (below, above)
    }

    /// Whether z is periodic.
    pub fn periodic(&self) -> bool {
        self.periodic
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_planes_are_shared_out_evenly() {
        let p = SlabPartition::balanced(&[10; 12], 3, false).unwrap();
        assert_eq!([p.owned(0), p.owned(1), p.owned(2)], [0..4, 4..8, 8..12]);
        assert_eq!(p.neighbours(0), (None, Some(1)));
        assert_eq!(p.neighbours(2), (Some(1), None));
        let q = SlabPartition::balanced(&[10; 12], 3, true).unwrap();
        assert_eq!(q.neighbours(0), (Some(2), Some(1)));
        assert_eq!(q.neighbours(2), (Some(1), Some(0)));
    }

    #[test]
    fn heavy_planes_get_narrower_slabs_but_never_below_the_halo() {
        let mut w = vec![1; 20];
        w[..5].fill(100);
        let p = SlabPartition::balanced(&w, 2, false).unwrap();
        assert_eq!(p.owned(0), 0..3);
        let q = SlabPartition::balanced(&[0, 0, 0, 0, 1000, 1000], 3, false).unwrap();
        for r in 0..3 {
            assert!(q.owned(r).len() >= HALO_PLANES, "{:?}", q.owned(r));
        }
        assert!(matches!(
            SlabPartition::balanced(&[1; 5], 3, false),
            Err(ParallelError::TooFewPlanes { most: 2, .. })
        ));
    }
}
