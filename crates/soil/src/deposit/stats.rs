//! Deposit statistics: porosity, void ratio, relative density and coordination, measured
//! geometrically on the bulk slab.

use serde::{Deserialize, Serialize};

use super::spatial_hash::{min_image, SpatialHash};
use super::{Deposit, DepositGrain};
use crate::gradation::mass_percentile_diameter_m;
use crate::SoilError;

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
}

/// Volume of the part of a sphere (centre height `zc`, radius `r`) between heights lo and hi.
pub(crate) fn sphere_slab_volume(zc: f64, r: f64, lo: f64, hi: f64) -> f64 {
    let f = |z: f64| {
        let u = (z - zc).clamp(-r, r);
        std::f64::consts::PI * (r * r * u - u * u * u / 3.0)
    };
    f(hi) - f(lo)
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

#[cfg(test)]
mod tests {
    use crate::deposit::{prepare, test_spec as spec, Base, D_M};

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
}
