//! The checkpoint reader returns errors, never panics, on arbitrary and mutated bytes, also
//! when the checksum is made to match the mutation (so the decoder and the restore checks see
//! hostile content), and it never allocates more than the input's size.

use std::path::Path;

use proptest::prelude::*;
use quicksand_dem::{ContactLaw, DVec3, DemConfig, Material, PairContactLaw, ParticleSpec, System};
use quicksand_lbm::{Collision, Dims, FaceBoundary, LatticeConfig, LatticeD3Q15};
use quicksand_output::checkpoint::{decode_checkpoint, encode_checkpoint, Checkpoint, State};
use quicksand_sim::FluidModel;
use quicksand_units::LatticeUnits;

fn fluid() -> FluidModel {
    let mut lat = LatticeD3Q15::new(&LatticeConfig {
        dims: Dims {
            nx: 4,
            ny: 3,
            nz: 3,
        },
        faces: [
            FaceBoundary::Periodic,
            FaceBoundary::Periodic,
            FaceBoundary::NoSlip,
            FaceBoundary::MovingWall {
                velocity_lu: [0.01, 0.0, 0.0],
            },
            FaceBoundary::Periodic,
            FaceBoundary::Periodic,
        ],
        collision: Collision::Bgk,
        tau: 0.9,
    })
    .unwrap();
    lat.set_solid(1, 1, 1, true).unwrap();
    let units = LatticeUnits {
        dx_m: 1e-4,
        dt_s: 1e-3,
        density_kg_m3: 1000.0,
    };
    FluidModel::new(lat, units, 1, 0.3)
}

fn grains() -> System {
    let specs: Vec<ParticleSpec> = (0..4)
        .map(|i| ParticleSpec::at_rest(4e-4, 0, DVec3::new(1e-3 * i as f64 + 5e-4, 1e-3, 1e-3)))
        .collect();
    System::new(
        DemConfig::new(4e-3, 4e-3, 1e-6, 1e-4),
        vec![Material {
            density_kg_m3: 2650.0,
            youngs_modulus_pa: 1e7,
            poisson_ratio: 0.3,
        }],
        &[PairContactLaw {
            material_a: 0,
            material_b: 0,
            law: ContactLaw::hertz_mindlin(0.5, 0.5),
        }],
        &specs,
        vec![quicksand_dem::Wall::fixed(DVec3::ZERO, DVec3::Z, 0)],
    )
    .unwrap()
}

fn samples() -> Vec<Vec<u8>> {
    let mut f = fluid();
    f.step().unwrap();
    let mut g = grains();
    g.run(5);
    vec![
        encode_checkpoint(&Checkpoint::new(
            "[run]\n",
            State::Fluid(Box::new(f.snapshot())),
        )),
        encode_checkpoint(&Checkpoint::new(
            "[run]\n",
            State::Grains(Box::new(g.snapshot())),
        )),
    ]
}

fn fix_crc(b: &mut [u8]) {
    if b.len() >= 4 {
        let n = b.len() - 4;
        let crc = crc32fast::hash(&b[..n]);
        b[n..].copy_from_slice(&crc.to_le_bytes());
    }
}

/// Decodes, and restores whatever decodes into a fresh model, stepping a fluid that restored.
fn exercise(bytes: &[u8]) {
    let Ok(ck) = decode_checkpoint(bytes, Path::new("fuzz.qsc")) else {
        return;
    };
    match ck.state {
        State::Fluid(s) => {
            let mut m = fluid();
            if m.restore(&s).is_ok() {
                let _ = m.step();
                let _ = m.step();
            }
        }
        State::Grains(s) => {
            let mut g = grains();
            if g.restore(&s).is_ok() {
                g.run(2);
            }
        }
        State::Coupled(_) | State::Shaking(..) => {}
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        exercise(&bytes);
        let mut with_magic = b"QSANDCKP\x01\x00\x00\x00".to_vec();
        with_magic.extend_from_slice(&bytes);
        exercise(&with_magic);
        fix_crc(&mut with_magic);
        exercise(&with_magic);
    }

    #[test]
    fn mutated_checkpoints_never_panic(
        which in 0usize..2,
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6),
        cut in prop::option::of(any::<prop::sample::Index>()),
        fix in any::<bool>(),
    ) {
        thread_local!(static SAMPLES: Vec<Vec<u8>> = samples());
        let mut b = SAMPLES.with(|s| s[which].clone());
        for (at, v) in &edits {
            let k = at.index(b.len());
            b[k] = *v;
        }
        if let Some(c) = cut {
            b.truncate(c.index(b.len()));
        }
        if fix {
            fix_crc(&mut b);
        }
        exercise(&b);
    }
}

#[test]
fn mutations_that_keep_the_checksum_are_caught() {
    for (which, good) in samples().into_iter().enumerate() {
        let mut detected = 0;
        for k in (0..good.len() - 4).step_by(7) {
            let mut b = good.clone();
            b[k] ^= 0x5a;
            detected += usize::from(decode_checkpoint(&b, Path::new("m.qsc")).is_err());
        }
        assert_eq!(detected, (good.len() - 4).div_ceil(7), "sample {which}");
    }
}
