//! The coupled model stepped slab by slab on 1-3 in-process ranks (the lattice cut into
//! z-slabs, the grains replicated) is, bit for bit, the model stepped whole: the grains'
//! states, their hydrodynamic loads and every population, while the sinking grain (radius 4
//! cells) spans the slab boundaries and the other moves obliquely, both over more than half a
//! cell (issue 23, docs/parallel.md).

mod common;

use common::{model_surface, DX};
use quicksand_lbm::BodySurface;
use quicksand_parallel::{Comm, LocalRanks};
use quicksand_sim::{CoupledSlab, CouplingMethod};

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn a_coupled_model_on_slabs_steps_bit_for_bit_as_the_whole_model() {
    let steps = 30;
    for surface in [BodySurface::HalfWay, BodySurface::Interpolated] {
        let mut whole = model_surface(CouplingMethod::MomentumExchange, surface);
        // A few steps first, so that the slabs start from a model that has mapped and moved.
        for _ in 0..3 {
            whole.step().unwrap();
        }
        let mut start = model_surface(CouplingMethod::MomentumExchange, surface);
        for _ in 0..3 {
            start.step().unwrap();
        }
        let z0: Vec<f64> = whole
            .grains()
            .particles()
            .position_m
            .iter()
            .map(|p| p.z / DX)
            .collect();
        for _ in 0..steps {
            whole.step().unwrap();
        }
        let z1: Vec<f64> = whole
            .grains()
            .particles()
            .position_m
            .iter()
            .map(|p| p.z / DX)
            .collect();
        // The grains moved across planes (the free one sinks, the other moves up obliquely).
        assert!(
            z0.iter().zip(&z1).all(|(a, b)| (a - b).abs() > 0.5),
            "{z0:?} -> {z1:?}"
        );
        let whole_grains = whole.grains().snapshot();
        let whole_loads: Vec<f64> = whole
            .hydro_loads()
            .iter()
            .flat_map(|l| [l.force_n.to_array(), l.torque_n_m.to_array()].concat())
            .collect();
        assert!(whole_loads.iter().any(|&v| v != 0.0));
        let whole_pops = whole.lattice().snapshot().populations;
        let whole_snap = format!("{:?}", whole.snapshot());
        let template = start.snapshot();
        for ranks in 1..=3 {
            let results = LocalRanks::run(ranks, |comm| {
                let mut part = CoupledSlab::new(&start, comm.size(), comm.rank()).unwrap();
                for _ in 0..steps {
                    part.step(comm).unwrap();
                }
                let loads: Vec<f64> = part
                    .hydro_loads()
                    .iter()
                    .flat_map(|l| [l.force_n.to_array(), l.torque_n_m.to_array()].concat())
                    .collect();
                let lattice = part
                    .gather_lattice(comm, 0, (comm.rank() == 0).then_some(&template.lattice))
                    .unwrap();
                let snap = part
                    .gather_snapshot(comm, 0, (comm.rank() == 0).then_some(&template))
                    .unwrap()
                    .map(|s| format!("{s:?}"));
                (part.grains().snapshot(), loads, lattice, snap)
            });
            // The whole model's complete state, as a checkpoint would hold it.
            assert!(
                results[0].3.as_ref() == Some(&whole_snap),
                "{surface:?}, {ranks} ranks"
            );
            for (r, (grains, loads, _, _)) in results.iter().enumerate() {
                let what = format!("{surface:?}, {ranks} ranks, rank {r}");
                assert!(*grains == whole_grains, "grains differ: {what}");
                assert_eq!(bits(loads), bits(&whole_loads), "loads differ: {what}");
            }
            let pops = results
                .into_iter()
                .next()
                .and_then(|r| r.2)
                .unwrap()
                .populations;
            let differ = pops
                .iter()
                .zip(&whole_pops)
                .filter(|(a, b)| a.to_bits() != b.to_bits())
                .count();
            assert_eq!(
                differ, 0,
                "{surface:?}, {ranks} ranks: {differ} populations differ"
            );
        }
    }
}
