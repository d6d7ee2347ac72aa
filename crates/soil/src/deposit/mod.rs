//! Deposit preparation: grains drawn from a gradation, placed at random without overlap in a
//! laterally periodic box, settled under gravity (dry, or submerged with the buoyant weight
//! only), measured (porosity, void ratio, relative density, coordination) and levelled.
//!
//! The density of the settled deposit is controlled by the inter-granular friction used during
//! deposition, the usual DEM practice (e.g. Thornton 2000, Geotechnique 50:43; Silbert 2010,
//! Soft Matter 6:2918): frictionless grains settle into a random close packing (solid fraction
//! about 0.64, porosity 0.36), frictional ones into looser packings down to random loose
//! packing (solid fraction about 0.55-0.60 for mu >= 0.5). The shaking run rebuilds its grain
//! system from the saved positions with its own friction.

use std::collections::HashMap;

use glam::DVec3;
use quicksand_dem::measure::total_kinetic_energy_j;
use quicksand_dem::rng::SplitMix64;
use quicksand_dem::{ContactLaw, DemConfig, Material, Motion, ParticleSpec, System, Wall};
use serde::{Deserialize, Serialize};

use crate::gradation::{mass_percentile_diameter_m, Gradation};
use crate::{SoilError, STANDARD_GRAVITY_M_S2};

/// One grain of a prepared deposit, the row of a deposit CSV file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DepositGrain {
    /// Centre (m); x in [0, L_x), y in [0, L_y), z above the base.
    pub position_m: DVec3,
    /// Radius (m), > 0.
    pub radius_m: f64,
    /// Grain density (kg/m^3); `None` uses the scenario's material density.
    pub density_kg_m3: Option<f64>,
    /// A glued grain of the rough base (does not move).
    pub fixed: bool,
    /// Velocity (m/s).
    pub velocity_m_s: DVec3,
    /// Angular velocity (rad/s).
    pub angular_velocity_rad_s: DVec3,
}

impl DepositGrain {
    /// A free grain at rest without its own density.
    pub fn at_rest(position_m: DVec3, radius_m: f64) -> Self {
        Self {
            position_m,
            radius_m,
            density_kg_m3: None,
            fixed: false,
            velocity_m_s: DVec3::ZERO,
            angular_velocity_rad_s: DVec3::ZERO,
        }
    }

    /// The grain solver's input form, with material id `material`.
    pub fn to_spec(&self, material: u16) -> ParticleSpec {
        let mut s = ParticleSpec::at_rest(self.radius_m, material, self.position_m);
        if self.fixed {
            s.motion = Motion::Fixed;
        } else {
            s.velocity_m_s = self.velocity_m_s;
            s.angular_velocity_rad_s = self.angular_velocity_rad_s;
        }
        s
    }
}

/// Elastic constants of a Hertz-Mindlin grain material.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HertzMaterial {
    /// Young's modulus (Pa), > 0.
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio (-), in (-1, 0.5).
    pub poisson_ratio: f64,
}

/// The base of the deposit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Base {
    /// A smooth rigid wall at z = 0 (with the grains' friction).
    Wall,
    /// One layer of fixed grains resting on the wall at z = 0 (centres at z = r), placed by
    /// random sequential addition in the horizontal plane until `attempts` consecutive trials
    /// fail (this approaches the jamming coverage of random disc addition, about 0.547; Feder
    /// 1980, J. Theor. Biol. 87:237). It prevents the slip of the deposit on a smooth base.
    Rough {
        /// Diameter of the base grains (m), > 0; the deposit's D50 is the usual choice.
        diameter_m: f64,
        /// Consecutive failed trials that end the placement (default 2000).
        attempts: usize,
    },
}

/// Dry or submerged settling.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Settling {
    /// Full weight m g.
    Dry,
    /// Buoyant weight only, (rho_s - rho_f) V g, applied as a reduced gravity g (1 - rho_f /
    /// rho_s): the hydrostatic pressure field is not simulated during preparation (no fluid
    /// drag either, so local damping takes its dissipating role).
    Submerged {
        /// Pore-fluid density (kg/m^3), in [0, grain density); water 1000.
        fluid_density_kg_m3: f64,
    },
}

/// When a settling run counts as at rest.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SettleCriteria {
    /// Largest kinetic energy ratio (-): total kinetic energy of the grains over sum m |g| d50,
    /// the energy every grain gains falling one median diameter. Default 1e-6: the rms grain
    /// speed is then about 0.14 % of the speed after a one-diameter fall.
    pub kinetic_energy_ratio: f64,
    /// Largest unbalanced-force ratio (-): mean norm of the net force (contacts, weight and
    /// external loads) on the free grains over the mean contact force norm (the measure of
    /// Yade's `unbalancedForce`; Smilauer et al. 2021, Yade documentation). Default 0.01, the
    /// customary quasi-static threshold.
    pub unbalanced_force_ratio: f64,
    /// Give up after this much simulated time (s), > 0. Default 5 s.
    pub max_time_s: f64,
    /// Test the criteria every this much simulated time (s), > 0. Default 0.005 s.
    pub check_interval_s: f64,
}

impl Default for SettleCriteria {
    fn default() -> Self {
        Self {
            kinetic_energy_ratio: 1e-6,
            unbalanced_force_ratio: 0.01,
            max_time_s: 5.0,
            check_interval_s: 0.005,
        }
    }
}

/// The state reached by [`settle`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SettleReport {
    /// Simulated settling time (s).
    pub time_s: f64,
    /// DEM steps taken.
    pub steps: u64,
    /// Final kinetic energy ratio (-), see [`SettleCriteria::kinetic_energy_ratio`].
    pub kinetic_energy_ratio: f64,
    /// Final unbalanced-force ratio (-), see [`SettleCriteria::unbalanced_force_ratio`].
    pub unbalanced_force_ratio: f64,
}

/// Everything needed to prepare a deposit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DepositSpec {
    /// Periodic box length along x (m), > 0.
    pub length_x_m: f64,
    /// Periodic box length along y (m), > 0.
    pub length_y_m: f64,
    /// Grain sizes.
    pub gradation: Gradation,
    /// Number of free grains, >= 1.
    pub grain_count: usize,
    /// Seed of the random generator (sizes and positions).
    pub seed: u64,
    /// Grain density (kg/m^3), > 0. Quartz sand: 2650.
    pub grain_density_kg_m3: f64,
    /// Normal contact stiffness of the linear spring (N/m), > 0; see
    /// [`normal_stiffness_for_overlap`]. Not used when [`Self::hertz`] is set.
    pub normal_stiffness_n_per_m: f64,
    /// Settle with a Hertz-Mindlin law of this grain material (Young's modulus in Pa, Poisson
    /// ratio) instead of the linear spring, e.g. the law a shaking run will use, so that the
    /// deposit's overlaps are already those of that law. Default `None` (linear spring).
    #[serde(default)]
    pub hertz: Option<HertzMaterial>,
    /// Normal restitution coefficient (-), in (0, 1]. 0.5 is a common value for sand.
    pub restitution: f64,
    /// Coulomb friction during deposition (-), >= 0: 0 gives the densest, 0.5 and above the
    /// loosest packings.
    pub deposition_friction: f64,
    /// Cundall local damping during settling (-), in [0, 1); 0.7 (Cundall 1987) for a
    /// quasi-static pluviation.
    pub local_damping: f64,
    /// Gravitational acceleration magnitude (m/s^2), > 0; default standard gravity. For a
    /// centrifuge model, N times it.
    pub gravity_m_s2: f64,
    /// Dry or submerged.
    pub settling: Settling,
    /// The base.
    pub base: Base,
    /// Solid fraction of the random cloud the grains start from (-), in (0, 0.3]. Default 0.2:
    /// random sequential addition of spheres jams near 0.38, and trials grow quickly above 0.3.
    pub generation_solid_fraction: f64,
    /// Time step as a fraction of the critical step (-), in (0, 0.2]. Default 0.15.
    pub time_step_fraction: f64,
    /// Settling criteria.
    pub criteria: SettleCriteria,
    /// Maximum void ratio of the sand (-), for the relative density; `None` if unknown.
    pub max_void_ratio: Option<f64>,
    /// Minimum void ratio of the sand (-), for the relative density; `None` if unknown.
    pub min_void_ratio: Option<f64>,
}

impl DepositSpec {
    /// A spec with the documented defaults: dense deposition (friction 0), submerged in water,
    /// smooth wall base, quartz density, restitution 0.5, local damping 0.7, seed 1.
    pub fn new(
        length_x_m: f64,
        length_y_m: f64,
        gradation: Gradation,
        grain_count: usize,
        normal_stiffness_n_per_m: f64,
    ) -> Self {
        Self {
            length_x_m,
            length_y_m,
            gradation,
            grain_count,
            seed: 1,
            grain_density_kg_m3: 2650.0,
            normal_stiffness_n_per_m,
            hertz: None,
            restitution: 0.5,
            deposition_friction: 0.0,
            local_damping: 0.7,
            gravity_m_s2: STANDARD_GRAVITY_M_S2,
            settling: Settling::Submerged {
                fluid_density_kg_m3: 1000.0,
            },
            base: Base::Wall,
            generation_solid_fraction: 0.2,
            time_step_fraction: 0.15,
            criteria: SettleCriteria::default(),
            max_void_ratio: None,
            min_void_ratio: None,
        }
    }

    fn validate(&self) -> Result<(), SoilError> {
        let positive = |name, v: f64| {
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(SoilError::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be finite and > 0",
                })
            }
        };
        positive("length_x_m", self.length_x_m)?;
        positive("length_y_m", self.length_y_m)?;
        positive("grain_density_kg_m3", self.grain_density_kg_m3)?;
        positive("normal_stiffness_n_per_m", self.normal_stiffness_n_per_m)?;
        positive("gravity_m_s2", self.gravity_m_s2)?;
        positive(
            "criteria.kinetic_energy_ratio",
            self.criteria.kinetic_energy_ratio,
        )?;
        positive(
            "criteria.unbalanced_force_ratio",
            self.criteria.unbalanced_force_ratio,
        )?;
        positive("criteria.max_time_s", self.criteria.max_time_s)?;
        positive("criteria.check_interval_s", self.criteria.check_interval_s)?;
        if self.grain_count == 0 {
            return Err(SoilError::InvalidParameter {
                name: "grain_count",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        if !(self.restitution > 0.0 && self.restitution <= 1.0) {
            return Err(SoilError::InvalidParameter {
                name: "restitution",
                value: self.restitution,
                reason: "must lie in (0, 1]",
            });
        }
        if !(self.deposition_friction >= 0.0 && self.deposition_friction.is_finite()) {
            return Err(SoilError::InvalidParameter {
                name: "deposition_friction",
                value: self.deposition_friction,
                reason: "must be finite and >= 0",
            });
        }
        if !(0.0..1.0).contains(&self.local_damping) {
            return Err(SoilError::InvalidParameter {
                name: "local_damping",
                value: self.local_damping,
                reason: "must lie in [0, 1)",
            });
        }
        if !(self.generation_solid_fraction > 0.0 && self.generation_solid_fraction <= 0.3) {
            return Err(SoilError::InvalidParameter {
                name: "generation_solid_fraction",
                value: self.generation_solid_fraction,
                reason: "must lie in (0, 0.3]",
            });
        }
        if !(self.time_step_fraction > 0.0 && self.time_step_fraction <= 0.2) {
            return Err(SoilError::InvalidParameter {
                name: "time_step_fraction",
                value: self.time_step_fraction,
                reason: "must lie in (0, 0.2]",
            });
        }
        if let Settling::Submerged {
            fluid_density_kg_m3,
        } = self.settling
        {
            if !(fluid_density_kg_m3 >= 0.0 && fluid_density_kg_m3 < self.grain_density_kg_m3) {
                return Err(SoilError::InvalidParameter {
                    name: "fluid_density_kg_m3",
                    value: fluid_density_kg_m3,
                    reason: "must lie in [0, grain_density_kg_m3): the grains must sink",
                });
            }
        }
        if let Base::Rough {
            diameter_m,
            attempts,
        } = self.base
        {
            positive("base.diameter_m", diameter_m)?;
            if attempts == 0 {
                return Err(SoilError::InvalidParameter {
                    name: "base.attempts",
                    value: 0.0,
                    reason: "must be >= 1",
                });
            }
        }
        void_ratio_limits(self.max_void_ratio, self.min_void_ratio)?;
        Ok(())
    }

    /// Effective gravity of the settling run (m/s^2): full, or reduced by buoyancy.
    pub fn settling_gravity_m_s2(&self) -> f64 {
        match self.settling {
            Settling::Dry => self.gravity_m_s2,
            Settling::Submerged {
                fluid_density_kg_m3,
            } => self.gravity_m_s2 * (1.0 - fluid_density_kg_m3 / self.grain_density_kg_m3),
        }
    }
}

fn void_ratio_limits(
    e_max: Option<f64>,
    e_min: Option<f64>,
) -> Result<Option<(f64, f64)>, SoilError> {
    match (e_max, e_min) {
        (Some(hi), Some(lo)) => {
            if !(lo > 0.0 && hi > lo && hi.is_finite()) {
                return Err(SoilError::InvalidRequest(format!(
                    "void ratio limits need 0 < min_void_ratio < max_void_ratio, got {lo} and {hi}"
                )));
            }
            Ok(Some((hi, lo)))
        }
        (None, None) => Ok(None),
        _ => Err(SoilError::InvalidRequest(
            "give both max_void_ratio and min_void_ratio, or neither".into(),
        )),
    }
}

/// A normal stiffness (N/m) that keeps the contact overlap near `overlap_ratio` of a diameter
/// under the vertical stress `stress_pa`, estimating the force per contact as stress_pa d^2
/// (the mean contact force in a random packing is of that order: sigma d^2 pi / ((1 - n) Z)
/// with n ~ 0.4, Z ~ 5 gives ~ 1.05 sigma d^2; Rothenburg & Bathurst 1989): k = stress_pa d /
/// overlap_ratio. `overlap_ratio` of 1e-3 to 1e-2 is the usual range (scaling.md: about 1 % or
/// less).
pub fn normal_stiffness_for_overlap(
    diameter_m: f64,
    stress_pa: f64,
    overlap_ratio: f64,
) -> Result<f64, SoilError> {
    for (name, v) in [
        ("diameter_m", diameter_m),
        ("stress_pa", stress_pa),
        ("overlap_ratio", overlap_ratio),
    ] {
        if !(v > 0.0 && v.is_finite()) {
            return Err(SoilError::InvalidParameter {
                name,
                value: v,
                reason: "must be finite and > 0",
            });
        }
    }
    Ok(stress_pa * diameter_m / overlap_ratio)
}

/// Porosity, void ratio and the like of a deposit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DepositStats {
    /// Free grains.
    pub free_grains: usize,
    /// Fixed (base) grains.
    pub fixed_grains: usize,
    /// Number-median diameter of the free grains (m).
    pub median_diameter_m: f64,
    /// Mass-median diameter D50 of the free grains (m).
    pub d50_m: f64,
    /// Top of the base (m): 0 for a wall, the top of the base grains for a rough base.
    pub base_level_m: f64,
    /// Equivalent surface height (m): base level plus the thickness of a layer of the bulk
    /// porosity holding the free grains' volume.
    pub surface_height_m: f64,
    /// Highest grain top z + r (m).
    pub top_m: f64,
    /// Bottom and top of the slab where the bulk values are measured (m): two D50 above the
    /// base and two D50 below the surface, which excludes the wall-ordered layers (the
    /// porosity oscillates over about 4-5 diameters next to a wall; Mueller 1992) and the loose
    /// surface.
    pub bulk_slab_m: (f64, f64),
    /// Bulk porosity n (-).
    pub porosity: f64,
    /// Bulk void ratio e = n / (1 - n) (-).
    pub void_ratio: f64,
    /// Relative density D_r = (e_max - e) / (e_max - e_min) (-), when the limits are known.
    pub relative_density: Option<f64>,
    /// Mean number of contacts per free grain in the bulk slab (geometric overlaps, walls
    /// included) (-).
    pub coordination: f64,
}

/// A prepared deposit: grains and box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Deposit {
    /// Periodic box length along x (m).
    pub length_x_m: f64,
    /// Periodic box length along y (m).
    pub length_y_m: f64,
    /// Top of the base (m), see [`DepositStats::base_level_m`].
    pub base_level_m: f64,
    /// The grains, base grains first.
    pub grains: Vec<DepositGrain>,
}

impl Deposit {
    /// Measures the deposit geometrically (exact sphere-slab volumes for the porosity,
    /// overlapping pairs for the coordination). `void_ratio_limits` = (e_max, e_min).
    pub fn stats(&self, void_ratio_limits: Option<(f64, f64)>) -> Result<DepositStats, SoilError> {
        let free: Vec<&DepositGrain> = self.grains.iter().filter(|g| !g.fixed).collect();
        if free.is_empty() {
            return Err(SoilError::InvalidRequest(
                "the deposit has no free grains".into(),
            ));
        }
        let area = self.length_x_m * self.length_y_m;
        let diam: Vec<f64> = free.iter().map(|g| 2.0 * g.radius_m).collect();
        let mut sorted = diam.clone();
        sorted.sort_by(f64::total_cmp);
        let median = sorted[sorted.len() / 2];
        let d50 = mass_percentile_diameter_m(&diam, 50.0).unwrap_or(median);
        let top = free
            .iter()
            .map(|g| g.position_m.z + g.radius_m)
            .fold(f64::NEG_INFINITY, f64::max);
        let v_free: f64 = free
            .iter()
            .map(|g| 4.0 / 3.0 * std::f64::consts::PI * g.radius_m.powi(3))
            .sum();
        let base = self.base_level_m;
        let bulk_porosity = |lo: f64, hi: f64| -> f64 {
            let solid: f64 = self
                .grains
                .iter()
                .map(|g| sphere_slab_volume(g.position_m.z, g.radius_m, lo, hi))
                .sum();
            1.0 - solid / (area * (hi - lo))
        };
        // First guess of the surface from the highest grain, then from the bulk porosity.
        let mut surface = top;
        let mut slab = (base, top);
        let mut n = 0.0;
        for _ in 0..3 {
            let lo = base + 2.0 * d50;
            let hi = surface - 2.0 * d50;
            slab = if hi > lo + d50 {
                (lo, hi)
            } else {
                (base, surface.max(base + d50))
            };
            n = bulk_porosity(slab.0, slab.1);
            surface = base + v_free / (area * (1.0 - n).max(1e-12));
        }
        let e = n / (1.0 - n);
        let relative_density = void_ratio_limits.map(|(hi, lo)| (hi - e) / (hi - lo));
        let counts = contact_counts(self);
        let (mut sum, mut cnt) = (0usize, 0usize);
        for (g, c) in self.grains.iter().zip(&counts) {
            if !g.fixed && g.position_m.z >= slab.0 && g.position_m.z < slab.1 {
                sum += *c as usize;
                cnt += 1;
            }
        }
        Ok(DepositStats {
            free_grains: free.len(),
            fixed_grains: self.grains.len() - free.len(),
            median_diameter_m: median,
            d50_m: d50,
            base_level_m: base,
            surface_height_m: surface,
            top_m: top,
            bulk_slab_m: slab,
            porosity: n,
            void_ratio: e,
            relative_density,
            coordination: if cnt > 0 {
                sum as f64 / cnt as f64
            } else {
                0.0
            },
        })
    }

    /// Removes the free grains whose centre lies above `height_m` (levelling the surface by
    /// centres keeps the mean grain top about one radius above the cut); returns how many.
    pub fn level(&mut self, height_m: f64) -> Result<usize, SoilError> {
        if !height_m.is_finite() {
            return Err(SoilError::InvalidParameter {
                name: "height_m",
                value: height_m,
                reason: "must be finite",
            });
        }
        let before = self.grains.len();
        self.grains
            .retain(|g| g.fixed || g.position_m.z <= height_m);
        Ok(before - self.grains.len())
    }

    /// The grains in the grain solver's input form, all with material id `material`.
    pub fn particle_specs(&self, material: u16) -> Vec<ParticleSpec> {
        self.grains.iter().map(|g| g.to_spec(material)).collect()
    }

    /// Replaces the grain states with those of a grain system built from this deposit's
    /// [`Deposit::particle_specs`] (matched by stable id).
    pub fn update_from_system(&mut self, sys: &System) -> Result<(), SoilError> {
        let p = sys.particles();
        if p.len() != self.grains.len() {
            return Err(SoilError::InvalidRequest(format!(
                "system has {} grains, deposit {}",
                p.len(),
                self.grains.len()
            )));
        }
        let bx = sys.periodic_box();
        for i in 0..p.len() {
            let g = &mut self.grains[p.id[i] as usize];
            g.position_m = bx.wrap(p.position_m[i]);
            g.velocity_m_s = p.velocity_m_s[i];
            g.angular_velocity_rad_s = p.angular_velocity_rad_s[i];
        }
        Ok(())
    }
}

/// Volume of the part of a sphere (centre height `zc`, radius `r`) between heights lo and hi.
pub(crate) fn sphere_slab_volume(zc: f64, r: f64, lo: f64, hi: f64) -> f64 {
    let f = |z: f64| {
        let u = (z - zc).clamp(-r, r);
        std::f64::consts::PI * (r * r * u - u * u * u / 3.0)
    };
    f(hi) - f(lo)
}

/// Uniform-grid hash of sphere centres, periodic in x and y, for overlap queries.
struct SpatialHash {
    cell_m: f64,
    nx: i64,
    ny: i64,
    lx: f64,
    ly: f64,
    cells: HashMap<(i64, i64, i64), Vec<usize>>,
}

impl SpatialHash {
    fn new(lx: f64, ly: f64, cell_m: f64) -> Self {
        let nx = ((lx / cell_m).floor() as i64).max(1);
        let ny = ((ly / cell_m).floor() as i64).max(1);
        Self {
            cell_m,
            nx,
            ny,
            lx,
            ly,
            cells: HashMap::new(),
        }
    }

    fn key(&self, p: DVec3) -> (i64, i64, i64) {
        let ix = ((p.x.rem_euclid(self.lx) / self.lx * self.nx as f64) as i64).min(self.nx - 1);
        let iy = ((p.y.rem_euclid(self.ly) / self.ly * self.ny as f64) as i64).min(self.ny - 1);
        let iz = (p.z / self.cell_m).floor() as i64;
        (ix, iy, iz)
    }

    fn insert(&mut self, p: DVec3, index: usize) {
        let k = self.key(p);
        self.cells.entry(k).or_default().push(index);
    }

    fn axis_cells(i: i64, n: i64) -> Vec<i64> {
        if n <= 3 {
            (0..n).collect()
        } else {
            vec![(i - 1).rem_euclid(n), i, (i + 1).rem_euclid(n)]
        }
    }

    /// Calls `f` with every stored index in the 27 cells around `p`.
    fn for_near(&self, p: DVec3, mut f: impl FnMut(usize) -> bool) -> bool {
        let (ix, iy, iz) = self.key(p);
        for x in Self::axis_cells(ix, self.nx) {
            for y in Self::axis_cells(iy, self.ny) {
                for z in iz - 1..=iz + 1 {
                    if let Some(v) = self.cells.get(&(x, y, z)) {
                        for &j in v {
                            if !f(j) {
                                return false;
                            }
                        }
                    }
                }
            }
        }
        true
    }
}

fn min_image(d: DVec3, lx: f64, ly: f64) -> DVec3 {
    DVec3::new(
        d.x - lx * (d.x / lx).round(),
        d.y - ly * (d.y / ly).round(),
        d.z,
    )
}

/// Number of geometric contacts (overlapping pairs and grains touching the wall z = 0) of each
/// grain of the deposit.
fn contact_counts(dep: &Deposit) -> Vec<u32> {
    let r_max = dep.grains.iter().map(|g| g.radius_m).fold(0.0, f64::max);
    let mut counts = vec![0u32; dep.grains.len()];
    if r_max <= 0.0 {
        return counts;
    }
    let mut hash = SpatialHash::new(dep.length_x_m, dep.length_y_m, 2.0 * r_max);
    for (i, g) in dep.grains.iter().enumerate() {
        hash.insert(g.position_m, i);
    }
    for (i, g) in dep.grains.iter().enumerate() {
        if g.position_m.z - g.radius_m < 0.0 {
            counts[i] += 1;
        }
        hash.for_near(g.position_m, |j| {
            if j > i {
                let h = &dep.grains[j];
                let d = min_image(h.position_m - g.position_m, dep.length_x_m, dep.length_y_m);
                if d.length() < g.radius_m + h.radius_m {
                    counts[i] += 1;
                    counts[j] += 1;
                }
            }
            true
        });
    }
    counts
}

/// The region random placement fills: the periodic cross-section between two heights.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlacementBox {
    /// Periodic length along x (m).
    pub length_x_m: f64,
    /// Periodic length along y (m).
    pub length_y_m: f64,
    /// Lowest grain bottom (m).
    pub z_lo_m: f64,
    /// Highest grain top (m).
    pub z_hi_m: f64,
}

/// Places spheres of the given radii at random without overlap inside `region`, avoiding the
/// `existing` grains. Radii are placed largest first; at most `attempts` trials per grain.
pub fn place_random(
    radii_m: &[f64],
    region: &PlacementBox,
    existing: &[DepositGrain],
    attempts: usize,
    rng: &mut SplitMix64,
) -> Result<Vec<DepositGrain>, SoilError> {
    let PlacementBox {
        length_x_m,
        length_y_m,
        z_lo_m,
        z_hi_m,
    } = *region;
    let r_max = radii_m
        .iter()
        .chain(existing.iter().map(|g| &g.radius_m))
        .fold(0.0f64, |a, &b| a.max(b));
    if !(r_max > 0.0 && r_max.is_finite()) || radii_m.iter().any(|r| !(*r > 0.0)) {
        return Err(SoilError::InvalidRequest(
            "radii must be finite and > 0".into(),
        ));
    }
    if !(z_hi_m - z_lo_m >= 2.0 * r_max) {
        return Err(SoilError::InvalidRequest(format!(
            "generation height {} m is below the largest diameter {} m",
            z_hi_m - z_lo_m,
            2.0 * r_max
        )));
    }
    let mut order: Vec<usize> = (0..radii_m.len()).collect();
    order.sort_by(|&a, &b| radii_m[b].total_cmp(&radii_m[a]).then(a.cmp(&b)));
    let mut all: Vec<DepositGrain> = existing.to_vec();
    let mut hash = SpatialHash::new(length_x_m, length_y_m, 2.0 * r_max);
    for (i, g) in all.iter().enumerate() {
        hash.insert(g.position_m, i);
    }
    let n_existing = all.len();
    for (placed, &k) in order.iter().enumerate() {
        let r = radii_m[k];
        let mut ok = false;
        for _ in 0..attempts {
            let p = DVec3::new(
                rng.range(0.0, length_x_m),
                rng.range(0.0, length_y_m),
                rng.range(z_lo_m + r, z_hi_m - r),
            );
            let free = hash.for_near(p, |j| {
                let g = &all[j];
                let d = min_image(g.position_m - p, length_x_m, length_y_m);
                d.length() >= g.radius_m + r
            });
            if free {
                hash.insert(p, all.len());
                all.push(DepositGrain::at_rest(p, r));
                ok = true;
                break;
            }
        }
        if !ok {
            return Err(SoilError::PlacementFailed {
                placed,
                requested: radii_m.len(),
                attempts,
            });
        }
    }
    Ok(all.split_off(n_existing))
}

/// A rough base: fixed grains of diameter `diameter_m` resting on z = 0, placed by random
/// sequential addition in the horizontal plane until `attempts` consecutive trials fail.
pub fn rough_base(
    length_x_m: f64,
    length_y_m: f64,
    diameter_m: f64,
    attempts: usize,
    rng: &mut SplitMix64,
) -> Vec<DepositGrain> {
    let r = 0.5 * diameter_m;
    let mut out: Vec<DepositGrain> = Vec::new();
    let mut hash = SpatialHash::new(length_x_m, length_y_m, diameter_m);
    let mut fails = 0;
    while fails < attempts {
        let p = DVec3::new(rng.range(0.0, length_x_m), rng.range(0.0, length_y_m), r);
        let free = hash.for_near(p, |j| {
            let d = min_image(out[j].position_m - p, length_x_m, length_y_m);
            d.length() >= diameter_m
        });
        if free {
            hash.insert(p, out.len());
            let mut g = DepositGrain::at_rest(p, r);
            g.fixed = true;
            out.push(g);
            fails = 0;
        } else {
            fails += 1;
        }
    }
    out
}

/// Settles a grain system at its configured gravity until the criteria hold; `d50_m` scales the
/// kinetic energy ratio. The system's own local damping is used.
pub fn settle(
    sys: &mut System,
    criteria: &SettleCriteria,
    d50_m: f64,
) -> Result<SettleReport, SoilError> {
    if !(d50_m > 0.0 && d50_m.is_finite()) {
        return Err(SoilError::InvalidParameter {
            name: "d50_m",
            value: d50_m,
            reason: "must be finite and > 0",
        });
    }
    let (t0, s0) = (sys.time_s(), sys.steps());
    loop {
        if let Interval::Settled(r) = settle_interval(sys, criteria, d50_m, t0, s0)? {
            return Ok(r);
        }
    }
}

/// Criteria of [`reseat`]: kinetic energy ratio 1e-6 (as [`SettleCriteria::default`]),
/// unbalanced-force ratio 1e-3 (ten times stricter than the default: the compaction left at
/// 1e-2 becomes a start-up excess pore pressure of some percent of sigma'_v0 once the pore
/// fluid is undrained), tested every 1 ms, at most 1 s.
pub const RESEAT_CRITERIA: SettleCriteria = SettleCriteria {
    kinetic_energy_ratio: 1e-6,
    unbalanced_force_ratio: 1e-3,
    max_time_s: 1.0,
    check_interval_s: 1e-3,
};

/// Cundall local damping of [`reseat`] (-): 0.7, as in the deposition (Cundall 1987).
pub const RESEAT_LOCAL_DAMPING: f64 = 0.7;

/// Re-seats the contacts of a deposit in a grain system built from its grain records, before
/// the pore fluid is added.
///
/// A deposit file holds the grains' positions only: the tangential springs of the settled
/// packing (the Cundall-Strack history) are lost, and a loose frictional packing without them is
/// out of equilibrium. The 1,000-grain deposit of `scenarios/strong.toml` has an
/// unbalanced-force ratio of 2e-4 when settled and 0.67 rebuilt from its records; left to
/// itself it compacts by about 0.5 % of a grain diameter. Coupled at once, that compaction
/// meets an undrained pore fluid and starts the run with an excess pore pressure of 8-23 % of
/// sigma'_v0, which then dissipates during the shaking. Instead, the grains settle here without
/// fluid under their buoyant weight (an upward external force rho_f V |g| on every free grain,
/// the system's gravity being the full one) with Cundall local damping `local_damping` until
/// `criteria` hold (see [`RESEAT_CRITERIA`]); the external loads, velocities, the damping and
/// the clock are then reset (velocities to zero, damping to its previous value, time to 0).
/// `d50_m` scales the kinetic energy ratio. Returns how the settling ended.
pub fn reseat(
    sys: &mut System,
    fluid_density_kg_m3: f64,
    local_damping: f64,
    criteria: &SettleCriteria,
    d50_m: f64,
) -> Result<SettleReport, SoilError> {
    if !(fluid_density_kg_m3 >= 0.0 && fluid_density_kg_m3.is_finite()) {
        return Err(SoilError::InvalidParameter {
            name: "fluid_density_kg_m3",
            value: fluid_density_kg_m3,
            reason: "must be finite and >= 0",
        });
    }
    let damping = sys.config().local_damping;
    sys.set_local_damping(local_damping)?;
    set_buoyancy(sys, fluid_density_kg_m3);
    let report = settle(sys, criteria, d50_m);
    let p = sys.particles_mut();
    for i in 0..p.len() {
        p.external_force_n[i] = DVec3::ZERO;
        if matches!(p.motion[i], Motion::Free) {
            p.velocity_m_s[i] = DVec3::ZERO;
            p.angular_velocity_rad_s[i] = DVec3::ZERO;
        }
    }
    sys.set_local_damping(damping)?;
    sys.reset_clock();
    report
}

/// Sets each free grain's external force to its buoyancy -rho_f V g (the system's gravity g)
/// and every other grain's to zero.
fn set_buoyancy(sys: &mut System, fluid_density_kg_m3: f64) {
    let g = sys.config().gravity_m_s2;
    let p = sys.particles_mut();
    for i in 0..p.len() {
        p.external_force_n[i] = if matches!(p.motion[i], Motion::Free) {
            let volume = 4.0 / 3.0 * std::f64::consts::PI * p.radius_m[i].powi(3);
            -fluid_density_kg_m3 * volume * g
        } else {
            DVec3::ZERO
        };
    }
}

/// Where settling stands after one check interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Interval {
    /// The criteria hold.
    Settled(SettleReport),
    /// Not yet: the two ratios of [`SettleCriteria`] now.
    Settling {
        /// Kinetic energy ratio (-).
        kinetic_energy_ratio: f64,
        /// Unbalanced-force ratio (-).
        unbalanced_force_ratio: f64,
    },
}

/// One check interval of [`settle`] counted from simulated time `t0_s` and step `s0`: runs the
/// interval, then says whether the criteria hold; an error if the time is up.
fn settle_interval(
    sys: &mut System,
    criteria: &SettleCriteria,
    d50_m: f64,
    t0_s: f64,
    s0: u64,
) -> Result<Interval, SoilError> {
    let dt = sys.config().time_step_s;
    let every = ((criteria.check_interval_s / dt).round() as usize).max(1);
    sys.run(every);
    sys.ensure_forces();
    let (ke, ub) = settle_ratios(sys, d50_m);
    let elapsed = sys.time_s() - t0_s;
    if ke <= criteria.kinetic_energy_ratio && ub <= criteria.unbalanced_force_ratio {
        return Ok(Interval::Settled(SettleReport {
            time_s: elapsed,
            steps: sys.steps() - s0,
            kinetic_energy_ratio: ke,
            unbalanced_force_ratio: ub,
        }));
    }
    if elapsed >= criteria.max_time_s || ke.is_nan() {
        return Err(SoilError::NotSettled {
            time_s: elapsed,
            kinetic_ratio: ke,
            kinetic_threshold: criteria.kinetic_energy_ratio,
            unbalanced_ratio: ub,
            unbalanced_threshold: criteria.unbalanced_force_ratio,
        });
    }
    Ok(Interval::Settling {
        kinetic_energy_ratio: ke,
        unbalanced_force_ratio: ub,
    })
}

/// (kinetic energy ratio, unbalanced-force ratio) of a system, see [`SettleCriteria`]. The
/// unbalanced ratio is infinite while no contact carries force (grains still falling).
pub fn settle_ratios(sys: &System, d50_m: f64) -> (f64, f64) {
    let p = sys.particles();
    let g = sys.config().gravity_m_s2;
    let (mut net_sum, mut n_free, mut weight_scale) = (0.0, 0usize, 0.0);
    for i in 0..p.len() {
        if !matches!(p.motion[i], Motion::Free) {
            continue;
        }
        let f = p.force_n[i] + p.mass_kg[i] * g + p.external_force_n[i];
        net_sum += f.length();
        n_free += 1;
        weight_scale += p.mass_kg[i] * g.length() * d50_m;
    }
    let (mut c_sum, mut c_n) = (0.0, 0usize);
    sys.for_each_contact(|c| {
        c_sum += c.force_on_i_n.length();
        c_n += 1;
    });
    let ke = if weight_scale > 0.0 {
        total_kinetic_energy_j(sys) / weight_scale
    } else {
        0.0
    };
    let ub = if n_free == 0 {
        0.0
    } else if c_n == 0 || c_sum == 0.0 {
        f64::INFINITY
    } else {
        (net_sum / n_free as f64) / (c_sum / c_n as f64)
    };
    (ke, ub)
}

/// What [`prepare`] returns: the deposit, its statistics, the settling record and the settled
/// grain system (ready to be continued or shaken dry).
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The settled grains.
    pub deposit: Deposit,
    /// Their statistics.
    pub stats: DepositStats,
    /// How settling ended.
    pub settle: SettleReport,
    /// The settled system (gravity = the settling gravity, friction = the deposition friction).
    pub system: System,
}

/// Prepares a deposit: sizes, random cloud, settling and statistics. Deterministic for a given
/// spec (seed included) whatever the thread count (the grain solver is). The same as
/// [`Deposition::begin`] followed by [`Deposition::advance`] until it reports.
pub fn prepare(spec: &DepositSpec) -> Result<Prepared, SoilError> {
    let mut d = Deposition::begin(spec)?;
    loop {
        if let Interval::Settled(r) = d.advance()? {
            return d.finish(r);
        }
    }
}

/// A deposit being prepared, one settling check interval at a time, so that a run can write
/// checkpoints and report progress between intervals. The grain system is the whole state:
/// [`Deposition::begin`] on the same spec rebuilds the rest (sizes, cloud and base come from
/// the seed), so restoring a [`System::snapshot`] into a new `Deposition` continues the
/// settling exactly.
#[derive(Debug, Clone)]
pub struct Deposition {
    deposit: Deposit,
    system: System,
    d50_m: f64,
    limits: Option<(f64, f64)>,
    criteria: SettleCriteria,
}

impl Deposition {
    /// Sizes the grains, places the random cloud (and the rough base) and builds the settling
    /// grain system at time 0.
    pub fn begin(spec: &DepositSpec) -> Result<Self, SoilError> {
        spec.validate()?;
        let limits = void_ratio_limits(spec.max_void_ratio, spec.min_void_ratio)?;
        let sampler = spec.gradation.sampler()?;
        let mut rng = SplitMix64::new(spec.seed);
        let diameters = sampler.sample_diameters_m(spec.grain_count, &mut rng);
        let radii: Vec<f64> = diameters.iter().map(|d| 0.5 * d).collect();
        let d50 = mass_percentile_diameter_m(&diameters, 50.0).unwrap_or(diameters[0]);
        let base_grains = match spec.base {
            Base::Wall => Vec::new(),
            Base::Rough {
                diameter_m,
                attempts,
            } => rough_base(
                spec.length_x_m,
                spec.length_y_m,
                diameter_m,
                attempts,
                &mut rng,
            ),
        };
        let base_level = base_grains
            .iter()
            .map(|g| g.position_m.z + g.radius_m)
            .fold(0.0, f64::max);
        let area = spec.length_x_m * spec.length_y_m;
        let v_solid: f64 = radii
            .iter()
            .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
            .sum();
        let d_max = 2.0 * radii.iter().fold(0.0f64, |a, &b| a.max(b));
        let height = (v_solid / (area * spec.generation_solid_fraction)).max(2.0 * d_max);
        let region = PlacementBox {
            length_x_m: spec.length_x_m,
            length_y_m: spec.length_y_m,
            z_lo_m: base_level,
            z_hi_m: base_level + height,
        };
        let free = place_random(&radii, &region, &base_grains, 10_000, &mut rng)?;
        let deposit = Deposit {
            length_x_m: spec.length_x_m,
            length_y_m: spec.length_y_m,
            base_level_m: base_level,
            grains: base_grains.into_iter().chain(free).collect(),
        };
        let (material, law) = match spec.hertz {
            Some(h) => (
                Material {
                    density_kg_m3: spec.grain_density_kg_m3,
                    youngs_modulus_pa: h.youngs_modulus_pa,
                    poisson_ratio: h.poisson_ratio,
                },
                ContactLaw::hertz_mindlin(spec.restitution, spec.deposition_friction),
            ),
            None => (
                Material {
                    density_kg_m3: spec.grain_density_kg_m3,
                    youngs_modulus_pa: 1e7,
                    poisson_ratio: 0.3,
                },
                ContactLaw::linear_frictional(
                    spec.normal_stiffness_n_per_m,
                    spec.restitution,
                    spec.deposition_friction,
                ),
            ),
        };
        let d_min = diameters.iter().fold(f64::INFINITY, |a, &b| a.min(b));
        let mut cfg = DemConfig::new(spec.length_x_m, spec.length_y_m, 1e-12, 0.1 * d_min);
        cfg.gravity_m_s2 = DVec3::new(0.0, 0.0, -spec.settling_gravity_m_s2());
        cfg.local_damping = spec.local_damping;
        let mut sys = System::single_material(
            cfg,
            material,
            law,
            &deposit.particle_specs(0),
            vec![Wall::fixed(DVec3::ZERO, DVec3::Z, 0)],
        )?;
        let (critical, _) = sys.critical_time_step();
        sys.set_time_step(spec.time_step_fraction * critical)?;
        Ok(Self {
            deposit,
            system: sys,
            d50_m: d50,
            limits,
            criteria: spec.criteria,
        })
    }

    /// The settling grains.
    pub fn system(&self) -> &System {
        &self.system
    }

    /// Continues from a snapshot of this deposition's system (taken between intervals).
    pub fn restore(&mut self, snap: &quicksand_dem::SystemSnapshot) -> Result<(), SoilError> {
        self.system.restore(snap)?;
        Ok(())
    }

    /// Runs one check interval of the settling ([`SettleCriteria::check_interval_s`]); returns
    /// the report once the criteria hold, the ratios while they do not, and an error when
    /// [`SettleCriteria::max_time_s`] passes without.
    pub fn advance(&mut self) -> Result<Interval, SoilError> {
        settle_interval(&mut self.system, &self.criteria, self.d50_m, 0.0, 0)
    }

    /// The settled deposit, with the report [`Deposition::advance`] returned.
    pub fn finish(mut self, report: SettleReport) -> Result<Prepared, SoilError> {
        self.deposit.update_from_system(&self.system)?;
        let stats = self.deposit.stats(self.limits)?;
        Ok(Prepared {
            deposit: self.deposit,
            stats,
            settle: report,
            system: self.system,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const D_M: f64 = 1.0e-3;

    fn spec(friction: f64, count: usize, seed: u64) -> DepositSpec {
        // Box 6 d x 6 d; buoyant stress at the base of ~15 layers ~ 150 Pa: overlap ~0.1 % d.
        let k = normal_stiffness_for_overlap(D_M, 150.0, 1e-3).unwrap();
        let mut s = DepositSpec::new(
            6.0 * D_M,
            6.0 * D_M,
            Gradation::Uniform {
                min_diameter_m: 0.9 * D_M,
                max_diameter_m: 1.1 * D_M,
            },
            count,
            k,
        );
        s.deposition_friction = friction;
        s.seed = seed;
        s
    }

    #[test]
    fn placement_has_no_overlap_and_respects_the_box() {
        let mut rng = SplitMix64::new(3);
        let radii: Vec<f64> = (0..400).map(|_| rng.range(0.4e-3, 0.6e-3)).collect();
        let base = rough_base(5e-3, 5e-3, 1e-3, 500, &mut rng);
        assert!(base.len() > 10);
        let region = PlacementBox {
            length_x_m: 5e-3,
            length_y_m: 5e-3,
            z_lo_m: 1e-3,
            z_hi_m: 30e-3,
        };
        let g = place_random(&radii, &region, &base, 10_000, &mut rng).unwrap();
        assert_eq!(g.len(), 400);
        let all: Vec<DepositGrain> = base.iter().chain(&g).copied().collect();
        for (i, a) in all.iter().enumerate() {
            assert!(a.position_m.x >= 0.0 && a.position_m.x < 5e-3);
            for b in &all[i + 1..] {
                let d = min_image(b.position_m - a.position_m, 5e-3, 5e-3);
                assert!(d.length() >= a.radius_m + b.radius_m - 1e-15);
            }
        }
        for a in &g {
            assert!(a.position_m.z - a.radius_m >= 1e-3 - 1e-15);
            assert!(a.position_m.z + a.radius_m <= 30e-3 + 1e-15);
        }
        // Too many grains for the space: a typed error, not a hang or a panic.
        let many = vec![0.5e-3; 2000];
        assert!(matches!(
            place_random(
                &many,
                &PlacementBox {
                    z_lo_m: 0.0,
                    z_hi_m: 5e-3,
                    ..region
                },
                &[],
                100,
                &mut rng
            ),
            Err(SoilError::PlacementFailed { .. })
        ));
    }

    #[test]
    fn frictionless_and_frictional_depositions_bracket_the_literature_porosities() {
        let dense = prepare(&spec(0.0, 600, 1)).unwrap();
        let loose = prepare(&spec(0.5, 600, 1)).unwrap();
        let (nd, nl) = (dense.stats.porosity, loose.stats.porosity);
        eprintln!(
            "dense n = {nd:.4} (Z {:.2}, {:.3} s), loose n = {nl:.4} (Z {:.2}, {:.3} s)",
            dense.stats.coordination,
            dense.settle.time_s,
            loose.stats.coordination,
            loose.settle.time_s
        );
        // mu = 0: random close packing, solid fraction 0.64 (porosity 0.36; Scott & Kilgour
        // 1969, Silbert 2010); a small box and +-10 % sizes allow 0.35-0.39.
        assert!((0.35..0.39).contains(&nd), "dense porosity {nd}");
        // mu = 0.5: solid fraction 0.58-0.61 (Silbert 2010 Fig. 1; Farrell et al. 2010), i.e.
        // porosity 0.39-0.42; allow 0.38-0.45.
        assert!((0.38..0.45).contains(&nl), "loose porosity {nl}");
        assert!(nl > nd + 0.02);
        assert!((dense.stats.void_ratio - nd / (1.0 - nd)).abs() < 1e-12);
        assert!(dense.settle.unbalanced_force_ratio <= 0.01);
    }

    #[test]
    fn same_seed_same_deposit_different_seed_different() {
        let a = prepare(&spec(0.3, 200, 5)).unwrap();
        let b = prepare(&spec(0.3, 200, 5)).unwrap();
        let c = prepare(&spec(0.3, 200, 6)).unwrap();
        assert_eq!(a.deposit, b.deposit);
        assert_ne!(a.deposit.grains, c.deposit.grains);
    }

    /// A loose deposit rebuilt from its grain records (no contact history, full gravity, no
    /// damping, as a coupled run builds it) is out of equilibrium under its buoyant weight;
    /// [`reseat`] brings it back below the criteria, moving the grains by a small fraction of a
    /// diameter, and leaves no external load, velocity, damping or clock behind.
    #[test]
    fn reseat_restores_the_equilibrium_a_rebuilt_deposit_lost() {
        let s = spec(0.5, 300, 3);
        let prep = prepare(&s).unwrap();
        let d50 = prep.stats.d50_m;
        let mut cfg = prep.system.config().clone();
        cfg.gravity_m_s2 = DVec3::new(0.0, 0.0, -s.gravity_m_s2);
        cfg.local_damping = 0.0;
        let law = ContactLaw::linear_frictional(
            s.normal_stiffness_n_per_m,
            s.restitution,
            s.deposition_friction,
        );
        let laws = [quicksand_dem::PairContactLaw {
            material_a: 0,
            material_b: 0,
            law,
        }];
        let build = || {
            System::new(
                cfg.clone(),
                prep.system.materials().to_vec(),
                &laws,
                &prep.deposit.particle_specs(0),
                prep.system.walls().to_vec(),
            )
            .unwrap()
        };
        let rho_f = 1000.0;
        let with_buoyancy = |sys: &System| {
            let mut b = sys.clone();
            set_buoyancy(&mut b, rho_f);
            b.ensure_forces();
            settle_ratios(&b, d50).1
        };
        let (_, settled) = settle_ratios(&prep.system, d50);
        let mut sys = build();
        let rebuilt = with_buoyancy(&sys);
        assert!(settled <= s.criteria.unbalanced_force_ratio, "{settled}");
        assert!(
            rebuilt > 0.1,
            "rebuilt without history: unbalanced ratio {rebuilt}"
        );
        let before = sys.particles().position_m.clone();
        let report = reseat(&mut sys, rho_f, RESEAT_LOCAL_DAMPING, &RESEAT_CRITERIA, d50).unwrap();
        assert!(report.steps > 0);
        let after = with_buoyancy(&sys);
        assert!(after <= RESEAT_CRITERIA.unbalanced_force_ratio, "{after}");
        let moved = before
            .iter()
            .zip(&sys.particles().position_m)
            .map(|(a, b)| (*a - *b).length())
            .fold(0.0, f64::max);
        assert!(moved < 0.05 * D_M, "largest displacement {moved}");
        let p = sys.particles();
        assert!(p.external_force_n.iter().all(|f| *f == DVec3::ZERO));
        assert!(p.velocity_m_s.iter().all(|v| *v == DVec3::ZERO));
        assert_eq!((sys.time_s(), sys.steps()), (0.0, 0));
        assert_eq!(sys.config().local_damping, 0.0);
    }

    #[test]
    fn relative_density_rough_base_and_levelling() {
        let mut s = spec(0.3, 300, 2);
        s.base = Base::Rough {
            diameter_m: D_M,
            attempts: 500,
        };
        s.max_void_ratio = Some(0.9);
        s.min_void_ratio = Some(0.5);
        let mut p = prepare(&s).unwrap();
        let st = p.stats;
        assert!(st.fixed_grains > 10);
        assert!((st.base_level_m - D_M).abs() < 1e-15);
        let dr = st.relative_density.unwrap();
        assert!((dr - (0.9 - st.void_ratio) / 0.4).abs() < 1e-12);
        // Fixed grains stay where they were glued.
        assert!(p.deposit.grains[..st.fixed_grains]
            .iter()
            .all(|g| g.fixed && (g.position_m.z - 0.5 * D_M).abs() < 1e-15));
        let cut = 0.5 * (st.base_level_m + st.surface_height_m);
        let removed = p.deposit.level(cut).unwrap();
        assert!(removed > 50);
        assert!(p
            .deposit
            .grains
            .iter()
            .all(|g| g.fixed || g.position_m.z <= cut));
        assert_eq!(
            p.deposit.grains.iter().filter(|g| g.fixed).count(),
            st.fixed_grains
        );
    }

    #[test]
    fn sieve_curve_deposit_saves_and_reloads_exactly() {
        use crate::deposit_csv::{read_deposit_csv, write_deposit_csv};
        use crate::gradation::{SievePoint, SizeBasis};
        let mut s = spec(0.2, 250, 9);
        s.gradation = Gradation::Sieve {
            points: [(0.8e-3, 0.0), (1.0e-3, 50.0), (1.2e-3, 100.0)]
                .iter()
                .map(|&(d, p)| SievePoint {
                    diameter_m: d,
                    percent_passing: p,
                })
                .collect(),
            basis: SizeBasis::Mass,
        };
        let p = prepare(&s).unwrap();
        assert!(
            (0.9e-3..1.1e-3).contains(&p.stats.d50_m),
            "{}",
            p.stats.d50_m
        );
        let mut buf = Vec::new();
        write_deposit_csv(&mut buf, &p.deposit.grains).unwrap();
        let back = read_deposit_csv(&buf[..]).unwrap();
        assert_eq!(back, p.deposit.grains);
        // The reloaded grains rebuild the same statistics.
        let again = Deposit {
            grains: back,
            ..p.deposit.clone()
        };
        assert_eq!(again.stats(None).unwrap(), p.stats);
    }

    #[test]
    fn bad_specs_are_refused() {
        let mut s = spec(0.0, 10, 1);
        s.restitution = 0.0;
        assert!(prepare(&s).is_err());
        let mut s = spec(0.0, 10, 1);
        s.settling = Settling::Submerged {
            fluid_density_kg_m3: 3000.0,
        };
        assert!(prepare(&s).is_err());
        let mut s = spec(0.0, 10, 1);
        s.max_void_ratio = Some(0.5);
        s.min_void_ratio = Some(0.9);
        assert!(prepare(&s).is_err());
        let mut s = spec(0.0, 10, 1);
        s.grain_count = 0;
        assert!(prepare(&s).is_err());
        assert!(normal_stiffness_for_overlap(1e-3, -1.0, 1e-3).is_err());
    }
}
