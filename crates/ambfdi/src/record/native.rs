//! Records as samples of named signals: the native layout, in any format (a time column `t` (s)
//! first, then channels named by their signal labels, `z1`, `xc3_z1`, `u_z1`, ..., as `ambfdi
//! simulate` writes them), or any file read through a channel map (its signals in SI units).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::layout::Layout;
use super::map::ChannelMap;
use super::open::open_source;
use super::source::{RecordSource, probe_rate, stream_samples};
use super::{IoError, RecordError};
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

/// The layout of a file: a channel map applied to its columns, or the native layout.
fn layout_of(src: &dyn RecordSource, map: Option<&ChannelMap>) -> Result<Layout, RecordError> {
    match map {
        Some(m) => Ok(Layout::mapped(m, src.columns())?),
        None => Layout::native(src.columns()).map_err(|m| {
            RecordError::Io(IoError::Format {
                path: src.name().to_string(),
                line: 1,
                message: m,
            })
        }),
    }
}

/// The signals (native labels, or the map's signals) and the rate of a record.
///
/// # Errors
/// A missing or unreadable file, a bad header, a map that does not fit, fewer than two samples.
pub fn read_header(path: &Path, map: Option<&ChannelMap>) -> Result<NativeHeader, RecordError> {
    let mut src = open_source(path)?;
    let layout = layout_of(src.as_ref(), map)?;
    let rate_hz = probe_rate(src.as_mut(), layout.time)?;
    Ok(NativeHeader {
        labels: layout.labels(),
        rate_hz,
    })
}

/// Stream the signals `labels` of a record (all when `None`), in that order and in SI units,
/// into `sink`; through a channel map when one is given. Breaks in the time column reach the
/// sink as discontinuities.
///
/// # Errors
/// A missing signal, a bad or non-finite number (naming the file and line), a short row, fewer
/// than two samples, a time that runs backwards; sink errors.
pub fn read_samples(
    path: &Path,
    map: Option<&ChannelMap>,
    labels: Option<&[String]>,
    sink: &mut dyn SampleSink,
) -> Result<SampleInfo, RecordError> {
    let mut src = open_source(path)?;
    let layout = layout_of(src.as_ref(), map)?;
    let have = layout.labels();
    let want: Vec<String> = labels.map(|l| l.to_vec()).unwrap_or_else(|| have.clone());
    let missing: Vec<&String> = want.iter().filter(|w| !have.contains(w)).collect();
    if !missing.is_empty() {
        return Err(RecordError::Io(IoError::Format {
            path: path.display().to_string(),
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
        }));
    }
    let picked: Vec<&super::layout::Input> = want
        .iter()
        .filter_map(|w| layout.inputs.iter().find(|i| &i.label == w))
        .collect();
    let columns: Vec<usize> = picked.iter().map(|i| i.column).collect();
    let factors: Vec<f64> = picked.iter().map(|i| i.to_si).collect();
    let t = if factors.iter().all(|f| *f == 1.0) {
        stream_samples(src.as_mut(), layout.time, &columns, sink)?
    } else {
        let mut scaled = super::read::ToSi::new(factors, sink);
        stream_samples(src.as_mut(), layout.time, &columns, &mut scaled)?
    };
    Ok(SampleInfo {
        labels: want,
        rate_hz: t.rate_hz,
        samples: t.samples,
    })
}
