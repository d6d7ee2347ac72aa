//! The selectable fluid-grain coupling of [`crate::CoupledModel`].

use quicksand_coupling::{
    CouplingError, ExchangeSnapshot, Grid, HydroLoad, MomentumExchange, PartiallySaturatedCells,
};
use quicksand_dem::Particles;
use quicksand_lbm::LatticeD3Q15;
use serde::{Deserialize, Serialize};

/// How the fluid sees the grains, as a user chooses it (`kind = "momentum_exchange"` or
/// `kind = "partially_saturated_cells"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum CouplingMethod {
    /// Moving-boundary bounce-back with the momentum exchanged on the links (the seed paper's
    /// method; Ladd 1994, Wen et al. 2014): grains cover lattice nodes.
    #[default]
    MomentumExchange,
    /// Partially saturated cells (Noble and Torczynski 1998): each cell carries the solid
    /// fraction of the grain overlapping it; smoother forces on moving grains.
    PartiallySaturatedCells,
}

/// The coupling state of one of the [`CouplingMethod`]s.
#[derive(Debug, Clone)]
pub enum Coupler {
    /// See [`CouplingMethod::MomentumExchange`].
    MomentumExchange(MomentumExchange),
    /// See [`CouplingMethod::PartiallySaturatedCells`].
    PartiallySaturatedCells(PartiallySaturatedCells),
}

impl Coupler {
    /// The coupling of `method` for a lattice placed by `grid`; `cover_impulse`, `surface` and
    /// `cover_mass` as [`MomentumExchange::cover_impulse`], [`MomentumExchange::surface`] and
    /// [`MomentumExchange::cover_mass`] (momentum exchange only).
    pub fn new(
        method: CouplingMethod,
        grid: Grid,
        cover_impulse: bool,
        surface: quicksand_lbm::BodySurface,
        cover_mass: quicksand_lbm::CoverMass,
    ) -> Self {
        match method {
            CouplingMethod::MomentumExchange => {
                let mut m = MomentumExchange::new(grid);
                m.cover_impulse = cover_impulse;
                m.surface = surface;
                m.cover_mass = cover_mass;
                Coupler::MomentumExchange(m)
            }
            CouplingMethod::PartiallySaturatedCells => {
                Coupler::PartiallySaturatedCells(PartiallySaturatedCells::new(grid))
            }
        }
    }

    /// The method.
    pub fn method(&self) -> CouplingMethod {
        match self {
            Coupler::MomentumExchange(_) => CouplingMethod::MomentumExchange,
            Coupler::PartiallySaturatedCells(_) => CouplingMethod::PartiallySaturatedCells,
        }
    }

    /// The lattice placement.
    pub fn grid(&self) -> &Grid {
        match self {
            Coupler::MomentumExchange(m) => m.grid(),
            Coupler::PartiallySaturatedCells(p) => p.grid(),
        }
    }

    /// Places the grains into the fluid at the start (momentum exchange: the displaced fluid
    /// leaves the box, see [`MomentumExchange::place`]).
    pub fn place(
        &mut self,
        lattice: &mut LatticeD3Q15,
        grains: &Particles,
    ) -> Result<(), CouplingError> {
        match self {
            Coupler::MomentumExchange(m) => m.place(lattice, grains),
            Coupler::PartiallySaturatedCells(p) => p.prepare(lattice, grains),
        }
    }

    /// Copies out the coupling state for a restart. Partially saturated cells carry nothing
    /// from one coupled step to the next (each `prepare` recomputes the fractions, owners and
    /// kinematics from the grains, and the lattice snapshot holds the populations): their state
    /// is the empty [`ExchangeSnapshot`].
    pub fn snapshot(&self) -> ExchangeSnapshot {
        match self {
            Coupler::MomentumExchange(m) => m.snapshot(),
            Coupler::PartiallySaturatedCells(_) => ExchangeSnapshot {
                cover: Vec::new(),
                motion: Vec::new(),
                impulse: Vec::new(),
                max_surface_speed_lu: 0.0,
                min_radius_cells: 0.0,
                cover_impulse: false,
            },
        }
    }

    /// Restores the coupling state of a snapshot.
    pub fn restore(&mut self, snap: &ExchangeSnapshot) -> Result<(), CouplingError> {
        match self {
            Coupler::MomentumExchange(m) => m.restore(snap),
            Coupler::PartiallySaturatedCells(_) => {
                if snap.cover.is_empty() && snap.motion.is_empty() && snap.impulse.is_empty() {
                    Ok(())
                } else {
                    Err(CouplingError::Fluid(
                        quicksand_lbm::LbmError::InvalidParameter {
                            name: "coupling snapshot",
                            value: snap.cover.len() as f64,
                            allowed: "the empty state of partially saturated cells, not a \
                                      momentum-exchange cover map",
                        },
                    ))
                }
            }
        }
    }

    /// Starts a coupling interval (lattice after an even number of steps).
    pub fn prepare(
        &mut self,
        lattice: &mut LatticeD3Q15,
        grains: &Particles,
    ) -> Result<(), CouplingError> {
        match self {
            Coupler::MomentumExchange(m) => m.prepare(lattice, grains),
            Coupler::PartiallySaturatedCells(p) => p.prepare(lattice, grains),
        }
    }

    /// Momentum (lattice units) the last `prepare` took from the fluid without giving it to a
    /// grain ([`MomentumExchange::withheld_momentum_lu`]; none for partially saturated cells).
    pub fn withheld_momentum_lu(&self) -> [f64; 3] {
        match self {
            Coupler::MomentumExchange(m) => m.withheld_momentum_lu(),
            Coupler::PartiallySaturatedCells(_) => [0.0; 3],
        }
    }

    /// Mean hydrodynamic force and torque per fluid step over the interval, by grain id (SI).
    pub fn loads(&self, lattice: &LatticeD3Q15) -> Vec<HydroLoad> {
        match self {
            Coupler::MomentumExchange(m) => m.loads(lattice),
            Coupler::PartiallySaturatedCells(p) => p.loads(lattice),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Deserialize)]
    struct Wrap {
        coupling: CouplingMethod,
    }

    #[test]
    fn method_is_tagged_and_refuses_unknown_kinds() {
        let j = |s: &str| serde_json::from_str::<Wrap>(s).map(|w| w.coupling);
        assert_eq!(
            j(r#"{"coupling":{"kind":"partially_saturated_cells"}}"#).unwrap(),
            CouplingMethod::PartiallySaturatedCells
        );
        assert_eq!(
            j(r#"{"coupling":{"kind":"momentum_exchange"}}"#).unwrap(),
            CouplingMethod::MomentumExchange
        );
        assert!(j(r#"{"coupling":{"kind":"immersed_boundary"}}"#).is_err());
        assert_eq!(CouplingMethod::default(), CouplingMethod::MomentumExchange);
    }
}
