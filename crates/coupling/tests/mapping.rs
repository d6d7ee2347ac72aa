//! `map_grains` against a brute-force oracle: every node tested against every grain, the node
//! going to the grain it lies deepest in (ties to the lower id), minimum image on periodic axes.

use glam::DVec3;
use quicksand_coupling::mapping::{map_grains, map_grains_planes, MapScratch};
use quicksand_coupling::Grid;
use quicksand_dem::Particles;
use quicksand_lbm::{Dims, NO_BODY};
use quicksand_units::LatticeUnits;

/// Deterministic numbers in [0, 1) (64-bit LCG, Knuth's MMIX constants).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn grid(periodic: [bool; 3]) -> Grid {
    Grid {
        origin_m: DVec3::ZERO,
        units: LatticeUnits {
            dx_m: 1.0,
            dt_s: 1.0,
            density_kg_m3: 1.0,
        },
        dims: Dims {
            nx: 20,
            ny: 18,
            nz: 16,
        },
        periodic,
    }
}

/// `n` grains of radius 2.5-4 spacings anywhere in the box (many overlap, some cross seams),
/// ids a permutation that differs from the storage order.
fn grains(n: usize, seed: u64, g: &Grid) -> Particles {
    let mut rng = Lcg(seed);
    let l = [g.dims.nx, g.dims.ny, g.dims.nz].map(|v| v as f64);
    let position_m = (0..n)
        .map(|_| DVec3::new(rng.next() * l[0], rng.next() * l[1], rng.next() * l[2]))
        .collect();
    let radius_m = (0..n).map(|_| 2.5 + 1.5 * rng.next()).collect();
    Particles {
        id: (0..n as u32).map(|i| (i * 7 + 3) % n as u32).collect(),
        radius_m,
        position_m,
        ..Particles::default()
    }
}

fn brute_force(g: &Grid, p: &Particles) -> Vec<u32> {
    let d = g.dims;
    let ext = [d.nx, d.ny, d.nz].map(|v| v as f64);
    let mut cover = vec![NO_BODY; d.cells()];
    for (c, slot) in cover.iter_mut().enumerate() {
        let (x, y, z) = d.coords(c);
        let node = [x as f64, y as f64, z as f64];
        let mut best = (f64::NEG_INFINITY, NO_BODY);
        for i in 0..p.len() {
            let centre = g.node_coordinates(p.position_m[i]);
            let r = p.radius_m[i] / g.units.dx_m;
            let mut v = [0.0; 3];
            for a in 0..3 {
                v[a] = node[a] - centre[a];
                if g.periodic[a] {
                    v[a] -= ext[a] * (v[a] / ext[a]).round();
                }
            }
            let d2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
            if d2 >= r * r {
                continue;
            }
            let depth = r - d2.sqrt();
            let id = p.id[i];
            if depth > best.0 || (depth == best.0 && id < best.1) {
                best = (depth, id);
            }
        }
        *slot = best.1;
    }
    cover
}

fn mapped(g: &Grid, p: &Particles, threads: usize) -> Vec<u32> {
    let mut cover = vec![0; g.dims.cells()];
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| map_grains(g, p, &mut cover, &mut MapScratch::default()));
    cover
}

#[test]
fn overlapping_grains_across_seams_map_as_the_brute_force_oracle() {
    for (k, periodic) in [
        [true, true, true],
        [true, true, false],
        [false, true, false],
    ]
    .into_iter()
    .enumerate()
    {
        let g = grid(periodic);
        let p = grains(40, 11 + k as u64, &g);
        let oracle = brute_force(&g, &p);
        let contested = (0..g.dims.cells())
            .filter(|&c| {
                let (x, y, z) = g.dims.coords(c);
                let node = DVec3::new(x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5);
                let inside = (0..p.len())
                    .filter(|&i| {
                        let mut v = node - p.position_m[i];
                        for a in 0..3 {
                            let l = [20.0, 18.0, 16.0][a];
                            if periodic[a] {
                                v[a] -= l * (v[a] / l).round();
                            }
                        }
                        v.length_squared() < p.radius_m[i] * p.radius_m[i]
                    })
                    .count();
                inside > 1
            })
            .count();
        assert!(
            contested > 100,
            "the set-up must make grains compete: {contested} nodes"
        );
        assert_eq!(
            mapped(&g, &p, 2),
            oracle,
            "periodic {periodic:?}, 2 threads"
        );
        assert_eq!(mapped(&g, &p, 1), oracle, "periodic {periodic:?}, 1 thread");
        // The storage order does not matter.
        let mut rev = p.clone();
        rev.id.reverse();
        rev.radius_m.reverse();
        rev.position_m.reverse();
        assert_eq!(
            mapped(&g, &rev, 2),
            oracle,
            "periodic {periodic:?}, reversed"
        );
    }
}

#[test]
fn a_slab_of_planes_maps_as_those_planes_of_the_whole_lattice() {
    for periodic in [[true, true, true], [true, true, false]] {
        let g = grid(periodic);
        let p = grains(40, 5, &g);
        let whole = mapped(&g, &p, 2);
        let plane = g.dims.nx * g.dims.ny;
        // A slab with halo planes across the periodic seam (where z is periodic), and one in
        // the middle; planes in the slab's own order.
        let slabs: Vec<Vec<usize>> = if periodic[2] {
            vec![vec![14, 15, 0, 1, 2, 3, 4], vec![5, 6, 7, 8, 9]]
        } else {
            vec![vec![0, 1, 2, 3], vec![5, 6, 7, 8, 9]]
        };
        for planes in slabs {
            let mut cover = vec![0; planes.len() * plane];
            map_grains_planes(&g, &p, &planes, &mut cover, &mut MapScratch::default());
            for (k, &z) in planes.iter().enumerate() {
                assert_eq!(
                    cover[k * plane..(k + 1) * plane],
                    whole[z * plane..(z + 1) * plane],
                    "{periodic:?}: plane {z}"
                );
            }
            assert!(cover.iter().any(|&c| c != NO_BODY));
        }
    }
}
