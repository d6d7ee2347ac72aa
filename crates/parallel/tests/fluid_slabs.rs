//! A lattice stepped slab by slab on 1-4 in-process ranks gives bit for bit the populations of
//! the undivided lattice, whatever its z faces, and its guard names the same cell.

use quicksand_lbm::{Collision, Dims, FaceBoundary, LatticeConfig, LatticeD3Q15, LatticeSnapshot};
use quicksand_parallel::{Comm, FluidSlab, LocalRanks};

/// A lattice with obstacles, a body force and a disturbed initial state, so that every
/// population differs from cell to cell.
fn lattice(z_faces: [FaceBoundary; 2], collision: Collision) -> LatticeD3Q15 {
    let dims = Dims {
        nx: 11,
        ny: 6,
        nz: 17,
    };
    let mut faces = [FaceBoundary::Periodic; 6];
    faces[2] = FaceBoundary::NoSlip;
    faces[3] = FaceBoundary::MovingWall {
        velocity_lu: [0.01, 0.0, 0.002],
    };
    faces[4] = z_faces[0];
    faces[5] = z_faces[1];
    let mut l = LatticeD3Q15::new(&LatticeConfig {
        dims,
        faces,
        collision,
        tau: 0.8,
    })
    .unwrap();
    for (x, y, z) in [
        (3, 2, 4),
        (4, 2, 4),
        (7, 3, 9),
        (1, 1, 16),
        (5, 4, 0),
        (2, 3, 8),
    ] {
        l.set_solid(x, y, z, true).unwrap();
    }
    l.set_body_force([2e-6, -1e-6, 3e-6]);
    l.fill_equilibrium(|c| {
        let (x, y, z) = dims.coords(c);
        let s = (0.3 * x as f64 + 0.7 * y as f64 + 0.45 * z as f64).sin();
        (
            1.0 + 0.01 * s,
            [0.01 * s, -0.004 * s * s, 0.006 * (z as f64 * 0.4).cos()],
        )
    });
    l
}

fn stepped(mut l: LatticeD3Q15, steps: u64) -> LatticeSnapshot<f64> {
    for _ in 0..steps {
        l.step();
    }
    l.snapshot()
}

fn decomposed(l: &LatticeD3Q15, ranks: usize, steps: u64) -> LatticeSnapshot<f64> {
    let global = l.snapshot();
    let results = LocalRanks::run(ranks, |comm| {
        let partition = FluidSlab::partition(&global, comm.size()).unwrap();
        let mut slab = FluidSlab::new(&global, &partition, comm.rank()).unwrap();
        for _ in 0..steps {
            slab.step(comm).unwrap();
        }
        slab.check_stability(comm, 0.3).unwrap();
        slab.gather(comm, 0, &partition, (comm.rank() == 0).then_some(&global))
            .unwrap()
    });
    results.into_iter().next().flatten().unwrap()
}

#[test]
fn slabs_step_bit_for_bit_as_the_undivided_lattice() {
    let cases = [
        ([FaceBoundary::Periodic; 2], Collision::Bgk),
        (
            [
                FaceBoundary::NoSlip,
                FaceBoundary::Pressure { density_lu: 0.998 },
            ],
            Collision::default(),
        ),
        (
            [
                FaceBoundary::MovingWall {
                    velocity_lu: [0.0, 0.003, 0.0],
                },
                FaceBoundary::NoSlip,
            ],
            Collision::Bgk,
        ),
    ];
    for (z_faces, collision) in cases {
        for steps in [6, 7] {
            let whole = stepped(lattice(z_faces, collision), steps);
            for ranks in 1..=4 {
                let parts = decomposed(&lattice(z_faces, collision), ranks, steps);
                assert_eq!(parts.steps, whole.steps);
                assert_eq!(parts.swapped, whole.swapped);
                let differ = parts
                    .populations
                    .iter()
                    .zip(&whole.populations)
                    .filter(|(a, b)| a.to_bits() != b.to_bits())
                    .count();
                assert_eq!(
                    differ, 0,
                    "{z_faces:?} {collision:?}, {ranks} ranks, {steps} steps: {differ} values differ"
                );
            }
        }
    }
}

#[test]
fn the_guard_names_the_cell_the_undivided_guard_names() {
    let mut l = lattice([FaceBoundary::Periodic; 2], Collision::Bgk);
    // Two cells far too fast, in different slabs; the lower index is the one reported.
    l.fill_equilibrium(|c| {
        let (x, y, z) = l_dims().coords(c);
        let fast = (x, y, z) == (6, 2, 12) || (x, y, z) == (2, 4, 3);
        (1.0, [if fast { 0.25 } else { 0.0 }, 0.0, 0.0])
    });
    let expected = quicksand_lbm::guard::check(&l, 0.3)
        .unwrap_err()
        .to_string();
    assert!(expected.contains("(2, 4, 3)"), "{expected}");
    let global = l.snapshot();
    for ranks in 1..=4 {
        let errors = LocalRanks::run(ranks, |comm| {
            let partition = FluidSlab::partition(&global, comm.size()).unwrap();
            let slab = FluidSlab::new(&global, &partition, comm.rank()).unwrap();
            slab.check_stability(comm, 0.3).unwrap_err().to_string()
        });
        for e in errors {
            assert_eq!(e, expected, "{ranks} ranks");
        }
    }
}

fn l_dims() -> Dims {
    Dims {
        nx: 11,
        ny: 6,
        nz: 17,
    }
}

/// Three moving, spinning spheres (one across the periodic z seam where z is periodic, one
/// across a slab boundary) covering the lattice of `lattice`, with `surface`.
fn with_bodies(z_faces: [FaceBoundary; 2], surface: quicksand_lbm::BodySurface) -> LatticeD3Q15 {
    use quicksand_lbm::{BodyMotion, CoverMass, NO_BODY};
    let mut l = lattice(z_faces, Collision::default());
    let d = l.dims();
    let bodies = [
        (
            [5.2, 3.1, 16.4],
            2.6,
            [0.004, -0.002, 0.003],
            [0.0, 0.003, -0.002],
        ),
        (
            [2.3, 2.4, 8.6],
            2.2,
            [-0.003, 0.001, -0.004],
            [0.002, 0.0, 0.004],
        ),
        (
            [8.1, 2.9, 4.2],
            2.4,
            [0.001, 0.002, 0.005],
            [-0.003, 0.001, 0.0],
        ),
    ];
    let motion: Vec<BodyMotion> = bodies
        .iter()
        .map(|&(c, _, v, w)| BodyMotion {
            centre_lu: c,
            velocity_lu: v,
            omega_lu: w,
        })
        .collect();
    let radius: Vec<f64> = bodies.iter().map(|b| b.1).collect();
    let periods = l.periods();
    let mut cover = vec![NO_BODY; d.cells()];
    for (c, slot) in cover.iter_mut().enumerate() {
        if l.is_solid(c) {
            continue;
        }
        let (x, y, z) = d.coords(c);
        for (b, &(centre, r, _, _)) in bodies.iter().enumerate() {
            let a = periods.min_image([x as f64, y as f64, z as f64], centre);
            if a.iter().map(|v| v * v).sum::<f64>() < r * r {
                *slot = b as u32;
            }
        }
    }
    l.set_body_motion(&motion);
    l.set_body_radii(&radius);
    l.set_body_surface(surface);
    l.cover_cells_with(&cover, CoverMass::KeepDensity).unwrap();
    l
}

#[test]
fn moving_body_links_on_slabs_step_bit_for_bit_as_on_the_undivided_lattice() {
    use quicksand_lbm::BodySurface;
    let walls = [
        FaceBoundary::NoSlip,
        FaceBoundary::Pressure { density_lu: 1.001 },
    ];
    for z_faces in [[FaceBoundary::Periodic; 2], walls] {
        for surface in [BodySurface::HalfWay, BodySurface::Interpolated] {
            let steps = 8;
            let mut whole = with_bodies(z_faces, surface);
            let global = whole.snapshot();
            for _ in 0..steps {
                whole.step();
            }
            let whole_loads = whole.body_loads();
            let whole = whole.snapshot();
            let radius = [2.6, 2.2, 2.4];
            for ranks in 1..=4 {
                let results = LocalRanks::run(ranks, |comm| {
                    let partition = FluidSlab::partition(&global, comm.size()).unwrap();
                    let mut slab = FluidSlab::new(&global, &partition, comm.rank()).unwrap();
                    slab.lattice_mut().set_body_radii(&radius);
                    slab.lattice_mut().set_body_surface(surface);
                    for _ in 0..steps {
                        slab.step(comm).unwrap();
                    }
                    let loads = slab.body_loads(comm).unwrap();
                    let snap = slab
                        .gather(comm, 0, &partition, (comm.rank() == 0).then_some(&global))
                        .unwrap();
                    (snap, loads)
                });
                for (_, loads) in &results {
                    assert_eq!(loads.len(), 3);
                    for (a, b) in loads.iter().zip(&whole_loads) {
                        let bits = |l: &quicksand_lbm::BodyLoad| {
                            [l.force_lu, l.torque_lu]
                                .concat()
                                .iter()
                                .map(|v| v.to_bits())
                                .collect::<Vec<_>>()
                        };
                        assert_eq!(bits(a), bits(b), "{z_faces:?} {surface:?}, {ranks} ranks");
                    }
                    assert!(whole_loads.iter().all(|l| l.force_lu != [0.0; 3]));
                }
                let parts = results.into_iter().next().and_then(|r| r.0).unwrap();
                let differ = parts
                    .populations
                    .iter()
                    .zip(&whole.populations)
                    .filter(|(a, b)| a.to_bits() != b.to_bits())
                    .count();
                assert_eq!(
                    differ, 0,
                    "{z_faces:?} {surface:?}, {ranks} ranks: {differ} differ"
                );
            }
        }
    }
}

/// The body covering each cell of the planes `planes` of the lattice `d` (spheres about the
/// motions' centres, minimum image where periodic; a later sphere wins an overlap).
fn sphere_cover(
    d: Dims,
    planes: &[usize],
    motion: &[quicksand_lbm::BodyMotion],
    radius: &[f64],
    periods: quicksand_lbm::Periods,
) -> Vec<u32> {
    let mut cover = vec![quicksand_lbm::NO_BODY; d.nx * d.ny * planes.len()];
    for (k, &z) in planes.iter().enumerate() {
        for y in 0..d.ny {
            for x in 0..d.nx {
                for (b, (m, r)) in motion.iter().zip(radius).enumerate() {
                    let a = periods.min_image([x as f64, y as f64, z as f64], m.centre_lu);
                    if a.iter().map(|v| v * v).sum::<f64>() < r * r {
                        cover[x + d.nx * (y + d.ny * k)] = b as u32;
                    }
                }
            }
        }
    }
    cover
}

/// Halo planes of the slabs in [`bodies_re_mapped_every_pair_on_slabs_match_the_undivided_lattice_bit_for_bit`].
const RE_MAPPED_HALO: usize = quicksand_parallel::slabs::MOVING_BODY_HALO_PLANES;

#[test]
fn bodies_re_mapped_every_pair_on_slabs_match_the_undivided_lattice_bit_for_bit() {
    use quicksand_lbm::{BodySurface, CoverMass};
    let walls = [
        FaceBoundary::NoSlip,
        FaceBoundary::Pressure { density_lu: 1.001 },
    ];
    let radius = [2.6, 2.2, 2.4];
    let pairs = 8;
    // Fast enough (0.08-0.1 cells per pair) that every pair covers and uncovers cells.
    let speed = |b: usize| {
        [
            [0.04, -0.02, 0.05],
            [-0.03, 0.01, -0.05],
            [0.01, 0.02, 0.05],
        ][b]
    };
    let motion_at = |start: &[quicksand_lbm::BodyMotion], pair: usize| {
        start
            .iter()
            .enumerate()
            .map(|(b, m)| quicksand_lbm::BodyMotion {
                centre_lu: [0, 1, 2].map(|a| m.centre_lu[a] + 2.0 * pair as f64 * speed(b)[a]),
                velocity_lu: speed(b),
                omega_lu: m.omega_lu,
            })
            .collect::<Vec<_>>()
    };
    let bits = |l: &quicksand_lbm::BodyLoad| {
        [l.force_lu, l.torque_lu]
            .concat()
            .iter()
            .map(|v| v.to_bits())
            .collect::<Vec<_>>()
    };
    for z_faces in [[FaceBoundary::Periodic; 2], walls] {
        for surface in [BodySurface::HalfWay, BodySurface::Interpolated] {
            let mut whole = with_bodies(z_faces, surface);
            let global = whole.snapshot();
            let start = whole.body_motion().to_vec();
            let d = whole.dims();
            let periods = whole.periods();
            let all: Vec<usize> = (0..d.nz).collect();
            let mut impulses = Vec::new();
            let covering_before = whole.covering_mass();
            for pair in 1..=pairs {
                let motion = motion_at(&start, pair);
                whole.set_body_motion(&motion);
                let cover = sphere_cover(d, &all, &motion, &radius, periods);
                impulses.push(
                    whole
                        .cover_cells_with(&cover, CoverMass::KeepDensity)
                        .unwrap(),
                );
                whole.step();
                whole.step();
            }
            assert!(impulses.iter().flatten().any(|l| l.force_lu != [0.0; 3]));
            let whole_loads = whole.body_loads();
            let whole_snap = whole.snapshot();
            for ranks in 1..=4 {
                let results = LocalRanks::run(ranks, |comm| {
                    let partition =
                        FluidSlab::partition_with_halo(&global, comm.size(), RE_MAPPED_HALO)
                            .unwrap();
                    let mut slab = FluidSlab::new(&global, &partition, comm.rank()).unwrap();
                    slab.lattice_mut().set_body_radii(&radius);
                    slab.lattice_mut().set_body_surface(surface);
                    let mut got = Vec::new();
                    for pair in 1..=pairs {
                        let motion = motion_at(&start, pair);
                        slab.lattice_mut().set_body_motion(&motion);
                        let cover = sphere_cover(d, slab.planes(), &motion, &radius, periods);
                        got.push(
                            slab.cover_cells(comm, &cover, CoverMass::KeepDensity)
                                .unwrap(),
                        );
                        slab.step(comm).unwrap();
                        slab.step(comm).unwrap();
                    }
                    let loads = slab.body_loads(comm).unwrap();
                    let covering = slab.lattice().covering_mass();
                    let snap = slab
                        .gather(comm, 0, &partition, (comm.rank() == 0).then_some(&global))
                        .unwrap();
                    (snap, loads, got, covering)
                });
                for (_, loads, got, covering) in &results {
                    let what = format!("{z_faces:?} {surface:?}, {ranks} ranks");
                    // Counted since the slab was cut (whole numbers: exact).
                    let since = whole.covering_mass() - covering_before;
                    assert_eq!(*covering, since, "{what}");
                    for (a, b) in loads.iter().zip(&whole_loads) {
                        assert_eq!(bits(a), bits(b), "loads: {what}");
                    }
                    for (p, (a, b)) in got.iter().zip(&impulses).enumerate() {
                        for (x, y) in a.iter().zip(b) {
                            assert_eq!(bits(x), bits(y), "impulse of pair {p}: {what}");
                        }
                    }
                }
                let parts = results.into_iter().next().and_then(|r| r.0).unwrap();
                let differ = parts
                    .populations
                    .iter()
                    .zip(&whole_snap.populations)
                    .filter(|(a, b)| a.to_bits() != b.to_bits())
                    .count();
                assert_eq!(
                    differ, 0,
                    "{z_faces:?} {surface:?}, {ranks} ranks: {differ} differ"
                );
            }
        }
    }
}
