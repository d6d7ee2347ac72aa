//! The undrained cyclic simple shear test with the resolved pore fluid: the shear cell of
//! [`super::cell`] saturated in a closed lattice box (issue 22).
//!
//! **The box.** The lattice spans the cell laterally (periodic, as the grains) and vertically
//! from the impervious no-slip base at z = 0 to a top face one cell above the highest point of
//! the glued platen grains. The top face is a moving wall that follows the rigid platen: its
//! normal velocity is the platen's vertical velocity (a piston of sub-cell stroke, Ladd's
//! moving-wall term passing the mass flux rho_0 v_z, as in
//! [`crate::poromechanics::SaturatedSpecimen`]) and its tangential velocity the platen's
//! shear velocity, so that the fluid between the platen grains and the lid moves with the
//! platen. This is the laminar-box analogue of a simple shear device with rigid platens: the
//! fluid is sheared by the grains it surrounds and by the platen it touches, with no slip
//! between the lid and the platen above it. Lees-Edwards boundaries would shear the lattice
//! and the grains homogeneously without platens, but the DEM's periodic box and the lattice
//! kernel have no sheared images; the glued-layer platens of the constant-volume test are
//! kept, so that the two drainage modes shear the same specimen between the same boundaries.
//!
//! **Vertical control: constant total vertical stress.** In a laboratory undrained simple
//! shear test the total vertical stress stays at its consolidation value while the pore
//! pressure rises. A rigid closed box of constant height cannot do this: with incompressible
//! grains its pore volume, hence the fluid's density and pressure, is fixed, and the fall of
//! the effective stress would show as a fall of the total stress with no pore pressure at all
//! (the constant-volume test again). So the platen is servo-controlled on the total vertical
//! stress sigma_v = sigma'_c + (1 - a_c) u, sigma'_c the free grains' contact stress on the
//! platen grains, u the mean excess pore pressure of the specimen's fluid (between the glued
//! layers' mean centres) and a_c the specimen's contact-area ratio
//! ([`crate::layers::layer_contact_area_ratio`]; Skempton's 1960 effective stress with a finite
//! contact area, the DEM carrying a_c u across contacts): its vertical velocity is
//! v_z = -H (sigma_v0 - sigma_v) / (M_u t_s), with the undrained constrained modulus
//! M_u = M + K_f / n (M of the vertical probe, n the porosity) and the servo time constant
//! t_s of the shear servo (several fluid acoustic transits). The platen moves by the strain
//! n du / K_f that compresses the fluid by the pore pressure du: about 1e-4 for u = 2 kPa at
//! K_f = 9 MPa, far below a lattice cell, as the piston model needs.
//!
//! **r_u.** r_u = (1 - a_c) u / sigma'_v0: the skeleton's share of the pore pressure, as the
//! column's layers record it ([`crate::layers::LayerRecorder`]). With the total stress held it
//! equals 1 - sigma'_c / sigma'_v0, the quantity the constant-volume test calls r_u, so the
//! two modes use one criterion. The full lattice pressure u / sigma'_v0 would exceed 1 by about
//! a_c (0.1) when the contacts are lost and would reach 0.95 early.
//!
//! **Skempton's B.** B = 1 / (1 + n M / K_f) for one-dimensional loading with incompressible
//! grains (Wang 2000, Eq. 3.26), K_f = rho_f c_s^2 the lattice fluid's bulk modulus, M the
//! constrained modulus of a vertical probe on the dry specimen ([`UndrainedNumbers`]). The
//! issue asks for B >= 0.95, n M / K_f <= 0.053: on the default sand at 2 kPa (n M about
//! 0.25 MPa) a sound speed of at least 70 m/s; the default is 80 m/s (B 0.963). The test also
//! measures B in the box by a platen step before shearing
//! ([`UndrainedNumbers::measured_skempton_b`]).

use glam::DVec3;
use quicksand_dem::System;
use quicksand_lbm::{Dims, FaceBoundary, LatticeConfig, LatticeD3Q15};
use quicksand_sim::{CoupledError, CoupledModel, CoupledSettings, SimError};
use serde::{Deserialize, Serialize};

use super::cell::ShearCell;
use crate::layers::{layer_contact_area_ratio, layer_pore_pressure_pa, Layers};
use crate::poromechanics::saturated::{closed_box_grid, TOP_FACE};
use crate::poromechanics::PoreFluidSpec;
use crate::SoilError;

/// Skempton's B the undrained test asks of its pore fluid (-): that of a saturated laboratory
/// sample, [`crate::column::SATURATED_B`].
pub const MIN_SKEMPTON_B: f64 = crate::column::SATURATED_B;

/// The pore fluid of the undrained test, in SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UndrainedFluid {
    /// Density rho_f (kg/m^3), > 0. Default 1,000.
    pub density_kg_m3: f64,
    /// Kinematic viscosity nu (m^2/s), > 0. Default 1.44e-3, the default column's scaled
    /// fluid.
    pub kinematic_viscosity_m2_s: f64,
    /// Lattice sound speed c_s (m/s), > 0: K_f = rho_f c_s^2. Default 80 (K_f = 6.4 MPa: B
    /// 1 / (1 + n M / K_f) = 0.963 on the default sand at 2 kPa, with n M about 0.25 MPa; 70 m/s
    /// gives 0.952 predicted and 0.946 measured in the box).
    pub sound_speed_m_s: f64,
    /// Lattice cells per median diameter (-), in [3, 20]. Default 5: the coupling needs a grain radius of at least two cells, 4.5 cells for the default sand's 0.9 mm grains.
    pub cells_per_d50: f64,
}

impl Default for UndrainedFluid {
    fn default() -> Self {
        Self {
            density_kg_m3: 1000.0,
            kinematic_viscosity_m2_s: 1.44e-3,
            sound_speed_m_s: 80.0,
            cells_per_d50: 5.0,
        }
    }
}

impl UndrainedFluid {
    /// The lattice fluid (TRT collision, as the scenarios).
    pub fn pore_fluid(&self) -> PoreFluidSpec {
        PoreFluidSpec {
            density_kg_m3: self.density_kg_m3,
            kinematic_viscosity_m2_s: self.kinematic_viscosity_m2_s,
            sound_speed_m_s: self.sound_speed_m_s,
            cells_per_d50: self.cells_per_d50,
            collision: Default::default(),
        }
    }

    /// K_f = rho_f c_s^2 (Pa).
    pub fn bulk_modulus_pa(&self) -> f64 {
        self.pore_fluid().bulk_modulus_pa()
    }

    pub(crate) fn validate(&self) -> Result<(), SoilError> {
        self.pore_fluid().validate()
    }
}

/// The numbers of the saturated cell, fixed when the shearing begins.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct UndrainedNumbers {
    /// Fluid bulk modulus K_f = rho_f c_s^2 (Pa).
    pub fluid_bulk_modulus_pa: f64,
    /// Constrained modulus M of the vertical probe on the dry specimen (Pa).
    pub constrained_modulus_pa: f64,
    /// Porosity n used in B (-): the specimen's, between the glued layers.
    pub porosity: f64,
    /// K_f / (n M) (-).
    pub stiffness_ratio: f64,
    /// Skempton's B = 1 / (1 + n M / K_f) (-).
    pub skempton_b: f64,
    /// Skempton's B measured in the saturated box by a platen step of the probe strain
    /// (-): d((1 - a_c) u) over the change of the total vertical stress.
    pub measured_skempton_b: f64,
    /// The pore pressure change of that step, d((1 - a_c) u) (Pa).
    pub measured_pore_pressure_change_pa: f64,
    /// The contact stress change of that step, d sigma'_c (Pa).
    pub measured_effective_stress_change_pa: f64,
    /// Lattice cells (nx, ny, nz).
    pub lattice_cells: [usize; 3],
    /// Lattice spacing (m).
    pub dx_m: f64,
    /// Lattice (acoustic) time step dx / (sqrt(3) c_s) (s).
    pub fluid_time_step_s: f64,
    /// Lattice steps per loading cycle (-).
    pub fluid_steps_per_cycle: f64,
    /// DEM sub-steps per coupled step (two lattice steps).
    pub grain_sub_steps: usize,
    /// Acoustic transit time of the specimen H / c_s (s).
    pub acoustic_transit_s: f64,
    /// Loading period over the acoustic transit time (-).
    pub period_over_transit: f64,
    /// Relaxation time tau of the lattice (-).
    pub tau: f64,
}

/// The saturated cell: the coupled model, which owns the grains while the test shears.
pub(crate) struct WetCell {
    pub(crate) model: CoupledModel,
    pub(crate) numbers: UndrainedNumbers,
    /// Undrained constrained modulus M + K_f / n of the vertical servo (Pa).
    pub(crate) undrained_modulus_pa: f64,
    /// Seconds per coupled step.
    pub(crate) interval_s: f64,
}

impl std::fmt::Debug for WetCell {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WetCell")
            .field("numbers", &self.numbers)
            .finish_non_exhaustive()
    }
}

/// What the lattice says of the specimen at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PoreState {
    /// Mean excess pore pressure of the specimen's fluid (Pa).
    pub pore_pressure_pa: f64,
    /// Contact-area ratio a_c of the specimen (-).
    pub contact_area_ratio: f64,
}

impl WetCell {
    /// Saturates a copy of `cell`'s grains (the cell keeps its own) with `fluid` in the closed
    /// box of the module documentation; `constrained_modulus_pa` is the dry specimen's M,
    /// `period_s` the loading period.
    pub(crate) fn saturate(
        cell: &ShearCell,
        d50_m: f64,
        fluid: &UndrainedFluid,
        constrained_modulus_pa: f64,
        period_s: f64,
    ) -> Result<Self, SoilError> {
        fluid.validate()?;
        let pore = fluid.pore_fluid();
        let sys: System = cell.sys.clone();
        let cfg = sys.config();
        let (nx, ny, units, tau) = closed_box_grid(cfg.length_x_m, cfg.length_y_m, d50_m, &pore)?;
        let dx = units.dx_m;
        let p = sys.particles();
        let top = (0..p.len())
            .filter(|&i| matches!(p.motion[i], quicksand_dem::Motion::Prescribed { .. }))
            .map(|i| p.position_m[i].z + p.radius_m[i])
            .fold(f64::NEG_INFINITY, f64::max);
        if !top.is_finite() {
            return Err(SoilError::InvalidRequest(
                "the undrained shear cell has no platen grains".into(),
            ));
        }
        let nz = (top / dx).ceil() as usize + 1;
        let mut faces = [FaceBoundary::Periodic; 6];
        faces[4] = FaceBoundary::NoSlip;
        faces[TOP_FACE] = FaceBoundary::MovingWall {
            velocity_lu: [0.0; 3],
        };
        let model_err = |source: CoupledError| SoilError::Model { step: 0, source };
        let lattice = LatticeD3Q15::new(&LatticeConfig {
            dims: Dims { nx, ny, nz },
            faces,
            collision: pore.collision,
            tau,
        })
        .map_err(|e| model_err(CoupledError::Fluid(SimError::Fluid(e))))?;
        let settings = CoupledSettings {
            buoyancy: false,
            ..CoupledSettings::default()
        };
        let model =
            CoupledModel::new(lattice, units, DVec3::ZERO, sys, settings).map_err(model_err)?;
        let k_f = pore.bulk_modulus_pa();
        let n = cell.porosity;
        let ratio = k_f / (n * constrained_modulus_pa);
        let h = cell.height_m();
        let transit = h / fluid.sound_speed_m_s;
        let interval_s = quicksand_sim::FLUID_STEPS_PER_COUPLING as f64 * units.dt_s;
        let sub_steps = (interval_s / model.grains().config().time_step_s).round() as usize;
        Ok(Self {
            numbers: UndrainedNumbers {
                fluid_bulk_modulus_pa: k_f,
                constrained_modulus_pa,
                porosity: n,
                stiffness_ratio: ratio,
                skempton_b: 1.0 / (1.0 + 1.0 / ratio),
                measured_skempton_b: f64::NAN,
                measured_pore_pressure_change_pa: f64::NAN,
                measured_effective_stress_change_pa: f64::NAN,
                lattice_cells: [nx, ny, nz],
                dx_m: dx,
                fluid_time_step_s: units.dt_s,
                fluid_steps_per_cycle: period_s / units.dt_s,
                grain_sub_steps: sub_steps,
                acoustic_transit_s: transit,
                period_over_transit: period_s / transit,
                tau,
            },
            undrained_modulus_pa: constrained_modulus_pa + k_f / n,
            interval_s,
            model,
        })
    }

    /// The grains.
    pub(crate) fn sys_mut(&mut self) -> &mut System {
        self.model.grains_mut()
    }

    /// The pore pressure and the contact-area ratio of the slab `base_z_m`..`top_z_m`.
    pub(crate) fn pore_state(&self, base_z_m: f64, top_z_m: f64) -> Result<PoreState, SoilError> {
        let layers = Layers::new(base_z_m, top_z_m, top_z_m - base_z_m)?;
        let grid = self.model.coupling().grid();
        let (u, _) = layer_pore_pressure_pa(self.model.lattice(), grid, &layers)[0];
        let a_c =
            layer_contact_area_ratio(self.model.lattice(), grid, self.model.grains(), &layers)
                .first()
                .copied()
                .unwrap_or(0.0);
        Ok(PoreState {
            pore_pressure_pa: u,
            contact_area_ratio: a_c,
        })
    }

    /// Skempton's B measured in the box: the platen (its grains and the lid) pushed down by
    /// `strain` of the height `h_m` over `ramp_steps` coupled steps and held for `hold_steps`,
    /// then brought back and held again; B = d((1 - a_c) u) / (d sigma'_c + d((1 - a_c) u))
    /// from the means over the second half of the first hold against the state before. The
    /// slab `base_z_m`..`top_z_m` is the specimen; `area_m2` the plan area.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn measure_b(
        &mut self,
        h_m: f64,
        area_m2: f64,
        base_z_m: f64,
        top_z_m: f64,
        strain: f64,
        ramp_steps: u64,
        hold_steps: u64,
    ) -> Result<(f64, f64, f64), SoilError> {
        let state = |w: &mut Self| -> Result<(f64, f64), SoilError> {
            let s = w.pore_state(base_z_m, top_z_m)?;
            let f = super::cell::boundary_forces(w.sys_mut()).platen_n;
            Ok((
                f.z / area_m2,
                (1.0 - s.contact_area_ratio) * s.pore_pressure_pa,
            ))
        };
        let (s0, u0) = state(self)?;
        let v = strain * h_m / (ramp_steps.max(1) as f64 * self.interval_s);
        let mut means = (0.0, 0.0, 0usize);
        for (sign, record) in [(-1.0, true), (1.0, false)] {
            let velocity = DVec3::new(0.0, 0.0, sign * v);
            super::cell::set_platen_velocity(self.sys_mut(), velocity);
            self.run(ramp_steps.max(1), velocity)?;
            super::cell::set_platen_velocity(self.sys_mut(), DVec3::ZERO);
            let chunk = (hold_steps / 20).max(1);
            let mut done = 0;
            while done < hold_steps {
                self.run(chunk, DVec3::ZERO)?;
                done += chunk;
                if record && 2 * done > hold_steps {
                    let (s, u) = state(self)?;
                    means.0 += s;
                    means.1 += u;
                    means.2 += 1;
                }
            }
        }
        let k = means.2.max(1) as f64;
        let (ds, du) = (means.0 / k - s0, means.1 / k - u0);
        Ok((du / (du + ds), du, ds))
    }

    /// Runs `steps` coupled steps with the lid at `velocity_m_s`.
    pub(crate) fn run(&mut self, steps: u64, velocity_m_s: DVec3) -> Result<(), SoilError> {
        let step = self.model.lattice().steps();
        let err = |source| SoilError::Model { step, source };
        self.model
            .set_moving_wall_velocity_m_s(TOP_FACE, velocity_m_s)
            .map_err(err)?;
        for _ in 0..steps {
            let step = self.model.lattice().steps();
            self.model
                .step()
                .map_err(|source| SoilError::Model { step, source })?;
        }
        Ok(())
    }
}
