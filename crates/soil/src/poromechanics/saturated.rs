//! A consolidated specimen saturated with the resolved pore fluid: the grains of a
//! [`Consolidated`] cell (laterally periodic, gravity off, under its smooth DEM platen) inside a
//! lattice whose base is the impervious no-slip wall at the cell's base (z = 0) and whose top
//! is either a closed piston face just above the platen ([`PoreFluidTop::Closed`]) or a
//! drained pressure face above a free-water layer ([`PoreFluidTop::Drained`]).
//!
//! The platen is a DEM wall, which the lattice does not see: it loads the skeleton only, like a
//! porous stone. In the closed box the lattice's top face follows the platen's vertical
//! velocity as a piston of sub-cell stroke (Ladd's moving-wall term passes the mass flux
//! rho_0 v that the platen displaces, `quicksand_lbm::Lattice::set_moving_wall_velocity_lu`),
//! so the pore fluid is squeezed by exactly the volume the platen sweeps.

use glam::DVec3;
use quicksand_dem::WallMotion;
use quicksand_lbm::{Collision, Dims, FaceBoundary, LatticeConfig, LatticeD3Q15};
use quicksand_sim::{CoupledError, CoupledModel, CoupledSettings, SimError};
use quicksand_units::LatticeUnits;

use crate::element_test::Consolidated;
use crate::error::{check_ranges, RangeCheck};
use crate::layers::{layer_pore_pressure_pa, Layers};
use crate::SoilError;

/// Lattice face index of the top (z+) face.
pub const TOP_FACE: usize = 5;

/// The top boundary of the saturated specimen's pore fluid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PoreFluidTop {
    /// A closed box: the top face lies one cell above the first lattice plane above the platen
    /// and moves with it as a piston. The fluid between the platen and the face (one to two
    /// cells) is part of the box; it keeps the top grains wetted all round, so that the pore
    /// pressure pushes them neither up nor down (a grain whose top cells touched the face would
    /// be pushed off the platen by the pressure on its unwetted side).
    Closed,
    /// A drained top: a pressure face at zero excess pressure `water_cells` cells above the
    /// lattice plane next above the platen (>= 1), the free water between them.
    Drained {
        /// Cells of free water above the platen (>= 1).
        water_cells: usize,
    },
}

/// The bottom boundary of the saturated specimen's pore fluid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PoreFluidBase {
    /// The impervious no-slip base at z = 0 (a laboratory cell's closed bottom).
    Impervious,
    /// A pressure face at z = 0 at `excess_pressure_pa` above the (drained) top, for a
    /// permeameter: the fluid starts from the linear pressure profile between the two faces.
    Inflow {
        /// Excess pressure of the base face over the top face (Pa).
        excess_pressure_pa: f64,
    },
}

/// The pore fluid and its lattice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoreFluidSpec {
    /// Density rho_f (kg/m^3), > 0.
    pub density_kg_m3: f64,
    /// Kinematic viscosity nu (m^2/s), > 0.
    pub kinematic_viscosity_m2_s: f64,
    /// Lattice sound speed c_s (m/s), > 0: the fluid's bulk modulus is K_f = rho_f c_s^2.
    pub sound_speed_m_s: f64,
    /// Lattice cells per median grain diameter (-), in [3, 20]; the spacing is rounded so that
    /// the cell's square side holds a whole number of cells.
    pub cells_per_d50: f64,
    /// Collision operator (TRT with the magic parameter 3/16 by default, as the scenarios).
    pub collision: Collision,
}

impl PoreFluidSpec {
    /// The default column's pore fluid as it was until 2026-12-22: 1,000 kg/m^3, 1.44e-3 m^2/s,
    /// sound speed 30 m/s (Skempton's B about 0.8), 6 cells per diameter. The shipped column
    /// now runs at 80 m/s (docs/soil.md, section 10); the poromechanics cases keep this fluid,
    /// whose lower B makes the B test sensitive to M / K_f and keeps them short.
    pub fn default_column() -> Self {
        Self {
            density_kg_m3: 1000.0,
            kinematic_viscosity_m2_s: 1.44e-3,
            sound_speed_m_s: 30.0,
            cells_per_d50: 6.0,
            collision: Collision::default(),
        }
    }

    /// Bulk modulus of the lattice fluid K_f = rho_f c_s^2 (Pa).
    pub fn bulk_modulus_pa(&self) -> f64 {
        self.density_kg_m3 * self.sound_speed_m_s * self.sound_speed_m_s
    }

    /// Dynamic viscosity mu = rho_f nu (Pa s).
    pub fn dynamic_viscosity_pa_s(&self) -> f64 {
        self.density_kg_m3 * self.kinematic_viscosity_m2_s
    }

    pub(crate) fn validate(&self) -> Result<(), SoilError> {
        let positive = |v: f64| v > 0.0 && v.is_finite();
        let checks: [RangeCheck; 4] = [
            (
                "density_kg_m3",
                self.density_kg_m3,
                positive(self.density_kg_m3),
                "must be finite and > 0",
            ),
            (
                "kinematic_viscosity_m2_s",
                self.kinematic_viscosity_m2_s,
                positive(self.kinematic_viscosity_m2_s),
                "must be finite and > 0",
            ),
            (
                "sound_speed_m_s",
                self.sound_speed_m_s,
                positive(self.sound_speed_m_s),
                "must be finite and > 0",
            ),
            (
                "cells_per_d50",
                self.cells_per_d50,
                (3.0..=20.0).contains(&self.cells_per_d50),
                "must lie in [3, 20]",
            ),
        ];
        check_ranges(&checks)
    }
}

/// The lattice of a laterally periodic cell of sides `lx_m` x `ly_m` (m) holding grains of median
/// diameter `d50_m` (m) in `fluid`: cells along x and y, the unit conversion (spacing
/// d50 / `cells_per_d50` rounded to a whole number of cells along x, the acoustic time step
/// dx / (sqrt(3) c_s)) and the BGK/TRT relaxation time tau = 1/2 + 3 nu dt / dx^2.
pub(crate) fn closed_box_grid(
    lx_m: f64,
    ly_m: f64,
    d50_m: f64,
    fluid: &PoreFluidSpec,
) -> Result<(usize, usize, LatticeUnits, f64), SoilError> {
    fluid.validate()?;
    let nx = (lx_m / d50_m * fluid.cells_per_d50).round().max(1.0) as usize;
    let dx = lx_m / nx as f64;
    let ny = (ly_m / dx).round() as usize;
    if ((ny as f64) * dx - ly_m).abs() > 1e-9 * ly_m || ny == 0 {
        return Err(SoilError::InvalidRequest(format!(
            "the cell's sides {lx_m} m and {ly_m} m do not hold whole numbers of cells of \
             {dx} m (a square cell does)"
        )));
    }
    let units = LatticeUnits {
        dx_m: dx,
        dt_s: dx / (3f64.sqrt() * fluid.sound_speed_m_s),
        density_kg_m3: fluid.density_kg_m3,
    };
    let tau = 0.5 + 3.0 * fluid.kinematic_viscosity_m2_s * units.dt_s / (dx * dx);
    Ok((nx, ny, units, tau))
}

/// A saturated specimen: the coupled model and its platen.
pub struct SaturatedSpecimen {
    model: CoupledModel,
    wall: usize,
    displacement_m: f64,
    base_level_m: f64,
    area_m2: f64,
    top: PoreFluidTop,
    fluid: PoreFluidSpec,
}

impl SaturatedSpecimen {
    /// Saturates `cell` with `fluid`; the grains keep their state, with Cundall's local damping
    /// set to `local_damping` (in [0, 1): 0 leaves the damping to the pore fluid; a
    /// quasi-static test may keep the consolidation's, which changes no state at rest).
    pub fn new(
        cell: Consolidated,
        fluid: &PoreFluidSpec,
        top: PoreFluidTop,
        local_damping: f64,
    ) -> Result<Self, SoilError> {
        Self::with_base(cell, fluid, top, PoreFluidBase::Impervious, local_damping)
    }

    /// [`SaturatedSpecimen::new`] with the base boundary `base` (an inflow base needs a
    /// drained top).
    pub fn with_base(
        cell: Consolidated,
        fluid: &PoreFluidSpec,
        top: PoreFluidTop,
        base: PoreFluidBase,
        local_damping: f64,
    ) -> Result<Self, SoilError> {
        fluid.validate()?;
        if let PoreFluidBase::Inflow { excess_pressure_pa } = base {
            if !excess_pressure_pa.is_finite() || matches!(top, PoreFluidTop::Closed) {
                return Err(SoilError::InvalidRequest(format!(
                    "an inflow base (excess pressure {excess_pressure_pa} Pa) needs a finite \
                     pressure and a drained top"
                )));
            }
        }
        let Consolidated {
            mut sys,
            wall,
            platen_z_m,
            displacement_m,
            base_level_m,
            d50_m: d50,
            area_m2,
            ..
        } = cell;
        sys.set_local_damping(local_damping)?;
        let cfg = sys.config();
        let (nx, ny, units, tau) = closed_box_grid(cfg.length_x_m, cfg.length_y_m, d50, fluid)?;
        let dx = units.dx_m;
        let below = (platen_z_m / dx).ceil() as usize;
        let nz = match top {
            PoreFluidTop::Closed => below + 1,
            PoreFluidTop::Drained { water_cells } => {
                if water_cells == 0 {
                    return Err(SoilError::InvalidParameter {
                        name: "water_cells",
                        value: 0.0,
                        reason: "must be >= 1",
                    });
                }
                below + water_cells
            }
        };
        let mut faces = [FaceBoundary::Periodic; 6];
        faces[4] = match base {
            PoreFluidBase::Impervious => FaceBoundary::NoSlip,
            PoreFluidBase::Inflow { excess_pressure_pa } => FaceBoundary::Pressure {
                density_lu: units.density_lu_for_pressure(excess_pressure_pa),
            },
        };
        faces[TOP_FACE] = match top {
            PoreFluidTop::Closed => FaceBoundary::MovingWall {
                velocity_lu: [0.0; 3],
            },
            PoreFluidTop::Drained { .. } => FaceBoundary::Pressure { density_lu: 1.0 },
        };
        let model_err = |source: CoupledError| SoilError::Model { step: 0, source };
        let dims = Dims { nx, ny, nz };
        let mut lattice = LatticeD3Q15::new(&LatticeConfig {
            dims,
            faces,
            collision: fluid.collision,
            tau,
        })
        .map_err(|e| model_err(CoupledError::Fluid(SimError::Fluid(e))))?;
        if let PoreFluidBase::Inflow { excess_pressure_pa } = base {
            let rho = |z: f64| units.density_lu_for_pressure(excess_pressure_pa * (1.0 - z));
            lattice.fill_equilibrium(|c| {
                let (_, _, k) = dims.coords(c);
                (rho((k as f64 + 0.5) / nz as f64), [0.0; 3])
            });
        }
        let settings = CoupledSettings {
            buoyancy: false,
            ..CoupledSettings::default()
        };
        let model =
            CoupledModel::new(lattice, units, DVec3::ZERO, sys, settings).map_err(model_err)?;
        Ok(Self {
            model,
            wall,
            displacement_m,
            base_level_m,
            area_m2,
            top,
            fluid: *fluid,
        })
    }

    /// Advances one coupled step with the platen moving at `velocity_m_s` (vertical, upward
    /// positive) over it; in a closed box the lattice's top face moves with it.
    pub fn step(&mut self, velocity_m_s: f64) -> Result<(), SoilError> {
        let interval = quicksand_sim::FLUID_STEPS_PER_COUPLING as f64 * self.units().dt_s;
        let t = self.model.grains().time_s();
        let u = self.displacement_m;
        let next = u + velocity_m_s * interval;
        self.model.grains_mut().set_wall_motion(
            self.wall,
            WallMotion::Table {
                times_s: vec![t, t + interval],
                displacements_m: vec![DVec3::new(0.0, 0.0, u), DVec3::new(0.0, 0.0, next)],
            },
        )?;
        if matches!(self.top, PoreFluidTop::Closed) {
            self.model
                .set_moving_wall_velocity_m_s(TOP_FACE, DVec3::new(0.0, 0.0, velocity_m_s))
                .map_err(|source| SoilError::Model {
                    step: self.model.lattice().steps(),
                    source,
                })?;
        }
        let step = self.model.lattice().steps();
        self.model
            .step()
            .map_err(|source| SoilError::Model { step, source })?;
        self.displacement_m = next;
        Ok(())
    }

    /// Vertical stress the grains exert on the platen (Pa, compression positive): the
    /// skeleton's share of the load.
    pub fn platen_stress_pa(&self) -> f64 {
        self.model.grains().wall_forces_n()[self.wall].z / self.area_m2
    }

    /// Height of the platen's face (m).
    pub fn platen_z_m(&self) -> f64 {
        self.platen_origin_m() + self.displacement_m
    }

    fn platen_origin_m(&self) -> f64 {
        self.model.grains().walls()[self.wall].point_m.z
    }

    /// Mean excess pore pressure of the fluid cells between the lattice base and the platen
    /// (Pa) and their number.
    pub fn pore_pressure_pa(&self) -> Result<(f64, usize), SoilError> {
        let layers = Layers::new(0.0, self.platen_z_m(), self.platen_z_m())?;
        Ok(layer_pore_pressure_pa(self.model.lattice(), self.model.coupling().grid(), &layers)[0])
    }

    /// Mean excess pore pressure (Pa) of `count` equal layers between the lattice base and the
    /// platen, bottom first.
    pub fn pore_pressure_profile_pa(&self, count: usize) -> Result<Vec<f64>, SoilError> {
        let h = self.platen_z_m();
        let layers = Layers::new(0.0, h, h / count.max(1) as f64)?;
        Ok(
            layer_pore_pressure_pa(self.model.lattice(), self.model.coupling().grid(), &layers)
                .into_iter()
                .map(|(p, _)| p)
                .collect(),
        )
    }

    /// Fraction of the lattice below the top face that is fluid (-): the porosity the lattice
    /// stores pore fluid in, the under-platen gap included.
    pub fn fluid_fraction(&self) -> f64 {
        let l = self.model.lattice();
        l.fluid_cells() as f64 / l.dims().cells() as f64
    }

    /// Total fluid volume of the lattice (m^3).
    pub fn fluid_volume_m3(&self) -> f64 {
        self.model.lattice().fluid_cells() as f64 * self.units().dx_m.powi(3)
    }

    /// Plan area (m^2).
    pub fn area_m2(&self) -> f64 {
        self.area_m2
    }

    /// Top of the base (m): 0 for a wall, the top of the fixed base grains for a rough base.
    pub fn base_level_m(&self) -> f64 {
        self.base_level_m
    }

    /// The pore fluid.
    pub fn fluid(&self) -> &PoreFluidSpec {
        &self.fluid
    }

    /// The unit conversion of the lattice.
    pub fn units(&self) -> LatticeUnits {
        self.model.coupling().grid().units
    }

    /// The coupled model.
    pub fn model(&self) -> &CoupledModel {
        &self.model
    }

    /// Simulated time of the lattice (s).
    pub fn time_s(&self) -> f64 {
        self.model.time_s()
    }
}
