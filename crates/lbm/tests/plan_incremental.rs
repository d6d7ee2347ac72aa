//! The plan kept up to date cell by cell as bodies move equals a plan built from scratch.

use quicksand_lbm::kernel::plan::{Plan, RowPlan};
use quicksand_lbm::{
    BodyMotion, Collision, Dims, FaceBoundary, Lattice, LatticeConfig, D3Q15, NO_BODY,
};

fn sorted_links(row: &RowPlan) -> Vec<(u32, u8, u32, u32, i8)> {
    row.moving
        .iter()
        .map(|l| (l.x, l.dir, l.solid, l.body, l.seam))
        .collect()
}

#[test]
fn incremental_plan_equals_full_rebuild() {
    let dims = Dims {
        nx: 24,
        ny: 20,
        nz: 18,
    };
    let mut faces = [FaceBoundary::Periodic; 6];
    faces[4] = FaceBoundary::NoSlip;
    faces[5] = FaceBoundary::NoSlip;
    let mut lat = Lattice::<f64, D3Q15, 15>::new(&LatticeConfig {
        dims,
        faces,
        collision: Collision::default(),
        tau: 0.8,
    })
    .unwrap();
    lat.set_solid(12, 3, 9, true).unwrap();
    // A resting obstacle at the x seam, next to the grain that crosses it.
    lat.set_solid(23, 15, 6, true).unwrap();
    let mut centres = [[6.3, 5.2, 8.1], [15.7, 12.4, 9.6], [0.4, 17.0, 5.0]];
    let radii = [3.3, 4.1, 2.6];
    let velocity = [
        [0.31, 0.17, -0.11],
        [-0.23, 0.29, 0.07],
        [0.19, -0.21, 0.13],
    ];
    for round in 0..12 {
        let motion: Vec<BodyMotion> = centres
            .iter()
            .map(|&c| BodyMotion {
                centre_lu: c,
                ..BodyMotion::default()
            })
            .collect();
        lat.set_body_motion(&motion);
        let mut cover = vec![NO_BODY; dims.cells()];
        for (c, slot) in cover.iter_mut().enumerate() {
            let (x, y, z) = dims.coords(c);
            let p = [x as f64, y as f64, z as f64];
            for (b, (m, r)) in centres.iter().zip(radii).enumerate() {
                let mut d2 = 0.0;
                for a in 0..3 {
                    let mut d = p[a] - m[a];
                    if a < 2 {
                        let n = [dims.nx, dims.ny][a] as f64;
                        d -= n * (d / n).round();
                    }
                    d2 += d * d;
                }
                if d2 < r * r && *slot == NO_BODY {
                    *slot = b as u32;
                }
            }
        }
        lat.cover_cells(&cover).unwrap();
        let counted = lat.flags().iter().filter(|&&f| f == 0).count();
        assert_eq!(lat.fluid_cells(), counted, "round {round} fluid cells kept");
        lat.step();
        lat.step();
        let mut full = Plan::default();
        let none = quicksand_lbm::PartialCells::default();
        full.rebuild::<D3Q15, 15>(&dims, &faces, lat.flags(), lat.owners(), &none, &[]);
        for (r, (a, b)) in lat.plan().rows.iter().zip(&full.rows).enumerate() {
            assert_eq!(a.fluid, b.fluid, "round {round} row {r} fluid runs");
            assert_eq!(
                a.interior, b.interior,
                "round {round} row {r} interior runs"
            );
            assert_eq!(
                a.obstacle, b.obstacle,
                "round {round} row {r} obstacle links"
            );
            assert_eq!(
                sorted_links(a),
                sorted_links(b),
                "round {round} row {r} body links"
            );
            assert_eq!(
                a.boundary, b.boundary,
                "round {round} row {r} general cells"
            );
            assert_eq!(
                a.pressure, b.pressure,
                "round {round} row {r} pressure cells"
            );
            for l in &a.moving {
                assert_eq!(
                    a.bodies[l.slot as usize], l.body,
                    "round {round} row {r} slot"
                );
            }
        }
        for (c, v) in centres.iter_mut().zip(velocity) {
            for a in 0..3 {
                c[a] += v[a];
            }
            c[2] = c[2].clamp(5.0, 12.0);
        }
    }
}
