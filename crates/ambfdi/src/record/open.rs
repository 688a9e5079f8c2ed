//! Opening and creating record files by their extension: the one place that knows every format.

use std::path::Path;

use super::IoError;
use super::binary::{BinarySource, BinaryWriter};
use super::csv_out::CsvWriter;
use super::csv_source::CsvSource;
use super::mat5::Mat5Source;
use super::mat5_out::Mat5Writer;
use super::source::RecordSource;
use super::writer::RecordWriter;

fn extension(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default()
}

#[cfg(not(feature = "hdf5"))]
fn without(path: &Path, feature: &str, what: &str) -> IoError {
    IoError::Content {
        path: path.display().to_string(),
        message: format!("{what} needs an ambfdi built with the cargo feature `{feature}`"),
    }
}

#[cfg(not(feature = "parquet"))]
fn without_parquet(path: &Path) -> IoError {
    IoError::Content {
        path: path.display().to_string(),
        message: "Parquet needs an ambfdi built with the cargo feature `parquet`".into(),
    }
}

/// Open a record file by its extension: `.csv` (`.txt`), `.bin` (this tool's binary format),
/// `.mat` (level 5, or v7.3 by its header), `.h5`/`.hdf5`, `.parquet`.
///
/// # Errors
/// [`IoError`] for a missing or unreadable file, a bad header, or an extension no reader knows.
pub fn open_source(path: &Path) -> Result<Box<dyn RecordSource>, IoError> {
    let ext = extension(path);
    match ext.as_str() {
        "csv" | "txt" | "" => Ok(Box::new(CsvSource::open(path)?)),
        "bin" => Ok(Box::new(BinarySource::open(path)?)),
        #[cfg(feature = "hdf5")]
        "mat" if super::mat5::is_mat73(path) => Ok(Box::new(super::hdf5::Hdf5Source::open(path)?)),
        #[cfg(not(feature = "hdf5"))]
        "mat" if super::mat5::is_mat73(path) => Err(without(path, "hdf5", "a v7.3 MAT-file")),
        "mat" => Ok(Box::new(Mat5Source::open(path)?)),
        #[cfg(feature = "hdf5")]
        "h5" | "hdf5" | "he5" => Ok(Box::new(super::hdf5::Hdf5Source::open(path)?)),
        #[cfg(not(feature = "hdf5"))]
        "h5" | "hdf5" | "he5" => Err(without(path, "hdf5", "HDF5")),
        #[cfg(feature = "parquet")]
        "parquet" | "pq" => Ok(Box::new(super::parquet::ParquetSource::open(path)?)),
        #[cfg(not(feature = "parquet"))]
        "parquet" | "pq" => Err(without_parquet(path)),
        other => Err(IoError::Content {
            path: path.display().to_string(),
            message: format!(
                "`.{other}` is not a record format this ambfdi reads (it reads .csv, .bin, .mat, .h5, .parquet)"
            ),
        }),
    }
}

/// The record formats a writer can write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecordFormat {
    /// CSV (`t,<labels>`).
    Csv,
    /// This tool's binary format (`.bin`: a header, then little-endian f64 rows).
    Binary,
    /// MATLAB level-5 MAT-file, one column vector per channel.
    Mat5,
    /// MATLAB v7.3 MAT-file (HDF5), one column vector per channel.
    Mat73,
    /// HDF5, one dataset per channel.
    Hdf5,
    /// Parquet, one column per channel.
    Parquet,
}

impl RecordFormat {
    /// The format of a file name's extension (`.mat` is level 5).
    pub fn of(path: &Path) -> Option<RecordFormat> {
        Some(match extension(path).as_str() {
            "csv" | "txt" => RecordFormat::Csv,
            "bin" => RecordFormat::Binary,
            "mat" => RecordFormat::Mat5,
            "h5" | "hdf5" | "he5" => RecordFormat::Hdf5,
            "parquet" | "pq" => RecordFormat::Parquet,
            _ => return None,
        })
    }

    /// Parse a format name: `csv`, `bin`, `mat` (`mat5`), `mat73`, `h5` (`hdf5`), `parquet`.
    pub fn parse(s: &str) -> Option<RecordFormat> {
        Some(match s.to_ascii_lowercase().as_str() {
            "csv" => RecordFormat::Csv,
            "bin" | "binary" => RecordFormat::Binary,
            "mat" | "mat5" | "v5" => RecordFormat::Mat5,
            "mat73" | "v7.3" | "mat7.3" => RecordFormat::Mat73,
            "h5" | "hdf5" => RecordFormat::Hdf5,
            "parquet" => RecordFormat::Parquet,
            _ => return None,
        })
    }
}

/// Start writing a record of the channels `labels` (after `t`) sampled at `rate_hz`, in `format`
/// (by the extension when `None`; `-`, standard output, is CSV).
///
/// # Errors
/// [`IoError`] for an unknown extension, a format this build lacks, or a file that cannot be
/// created.
pub fn create_writer(
    path: &Path,
    labels: &[String],
    rate_hz: f64,
    format: Option<RecordFormat>,
) -> Result<Box<dyn RecordWriter>, IoError> {
    let format = format
        .or_else(|| RecordFormat::of(path))
        .or_else(|| super::output::is_stdout(path).then_some(RecordFormat::Csv))
        .ok_or_else(|| IoError::Content {
            path: path.display().to_string(),
            message: format!(
                "`.{}` is not a record format this ambfdi writes (.csv, .bin, .mat, .h5, .parquet)",
                extension(path)
            ),
        })?;
    match format {
        RecordFormat::Csv => Ok(Box::new(CsvWriter::create(path, labels)?)),
        RecordFormat::Binary => Ok(Box::new(BinaryWriter::create(path, labels, rate_hz)?)),
        RecordFormat::Mat5 => Ok(Box::new(Mat5Writer::create(path, labels))),
        #[cfg(feature = "hdf5")]
        RecordFormat::Mat73 => Ok(Box::new(super::hdf5_out::Hdf5Writer::create(
            path,
            labels,
            super::hdf5_out::Hdf5Flavour::Mat73,
        ))),
        #[cfg(feature = "hdf5")]
        RecordFormat::Hdf5 => Ok(Box::new(super::hdf5_out::Hdf5Writer::create(
            path,
            labels,
            super::hdf5_out::Hdf5Flavour::Plain,
        ))),
        #[cfg(not(feature = "hdf5"))]
        RecordFormat::Mat73 | RecordFormat::Hdf5 => Err(without(path, "hdf5", "HDF5")),
        #[cfg(feature = "parquet")]
        RecordFormat::Parquet => Ok(Box::new(super::parquet::ParquetWriter::create(
            path, labels,
        ))),
        #[cfg(not(feature = "parquet"))]
        RecordFormat::Parquet => Err(without_parquet(path)),
    }
}
