//! Opening and creating record files by their extension: the one place that knows every format.

use std::path::Path;

use super::IoError;
use super::binary::{BinarySource, BinaryWriter};
use super::csv_out::CsvWriter;
use super::csv_source::CsvSource;
use super::source::RecordSource;
use crate::simulation::SampleSink;

fn extension(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default()
}

/// Open a record file by its extension (`.csv`, `.bin`).
///
/// # Errors
/// [`IoError`] for a missing or unreadable file, a bad header, or an extension no reader knows.
pub fn open_source(path: &Path) -> Result<Box<dyn RecordSource>, IoError> {
    match extension(path).as_str() {
        "csv" | "txt" | "" => Ok(Box::new(CsvSource::open(path)?)),
        "bin" => Ok(Box::new(BinarySource::open(path)?)),
        other => Err(IoError::Content {
            path: path.display().to_string(),
            message: format!(
                "`.{other}` is not a record format this ambfdi reads (it reads .csv and .bin)"
            ),
        }),
    }
}

/// A sample sink that writes a record file, whole or not at all.
pub trait SampleWriter: SampleSink {
    /// Finish the file and move it into place.
    ///
    /// # Errors
    /// [`IoError::Os`].
    fn finish(self: Box<Self>) -> Result<(), IoError>;
}

impl SampleWriter for CsvWriter {
    fn finish(self: Box<Self>) -> Result<(), IoError> {
        CsvWriter::finish(*self)
    }
}

impl SampleWriter for BinaryWriter {
    fn finish(self: Box<Self>) -> Result<(), IoError> {
        BinaryWriter::finish(*self)
    }
}

/// Create a record file for the channels `labels` at `rate_hz` by its extension (`.csv`, `.bin`):
/// the native layout, a time column `t` and then the channels.
///
/// # Errors
/// [`IoError`] for an extension no writer knows, or an OS error.
pub fn create_writer(
    path: &Path,
    labels: &[String],
    rate_hz: f64,
) -> Result<Box<dyn SampleWriter>, IoError> {
    match extension(path).as_str() {
        "csv" | "txt" | "" => Ok(Box::new(CsvWriter::create(path, labels)?)),
        "bin" => Ok(Box::new(BinaryWriter::create(path, labels, rate_hz)?)),
        other => Err(IoError::Content {
            path: path.display().to_string(),
            message: format!(
                "`.{other}` is not a record format this ambfdi writes (it writes .csv and .bin)"
            ),
        }),
    }
}
