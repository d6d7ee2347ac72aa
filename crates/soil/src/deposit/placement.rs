//! Placement: random placement of spheres without overlap and the rough base of fixed grains.

use glam::DVec3;
use quicksand_dem::rng::SplitMix64;

use super::spatial_hash::{min_image, SpatialHash};
use super::DepositGrain;
use crate::SoilError;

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

#[cfg(test)]
mod tests {
    use super::*;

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
}
