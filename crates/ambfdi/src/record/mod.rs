//! Records: the time-series CSV format (`t,<channel labels>`), its metadata sidecar, atomic writes,
//! and [`Record::read`], which reduces a file to the evidence a detector diagnoses.

mod csv_in;
mod csv_out;
mod read;

pub use csv_in::{CsvInfo, CsvProbe, probe_csv, read_csv, read_csv_header};
pub use csv_out::{CsvWriter, metadata_path, write_atomic};
pub use read::{ReadNote, ReadOptions, Record, Sidecar};

/// Errors reading a record for a detector.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The file could not be read or parsed.
    #[error(transparent)]
    Io(IoError),
    /// The content does not fit the detector.
    #[error("{path}: {message}")]
    Content {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
}

/// Errors reading or writing data files.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// An operating-system error on a path.
    #[error("{path}: {source}")]
    Os {
        /// The file.
        path: String,
        /// The error.
        source: std::io::Error,
    },
    /// Bad content, with the line.
    #[error("{path}, line {line}: {message}")]
    Format {
        /// The file.
        path: String,
        /// 1-based line.
        line: u64,
        /// What is wrong.
        message: String,
    },
    /// A consumer of the data failed.
    #[error("{0}")]
    Sink(String),
}
