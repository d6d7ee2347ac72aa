//! An element-test scenario run (`[element_test]`; docs/soil.md, "Cyclic simple shear"): the
//! deposit prepared from `[deposit]`, the specimen consolidated and sheared by
//! `quicksand_soil::element_test`, and its files:
//!
//! - `scenario.toml` (the scenario as read, defaults filled in), `deposit.csv` (the prepared
//!   grains);
//! - `element_test.csv`: one row per record, the columns of
//!   `quicksand_soil::element_test::ShearSample` in SI units (time_s, cycles,
//!   target_shear_stress_pa, shear_stress_pa, shear_strain, double_amplitude_strain,
//!   vertical_stress_pa, pore_pressure_ratio, pore_pressure_pa,
//!   total_vertical_stress_change_pa, mean_stress_pa, deviatoric_stress_pa);
//! - `summary.json`: `quicksand_soil::element_test::CyclicSimpleShearSummary` (the keys `csr`,
//!   `sigma_v0_pa`, `porosity`, `n_cycles_liquefaction_ru`, `n_cycles_liquefaction_strain`
//!   with null for a criterion not reached, and the test's other numbers; `undrained`, null
//!   at constant volume, holds Skempton's B, K_f / (n M) and the lattice of the resolved fluid);
//! - `stress_path.png`, `shear_stress_strain.png`, `pore_pressure_ratio.png`.
//!
//! The test writes no checkpoints: `--resume` is refused, and a stop signal ends the shearing
//! after the current record with the files of the records so far (`stop_reason` null).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::Instant;

use quicksand_output::atomic::write_atomic;
use quicksand_output::plots::write_cyclic_simple_shear_plots;
use quicksand_scenario::sections::element_test::ElementTestScenario;
use quicksand_soil::deposit::prepare;
use quicksand_soil::deposit_csv::write_deposit_csv;
use quicksand_soil::element_test::{
    element_system, CyclicSimpleShearSummary, CyclicSimpleShearTest, ShearSample,
};

use crate::{Progress, RunControl, RunError};

pub use quicksand_scenario::assemble::element_test::TIME_STEP_FRACTION;

/// What an element-test run did.
#[derive(Debug, Clone)]
pub struct ElementTestReport {
    /// The summary written to `summary.json`.
    pub summary: CyclicSimpleShearSummary,
    /// Records written to `element_test.csv`.
    pub records: usize,
    /// The files written, relative to the output folder.
    pub files: Vec<PathBuf>,
    /// Wall time of the whole run (s).
    pub wall_s: f64,
}

/// Runs the element test of `scenario` (read from `origin`) into the folder `out`; `progress`
/// is told (records done, records at most) after every record.
pub fn run_element_test(
    scenario: &ElementTestScenario,
    origin: &str,
    out: &Path,
    progress: Progress<'_>,
    control: RunControl<'_>,
) -> Result<ElementTestReport, RunError> {
    if control.resume {
        return Err(RunError::NotResumable {
            origin: origin.to_string(),
            what: "an element test",
        });
    }
    let started = Instant::now();
    let deposit_spec = scenario.deposit_spec(origin)?;
    let spec = scenario.cyclic_simple_shear_spec(origin)?;
    let (material, law) = scenario.material_and_law();
    let mut files = Vec::new();
    let resolved = toml::to_string(scenario).map_err(|source| RunError::Resolve {
        origin: origin.to_string(),
        source,
    })?;
    write_atomic(&out.join("scenario.toml"), resolved.as_bytes())?;
    files.push(PathBuf::from("scenario.toml"));
    tracing::info!(
        "element test: preparing {} grains",
        deposit_spec.grain_count
    );
    let prepared = prepare(&deposit_spec).map_err(RunError::soil(origin, "deposit: "))?;
    let mut csv = Vec::new();
    write_deposit_csv(&mut csv, &prepared.deposit.grains)
        .map_err(RunError::soil(origin, "deposit.csv: "))?;
    write_atomic(&out.join("deposit.csv"), &csv)?;
    files.push(PathBuf::from("deposit.csv"));
    let stats = prepared.stats;
    let sys = element_system(&prepared.deposit, material, law, TIME_STEP_FRACTION)
        .map_err(RunError::soil(origin, "element test: "))?;
    tracing::info!(
        "element test: consolidating to {} Pa (deposit porosity {:.3})",
        spec.cell.sigma_v0_pa,
        stats.porosity
    );
    let mut test = CyclicSimpleShearTest::begin(sys, stats.base_level_m, stats.d50_m, &spec)
        .map_err(RunError::soil(origin, "element test: "))?;
    tracing::info!(
        "element test: sigma'_v0 {:.1} Pa, porosity {:.3}, {} free grains, H {:.3e} m, probe \
         shear modulus {:.3e} Pa, shear-wave transit time {:.3e} s",
        test.sigma_v0_pa(),
        test.cell().porosity,
        test.cell().free_grains,
        test.cell().height_m(),
        test.probe_modulus_pa(),
        test.wave_time_s()
    );
    if let Some(u) = test.undrained_numbers() {
        tracing::info!(
            "element test: undrained with the resolved fluid: K_f {:.3e} Pa, constrained \
             modulus {:.3e} Pa, K_f / (n M) {:.1}, Skempton's B {:.3}; lattice {:?} of {:.3e} m, \
             {:.0} lattice steps per cycle, period / acoustic transit {:.0}",
            u.fluid_bulk_modulus_pa,
            u.constrained_modulus_pa,
            u.stiffness_ratio,
            u.skempton_b,
            u.lattice_cells,
            u.dx_m,
            u.fluid_steps_per_cycle,
            u.period_over_transit
        );
        if u.skempton_b < quicksand_soil::element_test::MIN_SKEMPTON_B {
            tracing::warn!(
                "element test: Skempton's B {:.3} is below 0.95; raise \
                 element_test.fluid_sound_speed_m_s",
                u.skempton_b
            );
        }
    }
    let total = (spec.max_cycles * spec.samples_per_cycle as f64).ceil() as u64;
    let mut done = 0u64;
    let mut stopped = false;
    while test.stopped().is_none() {
        test.advance()
            .map_err(RunError::soil(origin, "element test: "))?;
        done += 1;
        progress(done.min(total), total);
        if control.stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            stopped = true;
            break;
        }
    }
    let summary = test.summary();
    files.extend(write_outputs(test.samples(), &summary, out)?);
    let report = ElementTestReport {
        records: test.samples().len(),
        summary,
        files,
        wall_s: started.elapsed().as_secs_f64(),
    };
    if stopped {
        return Err(RunError::Stopped {
            origin: origin.to_string(),
            when: format!("after {:.2} cycles", report.summary.cycles_run),
            folder: out.to_path_buf(),
        });
    }
    Ok(report)
}

/// Writes `element_test.csv`, `summary.json` and the plots; returns their names.
fn write_outputs(
    samples: &[ShearSample],
    summary: &CyclicSimpleShearSummary,
    out: &Path,
) -> Result<Vec<PathBuf>, RunError> {
    let mut csv = String::from(
        "time_s,cycles,target_shear_stress_pa,shear_stress_pa,shear_strain,\
         double_amplitude_strain,vertical_stress_pa,pore_pressure_ratio,pore_pressure_pa,\
         total_vertical_stress_change_pa,mean_stress_pa,deviatoric_stress_pa\n",
    );
    for s in samples {
        let _ = writeln!(
            csv,
            "{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
            s.time_s,
            s.cycles,
            s.target_shear_stress_pa,
            s.shear_stress_pa,
            s.shear_strain,
            s.double_amplitude_strain,
            s.vertical_stress_pa,
            s.pore_pressure_ratio,
            s.pore_pressure_pa,
            s.total_vertical_stress_change_pa,
            s.mean_stress_pa,
            s.deviatoric_stress_pa
        );
    }
    write_atomic(&out.join("element_test.csv"), csv.as_bytes())?;
    let path = out.join("summary.json");
    let json = serde_json::to_string_pretty(summary).map_err(|e| RunError::File {
        action: "cannot serialise",
        path: path.clone(),
        source: std::io::Error::other(e),
    })?;
    write_atomic(&path, json.as_bytes())?;
    let mut files = vec![
        PathBuf::from("element_test.csv"),
        PathBuf::from("summary.json"),
    ];
    for p in write_cyclic_simple_shear_plots(samples, summary.pore_pressure_ratio_limit, out)? {
        if let Some(name) = p.file_name() {
            files.push(PathBuf::from(name));
        }
    }
    Ok(files)
}
