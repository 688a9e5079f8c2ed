//! Opening a record file by its extension: the one place that knows every format.

use std::path::Path;

use super::IoError;
use super::csv_source::CsvSource;
use super::source::RecordSource;

/// Open a record file by its extension (`.csv`).
///
/// # Errors
/// [`IoError`] for a missing or unreadable file, a bad header, or an extension no reader knows.
pub fn open_source(path: &Path) -> Result<Box<dyn RecordSource>, IoError> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "csv" | "txt" | "" => Ok(Box::new(CsvSource::open(path)?)),
        other => Err(IoError::Content {
            path: path.display().to_string(),
            message: format!("`.{other}` is not a record format this ambfdi reads (it reads .csv)"),
        }),
    }
}
