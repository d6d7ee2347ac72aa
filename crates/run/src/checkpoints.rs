//! The checkpoints of a run folder as a run uses them: writing one, the error of a run a signal
//! stopped, listing them among the run's files. The file format is
//! `quicksand_output::checkpoint`'s.

use std::path::Path;

use quicksand_output::checkpoint::{
    write_checkpoint, Checkpoint, State, CHECKPOINT_FILE, PREVIOUS_FILE,
};

use crate::RunError;

/// Writes a checkpoint of `state()` for the run of scenario `resolved` at `step` into `out`.
pub(crate) fn write_state(
    out: &Path,
    resolved: &str,
    step: u64,
    state: impl FnOnce() -> State,
) -> Result<(), RunError> {
    let path = write_checkpoint(out, &Checkpoint::new(resolved.to_string(), state()))?;
    tracing::debug!("wrote {} at step {step}", path.display());
    Ok(())
}

/// The error a run stopped by a signal after `step` returns (its checkpoint is in `out`).
pub(crate) fn interrupted(out: &Path, step: u64) -> RunError {
    RunError::Interrupted {
        step,
        when: format!("after step {step}"),
        checkpoint: out.join(CHECKPOINT_FILE),
        folder: out.to_path_buf(),
    }
}

/// Adds the checkpoint files present in `out` to a run's file list.
pub(crate) fn list_checkpoints(out: &Path, files: &mut Vec<String>) {
    for f in [CHECKPOINT_FILE, PREVIOUS_FILE] {
        if out.join(f).exists() {
            files.push(f.to_string());
        }
    }
}
