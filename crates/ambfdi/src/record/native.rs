//! The native record layout, in any format: a time column `t` (s) first, then channels named by
//! their signal labels (`z1`, `xc3_z1`, `u_z1`, ...), as `ambfdi simulate` writes them.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::IoError;
use super::open::open_source;
use super::source::{RecordSource, TimeBase, probe_rate, stream_samples};
use crate::simulation::SampleSink;

/// What a native record held.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampleInfo {
    /// The channels streamed.
    pub labels: Vec<String>,
    /// Sample rate from the time column (Hz).
    pub rate_hz: f64,
    /// Number of samples.
    pub samples: u64,
}

/// The channel labels of a native record and its rate, from its header and first rows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NativeHeader {
    /// Channel labels (without `t`).
    pub labels: Vec<String>,
    /// Sample rate (Hz).
    pub rate_hz: f64,
}

/// Open a native record: its source, checked to start with the time column `t`.
///
/// # Errors
/// [`IoError`] for a missing file, a bad header, or no `t` column first.
pub fn open_native(path: &Path) -> Result<Box<dyn RecordSource>, IoError> {
    let src = open_source(path)?;
    check_native(src.as_ref())?;
    Ok(src)
}

/// Check that a source has the native layout: the time column `t` first, then channels.
///
/// # Errors
/// [`IoError::Format`] naming the source.
pub fn check_native(src: &dyn RecordSource) -> Result<(), IoError> {
    let cols = src.columns();
    if cols.first().map(String::as_str) != Some("t") {
        return Err(IoError::Format {
            path: src.name().to_string(),
            line: 1,
            message: format!(
                "the header must start with the time column `t`, found `{}` (a record with other column names needs a channel map, --map)",
                cols.first().cloned().unwrap_or_default()
            ),
        });
    }
    if cols.len() < 2 {
        return Err(IoError::Format {
            path: src.name().to_string(),
            line: 1,
            message: "the header names no channel after `t`".into(),
        });
    }
    Ok(())
}

/// The column indices of the channels `want` in a native source.
///
/// # Errors
/// [`IoError::Format`] naming the channels the source lacks.
pub fn native_columns(src: &dyn RecordSource, want: &[String]) -> Result<Vec<usize>, IoError> {
    let have = &src.columns()[1..];
    let missing: Vec<&String> = want.iter().filter(|w| !have.contains(w)).collect();
    if !missing.is_empty() {
        return Err(IoError::Format {
            path: src.name().to_string(),
            line: 1,
            message: format!(
                "the data lack the column(s) {} (they have: {})",
                missing
                    .iter()
                    .map(|s| format!("`{s}`"))
                    .collect::<Vec<_>>()
                    .join(", "),
                have.join(", ")
            ),
        });
    }
    Ok(want
        .iter()
        .map(|w| 1 + have.iter().position(|h| h == w).unwrap_or(0))
        .collect())
}

/// The channels and rate of a native record.
///
/// # Errors
/// As [`open_native`], and fewer than two increasing times.
pub fn read_header(path: &Path) -> Result<NativeHeader, IoError> {
    let mut src = open_native(path)?;
    let rate_hz = probe_rate(src.as_mut(), TimeBase::Column(0))?;
    Ok(NativeHeader {
        labels: src.columns()[1..].to_vec(),
        rate_hz,
    })
}

/// Stream the channels `labels` of a native record (all when `None`), in that order, into `sink`.
///
/// # Errors
/// [`IoError`] naming the file and line for a missing column, a bad or non-finite number, a short
/// row, fewer than two samples, or a non-uniform time column; sink errors.
pub fn read_samples(
    path: &Path,
    labels: Option<&[String]>,
    sink: &mut dyn SampleSink,
) -> Result<SampleInfo, IoError> {
    let mut src = open_native(path)?;
    let want: Vec<String> = labels
        .map(|l| l.to_vec())
        .unwrap_or_else(|| src.columns()[1..].to_vec());
    let idx = native_columns(src.as_ref(), &want)?;
    let t = stream_samples(src.as_mut(), TimeBase::Column(0), &idx, sink)?;
    Ok(SampleInfo {
        labels: want,
        rate_hz: t.rate_hz,
        samples: t.samples,
    })
}
