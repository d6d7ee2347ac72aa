//! Whole-file writes that never leave a half-written file behind: write to a temporary file in
//! the same folder, sync it, then rename it over the target (atomic on POSIX file systems).

use std::fs::{self, File};
use std::io::Write;
use std::path::Path;

use crate::OutputError;

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = std::path::PathBuf::from(tmp);
    let err = |source| OutputError::File {
        action: "cannot write",
        path: path.to_path_buf(),
        source,
    };
    let mut f = File::create(&tmp).map_err(err)?;
    f.write_all(bytes).map_err(err)?;
    f.sync_all().map_err(err)?;
    drop(f);
    fs::rename(&tmp, path).map_err(err)
}

/// Removes the temporary files (`*.tmp`) a killed run may have left in `dir` while writing a
/// file atomically; returns how many. Called when a run resumes: none of them holds a result.
pub fn remove_temporaries(dir: &Path) -> Result<usize, OutputError> {
    let err = |path: &Path| {
        let path = path.to_path_buf();
        move |source| OutputError::File {
            action: "cannot clean",
            path,
            source,
        }
    };
    let mut n = 0;
    for entry in fs::read_dir(dir).map_err(err(dir))? {
        let path = entry.map_err(err(dir))?.path();
        if path.is_file() && path.extension().is_some_and(|e| e == "tmp") {
            fs::remove_file(&path).map_err(err(&path))?;
            tracing::info!("removed {}, left by an interrupted write", path.display());
            n += 1;
        }
    }
    Ok(n)
}
