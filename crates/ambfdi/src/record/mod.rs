//! Files: the time-series CSV format (`t,<channel labels>`), its metadata sidecar, and atomic
//! writes. A layer on top of the numerical modules.

mod csv_in;
mod csv_out;

pub use csv_in::{CsvInfo, read_csv, read_csv_header};
pub use csv_out::{CsvWriter, metadata_path, write_atomic};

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
