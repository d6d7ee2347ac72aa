//! Which lattice nodes each grain covers.
//!
//! A node is solid and belongs to a grain if it lies strictly inside the sphere (its distance to
//! the centre, minimum image on periodic axes, is below the radius); grains crossing a periodic
//! seam therefore cover nodes on both sides. Where two grains overlap (contact overlaps are a
//! small fraction of a radius) the node goes to the grain it lies deeper in, r - d largest, ties
//! to the lower id, so that the map depends only on the grains, not on their storage order or
//! the thread count.

use rayon::prelude::*;

use quicksand_dem::Particles;
use quicksand_lbm::NO_BODY;

use crate::Grid;

/// Reusable buffers of [`map_grains`].
#[derive(Debug, Default, Clone)]
pub struct MapScratch {
    /// Each grain's centre in node coordinates, radius in spacings and id, by storage index.
    spheres: Vec<([f64; 3], f64, u32)>,
    /// Storage index of each grain id.
    index_of_id: Vec<u32>,
    plane_grains: Vec<Vec<u32>>,
    /// The planes 0..nz of [`map_grains`].
    all_planes: Vec<usize>,
}

/// Fills `cover[c]` with the id of the grain covering node `c`, or [`NO_BODY`]. Parallel over
/// z-planes, each a pure function of the grains.
///
/// A node's depth in a grain is computed only where a second grain reaches a claimed node (a
/// contact's overlap), from the claimant's sphere, with the same operations as the newcomer's:
/// the result is that of keeping every node's depth, without its 8 bytes per cell.
pub fn map_grains(grid: &Grid, grains: &Particles, cover: &mut [u32], scratch: &mut MapScratch) {
    let mut planes = std::mem::take(&mut scratch.all_planes);
    planes.clear();
    planes.extend(0..grid.dims.nz);
    map_grains_planes(grid, grains, &planes, cover, scratch);
    scratch.all_planes = planes;
}

/// [`map_grains`] for the z-planes `planes` of the lattice only (a slab of it, halo planes
/// included, in the slab's order): plane k of `cover` is plane `planes[k]` of the whole
/// lattice, and each is computed with the same operations as there.
pub fn map_grains_planes(
    grid: &Grid,
    grains: &Particles,
    planes: &[usize],
    cover: &mut [u32],
    scratch: &mut MapScratch,
) {
    let d = grid.dims;
    let dx = grid.units.dx_m;
    let plane = d.nx * d.ny;
    scratch.plane_grains.resize(d.nz, Vec::new());
    for p in &mut scratch.plane_grains {
        p.clear();
    }
    scratch.spheres.clear();
    scratch.index_of_id.clear();
    // Grains by the z-planes they reach, in index order (the depth rule makes order irrelevant).
    for i in 0..grains.len() {
        let c = grid.node_coordinates(grains.position_m[i]);
        let r = grains.radius_m[i] / dx;
        let id = grains.id[i];
        scratch.spheres.push((c, r, id));
        let slot = id as usize;
        if scratch.index_of_id.len() <= slot {
            scratch.index_of_id.resize(slot + 1, u32::MAX);
        }
        scratch.index_of_id[slot] = i as u32;
        for k in node_range(c[2] - r, c[2] + r, d.nz, grid.periodic[2]) {
            scratch.plane_grains[k].push(i as u32);
        }
    }
    let periods = grid.periods();
    let spheres = &scratch.spheres;
    let index_of_id = &scratch.index_of_id;
    // r - |node - centre| of node (ix, jy, k) in sphere `s` (minimum image), or None outside.
    let depth = |s: &([f64; 3], f64, u32), ix: usize, jy: usize, k: usize| -> Option<f64> {
        let (c, r, _) = *s;
        let dz = periods.min_image([0.0, 0.0, k as f64], [0.0, 0.0, c[2]])[2];
        let dy = periods.min_image([0.0, jy as f64, 0.0], [0.0, c[1], 0.0])[1];
        let dxv = periods.min_image([ix as f64, 0.0, 0.0], [c[0], 0.0, 0.0])[0];
        let d2 = dxv * dxv + dy * dy + dz * dz;
        (d2 < r * r).then(|| r - d2.sqrt())
    };
    let plane_grains = &scratch.plane_grains;
    cover
        .par_chunks_mut(plane)
        .zip(planes.par_iter())
        .for_each(|(cov, &k)| {
            let list = &plane_grains[k];
            cov.fill(NO_BODY);
            for &i in list {
                let s = &spheres[i as usize];
                let (c, r, id) = *s;
                let dz = periods.min_image([0.0, 0.0, k as f64], [0.0, 0.0, c[2]])[2];
                let rz2 = r * r - dz * dz;
                if rz2 <= 0.0 {
                    continue;
                }
                let rz = rz2.sqrt();
                for jy in node_range(c[1] - rz, c[1] + rz, d.ny, grid.periodic[1]) {
                    let dy = periods.min_image([0.0, jy as f64, 0.0], [0.0, c[1], 0.0])[1];
                    let ry2 = rz2 - dy * dy;
                    if ry2 <= 0.0 {
                        continue;
                    }
                    let ry = ry2.sqrt();
                    for ix in node_range(c[0] - ry, c[0] + ry, d.nx, grid.periodic[0]) {
                        let dxv = periods.min_image([ix as f64, 0.0, 0.0], [c[0], 0.0, 0.0])[0];
                        let d2 = dxv * dxv + dy * dy + dz * dz;
                        if d2 >= r * r {
                            continue;
                        }
                        let n = ix + d.nx * jy;
                        let held = cov[n];
                        if held == NO_BODY {
                            cov[n] = id;
                            continue;
                        }
                        // Deeper wins, ties to the lower id.
                        let here = r - d2.sqrt();
                        let other = &spheres[index_of_id[held as usize] as usize];
                        let there = depth(other, ix, jy, k).unwrap_or(f64::NEG_INFINITY);
                        if here > there || (here == there && id < held) {
                            cov[n] = id;
                        }
                    }
                }
            }
        });
}

/// Node indices in `(lo, hi)` along an axis of `n` nodes, wrapped if periodic, clipped if not;
/// each index at most once.
pub(crate) fn node_range(
    lo: f64,
    hi: f64,
    n: usize,
    periodic: bool,
) -> impl Iterator<Item = usize> {
    let (a, b) = (lo.ceil() as i64, hi.floor() as i64);
    let (a, b) = if periodic {
        (a, b.min(a + n as i64 - 1))
    } else {
        (a.max(0), b.min(n as i64 - 1))
    };
    (a..=b).map(move |v| v.rem_euclid(n as i64) as usize)
}
