//! Records: the time-series CSV format (`t,<channel labels>`), its metadata sidecar, atomic writes,
//! and [`Record::read`], which reduces a file to the evidence a detector diagnoses.

mod binary;
mod csv_out;
mod csv_source;
mod keyphasor;
mod layout;
mod map;
mod native;
mod open;
mod output;
mod physical_out;
mod read;
mod sidecar;
mod source;

pub use binary::{BINARY_MAGIC, BINARY_MAX_COLUMNS, BINARY_VERSION, BinarySource, BinaryWriter};
pub use csv_out::{CsvWriter, metadata_path};
pub use csv_source::{CsvLimits, CsvSource};
pub use keyphasor::{SpeedEstimate, column_speed, keyphasor_speed};
pub use layout::{Input, Layout, SpeedSource};
pub use map::{ChannelMap, MapError, MappedChannel, SpeedSpec, TimeSpec};
pub use native::{NativeHeader, SampleInfo, open_native, read_header, read_samples};
pub use open::{SampleWriter, create_writer, open_source};
pub use output::{
    OutputFile, check_output, is_stdout, pending, remove_pending, same_file, write_atomic,
};
pub use physical_out::{
    KEYPHASOR_HIGH_V, KEYPHASOR_RISE_RAD, KEYPHASOR_WIDTH_RAD, PhysicalColumn, PhysicalLayout,
    PhysicalWriter, keyphasor_level,
};
pub use read::{ReadNote, ReadOptions, Record, SpeedOrigin};
pub use sidecar::Sidecar;
pub use source::{
    BLOCK_ROWS, Block, Flow, Gap, JITTER_TOLERANCE, RecordSource, TimeBase, Timeline, probe_rate,
    round_rate, stream_samples,
};

/// Errors reading a record for a detector.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The file could not be read or parsed.
    #[error(transparent)]
    Io(IoError),
    /// A channel map that does not parse or does not fit the file.
    #[error(transparent)]
    Map(MapError),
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
    /// Bad content, with its place in the message.
    #[error("{path}: {message}")]
    Content {
        /// The file.
        path: String,
        /// What is wrong, and where.
        message: String,
    },
    /// A consumer of the data failed.
    #[error("{0}")]
    Sink(String),
}
