//! Writing time series as CSV, through an [`OutputFile`] (whole or not at all).

use std::path::{Path, PathBuf};

use super::IoError;
use super::float_text::push_shortest;
use super::output::OutputFile;
use crate::simulation::{SampleSink, SimulationError};

/// The metadata sidecar of a CSV file: `F.csv` -> `F.meta.json`.
pub fn metadata_path(csv: &Path) -> PathBuf {
    let stem = csv
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "data".into());
    csv.with_file_name(format!("{stem}.meta.json"))
}

/// A CSV sink: header `t,<labels>`, one row per sample, `t = k / rate`; numbers in the shortest
/// form that reads back to the same f64.
pub struct CsvWriter {
    out: OutputFile,
    line: Vec<u8>,
    /// Per column, the factor from SI to the file's unit (empty: SI).
    factors: Vec<f64>,
    digits: zmij::Buffer,
}

impl CsvWriter {
    /// Start writing `path` (to a temporary file until [`CsvWriter::finish`]).
    ///
    /// # Errors
    /// [`IoError::Os`].
    pub fn create(path: &Path, labels: &[String]) -> Result<Self, IoError> {
        let mut out = OutputFile::create(path)?;
        out.write_all(format!("t,{}\n", labels.join(",")).as_bytes())?;
        Ok(CsvWriter {
            out,
            line: Vec::with_capacity(64 * (labels.len() + 1)),
            factors: Vec::new(),
            digits: zmij::Buffer::new(),
        })
    }

    /// Start writing `path` with a time column `time` (s) and `columns`, each value multiplied by
    /// its factor (from SI to the column's unit), as a logger of a real machine writes.
    ///
    /// # Errors
    /// [`IoError::Os`].
    pub fn with_columns(
        path: &Path,
        time: &str,
        columns: &[String],
        factors: Vec<f64>,
    ) -> Result<Self, IoError> {
        let mut out = OutputFile::create(path)?;
        out.write_all(format!("{time},{}\n", columns.join(",")).as_bytes())?;
        Ok(CsvWriter {
            out,
            line: Vec::with_capacity(64 * (columns.len() + 1)),
            factors,
            digits: zmij::Buffer::new(),
        })
    }

    /// Flush and move the file into place.
    ///
    /// # Errors
    /// [`IoError::Os`].
    pub fn finish(self) -> Result<(), IoError> {
        self.out.commit()
    }

    fn row(&mut self, t: f64, y: &[f64]) -> Result<(), SimulationError> {
        use std::io::Write as _;
        self.line.clear();
        let _ = write!(self.line, "{t}");
        if self.factors.is_empty() {
            for &v in y {
                self.line.push(b',');
                push_shortest(&mut self.line, v, &mut self.digits);
            }
        } else {
            for (v, f) in y.iter().zip(self.factors.iter()) {
                self.line.push(b',');
                push_shortest(&mut self.line, v * f, &mut self.digits);
            }
        }
        self.line.push(b'\n');
        let path = self.out.name();
        self.out
            .writer()
            .map_err(|e| SimulationError::Sink(e.to_string()))?
            .write_all(&self.line)
            .map_err(|e| SimulationError::Sink(format!("{path}: {e}")))
    }
}

impl SampleSink for CsvWriter {
    fn accept(&mut self, _k: u64, t: f64, y: &[f64]) -> Result<(), SimulationError> {
        self.row(t, y)
    }
}
