//! Neighbour search against the brute-force oracle, and thread-count determinism.

use quicksand_dem::rng::SplitMix64;
use quicksand_dem::{
    brute_force_pairs, ContactLaw, DVec3, DemConfig, DemError, Material, Motion, PairContactLaw,
    ParticleSpec, RollingModel, System, Wall,
};

use crate::report::CaseResult;
use crate::ValidationError;

fn material() -> Material {
    Material {
        density_kg_m3: 2650.0,
        youngs_modulus_pa: 1e7,
        poisson_ratio: 0.3,
    }
}

/// A random polydisperse packing (radii r0 * [0.5, 1.5), overlaps allowed) in a box periodic
/// in x and y, and in z too when `periodic_z` (then also seeded outside the box in z), with
/// random velocities; very soft springs so that grains fly through each other and across the
/// periodic boundaries.
fn random_system(seed: u64, periodic_z: bool) -> Result<System, DemError> {
    let mut rng = SplitMix64::new(seed);
    let r0 = 1e-3;
    let skin = 0.3 * r0;
    let range = 2.0 * 1.5 * r0 + skin;
    let n = 50 + (rng.next_u64() % 400) as usize;
    let lx = range * rng.range(2.05, 8.0);
    let ly = range * rng.range(2.05, 8.0);
    let h = if periodic_z {
        range * rng.range(3.05, 8.0)
    } else {
        range * rng.range(1.0, 8.0)
    };
    let (z0, z1) = if periodic_z {
        (-0.2 * h, 1.2 * h)
    } else {
        (0.0, h)
    };
    let specs: Vec<ParticleSpec> = (0..n)
        .map(|_| {
            let mut s = ParticleSpec::at_rest(
                r0 * rng.range(0.5, 1.5),
                0,
                DVec3::new(
                    rng.range(-0.2 * lx, 1.2 * lx),
                    rng.range(-0.2 * ly, 1.2 * ly),
                    rng.range(z0, z1),
                ),
            );
            s.velocity_m_s = DVec3::new(
                rng.range(-0.3, 0.3),
                rng.range(-0.3, 0.3),
                rng.range(-0.3, 0.3),
            );
            s
        })
        .collect();
    let mut cfg = DemConfig::new(lx, ly, 1e-3, skin);
    cfg.gravity_m_s2 = DVec3::ZERO;
    if periodic_z {
        cfg.length_z_m = Some(h);
    }
    System::new(
        cfg,
        vec![material()],
        &[PairContactLaw {
            material_a: 0,
            material_b: 0,
            law: ContactLaw::linear_elastic(1e-6),
        }],
        &specs,
        Vec::new(),
    )
}

/// Pairs (by id) of the Verlet list that are within `r_i + r_j + extra`.
fn listed_pairs(sys: &System, extra: f64) -> Vec<(u32, u32)> {
    let p = sys.particles();
    let l = sys.neighbour_list();
    let bx = sys.periodic_box();
    let mut out = Vec::new();
    for i in 0..p.len() {
        for e in l.row(i) {
            let j = l.partner[e] as usize;
            let d = bx.separation(p.position_m[i], p.position_m[j]);
            let r = p.radius_m[i] + p.radius_m[j] + extra;
            if d.length_squared() < r * r {
                out.push((p.id[i].min(p.id[j]), p.id[i].max(p.id[j])));
            }
        }
    }
    out.sort_unstable();
    out
}

/// Number of pairs in one list and not the other, over 24 random packings periodic in x and y
/// and 24 periodic in x, y and z: right after the build (criterion r_i + r_j + skin) and after
/// 30 steps of fast motion across the periodic boundaries with rebuilds (touching pairs,
/// criterion r_i + r_j). The oracle's minimum image covers the z images when z is periodic.
pub fn mismatches() -> Result<(usize, usize), DemError> {
    let (mut bad, mut total) = (0usize, 0usize);
    let count = |a: &[(u32, u32)], b: &[(u32, u32)]| {
        let sa: std::collections::BTreeSet<_> = a.iter().collect();
        let sb: std::collections::BTreeSet<_> = b.iter().collect();
        sa.symmetric_difference(&sb).count()
    };
    for seed in 0..48 {
        let mut sys = random_system(seed, seed >= 24)?;
        let skin = sys.config().skin_m;
        let p = sys.particles();
        let brute = brute_force_pairs(&sys.periodic_box(), &p.position_m, &p.radius_m, &p.id, skin);
        let listed = listed_pairs(&sys, skin);
        bad += count(&brute, &listed);
        total += brute.len();
        sys.run(30);
        let p = sys.particles();
        let brute = brute_force_pairs(&sys.periodic_box(), &p.position_m, &p.radius_m, &p.id, 0.0);
        let listed = listed_pairs(&sys, 0.0);
        bad += count(&brute, &listed);
        total += brute.len();
    }
    Ok((bad, total))
}

/// The neighbour-search case: mismatching pairs must be 0.
pub fn neighbour_search() -> Vec<CaseResult> {
    let case = "dem_neighbour_search";
    match mismatches() {
        Ok((bad, total)) => vec![CaseResult::new(
            case,
            &format!("pairs differing from brute force (of {total})"),
            bad as f64,
            0.0,
            0.0,
        )],
        Err(e) => vec![CaseResult::new(
            case,
            &format!("set-up failed: {e}"),
            f64::NAN,
            0.0,
            0.0,
        )],
    }
}

/// 2400 grains poured from a jittered lattice onto a base wall under gravity, frictional linear
/// law with rolling resistance, some fixed grains: every force path (pairs, walls, rolling,
/// parallel chunks) is exercised.
fn pour() -> Result<System, DemError> {
    let mut rng = SplitMix64::new(7);
    let r0 = 0.5e-3;
    let spacing = 2.3 * r0;
    let side = 12usize;
    let mut specs = Vec::new();
    for k in 0..(2400 / (side * side) + 1) {
        for j in 0..side {
            for i in 0..side {
                if specs.len() == 2400 {
                    continue;
                }
                let mut s = ParticleSpec::at_rest(
                    r0 * rng.range(0.8, 1.2),
                    0,
                    DVec3::new(
                        (i as f64 + 0.5) * spacing + rng.range(-0.1, 0.1) * r0,
                        (j as f64 + 0.5) * spacing + rng.range(-0.1, 0.1) * r0,
                        (k as f64 + 0.6) * spacing,
                    ),
                );
                s.velocity_m_s = DVec3::new(rng.range(-0.05, 0.05), 0.0, -0.1);
                if k == 0 && (i + j) % 5 == 0 {
                    s.motion = Motion::Fixed;
                }
                specs.push(s);
            }
        }
    }
    let m = 2650.0 * 4.0 / 3.0 * std::f64::consts::PI * (0.8 * r0).powi(3);
    let k = 200.0;
    let law = ContactLaw {
        rolling: RollingModel::ElasticPlastic {
            rolling_friction: 0.1,
            damping_ratio: 0.3,
        },
        ..ContactLaw::linear_frictional(k, 0.5, 0.5)
    };
    let dt = 0.1 * (m / k).sqrt();
    let length = side as f64 * spacing;
    System::new(
        DemConfig::new(length, length, dt, 0.2 * r0),
        vec![material()],
        &[PairContactLaw {
            material_a: 0,
            material_b: 0,
            law,
        }],
        &specs,
        vec![Wall::fixed(DVec3::ZERO, DVec3::Z, 0)],
    )
}

/// 1728 grains on a jittered lattice in a box periodic in x, y and z with random velocities,
/// no gravity, frictional linear law with rolling resistance: the cross-boundary pairs of the
/// top and bottom cell layers are written by the last chunk into chunk 0.
fn periodic_cloud() -> Result<System, DemError> {
    let mut rng = SplitMix64::new(11);
    let r0 = 0.5e-3;
    let spacing = 2.1 * r0;
    let side = 12usize;
    let mut specs = Vec::new();
    for k in 0..side {
        for j in 0..side {
            for i in 0..side {
                let mut s = ParticleSpec::at_rest(
                    r0 * rng.range(0.9, 1.0),
                    0,
                    DVec3::new(
                        (i as f64 + 0.5) * spacing,
                        (j as f64 + 0.5) * spacing,
                        (k as f64 + 0.5) * spacing,
                    ),
                );
                s.velocity_m_s = DVec3::new(
                    rng.range(-0.2, 0.2),
                    rng.range(-0.2, 0.2),
                    rng.range(-0.2, 0.2),
                );
                specs.push(s);
            }
        }
    }
    let m = 2650.0 * 4.0 / 3.0 * std::f64::consts::PI * (0.9 * r0).powi(3);
    let k = 200.0;
    let law = ContactLaw {
        rolling: RollingModel::ElasticPlastic {
            rolling_friction: 0.1,
            damping_ratio: 0.3,
        },
        ..ContactLaw::linear_frictional(k, 0.5, 0.5)
    };
    let length = side as f64 * spacing;
    let mut cfg = DemConfig::new(length, length, 0.1 * (m / k).sqrt(), 0.2 * r0);
    cfg.gravity_m_s2 = DVec3::ZERO;
    cfg.length_z_m = Some(length);
    System::single_material(cfg, material(), law, &specs, Vec::new())
}

/// State (by id) after `steps` steps in a pool of `threads` threads: positions, velocities,
/// angular velocities, forces, torques, then the wall forces; `periodic_z` selects the fully
/// periodic cloud instead of the pour.
pub fn run_with_threads(
    threads: usize,
    steps: usize,
    periodic_z: bool,
) -> Result<Vec<u64>, ValidationError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    pool.install(|| {
        let mut sys = if periodic_z {
            periodic_cloud()?
        } else {
            pour()?
        };
        sys.run(steps);
        let p = sys.particles();
        let idx = p.index_of_id();
        let mut bits = Vec::new();
        for &i in &idx {
            for v in [
                p.position_m[i],
                p.velocity_m_s[i],
                p.angular_velocity_rad_s[i],
                p.force_n[i],
                p.torque_n_m[i],
            ] {
                bits.extend(v.to_array().iter().map(|x| x.to_bits()));
            }
        }
        for w in sys.wall_forces_n() {
            bits.extend(w.to_array().iter().map(|x| x.to_bits()));
        }
        Ok(bits)
    })
}

/// The determinism case: number of differing state words between 1 and 2 threads must be 0,
/// for the pour (walls, fixed grains) and for the fully periodic cloud.
pub fn thread_determinism() -> Vec<CaseResult> {
    let case = "dem_thread_determinism";
    [(false, "pour"), (true, "periodic x, y, z cloud")]
        .into_iter()
        .map(
            |(pz, name)| match (run_with_threads(1, 600, pz), run_with_threads(2, 600, pz)) {
                (Ok(a), Ok(b)) => {
                    let diff = a.iter().zip(&b).filter(|(x, y)| x != y).count()
                        + a.len().abs_diff(b.len());
                    CaseResult::new(
                        case,
                        &format!(
                            "{name}: state words differing, 1 vs 2 threads (of {})",
                            a.len()
                        ),
                        diff as f64,
                        0.0,
                        0.0,
                    )
                }
                (Err(e), _) | (_, Err(e)) => CaseResult::new(
                    case,
                    &format!("{name}: run failed: {e}"),
                    f64::NAN,
                    0.0,
                    0.0,
                ),
            },
        )
        .collect()
}
