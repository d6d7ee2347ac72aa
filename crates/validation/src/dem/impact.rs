//! A two-body impact runner shared by the Chung-Ooi and closed-form cases.

use quicksand_dem::DVec3;
use quicksand_dem::{ContactLaw, DemConfig, Material, PairContactLaw, ParticleSpec, System, Wall};

use crate::ValidationError;

/// What happened during one impact.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Largest overlap (m).
    pub max_overlap_m: f64,
    /// Largest contact force magnitude on body 0 (N).
    pub max_force_n: f64,
    /// Time between the zero crossings of the overlap, linearly interpolated (s).
    pub duration_s: f64,
    /// Velocities after separation (m/s), by input order.
    pub velocity_m_s: Vec<DVec3>,
    /// Angular velocities after separation (rad/s), by input order.
    pub angular_velocity_rad_s: Vec<DVec3>,
}

/// One or two spheres (and at most one wall), no gravity, run until the contact has ended.
pub struct Impact {
    /// Materials (the wall's too).
    pub materials: Vec<Material>,
    /// The law of every material pair that meets.
    pub law: ContactLaw,
    /// The bodies (one with a wall, or two).
    pub bodies: Vec<ParticleSpec>,
    /// The wall, if any (the plane z = 0 with normal +z).
    pub wall_material: Option<u16>,
    /// Time step (s).
    pub time_step_s: f64,
}

impl Impact {
    /// Runs the impact; fails if the contact has not ended within `max_steps`.
    pub fn run(&self, max_steps: usize) -> Result<Outcome, ValidationError> {
        let r_max = self.bodies.iter().fold(0.0f64, |a, b| a.max(b.radius_m));
        let length = 20.0 * r_max;
        let mut cfg = DemConfig::new(length, length, self.time_step_s, 0.1 * r_max);
        cfg.gravity_m_s2 = DVec3::ZERO;
        let n_mat = self.materials.len() as u16;
        let mut laws = Vec::new();
        for a in 0..n_mat {
            for b in a..n_mat {
                laws.push(PairContactLaw {
                    material_a: a,
                    material_b: b,
                    law: self.law,
                });
            }
        }
        let walls = match self.wall_material {
            Some(m) => vec![Wall::fixed(DVec3::ZERO, DVec3::Z, m)],
            None => Vec::new(),
        };
        let mut sys = System::new(cfg, self.materials.clone(), &laws, &self.bodies, walls)?;
        let overlap = |s: &System| -> f64 {
            let p = s.particles();
            let idx = p.index_of_id();
            let a = idx[0];
            if self.wall_material.is_some() {
                p.radius_m[a] - p.position_m[a].z
            } else {
                let b = idx[1];
                let d = s
                    .periodic_box()
                    .separation(p.position_m[a], p.position_m[b]);
                p.radius_m[a] + p.radius_m[b] - d.length()
            }
        };
        let dt = self.time_step_s;
        let mut prev = overlap(&sys);
        if prev > 0.0 {
            return Err(ValidationError::Case("bodies overlap at the start".into()));
        }
        let (mut t_start, mut t_end) = (None, None);
        let (mut max_overlap, mut max_force) = (0.0f64, 0.0f64);
        for k in 1..=max_steps {
            sys.step();
            let d = overlap(&sys);
            let t = k as f64 * dt;
            if prev <= 0.0 && d > 0.0 && t_start.is_none() {
                t_start = Some(t - dt + dt * (-prev) / (d - prev));
            }
            if t_start.is_some() && prev > 0.0 && d <= 0.0 {
                t_end = Some(t - dt + dt * prev / (prev - d));
                break;
            }
            max_overlap = max_overlap.max(d);
            let p = sys.particles();
            let a = p.index_of_id()[0];
            max_force = max_force.max(p.force_n[a].length());
            prev = d;
        }
        let (Some(t0), Some(t1)) = (t_start, t_end) else {
            return Err(ValidationError::Case(format!(
                "contact did not end within {max_steps} steps"
            )));
        };
        let p = sys.particles();
        let idx = p.index_of_id();
        Ok(Outcome {
            max_overlap_m: max_overlap,
            max_force_n: max_force,
            duration_s: t1 - t0,
            velocity_m_s: idx.iter().map(|&i| p.velocity_m_s[i]).collect(),
            angular_velocity_rad_s: idx.iter().map(|&i| p.angular_velocity_rad_s[i]).collect(),
        })
    }
}

/// Analytic Hertz impact values (reference README): maximum overlap (m), peak force (N) and
/// duration (s) for effective modulus `e_star` (Pa), radius `r_star` (m), mass `m_star` (kg) and
/// relative approach speed `v` (m/s).
pub fn hertz_analytic(e_star: f64, r_star: f64, m_star: f64, v: f64) -> (f64, f64, f64) {
    let d = (15.0 * m_star * v * v / (16.0 * e_star * r_star.sqrt())).powf(0.4);
    let f = 4.0 / 3.0 * e_star * r_star.sqrt() * d.powf(1.5);
    let t = 2.8683 * (m_star * m_star / (r_star * e_star * e_star * v)).powf(0.2);
    (d, f, t)
}

/// Mass (kg) of a sphere.
pub fn sphere_mass(radius_m: f64, density: f64) -> f64 {
    density * 4.0 / 3.0 * std::f64::consts::PI * radius_m.powi(3)
}
