//! Momentum budget of the coupled model (issue 7, item 6): a fully periodic box of fluid (no
//! walls, so that nothing acts from outside but the forces set here) with four grains that
//! settle, spin, and collide with each other through the fluid.
//!
//! External forces (SI): gravity plus buoyancy on every grain, (m - rho_f V) g with V = 4/3 pi
//! r^3 (gravity is kept out of the fluid, `CoupledModel`), and the fluid body force f (N/m^3,
//! Guo forcing), which acts on every fluid cell: f N_f dx^3 with the momentum exchange, f
//! sum_c (1 - B_c) dx^3 with partially saturated cells (the fluid collision, Guo term included,
//! is weighted by 1 - B; Noble and Torczynski 1998). f balances 98 % of the grains' buoyant
//! weight, as the mean pressure gradient of periodic sedimentation does, and has a small
//! horizontal part: the external impulses are large, their sum is small, and the grains stay
//! below the coupling's speed limit for 100,000 steps.
//!
//! Total momentum P = sum over fluid cells of rho u dx^3 (u the half-force corrected velocity
//! the model reports) plus sum m v over the grains. Link by link (`quicksand_lbm::body`,
//! `Lattice::cover_cells`) the model changes it by dP = I_ext + C + W + H:
//!
//! - I_ext: the impulse of the external forces above;
//! - C (momentum exchange): the momentum of the nodes a grain covers, which leaves the fluid,
//!   minus the momentum rho u_b of the nodes it uncovers, which the refill puts in. With
//!   `cover_impulse = true` the grain receives exactly this (Aidun, Lu and Ding 1998, J. Fluid
//!   Mech. 373:287); by default (Wen et al. 2014's choice, no such force on the grain)
//!   `CoupledModel::step` gives it back to the fluid as a uniform body force over the same
//!   interval. Either way C = 0: the test counts no C and so checks that return. Without it the
//!   leak would be (and was, docs/coupling.md) 0.6-2 % of the exchange: the fluid at a node
//!   about to be covered lags the surface by the shear across one spacing, about (3/2) |v -
//!   u_f| / a for a Stokes sphere, so per grain and step C ~ (3 pi / 2) rho a |v| |v - u_f|
//!   against a drag 6 pi mu a K |v - u_f|: C / exchange ~ |v| dx / (4 nu K), a cell Reynolds
//!   number, the estimate the leak is still held below;
//! - W (momentum exchange): Wen, Zhang, Tu, Wang and Fang (2014, J. Comput. Phys. 266:161) add
//!   -u_b (f*_o - f_-o) = -6 w_o rho_0 (e_o . u_b) u_b to the classical link momentum (e_o from
//!   the fluid node into the grain, rho_0 = 1) for Galilean invariance, and the fluid gets no
//!   counterpart. Over a grain's links it vanishes for pure translation; by the discrete
//!   divergence identity sum_links w_o e_o r_link^T = -(N_S / 6) I (N_S the nodes the grain
//!   covers) it is rho_0 N_S omega x v per step for a grain whose nodes touch no other grain's,
//!   plus O(N_S omega^2 delta), delta the offset of the staircase's centroid from the centre:
//!   an O(u^2) spurious lift. The test sums W exactly, link by link, and prints the closed form;
//! - H = (f_lu / 2) (N_f - N_f(0)) dx^3: rho u = sum_i f_i e_i + F/2 in every fluid cell, so
//!   the sum of rho u moves by F/2 with each node covered or uncovered (bookkeeping only).
//!
//! The classical exchange gives grain and fluid equal and opposite momentum on every link, and
//! the reference pressure the grains do not feel (the populations are summed minus their
//! weights) sums to zero over all links of the union of grains in a periodic box, so the
//! closure dP - I_ext - C - W - H is rounding. Asserted:
//!
//! - the closure below 1e-10 of the momentum exchanged between fluid and grains, sum |F_hydro|
//!   dt over grains and steps (the 1e-10 for the mass; f64 accumulation over ~10^6 DEM
//!   sub-steps and 10^4 cells per step stays near 1e-13);
//! - the physical leak |C + W| below the cell-Reynolds estimate above, evaluated along the run
//!   without K (K > 1 in a suspension, so this overestimates) plus rho_0 N_S |omega| |v| per step;
//! - with partially saturated cells, which neither cover nodes nor have a link term, dP = I_ext
//!   within the same 1e-10;
//! - at least one grain-grain contact, grains crossing many nodes, fluid mass within 1e-10.
//!
//! Figures are in docs/coupling.md ("Conservation over long runs"). The quick tests run 4,000
//! fluid steps; the 100,000-step runs of all three couplings (about 4.5 minutes) are `#[ignore]`d:
//! `cargo test --release -p quicksand-sim --test momentum_balance -- --ignored --nocapture`.

use quicksand_dem::{ContactLaw, DVec3, DemConfig, Material, PairContactLaw, ParticleSpec, System};
use quicksand_lbm::psm::weighting;
use quicksand_lbm::{
    BodyMotion, BodySurface, Collision, Dims, FaceBoundary, LatticeConfig, LatticeD3Q15, Stencil,
    D3Q15, NO_BODY,
};
use quicksand_sim::{CoupledModel, CoupledSettings, Coupler, CouplingMethod};
use quicksand_units::LatticeUnits;

/// Cells per side of the periodic cube, spacing (m) and BGK relaxation time (lattice units).
const N: usize = 24;
const DX: f64 = 1e-4;
const TAU: f64 = 0.6;
/// Fluid density (kg/m^3) and kinematic viscosity (m^2/s).
const RHO_F: f64 = 1000.0;
const NU: f64 = 1e-6;
/// Grain radius (m) and density (kg/m^3).
const RADIUS: f64 = 3.5 * DX;
const RHO_S: f64 = 2650.0;
/// Reduced gravity (m/s^2, along -z): the grains settle well below the coupling's speed limit.
const G: f64 = 0.1;
/// Fluid body force (N/m^3): z balances about 98 % of the grains' buoyant weight (9.04 N/m^3
/// over the momentum exchange's fluid volume would balance it all), x drives a weak mean flow.
const F_FLUID: [f64; 3] = [0.1, 0.0, 8.9];
/// Budget closure allowed, relative to the momentum exchanged (rounding; see the module docs).
const CLOSURE_TOL: f64 = 1e-10;
/// Relative fluid mass drift allowed (issue 7).
const MASS_TOL: f64 = 1e-10;

fn units() -> LatticeUnits {
    LatticeUnits {
        dx_m: DX,
        dt_s: (TAU - 0.5) / 3.0 * DX * DX / NU,
        density_kg_m3: RHO_F,
    }
}

fn model(method: CouplingMethod, cover_impulse: bool, surface: BodySurface) -> CoupledModel {
    let u = units();
    let lattice = LatticeD3Q15::new(&LatticeConfig {
        dims: Dims {
            nx: N,
            ny: N,
            nz: N,
        },
        faces: [FaceBoundary::Periodic; 6],
        collision: Collision::default(),
        tau: TAU,
    })
    .unwrap();
    let at = |x: f64, y: f64, z: f64| DVec3::new(x, y, z) * DX;
    // Velocities in dx/dt, spins in rad per step. Grains 0 and 1 start 2 spacings apart and
    // closing at 0.06 dx/dt, off-centre by one spacing (an oblique contact that spins them);
    // grain 3 starts spinning.
    let grains: Vec<ParticleSpec> = [
        (at(7.0, 12.0, 12.0), [0.03, 0.0, 0.0], [0.0; 3]),
        (at(16.0, 13.0, 12.5), [-0.03, 0.0, 0.0], [0.0; 3]),
        (at(6.0, 4.0, 4.0), [0.0, 0.01, 0.0], [0.0; 3]),
        (at(17.0, 20.0, 19.0), [0.0, 0.0, 0.01], [0.004, 0.0, 0.0]),
    ]
    .iter()
    .map(|&(p, v, w)| {
        let mut s = ParticleSpec::at_rest(RADIUS, 0, p);
        s.velocity_m_s = DVec3::from_array(v) * (DX / u.dt_s);
        s.angular_velocity_rad_s = DVec3::from_array(w) / u.dt_s;
        s
    })
    .collect();
    let l = N as f64 * DX;
    let mut cfg = DemConfig::new(l, l, 1e-5, 0.1 * DX);
    cfg.length_z_m = Some(l);
    cfg.gravity_m_s2 = DVec3::new(0.0, 0.0, -G);
    let sys = System::new(
        cfg,
        vec![Material {
            density_kg_m3: RHO_S,
            youngs_modulus_pa: 1e6,
            poisson_ratio: 0.3,
        }],
        &[PairContactLaw {
            material_a: 0,
            material_b: 0,
            law: ContactLaw::hertz_mindlin(0.8, 0.3),
        }],
        &grains,
        Vec::new(),
    )
    .unwrap();
    let settings = CoupledSettings {
        method,
        cover_impulse,
        surface,
        ..CoupledSettings::default()
    };
    let mut m = CoupledModel::new(lattice, u, DVec3::ZERO, sys, settings).unwrap();
    m.set_fluid_body_force_n_m3(F_FLUID);
    m
}

/// Sum of rho u over the fluid cells (lattice units; solid cells report 0).
fn fluid_momentum_lu(m: &CoupledModel) -> DVec3 {
    m.lattice().all_moments().iter().fold(DVec3::ZERO, |s, c| {
        s + DVec3::from_array(c.velocity) * c.density
    })
}

/// Sum of m v over the grains (kg m/s).
fn grain_momentum(m: &CoupledModel) -> DVec3 {
    let p = m.grains().particles();
    (0..p.len()).fold(DVec3::ZERO, |s, i| s + p.velocity_m_s[i] * p.mass_kg[i])
}

/// Wen et al.'s term summed over every fluid-grain link, -6 w_o (e_o . u_b) u_b, per fluid step
/// (lattice units), with the kinematics `motion` the kernel used and u_b at the link midpoint.
fn wen_term_lu(m: &CoupledModel, motion: &[BodyMotion]) -> DVec3 {
    let lat = m.lattice();
    let d = lat.dims();
    let owners = lat.owners();
    let periods = lat.periods();
    let mut sum = DVec3::ZERO;
    for c in (0..d.cells()).filter(|&c| owners[c] == NO_BODY) {
        let (x, y, z) = d.coords(c);
        for i in 1..15 {
            let e = D3Q15::E[i];
            let n = [x, y, z].map(|v| v as i64);
            let wrap = |a: usize| (n[a] + e[a] as i64).rem_euclid(d.extent(a) as i64) as usize;
            let b = owners[d.index(wrap(0), wrap(1), wrap(2))];
            if b == NO_BODY {
                continue;
            }
            let mid = [0, 1, 2].map(|a| n[a] as f64 + 0.5 * e[a] as f64);
            let u = DVec3::from_array(motion[b as usize].surface_velocity(mid, &periods).0);
            let eo = DVec3::new(e[0] as f64, e[1] as f64, e[2] as f64);
            sum -= 6.0 * D3Q15::W[i] * eo.dot(u) * u;
        }
    }
    sum
}

/// The momentum budget of a run (kg m/s unless noted).
#[derive(Debug, Default)]
struct Budget {
    /// Change of the total momentum, fluid plus grains.
    change: DVec3,
    /// Impulse of the external forces.
    external: DVec3,
    /// Of which the grains' buoyant weight.
    buoyant_weight: DVec3,
    /// Covering and uncovering momentum not given to the grains (C).
    cover: DVec3,
    /// Wen et al.'s link term, summed link by link (W).
    wen: DVec3,
    /// Its closed form rho_0 N_S omega x v per step, summed over grains.
    wen_closed_form: DVec3,
    /// Half-force bookkeeping term (H).
    half_force: DVec3,
    /// Momentum exchanged between fluid and grains, sum of |F_hydro| dt over grains.
    exchanged: f64,
    /// Cell-Reynolds estimate of |C| + |W| (module docs), sum over grains of
    /// |v| dx / (4 nu) |F_hydro| dt + rho_0 N_S |omega| |v| per step.
    leak_estimate: f64,
    /// Largest grain-grain overlap (dx).
    max_overlap_cells: f64,
    /// Grain pairs found touching at the end of a coupled step but not at the end of the one
    /// before (contact onsets, re-contacts included).
    contacts_begun: usize,
    /// Largest number of nodes whose owner differs from the start.
    moved_cells: usize,
    /// Largest relative fluid mass drift.
    mass_drift: f64,
    covering_cells: f64,
    /// Largest grain surface speed (dx/dt).
    max_speed_lu: f64,
}

impl Budget {
    /// dP - I_ext - C - W - H, which the model keeps at rounding.
    fn closure(&self) -> DVec3 {
        self.change - self.external - self.cover - self.wen - self.half_force
    }

    /// dP - I_ext - H: the physical leak C + W.
    fn leak(&self) -> DVec3 {
        self.change - self.external - self.half_force
    }

    fn report(&self, name: &str, steps: usize) {
        let v = |v: DVec3| format!("({:+.4e}, {:+.4e}, {:+.4e})", v.x, v.y, v.z);
        let s = self.exchanged;
        println!("{name}, {steps} fluid steps:");
        println!("  dP                {} kg m/s", v(self.change));
        println!("  I_ext             {}", v(self.external));
        println!("    buoyant weight  {}", v(self.buoyant_weight));
        println!("  C (cover)         {}", v(self.cover));
        println!("  W (Wen term)      {}", v(self.wen));
        println!("    N_S omega x v   {}", v(self.wen_closed_form));
        println!("  H (half force)    {}", v(self.half_force));
        println!("  exchanged         {s:.4e} kg m/s");
        println!(
            "  |dP - I_ext| / exchanged {:.3e}, |dP - I_ext - H| / |I_ext| {:.3e}",
            (self.change - self.external).length() / s,
            self.leak().length() / self.external.length()
        );
        println!(
            "  |C| / exchanged {:.3e}, |W| / exchanged {:.3e}, leak estimate / exchanged {:.3e}",
            self.cover.length() / s,
            self.wen.length() / s,
            self.leak_estimate / s
        );
        println!(
            "  closure |dP - I_ext - C - W - H| / exchanged {:.3e}",
            self.closure().length() / s
        );
        println!(
            "  grain-grain contacts begun {}, largest overlap {:.4} dx, nodes moved {}, \
             largest surface speed {:.4} dx/dt, mass drift {:.3e} (covering took out {:.1} \
             cells)",
            self.contacts_begun,
            self.max_overlap_cells,
            self.moved_cells,
            self.max_speed_lu,
            self.mass_drift,
            self.covering_cells
        );
    }
}

fn run(steps: usize, method: CouplingMethod, cover_impulse: bool) -> Budget {
    run_with(steps, method, cover_impulse, BodySurface::HalfWay)
}

fn run_with(
    steps: usize,
    method: CouplingMethod,
    cover_impulse: bool,
    surface: BodySurface,
) -> Budget {
    let mut m = model(method, cover_impulse, surface);
    let u = units();
    let p_lu = RHO_F * DX.powi(4) / u.dt_s;
    let interval = 2.0 * u.dt_s;
    let nu_lu = (TAU - 0.5) / 3.0;
    let f_lu = DVec3::from_array(m.lattice().body_force());
    let tau_plus = 1.0 / m.lattice().relaxation().omega_plus;
    let n_f0 = m.lattice().fluid_cells() as f64;
    let m0 = m.lattice().total_mass();
    let start_owners = m.lattice().owners().to_vec();
    let p0 = fluid_momentum_lu(&m) * p_lu + grain_momentum(&m);
    let mut b = Budget::default();
    let n_grains = m.grains().particles().len();
    let mut touching = vec![false; n_grains * n_grains];
    for _ in 0..steps / 2 {
        m.step().unwrap();
        let lat = m.lattice();
        // Fluid cells the body force acted on over the two steps just taken (weighted 1 - B by
        // the partially saturated cells).
        let acted = match m.coupling() {
            Coupler::MomentumExchange(_) => lat.fluid_cells() as f64,
            Coupler::PartiallySaturatedCells(_) => lat
                .partial_cells()
                .fraction
                .iter()
                .map(|&e| 1.0 - weighting(e, tau_plus))
                .sum(),
        };
        b.external += f_lu * acted * 2.0 * p_lu;
        let p = m.grains().particles();
        let loads = m.hydro_loads();
        for i in 0..p.len() {
            let vol = 4.0 / 3.0 * std::f64::consts::PI * p.radius_m[i].powi(3);
            let w = (p.mass_kg[i] - RHO_F * vol) * DVec3::new(0.0, 0.0, -G) * interval;
            b.buoyant_weight += w;
            b.external += w;
            b.exchanged += loads[p.id[i] as usize].force_n.length() * interval;
        }
        if let Coupler::MomentumExchange(mex) = m.coupling() {
            let snap = mex.snapshot();
            b.wen += 2.0 * wen_term_lu(&m, &snap.motion) * p_lu;
            for (id, mo) in snap.motion.iter().enumerate() {
                let n_s = lat.owners().iter().filter(|&&o| o == id as u32).count() as f64;
                let w = DVec3::from_array(mo.omega_lu);
                let v = DVec3::from_array(mo.velocity_lu);
                b.wen_closed_form += 2.0 * n_s * w.cross(v) * p_lu;
                let f = loads[id].force_n.length() * interval;
                b.leak_estimate +=
                    v.length() / (4.0 * nu_lu) * f + 2.0 * n_s * w.length() * v.length() * p_lu;
            }
            let moved = lat
                .owners()
                .iter()
                .zip(&start_owners)
                .filter(|(a, b)| a != b)
                .count();
            b.moved_cells = b.moved_cells.max(moved);
            // With the default `CoverMass::KeepDensity` the net change of the covered cells'
            // number leaves the fluid at the reference density; it is counted apart.
            let mass = lat.total_mass() - lat.injected_mass() + lat.covering_mass();
            b.mass_drift = b.mass_drift.max((mass / m0 - 1.0).abs());
            b.covering_cells = lat.covering_mass();
        }
        for i in 0..p.len() {
            let speed = (p.velocity_m_s[i].length()
                + p.angular_velocity_rad_s[i].length() * RADIUS)
                * u.dt_s
                / DX;
            b.max_speed_lu = b.max_speed_lu.max(speed);
        }
        let mut now = vec![false; n_grains * n_grains];
        m.grains().for_each_contact(|c| {
            if let Some(j) = c.j {
                let (a, z) = (p.id[c.i] as usize, p.id[j] as usize);
                now[n_grains * a.min(z) + a.max(z)] = true;
                b.max_overlap_cells = b.max_overlap_cells.max(c.overlap_m / DX);
            }
        });
        b.contacts_begun += now
            .iter()
            .zip(&touching)
            .filter(|(n, t)| **n && !**t)
            .count();
        touching = now;
    }
    b.half_force = 0.5 * f_lu * (m.lattice().fluid_cells() as f64 - n_f0) * p_lu;
    b.change = fluid_momentum_lu(&m) * p_lu + grain_momentum(&m) - p0;
    b
}

/// The checks every momentum-exchange run must pass (module docs).
fn check_momentum_exchange(b: &Budget) {
    check_exchange_run(b, true);
}

/// [`check_momentum_exchange`], with the exact budget closure only if `closure` (it needs Wen's
/// term in the closed form of half-way links).
fn check_exchange_run(b: &Budget, closure: bool) {
    assert!(b.contacts_begun >= 1, "no grain-grain collision: {b:?}");
    assert!(
        b.moved_cells > 200,
        "the grains should cross many nodes: {b:?}"
    );
    assert!(
        b.mass_drift < MASS_TOL,
        "relative mass drift {:e}",
        b.mass_drift
    );
    if closure {
        let closure = b.closure().length() / b.exchanged;
        assert!(
            closure < CLOSURE_TOL,
            "momentum budget off by {closure:e} of the exchange"
        );
    }
    let leak = b.leak().length();
    assert!(
        leak < b.leak_estimate,
        "leak {leak:e} kg m/s above its cell-Reynolds estimate {:e}",
        b.leak_estimate
    );
}

#[test]
fn periodic_box_momentum_budget_momentum_exchange() {
    let b = run(4_000, CouplingMethod::MomentumExchange, false);
    b.report("momentum exchange", 4_000);
    check_momentum_exchange(&b);
}

#[test]
fn periodic_box_momentum_budget_with_cover_impulse() {
    let b = run(4_000, CouplingMethod::MomentumExchange, true);
    b.report("momentum exchange, cover impulse", 4_000);
    assert_eq!(b.cover, DVec3::ZERO);
    check_momentum_exchange(&b);
}

/// The interpolated surface: its links return what the interpolation gives, not the outgoing
/// population plus the moving-wall term, so Wen et al.'s term W has no closed form per link and
/// the exact closure is not checked; the fluid mass stays exact and the physical leak C + W stays
/// below the same cell-Reynolds estimate as with half-way links.
#[test]
fn periodic_box_momentum_budget_interpolated_surface() {
    let b = run_with(
        4_000,
        CouplingMethod::MomentumExchange,
        false,
        BodySurface::Interpolated,
    );
    b.report("momentum exchange, interpolated surface", 4_000);
    check_exchange_run(&b, false);
}

#[test]
fn periodic_box_momentum_budget_partially_saturated_cells() {
    let b = run(4_000, CouplingMethod::PartiallySaturatedCells, false);
    b.report("partially saturated cells", 4_000);
    assert!(b.contacts_begun >= 1, "no grain-grain collision: {b:?}");
    let closure = (b.change - b.external).length() / b.exchanged;
    assert!(
        closure < CLOSURE_TOL,
        "momentum budget off by {closure:e} of the exchange"
    );
}

#[test]
#[ignore = "long: 100,000 fluid steps of each coupling (a few minutes)"]
fn periodic_box_momentum_budget_100k_steps() {
    for (name, method, cover) in [
        ("momentum exchange", CouplingMethod::MomentumExchange, false),
        (
            "momentum exchange, cover impulse",
            CouplingMethod::MomentumExchange,
            true,
        ),
        (
            "partially saturated cells",
            CouplingMethod::PartiallySaturatedCells,
            false,
        ),
    ] {
        let b = run(100_000, method, cover);
        b.report(name, 100_000);
        match method {
            CouplingMethod::MomentumExchange => check_momentum_exchange(&b),
            CouplingMethod::PartiallySaturatedCells => {
                let closure = (b.change - b.external).length() / b.exchanged;
                assert!(closure < CLOSURE_TOL, "{name}: budget off by {closure:e}");
            }
        }
    }
}
