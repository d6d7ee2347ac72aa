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

/// Halo planes of a slab whose bodies are re-mapped every step pair: the cells a body
/// uncovers are refilled from their neighbours' density, so a refill in the outermost halo
/// plane is wrong too, and one more plane keeps every owned plane exact.
pub const MOVING_BODY_HALO_PLANES: usize = 3;

/// Resting-obstacle planes outside the halo planes on each shared side of a slab (not
/// exchanged): the slab's lattice ends in solid cells there, so its last fluid plane takes the
/// kernel's vector path with obstacle links instead of the general path of cells with links
/// through a face, which costs about 15 times a vector cell (`crate::fluid`).
pub const SEAL_PLANES: usize = 1;

/// Which z-planes each rank owns.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SlabPartition {
    /// `cuts[r]..cuts[r + 1]`: the planes of rank r; `cuts[0] = 0`, the last `nz`.
    cuts: Vec<usize>,
    /// Whether z is periodic (the first and the last slab are then neighbours).
    periodic: bool,
    /// Halo planes per shared side, also the fewest planes a slab has.
    halo: usize,
}

impl SlabPartition {
    /// Cuts `weight.len()` planes into `ranks` slabs, each at least [`HALO_PLANES`] planes,
    /// balancing the ranks' work: the smallest bound on any rank's work for which cutting each
    /// slab as long as the bound allows shares out every plane. A rank's work is the weight
    /// of its planes (e.g. their fluid cells, what the kernel updates) plus that of the halo
    /// planes it steps with them on each side it shares. A plane counts at least 1, so that
    /// solid planes are shared out too.
    pub fn balanced(weight: &[usize], ranks: usize, periodic: bool) -> Result<Self, ParallelError> {
        Self::balanced_with_halo(weight, ranks, periodic, HALO_PLANES)
    }

    /// [`SlabPartition::balanced`] for slabs with `halo` (>= [`HALO_PLANES`]) halo planes per
    /// shared side.
    pub fn balanced_with_halo(
        weight: &[usize],
        ranks: usize,
        periodic: bool,
        halo: usize,
    ) -> Result<Self, ParallelError> {
        let h = halo.max(HALO_PLANES);
        let nz = weight.len();
        let ranks = ranks.max(1);
        if nz < ranks * h {
            return Err(ParallelError::TooFewPlanes {
                planes: nz,
                ranks,
                min: h,
                most: nz / h,
            });
        }
        let w: Vec<u64> = weight.iter().map(|&v| v.max(1) as u64).collect();
        let mut cum = Vec::with_capacity(nz + 1);
        cum.push(0u64);
        for &v in &w {
            cum.push(cum[cum.len() - 1] + v);
        }
        let sum = |a: usize, b: usize| cum[b] - cum[a];
        // The halo planes below plane `a` and from plane `b` on (wrapped where periodic).
        let halo_below = |a: usize| -> u64 {
            (1..=h)
                .map(|k| {
                    if a >= k {
                        w[a - k]
                    } else if periodic {
                        w[nz + a - k]
                    } else {
                        0
                    }
                })
                .sum()
        };
        let halo_above = |b: usize| -> u64 {
            (0..h)
                .map(|k| {
                    if b + k < nz {
                        w[b + k]
                    } else if periodic {
                        w[b + k - nz]
                    } else {
                        0
                    }
                })
                .sum()
        };
        let shares = |r: usize, side_below: bool| -> bool {
            ranks > 1 && (periodic || if side_below { r > 0 } else { r + 1 < ranks })
        };
        let work = |r: usize, a: usize, b: usize| -> u64 {
            sum(a, b)
                + if shares(r, true) { halo_below(a) } else { 0 }
                + if shares(r, false) { halo_above(b) } else { 0 }
        };
        // Greedy cuts for a bound on the work: each slab as long as the bound allows, leaving
        // enough planes for the ranks after it; `None` where the bound is too small.
        let cuts_for = |bound: u64| -> Option<Vec<usize>> {
            let mut cuts = vec![0usize];
            for r in 0..ranks {
                let a = cuts[r];
                let last = nz - (ranks - 1 - r) * h;
                let mut b = a + h;
                if b > last || work(r, a, b) > bound {
                    return None;
                }
                while b < last && (r + 1 < ranks) && work(r, a, b + 1) <= bound {
                    b += 1;
                }
                if r + 1 == ranks {
                    if work(r, a, nz) > bound {
                        return None;
                    }
                    b = nz;
                }
                cuts.push(b);
            }
            Some(cuts)
        };
        // The smallest bound that admits cuts (work grows with the bound's slack: bisection).
        let (mut lo, mut hi) = (0u64, work(0, 0, nz) + cum[nz]);
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if cuts_for(mid).is_some() {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
        let cuts = cuts_for(lo).ok_or(ParallelError::TooFewPlanes {
            planes: nz,
            ranks,
            min: h,
            most: nz / h,
        })?;
        Ok(Self {
            cuts,
            periodic,
            halo: h,
        })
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

    /// Halo planes per shared side.
    pub fn halo(&self) -> usize {
        self.halo
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_planes_are_shared_out_by_work_halos_included() {
        // Edge ranks step one halo side, the middle one two: 5 + 2, 4 + 4, 5 + 2 planes
        // would be uneven; 5, 3, 5 planes give 7, 7, 7.
        let p = SlabPartition::balanced(&[10; 13], 3, false).unwrap();
        assert_eq!([p.owned(0), p.owned(1), p.owned(2)], [0..5, 5..8, 8..13]);
        let even = SlabPartition::balanced(&[10; 12], 2, false).unwrap();
        assert_eq!([even.owned(0), even.owned(1)], [0..6, 6..12]);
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
        // Rank 0: 3 heavy planes and 2 heavy halo planes (500); rank 1: 2 heavy and 15 light
        // planes and 2 heavy halo planes (415). Cutting after 2 planes would give 400 and 515.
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
