//! Deposition: a deposit prepared from its spec (sizes, random cloud, settling, statistics),
//! in one call or one check interval at a time.

use glam::DVec3;
use quicksand_dem::rng::SplitMix64;
use quicksand_dem::{ContactLaw, DemConfig, Material, System, Wall};

use super::settle::settle_interval;
use super::{
    place_random, rough_base, void_ratio_limits, Base, Deposit, DepositSpec, DepositStats,
    Interval, PlacementBox, SettleCriteria, SettleReport,
};
use crate::gradation::mass_percentile_diameter_m;
use crate::SoilError;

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
    use crate::deposit::test_spec as spec;
    use crate::gradation::Gradation;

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
}
