//! One scenario run of whatever kind it is: a deposition only (`run.stop_after =
//! "deposition"` with `[deposit]`), a coupled run (`[grains]`, the soil job with `[deposit]` and
//! `[shaking]`), or a fluid run. `quicksand run` goes through [`run_scenario`]; each run of a
//! sweep ([`crate::sweep`]) through [`run_document`], which also runs element tests
//! ([`run_element_test`]).

use std::path::Path;

use quicksand_scenario::check::sweep::RunDocument;
use quicksand_scenario::Scenario;

use crate::control::{Progress, RunControl};
use crate::coupled::{run_coupled_with, CoupledReport};
use crate::deposition::{run_deposition, DepositionRun};
use crate::element_test::{run_element_test, ElementTestReport};
use crate::fluid::{run_fluid_with, RunReport};
use crate::RunError;

/// The report of a finished run, by kind.
#[derive(Debug, Clone)]
pub enum Finished {
    /// A deposition-only run.
    Deposition(DepositionRun),
    /// A coupled run (the soil job included).
    Coupled(Box<CoupledReport>),
    /// A fluid run.
    Fluid(RunReport),
    /// An element test.
    ElementTest(Box<ElementTestReport>),
}

/// Runs `scenario` (checked, from the file `origin`) into the folder `out`, which must exist;
/// grain and motion files named relative are read from `base_dir`. `control` resumes it from
/// its newest checkpoint in `out` or stops it early.
pub fn run_scenario(
    scenario: &Scenario,
    origin: &str,
    base_dir: &Path,
    out: &Path,
    progress: Progress<'_>,
    control: RunControl<'_>,
) -> Result<Finished, RunError> {
    if scenario.run.deposition_only() && scenario.deposit.is_some() {
        return run_deposition(scenario, origin, out, control).map(Finished::Deposition);
    }
    if scenario.grains.is_some() {
        return run_coupled_with(scenario, origin, base_dir, out, progress, control)
            .map(|r| Finished::Coupled(Box::new(r)));
    }
    run_fluid_with(scenario, origin, out, progress, control).map(Finished::Fluid)
}

/// Runs the checked document `doc` of either kind into `out`: an ordinary scenario by
/// [`run_scenario`], an element test by [`run_element_test`] (which has no checkpoints, so
/// `control.resume` is refused for it).
pub fn run_document(
    doc: &RunDocument,
    origin: &str,
    base_dir: &Path,
    out: &Path,
    progress: Progress<'_>,
    control: RunControl<'_>,
) -> Result<Finished, RunError> {
    match doc {
        RunDocument::Scenario(s) => run_scenario(s, origin, base_dir, out, progress, control),
        RunDocument::ElementTest(t) => run_element_test(t, origin, out, progress, control)
            .map(|r| Finished::ElementTest(Box::new(r))),
    }
}
