//! The soil crate's types made from `[deposit]`, `[shaking]` and `[centrifuge]`: the deposit
//! specification, the excitation (read from its record file where it has one), the centrifuge
//! scaling, and the deposit a shaking run starts from.

use std::path::Path;

use quicksand_soil::deposit::{
    normal_stiffness_for_overlap, Base, Deposit, DepositGrain, DepositSpec, HertzMaterial, Settling,
};
use quicksand_soil::excitation::{read_acceleration_csv, read_at2, AccelerationRecord, Excitation};
use quicksand_soil::scaling::Centrifuge;

use crate::grain_file::GrainRecord;
use crate::sections::grains::GrainsSection;
use crate::sections::soil::{DepositSection, ExcitationSpec};
use crate::Scenario;
use crate::ScenarioError;

impl Scenario {
    fn soil_err(&self, origin: &str, key: &str, message: impl std::fmt::Display) -> ScenarioError {
        ScenarioError::Scenario {
            path: origin.to_string(),
            message: format!("{key}: {message}"),
        }
    }

    /// The centrifuge scaling, if any.
    pub fn centrifuge_scaling(&self, origin: &str) -> Result<Option<Centrifuge>, ScenarioError> {
        self.centrifuge
            .map(|c| Centrifuge::new(c.g_level).map_err(|e| self.soil_err(origin, "centrifuge", e)))
            .transpose()
    }

    /// The excitation in model units (files read relative to `base_dir`).
    pub fn excitation(&self, origin: &str, base_dir: &Path) -> Result<Excitation, ScenarioError> {
        let Some(sh) = &self.shaking else {
            return Err(self.soil_err(origin, "shaking", "no [shaking] section"));
        };
        let key = "shaking.excitation";
        let e = match &sh.excitation {
            ExcitationSpec::Sine {
                amplitude_g,
                frequency_hz,
                cycles,
                ramp_up_cycles,
                ramp_down_cycles,
            } => Excitation::sine(
                *amplitude_g,
                *frequency_hz,
                *cycles,
                *ramp_up_cycles,
                *ramp_down_cycles,
            )
            .map_err(|e| self.soil_err(origin, key, e))?,
            ExcitationSpec::Sines {
                components,
                duration_s,
                ramp_up_s,
                ramp_down_s,
            } => {
                let e = Excitation::Sines {
                    components: components.clone(),
                    duration_s: *duration_s,
                    ramp_up_s: *ramp_up_s,
                    ramp_down_s: *ramp_down_s,
                };
                e.validate().map_err(|e| self.soil_err(origin, key, e))?;
                e
            }
            ExcitationSpec::Ricker {
                amplitude_g,
                peak_frequency_hz,
            } => Excitation::Record(
                AccelerationRecord::ricker(
                    amplitude_g * quicksand_soil::STANDARD_GRAVITY_M_S2,
                    *peak_frequency_hz,
                )
                .map_err(|e| self.soil_err(origin, key, e))?,
            ),
            ExcitationSpec::Record {
                file,
                format,
                scale,
                baseline_correction,
            } => {
                let path = base_dir.join(file);
                let f = std::fs::File::open(&path).map_err(|source| ScenarioError::Named {
                    path: path.display().to_string(),
                    context: format!("cannot read the motion file named by {key}.file"),
                    source,
                })?;
                let r = std::io::BufReader::new(f);
                let parsed = match format.as_str() {
                    "at2" => read_at2(r),
                    "csv" => read_acceleration_csv(r),
                    other => {
                        return Err(ScenarioError::Value {
                            path: origin.to_string(),
                            key: format!("{key}.format"),
                            value: format!("\"{other}\""),
                            allowed: "\"at2\", \"csv\"".into(),
                        })
                    }
                };
                let mut rec =
                    parsed.map_err(ScenarioError::model(path.display().to_string(), ""))?;
                if !scale.is_finite() {
                    return Err(ScenarioError::Value {
                        path: origin.to_string(),
                        key: format!("{key}.scale"),
                        value: scale.to_string(),
                        allowed: "a finite number".into(),
                    });
                }
                rec = rec.scaled(*scale);
                if *baseline_correction {
                    rec = rec
                        .baseline_corrected()
                        .map_err(|e| self.soil_err(origin, key, e))?;
                }
                Excitation::Record(rec)
            }
        };
        match self.centrifuge_scaling(origin)? {
            Some(c) => e
                .to_model_scale(c.g_level)
                .map_err(|e| self.soil_err(origin, key, e)),
            None => Ok(e),
        }
    }

    /// The deposit preparation spec of `[deposit]`, with the grain material of `[grains]`
    /// (Hertz-Mindlin, so that the deposit's overlaps are those of the run), its gravity and
    /// the fluid's density.
    pub fn deposit_spec(&self, origin: &str) -> Result<DepositSpec, ScenarioError> {
        let (Some(d), Some(g)) = (&self.deposit, &self.grains) else {
            return Err(self.soil_err(
                origin,
                "deposit",
                "a [deposit] needs a [grains] section for the grain material",
            ));
        };
        let [nx, ny, _] = self.domain.cells;
        let dx = self.derive(origin)?.0.units.dx_m;
        deposit_spec(
            d,
            g,
            [nx as f64 * dx, ny as f64 * dx],
            self.fluid.density_kg_m3,
            origin,
        )
    }
}

/// The deposit preparation spec of `[deposit]` in a periodic box of `box_m` = [L_x, L_y] (m),
/// with the grain material of `[grains]` (Hertz-Mindlin), its gravity, and a submerged
/// settling in a fluid of `fluid_density_kg_m3`.
pub fn deposit_spec(
    d: &DepositSection,
    g: &GrainsSection,
    box_m: [f64; 2],
    fluid_density_kg_m3: f64,
    origin: &str,
) -> Result<DepositSpec, ScenarioError> {
    let err = |key: &str, message: &dyn std::fmt::Display| ScenarioError::Scenario {
        path: origin.to_string(),
        message: format!("{key}: {message}"),
    };
    let gravity = glam_len(g.gravity_m_s2);
    // The linear stiffness is unused with a Hertz material; it must still be valid.
    let k = normal_stiffness_for_overlap(1e-3, 1.0, 1e-2).map_err(|e| err("deposit", &e))?;
    let mut s = DepositSpec::new(box_m[0], box_m[1], d.gradation.clone(), d.grains, k);
    s.seed = d.seed;
    s.grain_density_kg_m3 = g.density_kg_m3;
    s.hertz = Some(HertzMaterial {
        youngs_modulus_pa: g.youngs_modulus_pa,
        poisson_ratio: g.poisson_ratio,
    });
    s.restitution = g.restitution;
    s.deposition_friction = d.friction;
    s.gravity_m_s2 = gravity;
    s.settling = match d.settling.as_str() {
        "submerged" => Settling::Submerged {
            fluid_density_kg_m3,
        },
        "dry" => Settling::Dry,
        other => {
            return Err(ScenarioError::Value {
                path: origin.to_string(),
                key: "deposit.settling".into(),
                value: format!("\"{other}\""),
                allowed: "\"submerged\", \"dry\"".into(),
            })
        }
    };
    if d.rough_base {
        let sampler = d
            .gradation
            .sampler()
            .map_err(|e| err("deposit.gradation", &e))?;
        let (lo, hi) = sampler.diameter_range_m();
        s.base = Base::Rough {
            diameter_m: 0.5 * (lo + hi),
            attempts: 2000,
        };
    }
    s.max_void_ratio = d.max_void_ratio;
    s.min_void_ratio = d.min_void_ratio;
    Ok(s)
}

/// Porosity and coordination a `[deposit]` settles to, interpolated linearly in the deposition
/// friction between the two deposits measured in docs/soil.md (section 1: 600 grains,
/// d = 1 mm +- 10 %, submerged: n = 0.363, Z = 6.27 at friction 0; n = 0.434, Z = 4.70 at 0.5)
/// and constant above 0.5. For `quicksand check`, before the deposit exists; the run measures
/// the prepared deposit instead.
pub fn expected_porosity_and_coordination(deposition_friction: f64) -> (f64, f64) {
    let w = (deposition_friction / 0.5).clamp(0.0, 1.0);
    (0.363 + w * (0.434 - 0.363), 6.27 + w * (4.70 - 6.27))
}

impl Scenario {
    /// The deposit a shaking run starts from: measured from `grains.file` (read relative to
    /// `base_dir`), or, for a `[deposit]` still to be prepared, estimated from its gradation
    /// and deposition friction (mean grain volume, [`expected_porosity_and_coordination`]).
    pub fn expected_deposit_stats(
        &self,
        origin: &str,
        base_dir: &Path,
        dx_m: f64,
    ) -> Result<quicksand_soil::deposit::DepositStats, ScenarioError> {
        let [nx, ny, _] = self.domain.cells;
        let (lx, ly) = (nx as f64 * dx_m, ny as f64 * dx_m);
        let err = |e: quicksand_soil::SoilError| self.soil_err(origin, "deposit", e);
        let Some(d) = &self.deposit else {
            let records = self.grain_records(base_dir)?;
            return deposit_from_records(&records, lx, ly)
                .stats(None)
                .map_err(err);
        };
        let sampler = d.gradation.sampler().map_err(err)?;
        let mut rng = quicksand_dem::rng::SplitMix64::new(d.seed);
        let diam = sampler.sample_diameters_m(d.grains.max(1), &mut rng);
        let volume: f64 = diam
            .iter()
            .map(|d| std::f64::consts::PI / 6.0 * d * d * d)
            .sum();
        let d50 =
            quicksand_soil::gradation::mass_percentile_diameter_m(&diam, 50.0).unwrap_or(diam[0]);
        let (n, z) = expected_porosity_and_coordination(d.friction);
        let (lo, hi) = sampler.diameter_range_m();
        let base = if d.rough_base { 0.5 * (lo + hi) } else { 0.0 };
        let surface = base + volume / (lx * ly * (1.0 - n));
        Ok(quicksand_soil::deposit::DepositStats {
            free_grains: d.grains,
            fixed_grains: 0,
            median_diameter_m: d50,
            d50_m: d50,
            base_level_m: base,
            surface_height_m: surface,
            top_m: surface + 0.5 * hi,
            bulk_slab_m: (base, surface),
            porosity: n,
            void_ratio: n / (1.0 - n),
            relative_density: None,
            coordination: z,
        })
    }
}

fn glam_len(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// A deposit from grain records (the box is the domain's).
pub fn deposit_from_records(records: &[GrainRecord], length_x_m: f64, length_y_m: f64) -> Deposit {
    let grains: Vec<DepositGrain> = records
        .iter()
        .map(|r| DepositGrain {
            position_m: quicksand_dem::DVec3::from_array(r.position_m),
            radius_m: r.radius_m,
            density_kg_m3: r.density_kg_m3,
            fixed: r.fixed,
            velocity_m_s: quicksand_dem::DVec3::from_array(r.velocity_m_s),
            angular_velocity_rad_s: quicksand_dem::DVec3::from_array(r.angular_velocity_rad_s),
        })
        .collect();
    let base_level_m = grains
        .iter()
        .filter(|g| g.fixed)
        .map(|g| g.position_m.z + g.radius_m)
        .fold(0.0, f64::max);
    Deposit {
        length_x_m,
        length_y_m,
        base_level_m,
        grains,
    }
}

/// The stiffness and drainage numbers of `scenario`'s column for the deposit `stats` under a
/// lattice of height `top_m` (`quicksand_soil::column`; K0 = 0.5).
pub fn column_for(
    scenario: &Scenario,
    origin: &str,
    units: &quicksand_units::LatticeUnits,
    stats: &quicksand_soil::deposit::DepositStats,
    top_m: f64,
    excitation: &quicksand_soil::excitation::Excitation,
) -> Result<quicksand_soil::column::ColumnNumbers, ScenarioError> {
    let gs = scenario
        .grains
        .as_ref()
        .ok_or_else(|| ScenarioError::Scenario {
            path: origin.to_string(),
            message: "a shaking run needs a [grains] section".into(),
        })?;
    let gravity = gs.gravity_m_s2.iter().map(|g| g * g).sum::<f64>().sqrt();
    quicksand_soil::column::column_numbers(&quicksand_soil::column::ColumnInputs {
        porosity: stats.porosity,
        coordination: stats.coordination.max(1e-3),
        d50_m: stats.d50_m,
        thickness_m: stats.surface_height_m - stats.base_level_m,
        fluid_column_height_m: top_m - stats.base_level_m,
        grain_density_kg_m3: gs.density_kg_m3,
        grain_shear_modulus_pa: gs.youngs_modulus_pa / (2.0 * (1.0 + gs.poisson_ratio)),
        grain_poisson_ratio: gs.poisson_ratio.max(0.0),
        gravity_m_s2: gravity,
        fluid_density_kg_m3: units.density_kg_m3,
        fluid_kinematic_viscosity_m2_s: scenario.fluid.kinematic_viscosity_m2_s,
        fluid_sound_speed_m_s: units.dx_m / units.dt_s / 3f64.sqrt(),
        earth_pressure_coefficient: 0.5,
        loading_period_s: excitation.dominant_period_s(),
    })
    .map_err(ScenarioError::model(origin, "shaking: "))
}
