//! Writing time series as CSV, through a temporary file renamed into place only when complete.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use super::IoError;
use crate::simulation::{SampleSink, SimulationError};

fn os(path: &Path, source: std::io::Error) -> IoError {
    IoError::Os {
        path: path.display().to_string(),
        source,
    }
}

fn partial_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    path.with_file_name(format!(".{name}.partial"))
}

/// Write bytes atomically (temporary sibling, then rename), so that a failure never leaves a
/// partial output file.
///
/// # Errors
/// [`IoError::Os`].
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    let tmp = partial_path(path);
    let res = (|| {
        let mut f = File::create(&tmp).map_err(|e| os(&tmp, e))?;
        f.write_all(bytes).map_err(|e| os(&tmp, e))?;
        f.sync_all().map_err(|e| os(&tmp, e))?;
        std::fs::rename(&tmp, path).map_err(|e| os(path, e))
    })();
    if res.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    res
}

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
    w: Option<BufWriter<File>>,
    tmp: PathBuf,
    path: PathBuf,
    line: String,
}

impl CsvWriter {
    /// Start writing `path` (to a temporary file until [`CsvWriter::finish`]).
    ///
    /// # Errors
    /// [`IoError::Os`].
    pub fn create(path: &Path, labels: &[String]) -> Result<Self, IoError> {
        let tmp = partial_path(path);
        let f = File::create(&tmp).map_err(|e| os(&tmp, e))?;
        let mut w = BufWriter::with_capacity(1 << 20, f);
        writeln!(w, "t,{}", labels.join(",")).map_err(|e| os(&tmp, e))?;
        Ok(CsvWriter {
            w: Some(w),
            tmp,
            path: path.to_path_buf(),
            line: String::with_capacity(64 * (labels.len() + 1)),
        })
    }

    /// Flush and move the file into place.
    ///
    /// # Errors
    /// [`IoError::Os`].
    pub fn finish(mut self) -> Result<(), IoError> {
        if let Some(mut w) = self.w.take() {
            w.flush().map_err(|e| os(&self.tmp, e))?;
            let f = w.into_inner().map_err(|e| os(&self.tmp, e.into_error()))?;
            f.sync_all().map_err(|e| os(&self.tmp, e))?;
        }
        std::fs::rename(&self.tmp, &self.path).map_err(|e| os(&self.path, e))
    }

    fn row(&mut self, t: f64, y: &[f64]) -> Result<(), SimulationError> {
        use std::fmt::Write as _;
        self.line.clear();
        let _ = write!(self.line, "{t}");
        for v in y {
            let _ = write!(self.line, ",{v:e}");
        }
        self.line.push('\n');
        let w = self
            .w
            .as_mut()
            .ok_or_else(|| SimulationError::Sink("CSV writer already finished".into()))?;
        w.write_all(self.line.as_bytes())
            .map_err(|e| SimulationError::Sink(format!("{}: {e}", self.tmp.display())))
    }
}

impl Drop for CsvWriter {
    fn drop(&mut self) {
        // Not finished: remove the partial file.
        if self.w.is_some() {
            self.w = None;
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

impl SampleSink for CsvWriter {
    fn accept(&mut self, _k: u64, t: f64, y: &[f64]) -> Result<(), SimulationError> {
        self.row(t, y)
    }
}
