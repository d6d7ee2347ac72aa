//! A coupled model (fluid, moving grains, momentum exchange or partially saturated cells)
//! restored from a snapshot into a freshly built model continues bit for bit, for one and two
//! threads; a fluid model likewise.

mod common;

use common::{lattice, model_surface, units, DX};
use quicksand_lbm::BodySurface;
use quicksand_sim::{CoupledModel, CoupledSnapshot, CouplingMethod, FluidModel};

/// Two grains of radius 4 cells: one free and sinking, one prescribed to move obliquely; the
/// momentum exchange.
fn model() -> CoupledModel {
    model_with(CouplingMethod::MomentumExchange)
}

/// [`model`] with the coupling `method`.
fn model_with(method: CouplingMethod) -> CoupledModel {
    model_surface(method, BodySurface::HalfWay)
}

/// Exact text: every float in shortest round-trip form, populations as bit patterns.
fn exact(s: &CoupledSnapshot) -> String {
    let pops: Vec<u64> = s.lattice.populations.iter().map(|v| v.to_bits()).collect();
    let mut rest = s.clone();
    rest.lattice.populations.clear();
    format!("{pops:?}{rest:?}")
}

fn split(total: usize, k: usize) -> CoupledSnapshot {
    split_with(CouplingMethod::MomentumExchange, total, k)
}

/// Runs `total` coupled steps of [`model_with`] `method`, restored into a new model after `k`.
fn split_with(method: CouplingMethod, total: usize, k: usize) -> CoupledSnapshot {
    split_surface(method, BodySurface::HalfWay, total, k)
}

/// [`split_with`] with the grain surface rule `surface`.
fn split_surface(
    method: CouplingMethod,
    surface: BodySurface,
    total: usize,
    k: usize,
) -> CoupledSnapshot {
    let mut m = model_surface(method, surface);
    for _ in 0..k {
        m.step().unwrap();
    }
    let snap = m.snapshot();
    drop(m);
    let mut m = model_surface(method, surface);
    m.restore(&snap).unwrap();
    assert_eq!(exact(&m.snapshot()), exact(&snap));
    for _ in k..total {
        m.step().unwrap();
    }
    m.snapshot()
}

#[test]
fn coupled_restart_is_bitwise_exact() {
    let total = 40;
    let mut m = model();
    let start = m.grains().particles().position_m.clone();
    for _ in 0..total {
        m.step().unwrap();
    }
    let reference = m.snapshot();
    let moved = m.grains().particles();
    let idx = moved.index_of_id();
    for id in 0..2 {
        let d = (moved.position_m[idx[id]] - start[id]).length() / DX;
        assert!(d > 0.5, "grain {id} moved {d} cells");
    }
    assert!(reference.loads.iter().all(|l| l.force_n.length() > 0.0));
    for k in [0, 1, 13, 39] {
        assert_eq!(exact(&split(total, k)), exact(&reference), "restart at {k}");
    }
}

#[test]
fn coupled_restart_is_exact_for_one_and_two_threads() {
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| split(20, 9))
    };
    assert_eq!(exact(&run(1)), exact(&run(2)));
}

#[test]
fn a_snapshot_of_another_model_is_refused_and_changes_nothing() {
    let mut m = model();
    m.step().unwrap();
    let mut snap = m.snapshot();
    let mut target = model();
    let before = exact(&target.snapshot());
    snap.coupling.motion.pop();
    assert!(target.restore(&snap).is_err());
    let mut snap = m.snapshot();
    snap.lattice.populations.pop();
    assert!(target.restore(&snap).is_err());
    assert_eq!(exact(&target.snapshot()), before);
}

#[test]
fn partially_saturated_cells_restart_is_bitwise_exact_for_one_and_two_threads() {
    let psm = CouplingMethod::PartiallySaturatedCells;
    let total = 30;
    let mut m = model_with(psm);
    for _ in 0..total {
        m.step().unwrap();
    }
    let reference = m.snapshot();
    assert!(reference.loads.iter().all(|l| l.force_n.length() > 0.0));
    for k in [0, 1, 11, 29] {
        assert_eq!(
            exact(&split_with(psm, total, k)),
            exact(&reference),
            "restart at {k}"
        );
    }
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| split_with(psm, 20, 9))
    };
    assert_eq!(exact(&run(1)), exact(&run(2)));
}

/// The interpolated surface restarts exactly too (its per-link scratch lives within a step
/// pair, and restarts happen between pairs), for one and two threads.
#[test]
fn interpolated_surface_restart_is_bitwise_exact_for_one_and_two_threads() {
    let mex = CouplingMethod::MomentumExchange;
    let split = |total, k| split_surface(mex, BodySurface::Interpolated, total, k);
    let total = 30;
    let mut m = model_surface(mex, BodySurface::Interpolated);
    for _ in 0..total {
        m.step().unwrap();
    }
    let reference = m.snapshot();
    assert!(reference.loads.iter().all(|l| l.force_n.length() > 0.0));
    assert_ne!(
        exact(&reference),
        exact(&split_with(mex, total, 0)),
        "the interpolated run should differ from the half-way one"
    );
    for k in [0, 1, 11, 29] {
        assert_eq!(exact(&split(total, k)), exact(&reference), "restart at {k}");
    }
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| split(20, 9))
    };
    assert_eq!(exact(&run(1)), exact(&run(2)));
}

#[test]
fn a_snapshot_of_the_other_coupling_method_is_refused() {
    let mut mex = model();
    mex.step().unwrap();
    let mut psm = model_with(CouplingMethod::PartiallySaturatedCells);
    psm.step().unwrap();
    let (a, b) = (mex.snapshot(), psm.snapshot());
    let before = exact(&psm.snapshot());
    assert!(psm.restore(&a).is_err());
    assert_eq!(exact(&psm.snapshot()), before);
    assert!(mex.restore(&b).is_err());
}

#[test]
fn fluid_model_restart_is_bitwise_exact() {
    let fluid = || {
        let mut f = FluidModel::new(lattice(), units(), 10, 0.3);
        f.set_body_force_n_m3([50.0, 0.0, 0.0]);
        f
    };
    let mut a = fluid();
    for _ in 0..25 {
        a.step().unwrap();
    }
    let mut b = fluid();
    for _ in 0..11 {
        b.step().unwrap();
    }
    let snap = b.snapshot();
    let mut c = fluid();
    c.restore(&snap).unwrap();
    for _ in 11..25 {
        c.step().unwrap();
    }
    assert_eq!(c.snapshot(), a.snapshot());
    assert_eq!(c.summary(), a.summary());
}
