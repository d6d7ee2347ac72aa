//! A moving wall with a normal velocity is a piston in the linear-acoustic sense: it stays at its
//! lattice position and passes the mass flux rho_0 u_n that the piston's motion would displace.
//! Checked against that mass balance (exact: D3Q15's weights of the directions leaving a face
//! sum to c_s^2 / 2 = 1/6 times their squared normal component, so Ladd's term 6 w_i e_i . u
//! adds u_n per face cell and step), and against the resting box's pressure rise
//! dp = c_s^2 dM / V, once the pressure wave has bounced about in the closed box.

use quicksand_lbm::{Collision, Dims, FaceBoundary, Lattice, LatticeConfig, LbmError, D3Q15};

fn closed_box(dims: Dims) -> Lattice<f64, D3Q15, 15> {
    let mut faces = [FaceBoundary::Periodic; 6];
    faces[4] = FaceBoundary::NoSlip;
    faces[5] = FaceBoundary::MovingWall {
        velocity_lu: [0.0; 3],
    };
    Lattice::new(&LatticeConfig {
        dims,
        faces,
        collision: Collision::default(),
        tau: 0.8,
    })
    .unwrap()
}

#[test]
fn a_piston_wall_passes_its_displaced_mass_and_raises_the_pressure_by_it() {
    let dims = Dims {
        nx: 6,
        ny: 5,
        nz: 12,
    };
    let mut lat = closed_box(dims);
    let m0 = lat.total_mass();
    let u = 2.0e-4;
    let push = 40;
    lat.set_moving_wall_velocity_lu(5, [0.0, 0.0, -u]).unwrap();
    for _ in 0..push {
        lat.step();
    }
    lat.set_moving_wall_velocity_lu(5, [0.0; 3]).unwrap();
    let dm = lat.total_mass() - m0;
    let expected = u * push as f64 * (dims.nx * dims.ny) as f64;
    assert!(
        (dm - expected).abs() <= 1e-12 * m0,
        "mass passed {dm}, the piston displaces {expected}"
    );
    // At rest again, the mean pressure rise is c_s^2 dM / V whatever the wave is doing (mass is
    // conserved and p = rho / 3), and it reaches the far wall: the mean over the bottom half
    // after many wall-to-wall transits (the box is 12 cells, c_s = 0.58 cells per step).
    for _ in 0..4000 {
        lat.step();
    }
    assert!((lat.total_mass() - m0 - dm).abs() <= 1e-12 * m0);
    let cells = dims.cells() as f64;
    let dp_expected = dm / cells / 3.0;
    let mut bottom = 0.0;
    let mut n = 0.0;
    for z in 0..dims.nz / 2 {
        for y in 0..dims.ny {
            for x in 0..dims.nx {
                bottom += (lat.moments(dims.index(x, y, z)).density - 1.0) / 3.0;
                n += 1.0;
            }
        }
    }
    let dp = bottom / n;
    assert!(
        (dp - dp_expected).abs() <= 0.02 * dp_expected,
        "bottom-half pressure rise {dp}, expected {dp_expected}"
    );
}

#[test]
fn only_a_moving_wall_face_takes_a_velocity() {
    let mut lat = closed_box(Dims {
        nx: 4,
        ny: 4,
        nz: 4,
    });
    assert!(matches!(
        lat.set_moving_wall_velocity_lu(4, [0.0, 0.0, 1e-3]),
        Err(LbmError::InvalidParameter { name: "face", .. })
    ));
    assert!(matches!(
        lat.set_moving_wall_velocity_lu(9, [0.0; 3]),
        Err(LbmError::InvalidParameter { name: "face", .. })
    ));
    assert!(matches!(
        lat.set_moving_wall_velocity_lu(5, [f64::NAN, 0.0, 0.0]),
        Err(LbmError::InvalidParameter {
            name: "velocity_lu",
            ..
        })
    ));
    assert!(lat.set_moving_wall_velocity_lu(5, [0.0, 0.0, 1e-3]).is_ok());
}
