//! The neighbour-list rebuild: grains re-sorted by cell, the Verlet list rebuilt in parallel
//! blocks, the contact history carried over by stable id, and the grains grouped into chunks of
//! whole cell layers for the force kernel.

use glam::DVec3;
use rayon::prelude::*;

use super::{System, SERIAL_BELOW};
use crate::neighbour::CellGrid;
use crate::particles::{Motion, PermuteScratch};

/// Grains per block of the parallel list build (fixed, independent of the thread count).
const REBUILD_BLOCK: usize = 1024;

/// Buffers of the rebuild, kept between rebuilds to avoid allocations.
#[derive(Debug, Clone, Default)]
pub(super) struct RebuildScratch {
    keys: Vec<u32>,
    cell_start: Vec<u32>,
    perm: Vec<u32>,
    permute: PermuteScratch,
    old_id: Vec<u32>,
    old_index_of_id: Vec<u32>,
    old_row_start: Vec<u32>,
    old_partner: Vec<u32>,
    old_tangential: Vec<DVec3>,
    old_rolling: Vec<DVec3>,
    block_partners: Vec<Vec<u32>>,
    block_rows: Vec<Vec<u32>>,
    block_cells: Vec<Vec<usize>>,
    wall_tmp: Vec<DVec3>,
}

impl System {
    /// Sorts the grains by cell, rebuilds the Verlet list and carries the contact history over
    /// by id.
    pub(super) fn rebuild(&mut self) {
        // Far more layers than any packing needs (a settled column of n grains spans about
        // n^(1/3) of them); the cap only binds for grains scattered far along an open z.
        fn max_cell_layers(n: usize) -> usize {
            4 * n + 64
        }
        let n = self.particles.len();
        let skin = self.config.skin_m;
        let bx = self.bx;
        for p in &mut self.particles.position_m {
            *p = bx.wrap(*p);
        }
        let p = &self.particles;
        let r_max = p.radius_m.iter().fold(0.0f64, |a, &b| a.max(b));
        let range = 2.0 * r_max + skin;
        let (mut z_min, mut z_max) = (f64::INFINITY, f64::NEG_INFINITY);
        for x in &p.position_m {
            z_min = z_min.min(x.z);
            z_max = z_max.max(x.z);
        }
        if n == 0 {
            z_min = 0.0;
            z_max = 0.0;
        }
        let grid = CellGrid::new(&bx, range, z_min, z_max, max_cell_layers(n));
        let sc = &mut self.scratch;
        sc.keys.clear();
        sc.keys.extend(
            p.position_m
                .iter()
                .map(|&x| grid.key(grid.coords(x)) as u32),
        );
        let nc = grid.count();
        sc.cell_start.clear();
        sc.cell_start.resize(nc + 1, 0);
        for &k in &sc.keys {
            sc.cell_start[k as usize + 1] += 1;
        }
        for c in 0..nc {
            sc.cell_start[c + 1] += sc.cell_start[c];
        }
        sc.perm.clear();
        sc.perm.resize(n, 0);
        {
            let mut fill = sc.cell_start.clone();
            for (i, &k) in sc.keys.iter().enumerate() {
                sc.perm[fill[k as usize] as usize] = i as u32;
                fill[k as usize] += 1;
            }
        }
        // Keep the old list (old index space) for the history carry-over.
        sc.old_id.clear();
        sc.old_id.extend_from_slice(&p.id);
        sc.old_index_of_id.clear();
        sc.old_index_of_id.resize(n, 0);
        for (i, &id) in p.id.iter().enumerate() {
            sc.old_index_of_id[id as usize] = i as u32;
        }
        std::mem::swap(&mut sc.old_row_start, &mut self.list.row_start);
        std::mem::swap(&mut sc.old_partner, &mut self.list.partner);
        std::mem::swap(&mut sc.old_tangential, &mut self.list.tangential_m);
        std::mem::swap(&mut sc.old_rolling, &mut self.list.rolling_n_m);
        let perm = std::mem::take(&mut sc.perm);
        self.particles.permute(&perm, &mut sc.permute);
        let nw = self.walls.len();
        for hist in [&mut self.wall_tangential, &mut self.wall_rolling] {
            if hist.is_empty() {
                continue;
            }
            sc.wall_tmp.clear();
            for &o in &perm {
                let o = o as usize;
                sc.wall_tmp.extend_from_slice(&hist[o * nw..(o + 1) * nw]);
            }
            std::mem::swap(hist, &mut sc.wall_tmp);
        }
        self.scratch.perm = perm;
        for k in self.scratch.keys.iter_mut() {
            *k = 0;
        }
        let p = &self.particles;
        let sc = &mut self.scratch;
        let list = &mut self.list;
        // Rows are built in parallel in fixed blocks of grains (each block serially, so the
        // list does not depend on the thread count), then concatenated.
        let nb = n.div_ceil(REBUILD_BLOCK).max(1);
        sc.block_partners.resize_with(nb, Vec::new);
        sc.block_rows.resize_with(nb, Vec::new);
        sc.block_cells.resize_with(nb, Vec::new);
        let cell_start = &sc.cell_start;
        let layer_cells = grid.nx * grid.ny;
        let build_block =
            |b: usize, parts: &mut Vec<u32>, rows: &mut Vec<u32>, cells: &mut Vec<usize>| {
                parts.clear();
                rows.clear();
                let mut last_cell = None;
                for i in b * REBUILD_BLOCK..((b + 1) * REBUILD_BLOCK).min(n) {
                    let xi = p.position_m[i];
                    let ri = p.radius_m[i];
                    let free_i = matches!(p.motion[i], Motion::Free);
                    let ci = grid.coords(xi);
                    if Some(ci) != last_cell {
                        grid.neighbours(ci, cells);
                        last_cell = Some(ci);
                    }
                    let row0 = parts.len();
                    for &c in cells.iter() {
                        let (a, b) = (cell_start[c] as usize, cell_start[c + 1] as usize);
                        // Pairs across a periodic z boundary go into the top-layer grain's row
                        // (module doc of `neighbour`); nz >= 3 keeps the two cases apart.
                        let cz = c / layer_cells;
                        let first = if grid.periodic_z && ci.2 == 0 && cz == grid.nz - 1 {
                            continue;
                        } else if grid.periodic_z && ci.2 == grid.nz - 1 && cz == 0 {
                            a
                        } else {
                            a.max(i + 1)
                        };
                        for j in first..b {
                            if !free_i && !matches!(p.motion[j], Motion::Free) {
                                continue;
                            }
                            let d = bx.separation(xi, p.position_m[j]);
                            let r = ri + p.radius_m[j] + skin;
                            if d.length_squared() < r * r {
                                parts.push(j as u32);
                            }
                        }
                    }
                    parts[row0..].sort_unstable();
                    rows.push((parts.len() - row0) as u32);
                }
            };
        if n >= SERIAL_BELOW {
            sc.block_partners
                .par_iter_mut()
                .zip(sc.block_rows.par_iter_mut())
                .zip(sc.block_cells.par_iter_mut())
                .enumerate()
                .for_each(|(b, ((parts, rows), cells))| build_block(b, parts, rows, cells));
        } else {
            for (b, ((parts, rows), cells)) in sc
                .block_partners
                .iter_mut()
                .zip(sc.block_rows.iter_mut())
                .zip(sc.block_cells.iter_mut())
                .enumerate()
            {
                build_block(b, parts, rows, cells);
            }
        }
        list.row_start.clear();
        list.partner.clear();
        list.row_start.push(0);
        for (parts, rows) in sc.block_partners.iter().zip(&sc.block_rows) {
            list.partner.extend_from_slice(parts);
            for &len in rows {
                let last = *list.row_start.last().unwrap_or(&0);
                list.row_start.push(last + len);
            }
        }
        // History carry-over by id.
        let m = list.partner.len();
        list.tangential_m.clear();
        list.tangential_m.resize(m, DVec3::ZERO);
        list.rolling_n_m.clear();
        if self.has_rolling {
            list.rolling_n_m.resize(m, DVec3::ZERO);
        }
        if !sc.old_row_start.is_empty() {
            let find = |a: u32, b: u32| -> Option<usize> {
                let oi = sc.old_index_of_id[a as usize] as usize;
                let (s, e) = (
                    sc.old_row_start[oi] as usize,
                    sc.old_row_start[oi + 1] as usize,
                );
                (s..e).find(|&k| sc.old_id[sc.old_partner[k] as usize] == b)
            };
            for i in 0..n {
                let a = p.id[i];
                for e in list.row_start[i] as usize..list.row_start[i + 1] as usize {
                    let b = p.id[list.partner[e] as usize];
                    let (k, sign) = match find(a, b) {
                        Some(k) => (k, 1.0),
                        None => match find(b, a) {
                            Some(k) => (k, -1.0),
                            None => continue,
                        },
                    };
                    list.tangential_m[e] = sc.old_tangential[k] * sign;
                    if self.has_rolling && !sc.old_rolling.is_empty() {
                        list.rolling_n_m[e] = sc.old_rolling[k] * sign;
                    }
                }
            }
        }
        // Chunks: groups of whole cell layers, at least `min_chunk` grains each.
        list.chunk_start.clear();
        list.chunk_start.push(0);
        let min_chunk = (n / 64).max(64);
        let layer_size = grid.nx * grid.ny;
        let mut last = 0usize;
        for z in 1..grid.nz {
            let s = sc.cell_start[z * layer_size] as usize;
            if s - last >= min_chunk {
                list.chunk_start.push(s);
                last = s;
            }
        }
        if n > last || list.chunk_start.len() == 1 {
            list.chunk_start.push(n);
        }
        // With a periodic z the last chunk also writes chunk 0, which the two-phase scheme
        // keeps free of conflicts only for an even number of chunks (or a single one): merge
        // the last two chunks of an odd count.
        let n_chunks = list.chunk_start.len() - 1;
        if grid.periodic_z && n_chunks >= 3 && n_chunks % 2 == 1 {
            list.chunk_start.remove(n_chunks - 1);
        }
        list.reference_position_m.clear();
        list.reference_position_m.extend_from_slice(&p.position_m);
        list.builds += 1;
        self.grid = grid;
        self.forces_valid = false;
    }
}
