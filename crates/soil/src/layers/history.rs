//! The history file of a recorder: every record as CSV in long form.

use super::LayerRecorder;
use crate::SoilError;

impl LayerRecorder {
    /// Writes every record as CSV in long form, one row per (record, layer), with the columns
    /// of [`HISTORY_COLUMNS`] (SI units in the names; an empty r_u or stress-reduction cell
    /// where its sigma'_v0 <= 0). The two sigma'_v0 columns repeat each layer's first-record
    /// values in every record.
    pub fn write_history_csv(&self, mut w: impl std::io::Write) -> Result<(), SoilError> {
        let io = |source| SoilError::Write {
            what: "history",
            source,
        };
        writeln!(w, "{}", HISTORY_COLUMNS.join(",")).map_err(io)?;
        let acc: Vec<Vec<f64>> = (0..self.layers.count)
            .map(|k| self.layer_acceleration_m_s2(k))
            .collect();
        let cell = |r: Option<f64>| r.map(|r| r.to_string()).unwrap_or_default();
        for (i, s) in self.samples.iter().enumerate() {
            for (k, l) in s.layers.iter().enumerate() {
                let ru = cell(l.pore_pressure_ratio);
                let lw = cell(l.stress_reduction_ratio);
                let r = &self.samples[0].layers[k].state;
                let a = acc[k].get(i).copied().unwrap_or(0.0);
                writeln!(
                    w,
                    "{},{k},{},{},{},{},{},{},{ru},{},{},{},{lw},{},{},{},{},{},{},{},{},{a},{}",
                    s.time_s,
                    l.state.z_mid_m,
                    s.base.acceleration_m_s2,
                    l.state.pore_pressure_pa,
                    l.excess_pore_pressure_pa,
                    l.state.contact_area_ratio,
                    l.skeleton_excess_pore_pressure_pa,
                    r.buoyant_overburden_pa,
                    l.state.vertical_effective_stress_pa,
                    r.vertical_effective_stress_pa,
                    l.state.horizontal_effective_stress_pa,
                    l.state.shear_stress_xz_pa,
                    l.shear_strain,
                    l.volumetric_strain,
                    l.state.porosity,
                    l.state.coordination,
                    l.velocity_x_lab_m_s,
                    l.displacement_x_rel_m,
                    s.surface_settlement_m
                )
                .map_err(io)?;
            }
        }
        Ok(())
    }
}

/// Columns of [`LayerRecorder::write_history_csv`].
pub const HISTORY_COLUMNS: [&str; 23] = [
    "time_s",
    "layer",
    "z_mid_m",
    "base_acceleration_m_s2",
    "pore_pressure_pa",
    "excess_pore_pressure_pa",
    "contact_area_ratio",
    "skeleton_excess_pore_pressure_pa",
    "pore_pressure_ratio",
    "sigma_v0_geostatic_pa",
    "vertical_effective_stress_pa",
    "sigma_v0_love_weber_pa",
    "stress_reduction_ratio_love_weber",
    "horizontal_effective_stress_pa",
    "shear_stress_xz_pa",
    "shear_strain",
    "volumetric_strain",
    "porosity",
    "coordination",
    "velocity_x_lab_m_s",
    "displacement_x_rel_m",
    "acceleration_x_lab_m_s2",
    "surface_settlement_m",
];
