//! Exact snapshot of the momentum exchange state between coupling intervals, and the
//! checkpoint encoding of it and of [`HydroLoad`] (`docs/checkpoints.md`, "Exchange").

use std::io::{self, Read, Write};

use glam::DVec3;
use quicksand_codec::{DecodeError, Decoder, Encoder, Snapshot};
use quicksand_lbm::{BodyLoad, BodyMotion, LbmError};

use super::{HydroLoad, MomentumExchange};
use crate::CouplingError;

/// The state a [`MomentumExchange`] carries from one interval to the next (lattice units).
/// The lattice placement (`Grid`) is not part of it: it comes from the scenario. The mapping
/// buffers are not needed (overwritten before they are read).
#[derive(Debug, Clone, PartialEq)]
pub struct ExchangeSnapshot {
    /// Grain id covering each node at the last `prepare`, or `NO_BODY`.
    pub cover: Vec<u32>,
    /// Kinematics of each grain (by id) at the last `prepare`.
    pub motion: Vec<BodyMotion>,
    /// Momentum and torque given to each grain (by id) by covering and uncovering nodes at the
    /// last `prepare`.
    pub impulse: Vec<BodyLoad>,
    /// Largest accepted surface speed (lattice spacings per fluid step).
    pub max_surface_speed_lu: f64,
    /// Smallest accepted radius (lattice spacings).
    pub min_radius_cells: f64,
    /// Whether the cover/uncover impulse is added to the loads.
    pub cover_impulse: bool,
}

impl MomentumExchange {
    /// Copies out the state.
    pub fn snapshot(&self) -> ExchangeSnapshot {
        ExchangeSnapshot {
            cover: self.cover.clone(),
            motion: self.motion.clone(),
            impulse: self.impulse.clone(),
            max_surface_speed_lu: self.max_surface_speed_lu,
            min_radius_cells: self.min_radius_cells,
            cover_impulse: self.cover_impulse,
        }
    }

    /// Restores the state; refused, with nothing changed, if the cover map does not have one
    /// entry per node of this coupling's lattice.
    pub fn restore(&mut self, snap: &ExchangeSnapshot) -> Result<(), CouplingError> {
        if snap.cover.len() != self.grid.dims.cells() {
            return Err(CouplingError::Fluid(LbmError::InvalidParameter {
                name: "snapshot cover map length",
                value: snap.cover.len() as f64,
                allowed: "one entry per lattice node",
            }));
        }
        self.cover.clone_from(&snap.cover);
        self.motion.clone_from(&snap.motion);
        self.impulse.clone_from(&snap.impulse);
        self.max_surface_speed_lu = snap.max_surface_speed_lu;
        self.min_radius_cells = snap.min_radius_cells;
        self.cover_impulse = snap.cover_impulse;
        Ok(())
    }
}

/// Cover map, grain motion, impulses, the two limits and the cover-impulse switch.
impl Snapshot for ExchangeSnapshot {
    fn encode<W: Write>(&self, e: &mut Encoder<W>) -> io::Result<()> {
        e.u32s(&self.cover)?;
        e.items(&self.motion)?;
        e.items(&self.impulse)?;
        e.f64(self.max_surface_speed_lu)?;
        e.f64(self.min_radius_cells)?;
        e.bool(self.cover_impulse)
    }

    fn decode<R: Read>(d: &mut Decoder<R>) -> Result<Self, DecodeError> {
        Ok(ExchangeSnapshot {
            cover: d.u32s("cover map")?,
            motion: d.items("grain motion")?,
            impulse: d.items("cover impulses")?,
            max_surface_speed_lu: d.f64()?,
            min_radius_cells: d.f64()?,
            cover_impulse: d.bool()?,
        })
    }
}

/// Force and torque: 6 f64 (N, N m).
impl Snapshot for HydroLoad {
    const MIN_BYTES: u64 = 48;

    fn encode<W: Write>(&self, e: &mut Encoder<W>) -> io::Result<()> {
        e.f64_array(&self.force_n.to_array())?;
        e.f64_array(&self.torque_n_m.to_array())
    }

    fn decode<R: Read>(d: &mut Decoder<R>) -> Result<Self, DecodeError> {
        Ok(HydroLoad {
            force_n: DVec3::from_array(d.f64_array()?),
            torque_n_m: DVec3::from_array(d.f64_array()?),
        })
    }
}

#[cfg(test)]
mod tests {
    use quicksand_codec::{from_bytes, to_bytes};

    use super::*;

    fn snapshot() -> ExchangeSnapshot {
        ExchangeSnapshot {
            cover: vec![quicksand_lbm::NO_BODY, 0, 1, quicksand_lbm::NO_BODY],
            motion: vec![
                BodyMotion {
                    centre_lu: [1.0, 2.0, 3.0],
                    velocity_lu: [0.01, -0.0, 0.0],
                    omega_lu: [0.0, 1e-3, 0.0],
                },
                BodyMotion::default(),
            ],
            impulse: vec![BodyLoad {
                force_lu: [1e-6, 0.0, -2e-6],
                torque_lu: [0.0, 3e-7, 0.0],
            }],
            max_surface_speed_lu: 0.1,
            min_radius_cells: 2.0,
            cover_impulse: true,
        }
    }

    #[test]
    fn round_trip_is_exact() {
        let s = snapshot();
        let bytes = to_bytes(&s);
        assert_eq!(bytes.len(), 8 + 16 + 8 + 2 * 72 + 8 + 48 + 17);
        assert_eq!(from_bytes::<ExchangeSnapshot>(&bytes).unwrap(), s);
        let load = HydroLoad {
            force_n: DVec3::new(1.0, -2.0, 3.0),
            torque_n_m: DVec3::new(-0.0, 5e-9, 6.0),
        };
        let bytes = to_bytes(&load);
        assert_eq!(bytes.len() as u64, HydroLoad::MIN_BYTES);
        assert_eq!(from_bytes::<HydroLoad>(&bytes).unwrap(), load);
    }

    #[test]
    fn cut_or_damaged_input_is_a_typed_error() {
        let bytes = to_bytes(&snapshot());
        for cut in 0..bytes.len() {
            let e = from_bytes::<ExchangeSnapshot>(&bytes[..cut]).unwrap_err();
            assert!(
                matches!(
                    e,
                    DecodeError::Truncated { .. } | DecodeError::Corrupt { .. }
                ),
                "cut {cut}: {e}"
            );
        }
        let mut bad = bytes.clone();
        *bad.last_mut().unwrap() = 2;
        let e = from_bytes::<ExchangeSnapshot>(&bad).unwrap_err();
        assert!(e.to_string().contains("flag byte 2"), "{e}");
    }
}
