//! Chung & Ooi (2011), Granular Matter 13:643-656: eight particle-impact benchmarks of DEM
//! codes. Tests 1-3 are compared with the analytic Hertz values and the input restitution
//! (tolerance 1 %, reference README: a correct Hertz-Mindlin code at dt ~ 1-2 % of the Rayleigh
//! time is well within it); tests 4-7 with curves digitised from the paper (tolerance 3 %, what
//! established suites accept on these curves).
//!
//! Curve metric: the largest deviation over the digitised points divided by the largest
//! magnitude of the reference curve, `max_k |y_k - y_ref,k| / max_k |y_ref,k|`. Several curves
//! cross zero (the rebound angle of test 4, beta of test 6), where a pointwise relative error is
//! meaningless; normalising by the curve's range is the usual choice for such curves.
//!
//! Set-ups: gravity off; spheres approach along x (two bodies) or fall along -z onto the plane
//! z = 0 (one body); the rigid plane has E = infinity. Sign convention of spins (tests 4-6): the
//! paper's 2-D frame has x along the plane, y normal, z out of the page, in which rolling forward
//! is a negative spin; our tangential direction is +x and the plane normal +z, so the paper's
//! spin is `-omega_y`.

use quicksand_dem::material::effective_youngs_modulus_pa;
use quicksand_dem::{ContactLaw, DVec3, DampingModel, Material, Motion, ParticleSpec};

use super::data::{self, Curve};
use super::impact::{hertz_analytic, sphere_mass, Impact, Outcome};
use crate::report::CaseResult;
use crate::ValidationError;

const TOL_ANALYTIC: f64 = 0.01;
const TOL_CURVE: f64 = 0.03;
/// Time step as a fraction of the Rayleigh time (README: 1-2 % reproduces the Hertz values
/// well under 1 %).
const DT_RAYLEIGH: f64 = 0.01;

fn mat(e: f64, nu: f64, rho: f64) -> Material {
    Material {
        density_kg_m3: rho,
        youngs_modulus_pa: e,
        poisson_ratio: nu,
    }
}

fn glass() -> Material {
    mat(4.8e10, 0.20, 2800.0)
}
fn limestone() -> Material {
    mat(2.0e10, 0.25, 2500.0)
}
fn al_alloy() -> Material {
    mat(7.0e10, 0.30, 2699.0)
}
fn mg_alloy() -> Material {
    mat(4.0e10, 0.35, 1800.0)
}
fn al_oxide() -> Material {
    mat(3.8e11, 0.23, 4000.0)
}
fn cast_iron() -> Material {
    mat(1.0e11, 0.25, 7000.0)
}
fn nylon() -> Material {
    mat(2.5e9, 0.40, 1000.0)
}
fn copper() -> Material {
    mat(1.2e11, 0.35, 8900.0)
}
fn steel() -> Material {
    mat(2.0e11, 0.30, 7800.0)
}
fn polyethylene() -> Material {
    mat(1.0e9, 0.40, 1400.0)
}
/// The rigid plane (Kratos uses E = 7e20 for the same purpose).
fn rigid() -> Material {
    mat(f64::INFINITY, 0.23, 1.0)
}

fn sphere(r: f64, pos: DVec3, vel: DVec3, omega: DVec3) -> ParticleSpec {
    ParticleSpec {
        radius_m: r,
        material: 0,
        position_m: pos,
        velocity_m_s: vel,
        angular_velocity_rad_s: omega,
        motion: Motion::Free,
    }
}

/// A sphere of material `m` falling onto the rigid plane with velocity `v` (v.z < 0) and spin.
fn on_plane(m: Material, law: ContactLaw, r: f64, v: DVec3, omega: DVec3) -> Impact {
    let dt = DT_RAYLEIGH * m.rayleigh_time_s(r);
    let gap = 2.0 * v.length() * dt;
    let c = 10.0 * r;
    Impact {
        materials: vec![m, rigid()],
        law,
        bodies: vec![sphere(r, DVec3::new(c, c, r + gap), v, omega)],
        wall_material: Some(1),
        time_step_s: dt,
    }
}

/// Two spheres of material `m` approaching along x with speeds +-v and spins w0, w1.
fn pair(m: Material, law: ContactLaw, r: f64, v: f64, w0: DVec3, w1: DVec3) -> Impact {
    let dt = DT_RAYLEIGH * m.rayleigh_time_s(r);
    let gap = 2.0 * v * dt;
    let c = 10.0 * r;
    Impact {
        materials: vec![m],
        law,
        bodies: vec![
            sphere(
                r,
                DVec3::new(c - r - gap, c, c),
                DVec3::new(v, 0.0, 0.0),
                w0,
            ),
            sphere(
                r,
                DVec3::new(c + r + gap, c, c),
                DVec3::new(-v, 0.0, 0.0),
                w1,
            ),
        ],
        wall_material: None,
        time_step_s: dt,
    }
}

fn run(imp: &Impact) -> Result<Outcome, ValidationError> {
    imp.run(2_000_000)
}

fn failed(case: &str, quantity: &str, err: impl std::fmt::Display, tol: f64) -> CaseResult {
    CaseResult::new(
        case,
        &format!("{quantity} (failed: {err})"),
        f64::NAN,
        1.0,
        tol,
    )
}

fn elastic_hertz() -> ContactLaw {
    ContactLaw {
        damping: DampingModel::None,
        ..ContactLaw::hertz_mindlin(1.0, 0.0)
    }
}

fn analytic_records(
    case: &str,
    name: &str,
    out: &Outcome,
    e_star: f64,
    r_star: f64,
    m_star: f64,
    v: f64,
) -> Vec<CaseResult> {
    let (d, f, t) = hertz_analytic(e_star, r_star, m_star, v);
    vec![
        CaseResult::new(
            case,
            &format!("{name}: max overlap (m)"),
            out.max_overlap_m,
            d,
            TOL_ANALYTIC,
        ),
        CaseResult::new(
            case,
            &format!("{name}: peak force (N)"),
            out.max_force_n,
            f,
            TOL_ANALYTIC,
        ),
        CaseResult::new(
            case,
            &format!("{name}: contact duration (s)"),
            out.duration_s,
            t,
            TOL_ANALYTIC,
        ),
    ]
}

/// Test 1: two identical spheres (R = 0.01 m) head-on at +-10 m/s, elastic Hertz; glass and
/// limestone. Reference: analytic delta_max, F_max, t_c with E*, R* = R/2, m* = m/2, v = 20 m/s.
pub fn test1() -> Vec<CaseResult> {
    let case = "dem_chung_ooi_1_head_on";
    let mut out = Vec::new();
    for (name, m) in [("glass", glass()), ("limestone", limestone())] {
        let r = 0.010;
        match run(&pair(m, elastic_hertz(), r, 10.0, DVec3::ZERO, DVec3::ZERO)) {
            Ok(o) => {
                let e_star = effective_youngs_modulus_pa(&m, &m);
                let m_star = 0.5 * sphere_mass(r, m.density_kg_m3);
                out.extend(analytic_records(
                    case,
                    name,
                    &o,
                    e_star,
                    0.5 * r,
                    m_star,
                    20.0,
                ));
                out.push(CaseResult::new(
                    case,
                    &format!("{name}: rebound/incident speed"),
                    o.velocity_m_s[0].x.abs() / 10.0,
                    1.0,
                    TOL_ANALYTIC,
                ));
            }
            Err(e) => out.push(failed(case, name, &e, TOL_ANALYTIC)),
        }
    }
    out
}

/// Test 2: sphere (R = 0.1 m) on a rigid plane at 0.2 m/s, elastic Hertz; Al and Mg alloys.
/// Reference: analytic values with E* = E / (1 - nu^2), R* = R, m* = m.
pub fn test2() -> Vec<CaseResult> {
    let case = "dem_chung_ooi_2_sphere_plane";
    let mut out = Vec::new();
    for (name, m) in [("Al alloy", al_alloy()), ("Mg alloy", mg_alloy())] {
        let r = 0.10;
        let imp = on_plane(
            m,
            elastic_hertz(),
            r,
            DVec3::new(0.0, 0.0, -0.2),
            DVec3::ZERO,
        );
        match run(&imp) {
            Ok(o) => {
                let e_star = effective_youngs_modulus_pa(&m, &rigid());
                let m_star = sphere_mass(r, m.density_kg_m3);
                out.extend(analytic_records(case, name, &o, e_star, r, m_star, 0.2));
            }
            Err(e) => out.push(failed(case, name, &e, TOL_ANALYTIC)),
        }
    }
    out
}

/// Test 3: sphere (R = 2.5 mm) on a rigid plane at 3.9 m/s with restitution e = 0.2 ... 1.0
/// through the Hertz nonlinear dashpot of Thornton et al. (2013); Al oxide and cast iron.
/// Reference: rebound/incident speed = e.
pub fn test3() -> Vec<CaseResult> {
    let case = "dem_chung_ooi_3_restitution";
    let mut out = Vec::new();
    for (name, m) in [("Al oxide", al_oxide()), ("cast iron", cast_iron())] {
        for e in [0.2, 0.4, 0.6, 0.8, 1.0] {
            let law = ContactLaw::hertz_mindlin(e, 0.0);
            let imp = on_plane(m, law, 2.5e-3, DVec3::new(0.0, 0.0, -3.9), DVec3::ZERO);
            let q = format!("{name}, e = {e}: rebound/incident speed");
            match run(&imp) {
                Ok(o) => out.push(CaseResult::new(
                    case,
                    &q,
                    o.velocity_m_s[0].z / 3.9,
                    e,
                    TOL_ANALYTIC,
                )),
                Err(err) => out.push(failed(case, &q, &err, TOL_ANALYTIC)),
            }
        }
    }
    out
}

/// Largest deviation over the points divided by the reference curve's largest magnitude, held
/// against the digitised-curve tolerance.
fn curve_record<E: std::fmt::Display>(
    case: &str,
    quantity: &str,
    reference: &Curve,
    f: impl Fn(f64) -> Result<f64, E>,
) -> CaseResult {
    curve_record_tol(case, quantity, reference, f, TOL_CURVE)
}

/// [`curve_record`] with tolerance `tol`.
fn curve_record_tol<E: std::fmt::Display>(
    case: &str,
    quantity: &str,
    reference: &Curve,
    f: impl Fn(f64) -> Result<f64, E>,
    tol: f64,
) -> CaseResult {
    let scale = reference
        .points
        .iter()
        .fold(0.0f64, |a, &(_, y)| a.max(y.abs()));
    let mut worst = -1.0f64;
    let mut worst_x = f64::NAN;
    for &(x, y) in &reference.points {
        match f(x) {
            Ok(v) => {
                let d = (v - y).abs() / scale;
                if !(d <= worst) {
                    worst = d;
                    worst_x = x;
                }
            }
            Err(e) => return failed(case, quantity, &e, tol),
        }
    }
    CaseResult::with_error(
        case,
        &format!("{quantity}: max |y - y_ref| / max |y_ref| (worst at x = {worst_x:.3})"),
        worst,
        0.0,
        worst,
        tol,
    )
}

/// Oblique impact of test 4 at `angle_deg` from the normal: (tangential restitution v_t'/v_t,
/// paper spin -omega_y' (rad/s), contact-point rebound angle atan((v_x' - R omega_y') / v_z')
/// (deg)).
fn test4_impact(angle_deg: f64) -> Result<(f64, f64, f64), ValidationError> {
    let r = 2.5e-3;
    let th = angle_deg.to_radians();
    let v = DVec3::new(3.9 * th.sin(), 0.0, -3.9 * th.cos());
    let o = run(&on_plane(
        al_oxide(),
        ContactLaw::hertz_mindlin(0.98, 0.092),
        r,
        v,
        DVec3::ZERO,
    ))?;
    let (vf, wf) = (o.velocity_m_s[0], o.angular_velocity_rad_s[0]);
    let et = vf.x / v.x;
    let spin = -wf.y;
    let angle = ((vf.x - r * wf.y) / vf.z).atan().to_degrees();
    Ok((et, spin, angle))
}

/// Test 4: Al oxide sphere (R = 2.5 mm, |v| = 3.9 m/s, mu = 0.092, e = 0.98) on a rigid plane
/// at incident angles 5-85 deg from the normal. Curves: x = incident angle (deg); y =
/// tangential restitution v_t'/v_t of the centre (-), rebound spin (rad/s, paper sign) and
/// contact-point rebound angle (deg), the DEM curves of the paper.
pub fn test4() -> Vec<CaseResult> {
    let case = "dem_chung_ooi_4_oblique";
    let cor = &data::parse(data::TEST4_TANGENTIAL_COR)[0];
    let spin = &data::parse(data::TEST4_ANGVEL)[0];
    let angle = &data::parse(data::TEST4_REBOUND_ANGLE)[0];
    vec![
        curve_record(case, "tangential restitution vs angle", cor, |x| {
            test4_impact(x).map(|r| r.0)
        }),
        curve_record(case, "rebound spin (rad/s) vs angle", spin, |x| {
            test4_impact(x).map(|r| r.1)
        }),
        curve_record(
            case,
            "contact-point rebound angle (deg) vs angle",
            angle,
            |x| test4_impact(x).map(|r| r.2),
        ),
    ]
}

/// Test 5: sphere (R = 0.01 m) on a rigid plane, normal speed 5 m/s, tangential speed
/// v_t = x mu v_n, mu = 0.3, elastic; steel and polyethylene. Curve: x = v_t / (mu v_n),
/// y = R omega' / (mu v_n) in the paper's sign. Compared on the gross-sliding plateau only
/// (README), at the reference points x >= 10: beyond the rigid-body sliding threshold
/// 3.5 (1 + e) = 7 of this x, so the plateau value -2.5 (1 + e) = -5 holds whatever the
/// compliance. (The paper's curve reaches its plateau already near x = 5, so its abscissa is
/// normalised differently from ours there; those points are not used.)
pub fn test5() -> Vec<CaseResult> {
    let case = "dem_chung_ooi_5_sliding_plateau";
    let blocks = data::parse(data::TEST5_SPIN);
    let mut out = Vec::new();
    for (k, (name, m)) in [("steel", steel()), ("polyethylene", polyethylene())]
        .into_iter()
        .enumerate()
    {
        let (r, vn, mu) = (0.01, 5.0, 0.3);
        for &(x, y) in blocks[k].points.iter().filter(|p| p.0 >= 10.0) {
            let v = DVec3::new(x * mu * vn, 0.0, -vn);
            let law = ContactLaw::hertz_mindlin(1.0, mu);
            let q = format!("{name}, v_t/(mu v_n) = {x:.2}: R w'/(mu v_n)");
            match run(&on_plane(m, law, r, v, DVec3::ZERO)) {
                Ok(o) => out.push(CaseResult::new(
                    case,
                    &q,
                    -o.angular_velocity_rad_s[0].y * r / (mu * vn),
                    y,
                    TOL_CURVE,
                )),
                Err(e) => out.push(failed(case, &q, &e, TOL_CURVE)),
            }
        }
    }
    out
}

/// Test 6: Al alloy and nylon spheres (R = 0.1 m) on a rigid plane with normal speed 0.2 m/s
/// and initial spin only (mu = 0.4, e = 0.5). Curve (the "sphere vs rigid surface (Test 6)"
/// block of the beta file): x = 3.5 mu (1 + e) v_n / v_c with v_c = R |omega_0| the incident
/// tangential speed of the contact point; y = beta = -v_c' / v_c, the rebound over incident
/// contact-point tangential velocity.
///
/// The axes are confirmed by the data: the 17 abscissae are x = 2.1 / tan(theta) for theta = 5,
/// 10, ..., 85 deg (the contact-point incidence angles of test 7, omega_0 = 2 tan theta rad/s),
/// and for x < 1 the curve is the rigid-body gross-sliding line beta = x - 1 (a centre-velocity
/// definition is impossible: the incident centre has no tangential velocity). So two records per
/// material: the gross-sliding branch x < 1 against the rigid-body line (1 %, it holds whatever
/// the compliance), and the whole digitised curve (3 %). The second fails from the transition on
/// (x > 1.2) and most in the sticking range (beta levels off near -0.05 for Al alloy, -0.02 for nylon; the curve falls to -0.34 at
/// x = 24). No standard tangential law reproduces that range (docs/grains.md, "Chung-Ooi test
/// 6"), so the failure is reported, not tuned away.
pub fn test6() -> Vec<CaseResult> {
    let case = "dem_chung_ooi_6_spin_on_plane";
    let blocks = data::parse(data::TEST8_BETA);
    let Some(block) = blocks.iter().find(|b| b.name.contains("Test 6")) else {
        return vec![failed(case, "beta", "reference block missing", TOL_CURVE)];
    };
    let (r, vn, mu, e) = (0.1, 0.2, 0.4, 0.5);
    let beta = |m: Material, x: f64| -> Result<f64, ValidationError> {
        let vc = 3.5 * mu * (1.0 + e) * vn / x;
        let w0 = DVec3::new(0.0, -vc / r, 0.0);
        let law = ContactLaw::hertz_mindlin(e, mu);
        let o = run(&on_plane(m, law, r, DVec3::new(0.0, 0.0, -vn), w0))?;
        let vc_after = o.velocity_m_s[0].x - r * o.angular_velocity_rad_s[0].y;
        Ok(-vc_after / vc)
    };
    let not_computed = ValidationError::Case("abscissa not computed".into());
    let mut out = Vec::new();
    for (name, m) in [("Al alloy", al_alloy()), ("nylon", nylon())] {
        let computed: Vec<(f64, Result<f64, ValidationError>)> =
            block.points.iter().map(|&(x, _)| (x, beta(m, x))).collect();
        let lookup = |x: f64| -> Result<f64, &ValidationError> {
            computed
                .iter()
                .find(|c| c.0 == x)
                .map_or(Err(&not_computed), |c| c.1.as_ref().copied())
        };
        let sliding = Curve {
            name: "rigid-body gross sliding".into(),
            points: block
                .points
                .iter()
                .filter(|p| p.0 < 1.0)
                .map(|&(x, _)| (x, x - 1.0))
                .collect(),
        };
        out.push(curve_record_tol(
            case,
            &format!("{name}: beta vs rigid-body x - 1, x < 1"),
            &sliding,
            lookup,
            TOL_ANALYTIC,
        ));
        out.push(curve_record(
            case,
            &format!("{name}: beta vs 3.5 mu (1 + e) v_n / v_c"),
            block,
            lookup,
        ));
    }
    out
}

/// Test 7: two identical spheres (R = 0.1 m) at +-0.2 m/s along the line of centres, with
/// initial spins omega_0 about z of opposite sign (omega_1 = +omega_0, omega_2 = -omega_0), so
/// that their surfaces move together at the contact: no slip, no tangential force, and the spin
/// is unchanged. This is the set-up whose reference curve is the identity line (the data file's
/// note). mu = 0.4, e = 0.5; Al alloy and copper. Curve: x = initial spin (rad/s), y = final
/// spin of sphere 1 (rad/s).
pub fn test7() -> Vec<CaseResult> {
    let case = "dem_chung_ooi_7_spin_pair";
    let curve = &data::parse(data::TEST7_SPIN)[0];
    let mut out = Vec::new();
    for (name, m) in [("Al alloy", al_alloy()), ("copper", copper())] {
        out.push(curve_record(
            case,
            &format!("{name}: final vs initial spin"),
            curve,
            |x| -> Result<f64, ValidationError> {
                let law = ContactLaw::hertz_mindlin(0.5, 0.4);
                let o = run(&pair(
                    m,
                    law,
                    0.1,
                    0.2,
                    DVec3::new(0.0, 0.0, x),
                    DVec3::new(0.0, 0.0, -x),
                ))?;
                Ok(o.angular_velocity_rad_s[0].z)
            },
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// beta of two spheres of radii `r1`, `r2` (material `m`, relative normal speed 0.2 m/s
    /// along x, sphere 1 spinning about z so that its contact point moves along y at v_c).
    fn unequal_pair_beta(m: Material, r1: f64, r2: f64, x: f64) -> f64 {
        let (vn, mu, e) = (0.2, 0.4, 0.5);
        let vc = 3.5 * mu * (1.0 + e) * vn / x;
        let dt = DT_RAYLEIGH * m.rayleigh_time_s(r1.min(r2));
        let gap = vn * dt;
        let c = 10.0 * r1.max(r2);
        let imp = Impact {
            materials: vec![m],
            law: ContactLaw::hertz_mindlin(e, mu),
            bodies: vec![
                sphere(
                    r1,
                    DVec3::new(c - r1 - gap, c, c),
                    DVec3::new(0.5 * vn, 0.0, 0.0),
                    DVec3::new(0.0, 0.0, vc / r1),
                ),
                sphere(
                    r2,
                    DVec3::new(c + r2 + gap, c, c),
                    DVec3::new(-0.5 * vn, 0.0, 0.0),
                    DVec3::ZERO,
                ),
            ],
            wall_material: None,
            time_step_s: dt,
        };
        let o = run(&imp).unwrap();
        let (v, w) = (&o.velocity_m_s, &o.angular_velocity_rad_s);
        let u = (v[0].y + r1 * w[0].z) - (v[1].y - r2 * w[1].z);
        -u / vc
    }

    /// The reason test 8 (spheres of different size) adds nothing to test 6 for one material:
    /// with Hertz-Mindlin and a restitution-based dashpot, beta depends only on G*/E*, mu, e and
    /// x (the tangential effective mass is m*/3.5 for any two solid spheres and for a sphere on a
    /// plane), so unequal spheres reproduce the sphere-on-plane beta. Checked in the sliding,
    /// transition and sticking ranges (differences are time-step effects, dt = 1 % of the
    /// Rayleigh time of the smaller sphere).
    #[test]
    fn beta_does_not_depend_on_sizes() {
        let (r, vn, mu, e) = (0.1, 0.2, 0.4, 0.5);
        for x in [0.5, 1.8, 12.0] {
            let vc = 3.5 * mu * (1.0 + e) * vn / x;
            let o = run(&on_plane(
                al_alloy(),
                ContactLaw::hertz_mindlin(e, mu),
                r,
                DVec3::new(0.0, 0.0, -vn),
                DVec3::new(0.0, -vc / r, 0.0),
            ))
            .unwrap();
            let plane = -(o.velocity_m_s[0].x - r * o.angular_velocity_rad_s[0].y) / vc;
            let pair = unequal_pair_beta(al_alloy(), 0.1, 0.04, x);
            assert!(
                (pair - plane).abs() < 2e-3,
                "x = {x}: pair {pair}, plane {plane}"
            );
        }
    }
}
