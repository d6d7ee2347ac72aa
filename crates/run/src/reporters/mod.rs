//! What a run writes while it steps, as one interface: each output is a [`Reporter`] in a file
//! of its own, with its own interval, and a run loop holds them in a [`Reporters`] list, calls
//! them in the order they were registered, and knows nothing of the files they write. A new
//! output is one file here and one line where a run registers it.
//!
//! The order of registration is the order of their records in a step and of their files in
//! `summary.json`'s list, so a run registers its reporters in a fixed order.

pub mod coupled_summary;
pub mod fields_vtk;
pub mod fluid_summary;
pub mod grains_csv;
pub mod model_view;

pub use coupled_summary::CoupledSummaryCsv;
pub use fields_vtk::FieldsVtk;
pub use fluid_summary::FluidSummaryCsv;
pub use grains_csv::GrainsCsv;
pub use model_view::ModelView;

use std::path::Path;

use quicksand_output::series::CsvSeries;

use crate::RunError;

/// One output of a run: a file or a series of files written from the model's state.
///
/// `M` is the model it observes (`FluidModel`, `CoupledModel`). Every method lists the files it
/// writes in `files` (names relative to the output folder), in the order they appear.
pub trait Reporter<M: ?Sized> {
    /// Fluid steps between records (`run.csv_every_steps`, `run.vtk_every_steps`, ...): a
    /// record falls on the first step at or after each multiple; 0 records only at the end.
    fn every_steps(&self) -> u64;

    /// Opens the output of a run that starts at fluid step `start_step` with `model` in that
    /// state: 0 for a new run (create the files, record the initial state where the output
    /// does); later for a run resumed from a checkpoint of that step, whose earlier records are
    /// kept, cut back to that step, or listed again, so that the run ends with the files of an
    /// uninterrupted one.
    fn start(
        &mut self,
        model: &M,
        start_step: u64,
        files: &mut Vec<String>,
    ) -> Result<(), RunError>;

    /// Records `model`'s state now (a record is due).
    fn record(&mut self, model: &M, files: &mut Vec<String>) -> Result<(), RunError>;

    /// Ends the output after the last step (e.g. lists a series file). Nothing by default.
    fn finish(&mut self, _files: &mut Vec<String>) -> Result<(), RunError> {
        Ok(())
    }
}

/// Whether a record with interval `every` falls on `step`, the run advancing `stride` fluid
/// steps at a time (1 for a fluid run, `FLUID_STEPS_PER_COUPLING` for a coupled one): on the
/// first step at or after each multiple of `every`; never for `every` = 0.
pub fn due(every: u64, step: u64, stride: u64) -> bool {
    every > 0 && step / every > (step - stride) / every
}

/// Opens the CSV series `file` in folder `out` for a run starting at `start_step`: created
/// with `columns` as its header for a new run, cut back to that step for a resumed one; lists
/// it in `files`.
fn open_csv(
    out: &Path,
    file: &str,
    columns: &[&str],
    start_step: u64,
    files: &mut Vec<String>,
) -> Result<CsvSeries, RunError> {
    let path = out.join(file);
    let csv = if start_step > 0 {
        CsvSeries::resume(&path, columns, start_step)?
    } else {
        CsvSeries::create(&path, columns)?
    };
    files.push(file.to_string());
    Ok(csv)
}

/// The outputs of a run, called in the order they were added.
pub struct Reporters<'a, M: ?Sized> {
    list: Vec<Box<dyn Reporter<M> + 'a>>,
    stride: u64,
}

impl<'a, M: ?Sized> Reporters<'a, M> {
    /// An empty list for a run advancing `stride` fluid steps at a time (>= 1).
    pub fn new(stride: u64) -> Self {
        Self {
            list: Vec::new(),
            stride: stride.max(1),
        }
    }

    /// Adds `reporter` after those already added.
    pub fn add(&mut self, reporter: impl Reporter<M> + 'a) -> &mut Self {
        self.list.push(Box::new(reporter));
        self
    }

    /// [`Reporter::start`] of each, in order.
    pub fn start(
        &mut self,
        model: &M,
        start_step: u64,
        files: &mut Vec<String>,
    ) -> Result<(), RunError> {
        self.list
            .iter_mut()
            .try_for_each(|r| r.start(model, start_step, files))
    }

    /// After the step that reached fluid step `step` of `total`: records each reporter whose
    /// record is [`due`], and every one at the last step.
    pub fn after_step(
        &mut self,
        model: &M,
        step: u64,
        total: u64,
        files: &mut Vec<String>,
    ) -> Result<(), RunError> {
        for r in &mut self.list {
            if due(r.every_steps(), step, self.stride) || step == total {
                r.record(model, files)?;
            }
        }
        Ok(())
    }

    /// Whether any reporter records after the step that reached `step` of `total` (what
    /// [`Reporters::after_step`] would do): a decomposed run gathers its state only then.
    pub fn any_due(&self, step: u64, total: u64) -> bool {
        step == total
            || self
                .list
                .iter()
                .any(|r| due(r.every_steps(), step, self.stride))
    }

    /// [`Reporter::finish`] of each, in order.
    pub fn finish(&mut self, files: &mut Vec<String>) -> Result<(), RunError> {
        self.list.iter_mut().try_for_each(|r| r.finish(files))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_record_falls_on_the_first_step_at_or_after_each_multiple() {
        let fluid: Vec<u64> = (1..=10).filter(|&s| due(3, s, 1)).collect();
        assert_eq!(fluid, [3, 6, 9]);
        let coupled: Vec<u64> = (1..=6).map(|k| 2 * k).filter(|&s| due(3, s, 2)).collect();
        assert_eq!(coupled, [4, 6, 10, 12]);
        assert!(!(1..=10).any(|s| due(0, s, 1)));
    }

    struct Counter<'a>(u64, &'a mut Vec<u64>);

    impl Reporter<u64> for Counter<'_> {
        fn every_steps(&self) -> u64 {
            self.0
        }
        fn start(&mut self, _: &u64, _: u64, files: &mut Vec<String>) -> Result<(), RunError> {
            files.push(format!("every{}", self.0));
            Ok(())
        }
        fn record(&mut self, step: &u64, _: &mut Vec<String>) -> Result<(), RunError> {
            self.1.push(*step);
            Ok(())
        }
    }

    #[test]
    fn reporters_record_in_their_own_intervals_and_all_at_the_end() {
        let (mut a, mut b) = (Vec::new(), Vec::new());
        let mut files = Vec::new();
        {
            let mut list = Reporters::new(1);
            list.add(Counter(4, &mut a)).add(Counter(0, &mut b));
            list.start(&0, 0, &mut files).unwrap();
            for step in 1..=10 {
                list.after_step(&step, step, 10, &mut files).unwrap();
            }
            list.finish(&mut files).unwrap();
        }
        assert_eq!(a, [4, 8, 10]);
        assert_eq!(b, [10]);
        assert_eq!(files, ["every4", "every0"]);
    }
}
