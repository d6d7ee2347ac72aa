//! Layer geometry: equal horizontal slabs between a base and a top.

use serde::{Deserialize, Serialize};

use crate::SoilError;

/// Equal horizontal layers between a base and a top.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Layers {
    /// Bottom of the lowest layer (m).
    pub z_base_m: f64,
    /// Thickness of each layer (m), > 0.
    pub thickness_m: f64,
    /// Number of layers, >= 1.
    pub count: usize,
}

impl Layers {
    /// Layers from `z_base_m` to `z_top_m` of about `target_thickness_m` each (the count is
    /// rounded, at least 1, and the thickness adjusted to fill the span exactly).
    pub fn new(z_base_m: f64, z_top_m: f64, target_thickness_m: f64) -> Result<Self, SoilError> {
        if !(z_top_m > z_base_m && z_base_m.is_finite() && z_top_m.is_finite()) {
            return Err(SoilError::InvalidRequest(format!(
                "layers need finite z_base < z_top, got {z_base_m} .. {z_top_m}"
            )));
        }
        if !(target_thickness_m > 0.0 && target_thickness_m.is_finite()) {
            return Err(SoilError::InvalidParameter {
                name: "target_thickness_m",
                value: target_thickness_m,
                reason: "must be finite and > 0",
            });
        }
        let span = z_top_m - z_base_m;
        let count = ((span / target_thickness_m).round() as usize).clamp(1, 100_000);
        Ok(Self {
            z_base_m,
            thickness_m: span / count as f64,
            count,
        })
    }

    /// Bottom and top of layer `k` (m).
    pub fn bounds_m(&self, k: usize) -> (f64, f64) {
        let lo = self.z_base_m + k as f64 * self.thickness_m;
        (lo, lo + self.thickness_m)
    }

    /// Mid-height of layer `k` (m).
    pub fn mid_m(&self, k: usize) -> f64 {
        self.z_base_m + (k as f64 + 0.5) * self.thickness_m
    }

    /// Top of the highest layer (m).
    pub fn top_m(&self) -> f64 {
        self.z_base_m + self.count as f64 * self.thickness_m
    }

    /// The layer containing height `z_m` (bottom inclusive), if any.
    pub fn index_of(&self, z_m: f64) -> Option<usize> {
        let f = (z_m - self.z_base_m) / self.thickness_m;
        if f >= 0.0 && f < self.count as f64 {
            Some((f as usize).min(self.count - 1))
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layer_geometry() {
        let l = Layers::new(1.0, 2.0, 0.3).unwrap();
        assert_eq!(l.count, 3);
        assert!((l.thickness_m - 1.0 / 3.0).abs() < 1e-15);
        assert_eq!(l.index_of(1.0), Some(0));
        assert_eq!(l.index_of(1.999), Some(2));
        assert_eq!(l.index_of(2.0), None);
        assert_eq!(l.index_of(0.99), None);
        assert!((l.mid_m(1) - 1.5).abs() < 1e-15);
        assert!(Layers::new(2.0, 1.0, 0.1).is_err());
        assert!(Layers::new(0.0, 1.0, 0.0).is_err());
    }
}
