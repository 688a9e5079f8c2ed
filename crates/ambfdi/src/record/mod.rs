//! Records: the time-series formats (CSV, MATLAB .mat v5 and v7.3, HDF5, Parquet with the
//! `parquet` feature; `docs/record-formats.md`), the metadata sidecar, atomic writes, and
//! [`Record::read`] / [`Record::from_source`], which reduce a record to the evidence a detector
//! diagnoses.

mod array_layout;
mod binary;
mod csv_out;
mod csv_source;
mod float_text;
#[cfg(feature = "hdf5")]
mod hdf5;
#[cfg(feature = "hdf5")]
mod hdf5_out;
mod keyphasor;
mod layout;
mod map;
mod mat5;
mod mat5_out;
mod memory;
mod native;
mod open;
mod output;
#[cfg(feature = "parquet")]
mod parquet;
mod physical_out;
mod read;
mod sidecar;
mod source;
mod table;
mod writer;

pub use binary::{BINARY_MAGIC, BINARY_MAX_COLUMNS, BINARY_VERSION, BinarySource, BinaryWriter};
pub use csv_out::{CsvWriter, metadata_path};
pub use csv_source::{CsvLimits, CsvSource};
#[cfg(feature = "hdf5")]
pub use hdf5::Hdf5Source;
#[cfg(feature = "hdf5")]
pub use hdf5_out::{Hdf5Flavour, Hdf5Writer, write_hdf5, write_mat73};
pub use keyphasor::{SpeedEstimate, column_speed, keyphasor_speed};
pub use layout::{Input, Layout, SpeedSource};
pub use map::{ChannelMap, MapError, MappedChannel, SpeedSpec, TimeSpec};
pub use mat5::{Mat5Source, is_mat73};
pub use mat5_out::{Mat5Writer, write_mat5};
pub use memory::MemorySource;
pub use native::{
    NativeHeader, SampleInfo, check_native, native_columns, open_native, read_header, read_samples,
};
pub use open::{RecordFormat, create_writer, open_source};
pub use output::{
    OutputFile, check_output, is_stdout, pending, remove_pending, same_file, write_atomic,
};
#[cfg(feature = "parquet")]
pub use parquet::{ParquetSource, ParquetWriter, write_parquet};
pub use physical_out::{
    KEYPHASOR_HIGH_V, KEYPHASOR_RISE_RAD, KEYPHASOR_WIDTH_RAD, PhysicalColumn, PhysicalLayout,
    PhysicalWriter, keyphasor_level,
};
pub use read::{ReadNote, ReadOptions, Record, SpeedOrigin, ToSi};
pub use sidecar::Sidecar;
pub use source::{
    BLOCK_ROWS, Block, Flow, Gap, JITTER_TOLERANCE, RecordSource, TimeBase, Timeline, probe_rate,
    round_rate, stream_samples,
};
pub use writer::{ColumnBuffer, RecordWriter};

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
