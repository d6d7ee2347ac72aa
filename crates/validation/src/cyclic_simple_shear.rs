//! The constant-volume cyclic simple shear test (`quicksand_soil::element_test`; issue 22)
//! against the behaviour every laboratory and DEM study of loose sand reports.
//!
//! The specimen is the deposit of the embedded default column (400 grains of 0.9-1.1 mm,
//! deposited submerged with friction 0.5, porosity about 0.44: loose and contractive) with its
//! Hertz-Mindlin grains (E = 50 MPa, nu = 0.25, friction 0.5, restitution 0.5), consolidated
//! without gravity to sigma'_v0 = 2 kPa (about the mid-depth stress of the default column), and
//! sheared at constant volume under stress control. The quick case `css_constant_volume`
//! shears at a large CSR = 0.12 ([`QUICK_CSR`]) with a period of [`QUICK_PERIOD_S`]; the long
//! case `css_seed_curve` shears a 2,000-grain deposit of the same sand (13.4 mm square cell,
//! deposited with friction 0.3: medium-loose, porosity about 0.425) at CSR = 0.07, so that N_L
//! is several cycles, and compares the pore-pressure growth with Seed, Martin & Lysmer (1976).
//!
//! Records of `css_constant_volume`:
//! 1. **Consolidation**: the platen stress when the layers are glued against the target,
//!    within 1 % (the servo is asked for 0.5 %; gluing the layers passes the wall's load to the
//!    platen grains, and the residual unbalance of the quasi-static state, an unbalanced-force
//!    ratio below 0.01, moves it by a few tenths of a per cent).
//! 2. **Initial liquefaction reached**: the largest r_u against 1, tolerance 0.05 (passes when
//!    r_u reaches the 0.95 of the stop criterion; r_u cannot exceed 1 since sigma'_v >= 0).
//! 3. **N_L by r_u is finite** and within the cycle budget: N_L against half the budget,
//!    tolerance 1 (passes for 0 <= N_L <= budget).
//! 4. **r_u grows cycle by cycle**: r_u at the end of each full cycle (tau_t = 0; the residual
//!    pore pressure of the cycle) before liquefaction; the largest fall from one cycle to the
//!    next against 0, tolerance 0.05 (a loose sand's residual pore pressure never falls under
//!    cycles of constant amplitude, Seed & Lee 1966, J. Soil Mech. Found. Div. 92(SM6):105;
//!    0.05 is the scatter of the platen stress of a few hundred grains, a few per cent of
//!    sigma'_v0 between records).
//!
//! Records of `css_csr_curve` (the CSR-N_L curve of `examples/sweep_cyclic_simple_shear.toml`:
//! 1,000 grains in an 8 mm square cell, deposited with friction 0.3, period 0.15 s, sheared
//! until both stop criteria are met, CSR 0.10, 0.12 and 0.15, seeds 1 and 2):
//! - the exponent b of CSR = a N_L^-b fitted to the six (N_L, CSR) points by least squares in
//!   log-log space, against 0.3 with an absolute tolerance of 0.1: the range 0.2-0.4, which holds the
//!   clean sands' b of about 0.34 (Idriss & Boulanger 2008, EERI MNO-12, Eq. 69 and their
//!   Fig. 66 from cyclic simple shear and frozen-sample data) and the b of 0.25-0.4 of the
//!   laboratory curves they summarise;
//! - N_L falls as CSR rises: the largest ratio of the seeds' mean N_L at one CSR to that at the
//!   next lower CSR, in [0, 1] (against 0.5, absolute tolerance 0.5);
//! - the seeds' scatter is reported with the fit (means are compared, not single runs).
//!
//! Records of `css_density_series` (the specimen of `css_csr_curve` at CSR 0.12, deposited with
//! friction 0.5, 0.3 and 0.1 for three porosities, seeds 1 and 2, stopped at r_u = 0.95 or
//! after 10 cycles):
//! - N_L at a fixed CSR rises with density (the issue's; Seed & Lee 1966 and every laboratory
//!   series since, e.g. the relative-density dependence of Idriss & Boulanger 2008, Fig. 66):
//!   the levels sorted by their seeds' mean porosity, the largest ratio of the mean N_L at one
//!   porosity to that at the next lower one, in [0, 1] (against 0.5, absolute tolerance 0.5).
//!   A test of the densest deposit that has not liquefied after 10 cycles counts as N_L = 10,
//!   a lower bound, which can only raise that ratio; a looser one that has not is a failure;
//! - the porosities span at least 0.01 (the loosest level's mean minus the densest's), so that
//!   the series is one of density.
//!
//! Records of `css_seed_curve`:
//! - r_u at N / N_L = 0.1, 0.2, ..., 0.9 against Seed, Martin & Lysmer (1976)'s curve
//!   r_u = 1/2 + arcsin(2 (N / N_L)^(1/alpha) - 1) / pi with alpha = 0.7, tolerance 0.1 (the
//!   issue's; Seed et al.'s own data for sands scatter over alpha = 0.6-1.0, about +-0.1 in
//!   r_u at mid-range). r_u is taken as the residual value at each half cycle (tau_t = 0)
//!   before N_L, and as the limit 0.95 at N_L itself (its definition), interpolated linearly
//!   to the N / N_L points. A known failure (docs/validation.md): within 0.09 up to N / N_L
//!   = 0.6, then 0.13-0.22 below the curve at 0.7-0.9.
//!
//! The undrained test with the resolved pore fluid (`Drainage::Undrained`): `css_undrained_b`
//! (CI) saturates the quick case's cell in the closed lattice box and measures Skempton's B by
//! a platen step, at least 0.95 and within 2 % of 1 / (1 + n M / K_f); `css_undrained` (long)
//! shears it at CSR 0.3 to r_u = 0.95 with the total vertical stress held within 5 %;
//! `css_undrained_vs_constant_volume` (long) compares the mean N_L of both modes over seeds 1-3
//! at CSR 0.2 within 20 % (the issue's). Both long cases are known failures (docs/validation.md).

use quicksand_dem::{ContactLaw, Material};
use quicksand_scenario::{Scenario, DEFAULT_SCENARIO};
use quicksand_soil::deposit::prepare;
use quicksand_soil::element_test::{
    element_system, half_cycle_pore_pressure, seed_pore_pressure_ratio, CellSpec,
    CyclicSimpleShear, CyclicSimpleShearSpec, CyclicSimpleShearTest, Drainage, StopReason,
    UndrainedFluid,
};

use crate::report::{Case, CaseResult};

/// The cyclic simple shear cases, in the order `quicksand validate --list` prints them.
pub fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "css_constant_volume",
            description: "constant-volume cyclic simple shear of the default deposit at CSR 0.12: \
                          consolidation, r_u -> 0.95, finite N_L, r_u growing cycle by cycle",
            run: css_constant_volume,
            long: false,
        },
        Case {
            name: "css_seed_curve",
            description:
                "constant-volume cyclic simple shear, 2,000 grains, CSR 0.07: r_u vs N/N_L \
                          against Seed, Martin & Lysmer (1976), alpha 0.7",
            run: css_seed_curve,
            long: true,
        },
        Case {
            name: "css_density_series",
            description: "constant-volume cyclic simple shear, 1,000 grains, CSR 0.12, three \
                          porosities (deposition friction 0.5, 0.3, 0.1) over two seeds: mean \
                          N_L rising as the porosity falls",
            run: css_density_series,
            long: true,
        },
        Case {
            name: "css_csr_curve",
            description: "constant-volume cyclic simple shear, 1,000 grains, CSR 0.10-0.15 over \
                          two seeds: the fitted exponent b of CSR = a N_L^-b and N_L falling \
                          with CSR",
            run: css_csr_curve,
            long: true,
        },
        Case {
            name: "css_undrained_b",
            description: "the default deposit's 400-grain shear cell saturated in the closed \
                          lattice box of the undrained test: Skempton's B measured by a platen \
                          step >= 0.95 and against 1 / (1 + n M / K_f)",
            run: css_undrained_b,
            long: false,
        },
        Case {
            name: "css_undrained",
            description: "undrained cyclic simple shear with the resolved pore fluid (closed \
                          lattice box, total vertical stress held), default deposit at CSR \
                          0.3: Skempton's B >= 0.95, r_u from the lattice -> 0.95, finite N_L, \
                          total vertical stress held",
            run: css_undrained,
            long: true,
        },
        Case {
            name: "css_undrained_vs_constant_volume",
            description: "N_L of the undrained test with the resolved pore fluid against the \
                          constant-volume test on the same specimens (default deposit, CSR \
                          0.2, three seeds): mean N_L within 20 %",
            run: css_undrained_vs_constant_volume,
            long: true,
        },
    ]
}

/// CSR of `css_undrained` (-): the default deposit liquefies at constant volume in about a
/// third of a cycle, so that the lattice runs some 10^4 steps.
pub const UNDRAINED_QUICK_CSR: f64 = 0.3;
/// Loading period of `css_undrained` (s): 50 servo time constants of one shear-wave transit
/// time each (about 0.85 ms for the 400-grain specimen) is 0.043 s.
pub const UNDRAINED_QUICK_PERIOD_S: f64 = 0.05;
/// Cycle budget of `css_undrained`.
const UNDRAINED_QUICK_MAX_CYCLES: f64 = 3.0;
/// CSR of `css_undrained_vs_constant_volume`: N_L of about a cycle at constant volume.
const COMPARISON_CSR: f64 = 0.2;
/// Seeds of `css_undrained_vs_constant_volume`.
const COMPARISON_SEEDS: [u64; 3] = [1, 2, 3];
/// Cycle budget of `css_undrained_vs_constant_volume`.
const COMPARISON_MAX_CYCLES: f64 = 6.0;

/// The quick case of the saturated box: the undrained test's preparation (consolidation, the
/// probes, saturation and the platen step that measures B) on the default deposit, sheared for
/// two records only.
pub fn css_undrained_b() -> Vec<CaseResult> {
    let case = "css_undrained_b";
    let r = match shear_in(
        400,
        None,
        None,
        QUICK_CSR,
        QUICK_PERIOD_S,
        0.02,
        1,
        false,
        &|s| {
            s.drainage = Drainage::Undrained;
            s.fluid = UndrainedFluid::default();
        },
    ) {
        Ok(r) => r,
        Err(e) => return vec![failed(case, &e.to_string())],
    };
    let Some(u) = r.summary.undrained else {
        return vec![failed(case, "the summary has no undrained numbers")];
    };
    vec![
        CaseResult::new(
            case,
            &format!(
                "Skempton's B measured by a platen step of 1e-4 in the closed box, at least \
                 0.95 (du {:.1} Pa, dsigma'_c {:.1} Pa; K_f {:.3e} Pa, lattice {:?}, {:.0} \
                 lattice steps per cycle)",
                u.measured_pore_pressure_change_pa,
                u.measured_effective_stress_change_pa,
                u.fluid_bulk_modulus_pa,
                u.lattice_cells,
                u.fluid_steps_per_cycle
            ),
            u.measured_skempton_b,
            1.0,
            0.05,
        ),
        CaseResult::new(
            case,
            &format!(
                "measured B against 1 / (1 + n M / K_f) (n {:.3}, M of the dry vertical probe \
                 {:.3e} Pa), within 2 % (the skempton_b case's agreement is 0.4 %)",
                u.porosity, u.constrained_modulus_pa
            ),
            u.measured_skempton_b,
            u.skempton_b,
            0.02,
        ),
    ]
}

/// The quick undrained case: the default deposit's 400 grains, the fluid of
/// [`UndrainedFluid::default`] (c_s 70 m/s, 5 cells per d50), the servo at one wave transit
/// time.
pub fn css_undrained() -> Vec<CaseResult> {
    let case = "css_undrained";
    let r = match shear_in(
        400,
        None,
        None,
        UNDRAINED_QUICK_CSR,
        UNDRAINED_QUICK_PERIOD_S,
        UNDRAINED_QUICK_MAX_CYCLES,
        1,
        false,
        &|s| {
            s.drainage = Drainage::Undrained;
            s.fluid = UndrainedFluid::default();
            s.servo_wave_times = 1.0;
        },
    ) {
        Ok(r) => r,
        Err(e) => return vec![failed(case, &e.to_string())],
    };
    let s = &r.summary;
    let Some(u) = s.undrained else {
        return vec![failed(case, "the summary has no undrained numbers")];
    };
    let n_l = s.n_cycles_liquefaction_ru.unwrap_or(f64::INFINITY);
    let held = r
        .samples
        .iter()
        .filter(|x| x.cycles <= n_l)
        .map(|x| x.total_vertical_stress_change_pa.abs())
        .fold(0.0f64, f64::max)
        / s.sigma_v0_pa;
    vec![
        CaseResult::new(
            case,
            &format!(
                "Skempton's B = 1 / (1 + n M / K_f) of the saturated cell, at least 0.95 (K_f \
                 {:.3e} Pa, n {:.3}, M of the vertical probe {:.3e} Pa; lattice {:?}, {:.0} \
                 lattice steps per cycle, period / acoustic transit {:.0})",
                u.fluid_bulk_modulus_pa,
                u.porosity,
                u.constrained_modulus_pa,
                u.lattice_cells,
                u.fluid_steps_per_cycle,
                u.period_over_transit
            ),
            u.skempton_b,
            1.0,
            0.05,
        ),
        CaseResult::new(
            case,
            &format!(
                "largest r_u = (1 - a_c) u / sigma'_v0 from the lattice (n {:.3}, {} grains; \
                 stop: {:?})",
                s.porosity,
                s.free_grains,
                s.stop_reason
                    .map_or("none".to_string(), |r| format!("{r:?}"))
            ),
            s.max_pore_pressure_ratio,
            1.0,
            0.05,
        ),
        CaseResult::new(
            case,
            &format!(
                "N_L by r_u >= 0.95 (cycles) in [0, {UNDRAINED_QUICK_MAX_CYCLES}] (N_L by \
                 strain {:?})",
                s.n_cycles_liquefaction_strain
            ),
            s.n_cycles_liquefaction_ru.unwrap_or(f64::NAN),
            0.5 * UNDRAINED_QUICK_MAX_CYCLES,
            1.0,
        ),
        CaseResult::with_error(
            case,
            "largest change of the total vertical stress sigma'_v + (1 - a_c) u up to N_L over \
             sigma'_v0, at most 0.05 (the servo's lag)",
            held,
            0.0,
            held,
            0.05,
        ),
    ]
}

/// The comparison: both drainage modes on the same deposits at one CSR.
pub fn css_undrained_vs_constant_volume() -> Vec<CaseResult> {
    let case = "css_undrained_vs_constant_volume";
    let (mut cv, mut ud, mut bs) = (Vec::new(), Vec::new(), Vec::new());
    for &seed in &COMPARISON_SEEDS {
        for undrained in [false, true] {
            let r = match shear_in(
                400,
                None,
                None,
                COMPARISON_CSR,
                QUICK_PERIOD_S,
                COMPARISON_MAX_CYCLES,
                seed,
                false,
                &|s| {
                    if undrained {
                        s.drainage = Drainage::Undrained;
                        s.fluid = UndrainedFluid::default();
                    }
                },
            ) {
                Ok(r) => r,
                Err(e) => return vec![failed(case, &format!("seed {seed}: {e}"))],
            };
            let Some(n_l) = r.summary.n_cycles_liquefaction_ru else {
                return vec![failed(
                    case,
                    &format!(
                        "seed {seed} ({}): r_u did not reach 0.95 in {} cycles (largest {:.3})",
                        r.summary.drainage, r.summary.cycles_run, r.summary.max_pore_pressure_ratio
                    ),
                )];
            };
            if let Some(u) = r.summary.undrained {
                bs.push(u.skempton_b);
                ud.push(n_l);
            } else {
                cv.push(n_l);
            }
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (m_cv, m_ud) = (mean(&cv), mean(&ud));
    let b_min = bs.iter().copied().fold(f64::INFINITY, f64::min);
    vec![
        CaseResult::new(
            case,
            "smallest Skempton's B of the undrained tests, at least 0.95",
            b_min,
            1.0,
            0.05,
        ),
        CaseResult::new(
            case,
            &format!(
                "mean N_L undrained (resolved fluid) over mean N_L at constant volume, CSR \
                 {COMPARISON_CSR} (undrained {ud:.2?}, constant volume {cv:.2?}, seeds \
                 {COMPARISON_SEEDS:?}; means {m_ud:.3} and {m_cv:.3})"
            ),
            m_ud / m_cv,
            1.0,
            0.2,
        ),
    ]
}

/// sigma'_v0 of both cases (Pa).
pub const SIGMA_V0_PA: f64 = 2000.0;
/// Loading period of the quick case (s).
pub const QUICK_PERIOD_S: f64 = 0.1;
/// CSR of the quick case.
pub const QUICK_CSR: f64 = 0.12;
/// Cycle budget of the quick case.
const QUICK_MAX_CYCLES: f64 = 20.0;
/// Side of the long case's square cell (m): 2,000 grains stand about 14 diameters high, as
/// the quick case's 400 grains in 6 mm do (a tall narrow cell rings slowly under the servo).
const LONG_CELL_M: f64 = 0.0134;
/// Deposition friction of the long case (-): a medium-loose packing (porosity about 0.425)
/// that liquefies by cyclic mobility over several cycles, the behaviour of the sands of Seed
/// et al. (1976); the default column's loose deposit (friction 0.5, n = 0.435) flows after a
/// few cycles.
const LONG_DEPOSITION_FRICTION: f64 = 0.3;
/// Loading period of the long case (s): its taller, softer specimen needs more than 0.137 s.
const LONG_PERIOD_S: f64 = 0.15;
/// CSR of the long case: N_L of several cycles, so that the residual r_u of each half cycle
/// samples the curve finely (Seed et al.'s tests liquefied in 10 to 100 cycles; at CSR 0.1
/// this deposit does in about 2.4).
const LONG_CSR: f64 = 0.07;
/// Cycle budget of the long case.
const LONG_MAX_CYCLES: f64 = 40.0;

/// CSRs of `css_csr_curve`.
const CURVE_CSR: [f64; 3] = [0.10, 0.12, 0.15];
/// Seeds of `css_csr_curve`.
const CURVE_SEEDS: [u64; 2] = [1, 2];

/// Deposition frictions of `css_density_series`, loosest first: the default column's loose
/// deposit (0.5), the medium-loose one of the other long cases (0.3) and a dense one (0.1).
const DENSITY_FRICTIONS: [f64; 3] = [0.5, 0.3, 0.1];
/// CSR of `css_density_series`: the middle of `css_csr_curve`'s.
const DENSITY_CSR: f64 = 0.12;
/// Seeds of `css_density_series`.
const DENSITY_SEEDS: [u64; 2] = [1, 2];
/// Cycle budget of `css_density_series`: a test of the densest deposit still short of
/// r_u = 0.95 after it counts as N_L > budget (a lower bound, which can only understate the
/// rise), the looser ones must liquefy within it.
const DENSITY_MAX_CYCLES: f64 = 10.0;

/// The density series: N_L at one CSR against porosity.
pub fn css_density_series() -> Vec<CaseResult> {
    let case = "css_density_series";
    // (mean porosity, mean N_L, N_L of each seed, any censored, friction) per level.
    let mut levels: Vec<(f64, f64, Vec<f64>, bool, f64)> = Vec::new();
    for &friction in &DENSITY_FRICTIONS {
        let (mut n_ls, mut porosities, mut censored) = (Vec::new(), Vec::new(), false);
        for &seed in &DENSITY_SEEDS {
            let r = match shear(
                1000,
                Some(0.008),
                Some(friction),
                DENSITY_CSR,
                0.15,
                DENSITY_MAX_CYCLES,
                seed,
                false,
            ) {
                Ok(r) => r,
                Err(e) => return vec![failed(case, &e.to_string())],
            };
            porosities.push(r.summary.porosity);
            match (r.summary.n_cycles_liquefaction_ru, r.stop_reason) {
                (Some(n), _) => n_ls.push(n),
                (None, StopReason::MaxCycles) => {
                    censored = true;
                    n_ls.push(r.summary.cycles_run);
                }
                (None, reason) => {
                    return vec![failed(
                        case,
                        &format!(
                            "friction {friction}, seed {seed}: stopped ({reason:?}) before r_u \
                             reached 0.95"
                        ),
                    )]
                }
            }
        }
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        levels.push((mean(&porosities), mean(&n_ls), n_ls, censored, friction));
    }
    levels.sort_by(|a, b| b.0.total_cmp(&a.0));
    let text: Vec<String> = levels
        .iter()
        .map(|(n, m, v, c, f)| {
            format!(
                "friction {f}: n {n:.4}, mean N_L {}{m:.2} of {v:.2?}",
                if *c { ">= " } else { "" }
            )
        })
        .collect();
    let text = text.join("; ");
    // A censored mean is a lower bound: it may stand only as the denser of a pair.
    if let Some(l) = levels[..levels.len() - 1].iter().find(|l| l.3) {
        return vec![failed(
            case,
            &format!(
                "deposit of porosity {:.4} (friction {}) did not liquefy in {DENSITY_MAX_CYCLES} \
                 cycles while a denser one is still to compare ({text})",
                l.0, l.4
            ),
        )];
    }
    let ratio = levels
        .windows(2)
        .map(|w| w[0].1 / w[1].1)
        .fold(0.0f64, f64::max);
    let spread = levels[0].0 - levels[levels.len() - 1].0;
    vec![
        CaseResult::with_error(
            case,
            &format!(
                "largest ratio of mean N_L at a porosity to that at the next lower porosity, in \
                 [0, 1] (CSR {DENSITY_CSR}; {text})"
            ),
            ratio,
            0.5,
            (ratio - 0.5).abs(),
            0.5,
        ),
        CaseResult::with_error(
            case,
            "porosity range of the series (loosest minus densest mean), at least 0.01",
            spread,
            0.01,
            (0.01 - spread).max(0.0),
            0.0,
        ),
    ]
}

/// The CSR-N_L curve case.
pub fn css_csr_curve() -> Vec<CaseResult> {
    let case = "css_csr_curve";
    let mut points = Vec::new();
    let mut means = Vec::new();
    for &csr in &CURVE_CSR {
        let mut n_ls = Vec::new();
        for &seed in &CURVE_SEEDS {
            let r = match shear(1000, Some(0.008), Some(0.3), csr, 0.15, 30.0, seed, true) {
                Ok(r) => r,
                Err(e) => return vec![failed(case, &e.to_string())],
            };
            let Some(n_l) = r.summary.n_cycles_liquefaction_ru else {
                return vec![failed(
                    case,
                    &format!(
                        "CSR {csr}, seed {seed}: r_u did not reach 0.95 in {} cycles",
                        r.summary.cycles_run
                    ),
                )];
            };
            n_ls.push(n_l);
            points.push((n_l, csr));
        }
        let mean = n_ls.iter().sum::<f64>() / n_ls.len() as f64;
        means.push((csr, mean, n_ls));
    }
    let Some(fit) = quicksand_run::sweep::fit::fit_power_law(&points) else {
        return vec![failed(case, "no power law to fit: every N_L the same")];
    };
    let scatter: Vec<String> = means
        .iter()
        .map(|(c, m, n)| format!("CSR {c}: mean {m:.2} of {n:.2?}"))
        .collect();
    let ratio = means
        .windows(2)
        .map(|w| w[1].1 / w[0].1)
        .fold(0.0f64, f64::max);
    vec![
        CaseResult::with_error(
            case,
            &format!(
                "exponent b of CSR = a N_L^-b, in [0.2, 0.4] (a {:.3}, R^2 {:.2}; {})",
                fit.a,
                fit.r_squared.unwrap_or(f64::NAN),
                scatter.join("; ")
            ),
            fit.b,
            0.3,
            (fit.b - 0.3).abs(),
            0.1,
        ),
        CaseResult::with_error(
            case,
            "largest ratio of mean N_L at a CSR to that at the next lower CSR, in [0, 1]",
            ratio,
            0.5,
            (ratio - 0.5).abs(),
            0.5,
        ),
    ]
}

/// The quick case.
pub fn css_constant_volume() -> Vec<CaseResult> {
    let case = "css_constant_volume";
    match shear(
        400,
        None,
        None,
        QUICK_CSR,
        QUICK_PERIOD_S,
        QUICK_MAX_CYCLES,
        1,
        false,
    ) {
        Ok(r) => quick_records(case, &r),
        Err(e) => vec![failed(case, &e.to_string())],
    }
}

/// The long case.
pub fn css_seed_curve() -> Vec<CaseResult> {
    let case = "css_seed_curve";
    match shear(
        2000,
        Some(LONG_CELL_M),
        Some(LONG_DEPOSITION_FRICTION),
        LONG_CSR,
        LONG_PERIOD_S,
        LONG_MAX_CYCLES,
        1,
        false,
    ) {
        Ok(r) => seed_records(case, &r),
        Err(e) => vec![failed(case, &e.to_string())],
    }
}

fn failed(case: &str, message: &str) -> CaseResult {
    CaseResult::with_error(
        case,
        &format!("cyclic simple shear: {message}"),
        f64::NAN,
        0.0,
        f64::INFINITY,
        0.0,
    )
}

/// Prepares the default column's deposit with `grains` grains and seed `seed` (in a square
/// cell of side `cell_m`, the default column's 6 mm when `None`; deposited with
/// `deposition_friction`, the default column's 0.5 when `None`), and runs the test at `csr`
/// with period `period_s` for at most `max_cycles` (until both stop criteria are met with
/// `stop_after_both`).
#[allow(clippy::too_many_arguments)]
pub fn shear(
    grains: usize,
    cell_m: Option<f64>,
    deposition_friction: Option<f64>,
    csr: f64,
    period_s: f64,
    max_cycles: f64,
    seed: u64,
    stop_after_both: bool,
) -> Result<CyclicSimpleShear, Box<dyn std::error::Error>> {
    shear_in(
        grains,
        cell_m,
        deposition_friction,
        csr,
        period_s,
        max_cycles,
        seed,
        stop_after_both,
        &|_| {},
    )
}

/// [`shear`] with the test's spec changed by `adjust` before the test begins (e.g. to
/// [`Drainage::Undrained`] and its fluid).
#[allow(clippy::too_many_arguments)]
pub fn shear_in(
    grains: usize,
    cell_m: Option<f64>,
    deposition_friction: Option<f64>,
    csr: f64,
    period_s: f64,
    max_cycles: f64,
    seed: u64,
    stop_after_both: bool,
    adjust: &dyn Fn(&mut CyclicSimpleShearSpec),
) -> Result<CyclicSimpleShear, Box<dyn std::error::Error>> {
    let scenario = Scenario::parse(DEFAULT_SCENARIO, "default.toml")?;
    let mut spec = scenario.deposit_spec("default.toml")?;
    spec.grain_count = grains;
    if let Some(f) = deposition_friction {
        spec.deposition_friction = f;
    }
    if let Some(l) = cell_m {
        spec.length_x_m = l;
        spec.length_y_m = l;
    }
    spec.seed = seed;
    let g = scenario
        .grains
        .as_ref()
        .ok_or("the default scenario has no [grains]")?;
    let prepared = prepare(&spec)?;
    let stats = prepared.stats;
    let material = Material {
        density_kg_m3: g.density_kg_m3,
        youngs_modulus_pa: g.youngs_modulus_pa,
        poisson_ratio: g.poisson_ratio,
    };
    let law = ContactLaw::hertz_mindlin(g.restitution, g.friction);
    let sys = element_system(&prepared.deposit, material, law, 0.15)?;
    let mut cell = CellSpec::new(SIGMA_V0_PA, 2.0, 0.002);
    cell.stress_tolerance = 0.005;
    let mut test_spec = CyclicSimpleShearSpec::new(cell, csr, period_s, max_cycles);
    test_spec.stop_after_both = stop_after_both;
    adjust(&mut test_spec);
    let test = CyclicSimpleShearTest::begin(sys, stats.base_level_m, stats.d50_m, &test_spec)?;
    Ok(test.run_to_end()?)
}

fn quick_records(case: &str, r: &CyclicSimpleShear) -> Vec<CaseResult> {
    let s = &r.summary;
    let mut out = vec![
        CaseResult::new(
            case,
            &format!(
                "platen stress at the end of consolidation (Pa) vs the target (sigma'_v0 at \
                 the start of shearing {:.1})",
                s.sigma_v0_pa
            ),
            s.consolidated_stress_pa,
            s.sigma_v0_target_pa,
            0.01,
        ),
        CaseResult::new(
            case,
            &format!(
                "largest r_u (n {:.3}, {} grains; stop: {:?})",
                s.porosity,
                s.free_grains,
                s.stop_reason
                    .map_or("none".to_string(), |r| format!("{r:?}"))
            ),
            s.max_pore_pressure_ratio,
            1.0,
            0.05,
        ),
    ];
    let budget = QUICK_MAX_CYCLES;
    out.push(CaseResult::new(
        case,
        &format!(
            "N_L by r_u >= 0.95 (cycles) in [0, {budget}] (N_L by strain {:?})",
            s.n_cycles_liquefaction_strain
        ),
        s.n_cycles_liquefaction_ru.unwrap_or(f64::NAN),
        0.5 * budget,
        1.0,
    ));
    let n_l = s.n_cycles_liquefaction_ru.unwrap_or(f64::INFINITY);
    let full: Vec<f64> = half_cycle_pore_pressure(&r.samples)
        .into_iter()
        .filter(|&(n, _)| n < n_l)
        .map(|(_, ru)| ru)
        .collect();
    let drop = full.windows(2).map(|w| w[0] - w[1]).fold(0.0f64, f64::max);
    out.push(CaseResult::new(
        case,
        &format!(
            "largest fall of the residual r_u between half cycles ({} half cycles)",
            full.len()
        ),
        drop,
        0.0,
        0.05,
    ));
    out
}

fn seed_records(case: &str, r: &CyclicSimpleShear) -> Vec<CaseResult> {
    let s = &r.summary;
    let Some(n_l) = s.n_cycles_liquefaction_ru else {
        return vec![failed(
            case,
            &format!(
                "r_u did not reach 0.95 in {} cycles (largest {:.3})",
                s.cycles_run, s.max_pore_pressure_ratio
            ),
        )];
    };
    // r_u = the limit at N_L by definition: the last point of the curve.
    let mut half: Vec<(f64, f64)> = half_cycle_pore_pressure(&r.samples)
        .into_iter()
        .filter(|&(n, _)| n < n_l)
        .collect();
    half.push((n_l, s.pore_pressure_ratio_limit));
    let mut out = Vec::new();
    for k in 1..=9 {
        let x = 0.1 * k as f64;
        let n = x * n_l;
        let ru = interpolate(&half, n);
        let reference = seed_pore_pressure_ratio(x, 0.7);
        out.push(CaseResult::with_error(
            case,
            &format!("r_u at N/N_L = {x:.1} (N_L {n_l:.2}) vs Seed et al. 1976, alpha 0.7"),
            ru,
            reference,
            (ru - reference).abs(),
            0.1,
        ));
    }
    out
}

/// Linear interpolation of (N, r_u) pairs at `n`, with r_u = 0 at N = 0.
fn interpolate(points: &[(f64, f64)], n: f64) -> f64 {
    let mut prev = (0.0, 0.0);
    for &p in points {
        if p.0 >= n {
            let w = (n - prev.0) / (p.0 - prev.0);
            return prev.1 + w * (p.1 - prev.1);
        }
        prev = p;
    }
    f64::NAN
}
