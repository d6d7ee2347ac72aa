//! Time-series CSV files appended in whole records: a header row with units in the column
//! names, then one flushed line per record, so that a killed run leaves only complete lines.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::OutputError;

/// An open CSV time series.
pub struct CsvSeries {
    path: PathBuf,
    out: BufWriter<File>,
    columns: usize,
}

impl CsvSeries {
    /// Creates `path` and writes the header.
    pub fn create(path: &Path, header: &[&str]) -> Result<Self, OutputError> {
        let err = |source| OutputError::File {
            action: "cannot write",
            path: path.to_path_buf(),
            source,
        };
        let f = File::create(path).map_err(err)?;
        let mut s = Self {
            path: path.to_path_buf(),
            out: BufWriter::new(f),
            columns: header.len(),
        };
        let line = header.join(",");
        s.write_line(&line)?;
        Ok(s)
    }

    /// Reopens the series of a resumed run at `path`: keeps the header, which must be
    /// `header`, and the complete records up to step `last_step` (the first column), drops
    /// the rest (records written after the checkpoint the run resumes from, or a line cut by
    /// a kill), then appends.
    pub fn resume(path: &Path, header: &[&str], last_step: u64) -> Result<Self, OutputError> {
        let text = std::fs::read_to_string(path).map_err(|source| OutputError::File {
            action: "cannot read",
            path: path.to_path_buf(),
            source,
        })?;
        let head = header.join(",");
        let mut lines = text.split_inclusive('\n');
        if lines.next() != Some(&format!("{head}\n")) {
            return Err(OutputError::File {
                action: "cannot resume",
                path: path.to_path_buf(),
                source: std::io::Error::new(
                    std::io::ErrorKind::InvalidData,
                    "its header is not that of this run",
                ),
            });
        }
        let mut kept = format!("{head}\n");
        for line in lines {
            let step = line.split(',').next().and_then(|v| v.parse::<f64>().ok());
            match step {
                Some(s) if line.ends_with('\n') && s <= last_step as f64 => kept.push_str(line),
                _ => break,
            }
        }
        crate::atomic::write_atomic(path, kept.as_bytes())?;
        let f = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(|source| OutputError::File {
                action: "cannot write",
                path: path.to_path_buf(),
                source,
            })?;
        Ok(Self {
            path: path.to_path_buf(),
            out: BufWriter::new(f),
            columns: header.len(),
        })
    }

    /// Appends one record (must have as many values as the header has columns).
    pub fn record(&mut self, values: &[f64]) -> Result<(), OutputError> {
        debug_assert_eq!(values.len(), self.columns);
        let line = values
            .iter()
            .map(|v| format!("{v}"))
            .collect::<Vec<_>>()
            .join(",");
        self.write_line(&line)
    }

    fn write_line(&mut self, line: &str) -> Result<(), OutputError> {
        let path = &self.path;
        let err = |source| OutputError::File {
            action: "cannot write",
            path: path.clone(),
            source,
        };
        self.out.write_all(line.as_bytes()).map_err(err)?;
        self.out.write_all(b"\n").map_err(err)?;
        self.out.flush().map_err(err)
    }
}
