//! The `quicksand bench dem` entry point: throughput of a settled, dense, frictional packing.
//!
//! Set-up: sand-like polydisperse spheres (radius 0.5 mm +- 10 %, density 2650 kg/m^3) poured
//! from a jittered lattice onto a base wall in a box periodic in x and y, under gravity, with
//! Coulomb friction 0.5 and restitution 0.5; settled with Cundall local damping 0.7 (excluded
//! from the timing), then timed without local damping. Contacts are soft (about 0.2 % overlap
//! at the base) as usual in granular DEM, which sets the time step but not the cost per step.

use std::time::Instant;

use glam::DVec3;
use serde::Serialize;

use crate::material::{linear_from_restitution_duration, ContactLaw, Material};
use crate::measure::contact_counts;
use crate::rng::SplitMix64;
use crate::{DemConfig, DemError, ParticleSpec, System, Wall};

/// Contact law of the benchmark.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum BenchLaw {
    /// Linear spring-dashpot with tangential spring history (LAMMPS gran/hooke/history).
    Linear,
    /// Hertz-Mindlin with Thornton damping (LIGGGHTS granular hertz/history).
    HertzMindlin,
}

/// What to run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BenchOptions {
    /// Number of grains, >= 100.
    pub particles: usize,
    /// Rayon threads, >= 1.
    pub threads: usize,
    /// Contact law.
    pub law: BenchLaw,
    /// Timed steps; `None` picks about 1e8 / particles (at least 500).
    pub steps: Option<usize>,
}

impl Default for BenchOptions {
    fn default() -> Self {
        Self {
            particles: 32_000,
            threads: 2,
            law: BenchLaw::Linear,
            steps: None,
        }
    }
}

/// Measured throughput.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchReport {
    /// `"settled_bed"` ([`run_bench`]) or `"lammps_chute"` ([`run_chute_bench`]).
    pub case: String,
    /// `"linear"` or `"hertz_mindlin"`.
    pub law: String,
    /// Number of grains.
    pub particles: usize,
    /// Mean touching contacts per grain (grains and the base wall) during the timed run.
    pub contacts_per_particle: f64,
    /// Neighbour-list entries per grain at the end of the timed run (pairs within the contact
    /// range plus the skin, each pair once: LAMMPS' "Ave neighs/atom" of a half list).
    pub list_entries_per_particle: f64,
    /// Threads used.
    pub threads: usize,
    /// Timed steps.
    pub steps: usize,
    /// Grains times steps per second of wall time.
    pub particle_steps_per_s: f64,
    /// Wall time of the timed steps (s).
    pub wall_s: f64,
}

const RADIUS_M: f64 = 0.5e-3;
const DENSITY: f64 = 2650.0;

/// Builds the settled packing of the benchmark (also used by tests).
pub fn settled_packing(particles: usize, law: BenchLaw) -> Result<System, DemError> {
    if particles < 100 {
        return Err(DemError::InvalidRequest(format!(
            "benchmark needs at least 100 particles, got {particles}"
        )));
    }
    let r_max = 1.1 * RADIUS_M;
    let spacing = 2.0 * r_max * 1.05;
    let layers_target = 20.0;
    let side = ((particles as f64 / layers_target).sqrt().ceil() as usize).max(6);
    let length = side as f64 * spacing;
    let mut rng = SplitMix64::new(12345);
    let mut specs = Vec::with_capacity(particles);
    'outer: for k in 0.. {
        for j in 0..side {
            for i in 0..side {
                if specs.len() == particles {
                    break 'outer;
                }
                let jitter = 0.02 * spacing;
                let pos = DVec3::new(
                    (i as f64 + 0.5) * spacing + rng.range(-jitter, jitter),
                    (j as f64 + 0.5) * spacing + rng.range(-jitter, jitter),
                    (k as f64 + 0.5) * spacing + r_max,
                );
                let r = RADIUS_M * rng.range(0.9, 1.1);
                let mut s = ParticleSpec::at_rest(r, 0, pos);
                s.velocity_m_s = DVec3::new(
                    rng.range(-0.01, 0.01),
                    rng.range(-0.01, 0.01),
                    rng.range(-0.01, 0.01),
                );
                specs.push(s);
            }
        }
    }
    let mass = DENSITY * 4.0 / 3.0 * std::f64::consts::PI * RADIUS_M.powi(3);
    let (material, contact, dt) = match law {
        BenchLaw::Linear => {
            let p = linear_from_restitution_duration(0.5, 2.0e-4, 0.5 * mass)?;
            let law = ContactLaw::linear_frictional(p.stiffness_n_per_m, 0.5, 0.5);
            let m = Material {
                density_kg_m3: DENSITY,
                youngs_modulus_pa: 1e7,
                poisson_ratio: 0.3,
            };
            (m, law, 2.0e-4 / 12.0)
        }
        BenchLaw::HertzMindlin => {
            let m = Material {
                density_kg_m3: DENSITY,
                youngs_modulus_pa: 5e6,
                poisson_ratio: 0.3,
            };
            let dt = 0.15 * m.rayleigh_time_s(0.9 * RADIUS_M);
            (m, ContactLaw::hertz_mindlin(0.5, 0.5), dt)
        }
    };
    let cfg = DemConfig::new(length, length, dt, 0.2 * RADIUS_M);
    let mut sys = System::single_material(
        cfg,
        material,
        contact,
        &specs,
        vec![Wall::fixed(DVec3::ZERO, DVec3::Z, 0)],
    )?;
    // Fall (the loose lattice compacts to about half its height: the top drops ~10 mm in
    // ~0.05 s), then damp to rest.
    let phase_steps = (0.07 / dt).ceil() as usize;
    sys.run(phase_steps);
    sys.set_local_damping(0.7)?;
    sys.run(phase_steps);
    sys.set_local_damping(0.0)?;
    Ok(sys)
}

/// Runs the benchmark in a rayon pool of `opts.threads` threads.
pub fn run_bench(opts: &BenchOptions) -> Result<BenchReport, DemError> {
    let steps = opts
        .steps
        .unwrap_or_else(|| (100_000_000 / opts.particles.max(1)).max(500));
    let law = match opts.law {
        BenchLaw::Linear => "linear",
        BenchLaw::HertzMindlin => "hertz_mindlin",
    };
    timed_in_pool(opts.threads, "settled_bed", law, 10, steps, || {
        settled_packing(opts.particles, opts.law)
    })
}

/// Builds a system with `build` in a rayon pool of `threads` threads, runs `warmup` steps
/// untimed and `steps` timed, and reports the timed part with the contact and list counts at
/// its end.
fn timed_in_pool(
    threads: usize,
    case: &str,
    law: &str,
    warmup: usize,
    steps: usize,
    build: impl FnOnce() -> Result<System, DemError> + Send,
) -> Result<BenchReport, DemError> {
    if threads == 0 || steps == 0 {
        return Err(DemError::InvalidRequest(
            "threads and steps must be >= 1".into(),
        ));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| DemError::ThreadPool {
            threads,
            source: e.into(),
        })?;
    pool.install(|| {
        let mut sys = build()?;
        sys.run(warmup);
        let t0 = Instant::now();
        sys.run(steps);
        let wall = t0.elapsed().as_secs_f64();
        let n = sys.particles().len();
        let contacts: u64 = contact_counts(&sys).iter().map(|&c| c as u64).sum();
        Ok(BenchReport {
            case: case.into(),
            law: law.into(),
            particles: n,
            contacts_per_particle: contacts as f64 / n as f64,
            list_entries_per_particle: sys.neighbour_list().partner.len() as f64 / n as f64,
            threads,
            steps,
            particle_steps_per_s: (n * steps) as f64 / wall,
            wall_s: wall,
        })
    })
}

/// One sphere of a LAMMPS data file written for `atom_style sphere` (LAMMPS units as they are;
/// the chute benchmark uses Lennard-Jones units, read here as SI numbers of the same value).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LammpsSphere {
    /// Atom type (1-based, as in the file).
    pub atom_type: u32,
    /// Diameter, > 0.
    pub diameter: f64,
    /// Density, > 0.
    pub density: f64,
    /// Centre position.
    pub position: DVec3,
    /// Velocity (zero when the file has no `Velocities` section).
    pub velocity: DVec3,
    /// Angular velocity (zero when the file has no `Velocities` section).
    pub angular_velocity: DVec3,
}

/// The parts of a LAMMPS data file the chute benchmark needs: the box and the spheres in the
/// order of their atom ids.
#[derive(Debug, Clone, PartialEq)]
pub struct LammpsSphereData {
    /// Lower box corner (`xlo ylo zlo`).
    pub box_lo: DVec3,
    /// Upper box corner (`xhi yhi zhi`).
    pub box_hi: DVec3,
    /// Spheres, index = atom id - 1.
    pub spheres: Vec<LammpsSphere>,
}

fn data_error(line: usize, what: impl std::fmt::Display) -> DemError {
    DemError::InvalidRequest(format!("LAMMPS data file, line {line}: {what}"))
}

/// Parses a LAMMPS data file of `atom_style sphere` (`Atoms` lines `id type diameter density x y
/// z [ix iy iz]`, optional `Velocities` lines `id vx vy vz wx wy wz`), such as the chute
/// benchmark's `data.chute` from the LAMMPS sources. Other sections are refused: this is the
/// benchmark's reader, not a general converter.
pub fn parse_lammps_sphere_data(text: &str) -> Result<LammpsSphereData, DemError> {
    enum Section {
        Header,
        Atoms,
        Velocities,
    }
    let mut n_atoms: Option<usize> = None;
    let mut lo = [f64::NAN; 3];
    let mut hi = [f64::NAN; 3];
    let mut spheres: Vec<Option<LammpsSphere>> = Vec::new();
    let mut seen_velocity: Vec<bool> = Vec::new();
    let mut section = Section::Header;
    let num = |line: usize, tok: Option<&str>, what: &str| -> Result<f64, DemError> {
        let tok = tok.ok_or_else(|| data_error(line, format!("missing {what}")))?;
        tok.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| data_error(line, format!("{what} `{tok}` is not a finite number")))
    };
    let atom_id = |line: usize, tok: Option<&str>, n: usize| -> Result<usize, DemError> {
        let tok = tok.ok_or_else(|| data_error(line, "missing atom id"))?;
        match tok.parse::<usize>() {
            Ok(id) if (1..=n).contains(&id) => Ok(id - 1),
            _ => Err(data_error(
                line,
                format!("atom id `{tok}` is not in 1..={n}"),
            )),
        }
    };
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        if k == 0 {
            continue;
        }
        let content = raw.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        let mut tok = content.split_whitespace();
        let first = tok.clone().next().unwrap_or("");
        if first
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic())
        {
            section = match first {
                "Atoms" => Section::Atoms,
                "Velocities" => Section::Velocities,
                other => {
                    return Err(data_error(
                        line,
                        format!("section `{other}` is not read (allowed: Atoms, Velocities)"),
                    ))
                }
            };
            let n = n_atoms.ok_or_else(|| data_error(line, "section before the `atoms` count"))?;
            if spheres.is_empty() {
                spheres = vec![None; n];
                seen_velocity = vec![false; n];
            }
            continue;
        }
        match section {
            Section::Header => {
                let words: Vec<&str> = tok.collect();
                match words.as_slice() {
                    [v, "atoms"] => {
                        n_atoms = Some(v.parse().map_err(|_| {
                            data_error(line, format!("atom count `{v}` is not a whole number"))
                        })?)
                    }
                    [_, "atom", "types"] => {}
                    [a, b, lo_name, hi_name]
                        if lo_name.ends_with("lo") && hi_name.ends_with("hi") =>
                    {
                        let axis = match (*lo_name, *hi_name) {
                            ("xlo", "xhi") => 0,
                            ("ylo", "yhi") => 1,
                            ("zlo", "zhi") => 2,
                            _ => {
                                return Err(data_error(line, format!("unknown bounds `{content}`")))
                            }
                        };
                        lo[axis] = num(line, Some(a), "lower bound")?;
                        hi[axis] = num(line, Some(b), "upper bound")?;
                    }
                    _ => {
                        return Err(data_error(
                            line,
                            format!(
                                "header line `{content}` is not read (allowed: N atoms, N atom \
                                 types, lo hi xlo xhi / ylo yhi / zlo zhi)"
                            ),
                        ))
                    }
                }
            }
            Section::Atoms => {
                let n = spheres.len();
                let i = atom_id(line, tok.next(), n)?;
                let atom_type = num(line, tok.next(), "atom type")?;
                let diameter = num(line, tok.next(), "diameter")?;
                let density = num(line, tok.next(), "density")?;
                let x = num(line, tok.next(), "x")?;
                let y = num(line, tok.next(), "y")?;
                let z = num(line, tok.next(), "z")?;
                if !(diameter > 0.0 && density > 0.0) || atom_type < 1.0 || atom_type.fract() != 0.0
                {
                    return Err(data_error(
                        line,
                        "needs a whole atom type >= 1 and a diameter and density > 0",
                    ));
                }
                if spheres[i].is_some() {
                    return Err(data_error(line, format!("atom id {} given twice", i + 1)));
                }
                spheres[i] = Some(LammpsSphere {
                    atom_type: atom_type as u32,
                    diameter,
                    density,
                    position: DVec3::new(x, y, z),
                    velocity: DVec3::ZERO,
                    angular_velocity: DVec3::ZERO,
                });
            }
            Section::Velocities => {
                let n = spheres.len();
                let i = atom_id(line, tok.next(), n)?;
                let mut v = [0.0; 6];
                for (c, name) in v.iter_mut().zip(["vx", "vy", "vz", "wx", "wy", "wz"]) {
                    *c = num(line, tok.next(), name)?;
                }
                if seen_velocity[i] {
                    return Err(data_error(
                        line,
                        format!("velocity of atom {} given twice", i + 1),
                    ));
                }
                seen_velocity[i] = true;
                let s = spheres[i].as_mut().ok_or_else(|| {
                    data_error(
                        line,
                        format!("velocity of atom {} before its Atoms line", i + 1),
                    )
                })?;
                s.velocity = DVec3::new(v[0], v[1], v[2]);
                s.angular_velocity = DVec3::new(v[3], v[4], v[5]);
            }
        }
    }
    if lo.iter().chain(hi.iter()).any(|v| v.is_nan()) || (0..3).any(|a| hi[a] <= lo[a]) {
        return Err(DemError::InvalidRequest(
            "LAMMPS data file: needs xlo xhi, ylo yhi and zlo zhi with hi > lo".into(),
        ));
    }
    let n = n_atoms.unwrap_or(0);
    let spheres: Vec<LammpsSphere> = spheres.into_iter().flatten().collect();
    if n == 0 || spheres.len() != n {
        return Err(DemError::InvalidRequest(format!(
            "LAMMPS data file: {} of {n} atoms have an Atoms line",
            spheres.len()
        )));
    }
    Ok(LammpsSphereData {
        box_lo: DVec3::from_array(lo),
        box_hi: DVec3::from_array(hi),
        spheres,
    })
}

/// LAMMPS' granular chute benchmark (`bench/in.chute` of the LAMMPS sources, the peers'
/// `in.chute.timed`) rebuilt from its data file: periodic x and y, open z, the type-2 spheres
/// frozen (and no pairs among them, LAMMPS' `neigh_modify exclude group bottom bottom`), gravity
/// 1 tilted by 26 degrees (`fix gravity 1.0 chute 26.0`: (sin 26, 0, -cos 26)), time step 1e-4,
/// skin 0.1, `pair_style gran/hooke/history 200000.0 NULL 50.0 NULL 0.5 0`: k_n = 2e5,
/// k_t = 2/7 k_n, Coulomb friction 0.5, normal damping gamma_n = 50 per unit effective mass,
/// converted to quicksand's damping ratio zeta = gamma_n sqrt(m*/k_n) / 2 with m* = m / 2 of two
/// equal free spheres (the restitution is exp(-zeta pi / sqrt(1 - zeta^2)) = 0.914). Differences
/// that change the dynamics slightly but not the work per step: quicksand's tangential dashpot
/// (LAMMPS' dampflag 0 has none) and its m* = m against a frozen sphere (LAMMPS uses m / 2).
pub fn lammps_chute(data: &LammpsSphereData) -> Result<System, DemError> {
    let first = data
        .spheres
        .first()
        .ok_or_else(|| DemError::InvalidRequest("LAMMPS chute: the data hold no spheres".into()))?;
    let (d0, rho) = (first.diameter, first.density);
    if data
        .spheres
        .iter()
        .any(|s| s.diameter != d0 || s.density != rho)
    {
        return Err(DemError::InvalidRequest(
            "LAMMPS chute: the benchmark's spheres share one diameter and density".into(),
        ));
    }
    let len = data.box_hi - data.box_lo;
    let specs: Vec<ParticleSpec> = data
        .spheres
        .iter()
        .map(|s| {
            let rel = s.position - data.box_lo;
            let pos = DVec3::new(rel.x.rem_euclid(len.x), rel.y.rem_euclid(len.y), rel.z);
            let mut p = ParticleSpec::at_rest(0.5 * s.diameter, 0, pos);
            if s.atom_type == 2 {
                p.motion = crate::Motion::Fixed;
            } else {
                p.velocity_m_s = s.velocity;
                p.angular_velocity_rad_s = s.angular_velocity;
            }
            p
        })
        .collect();
    let k_n = 200_000.0;
    let gamma_n = 50.0;
    let mass = rho * std::f64::consts::PI / 6.0 * d0.powi(3);
    let zeta: f64 = 0.5 * gamma_n * (0.5 * mass / k_n).sqrt();
    let restitution = (-zeta * std::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp();
    let law = ContactLaw::linear_frictional(k_n, restitution, 0.5);
    let material = Material {
        density_kg_m3: rho,
        youngs_modulus_pa: 1.0,
        poisson_ratio: 0.3,
    };
    let theta = 26.0f64.to_radians();
    let mut cfg = DemConfig::new(len.x, len.y, 1e-4, 0.1 * d0);
    cfg.gravity_m_s2 = DVec3::new(theta.sin(), 0.0, -theta.cos());
    System::single_material(cfg, material, law, &specs, Vec::new())
}

/// Runs the chute benchmark as `in.chute.timed` does: 100 steps untimed, then `steps` timed
/// (LAMMPS' `run ${nsteps}`, 2000 by default), in a rayon pool of `threads` threads.
pub fn run_chute_bench(
    data: &LammpsSphereData,
    threads: usize,
    steps: usize,
) -> Result<BenchReport, DemError> {
    timed_in_pool(threads, "lammps_chute", "linear", 100, steps, || {
        lammps_chute(data)
    })
}
