//! Measurements per horizontal layer and their time histories.
//!
//! A deposit is cut into horizontal layers of equal thickness (a few grain diameters: thin
//! enough to resolve the r_u profile, thick enough that each layer holds some tens of grains,
//! which keeps the contact-stress average meaningful). Two kinds of layer membership are used:
//!
//! - **Eulerian** (fixed slabs): excess pore pressure (the mean over the slab's lattice planes
//!   of each plane's mean lattice pressure over its fluid cells), the contact-area ratio a_c
//!   (the part of the pore pressure that does not act on touching grains), contact stress
//!   tensor (Love-Weber, `dem::measure`, the
//!   branch vectors clipped to the slab), porosity (exact sphere-slab volumes), coordination
//!   number of the grains with centre in the slab, and the buoyant overburden at the slab's
//!   mid-height (the buoyant weight of the grain volume above it over the plan area);
//! - **Lagrangian** (the grains in each slab at the first record, followed by id): horizontal
//!   velocity and displacement (x unwrapped across the periodic box), from which shear strain
//!   and accelerations follow, and the surface settlement (the grains of the top layer).
//!
//! Shaking is along x. The vertical effective stress is the contact stress sigma'_zz (the
//! lattice carries only the excess pore pressure, gravity being kept out of the fluid).
//! r_u = u_excess / sigma'_v0 with both at the same layer, u_excess the excess of the part of
//! the pore pressure the grains feel, (1 - a_c) u, a_c the layer's contact-area ratio (the
//! lattice has no fluid between touching grains; `layer_contact_area_ratio`), and sigma'_v0
//! the buoyant geostatic stress at the first record, integral of (1 - n) (rho_s - rho_f) g over the height above
//! the layer's mid-height, as centrifuge and field practice normalise it; the first record's
//! Love-Weber sigma'_zz is kept beside it, with the ratio 1 - sigma'_v / sigma'_v0 of the
//! contact stresses, so that the two measures of the same loss of effective stress can be
//! compared (docs/soil.md, section 4).

mod base;
mod dissipation;
mod geometry;
mod history;
mod measure;
mod planes;
mod recorder;
mod spectral;
mod summary;

pub use base::{BaseState, Frame};
pub use dissipation::{Dissipation, DissipationHistory};
pub use geometry::Layers;
pub use history::HISTORY_COLUMNS;
pub(crate) use measure::{bodies, fluid_density_kg_m3};
pub use measure::{
    buoyant_overburden_pa, layer_buoyant_overburden_pa, layer_contact_area_ratio,
    layer_pore_pressure_pa, layer_velocity_m_s, measure_layers, measure_model,
    measure_with_lattice, LayerState,
};
pub use planes::{plane_sums, whole_lattice_sums, LatticeLayers, PlaneSums};
pub use recorder::{LayerRecorder, LayerSample, Sample};
pub use spectral::{
    fourier_amplitude, konno_ohmachi_weight, spectral_ratio, SpectralOptions, SpectralRatio,
    SpectralSmoothing,
};
pub use summary::{DissipationStop, LayerSummary, ShakingSummary};

/// Grain diameter of [`test_deposit`] (m).
#[cfg(test)]
const D_M: f64 = 1.0e-3;

/// The unit tests' deposit: 500 grains of 0.9-1.1 mm settled with friction 0.3 in a box of
/// 6 x 6 diameters.
#[cfg(test)]
fn test_deposit() -> crate::deposit::Prepared {
    use crate::deposit::{normal_stiffness_for_overlap, prepare, DepositSpec};
    use crate::gradation::Gradation;
    let k = normal_stiffness_for_overlap(D_M, 150.0, 1e-3).unwrap();
    let mut s = DepositSpec::new(
        6.0 * D_M,
        6.0 * D_M,
        Gradation::Uniform {
            min_diameter_m: 0.9 * D_M,
            max_diameter_m: 1.1 * D_M,
        },
        500,
        k,
    );
    s.deposition_friction = 0.3;
    prepare(&s).unwrap()
}
