//! Records held in memory: [`MemorySource`], a [`RecordSource`] over named columns (a Python
//! dict of arrays, a data frame, a test), and [`Record::from_source`], which reads any source
//! for a detector the way [`Record::read`] reads a file.

use std::path::PathBuf;

use super::native::{check_native, native_columns};
use super::read::{ReadOptions, Record, Sidecar};
use super::source::{Block, Flow, RecordSource, TimeBase, probe_rate, stream_samples};
use super::table::stream_columns;
use super::{IoError, RecordError};
use crate::diagnosis::{Detector, EvidenceSettings, EvidenceSink};
use crate::simulation::View;

/// Named columns of equal length, in memory.
#[derive(Debug, Clone)]
pub struct MemorySource {
    name: String,
    columns: Vec<String>,
    data: Vec<Vec<f64>>,
}

impl MemorySource {
    /// Columns `(name, values)`, in that order; `name` names the whole record in messages.
    ///
    /// # Errors
    /// [`IoError::Content`] for no column, an empty or repeated column name, or columns of
    /// different lengths.
    pub fn new(name: &str, columns: Vec<(String, Vec<f64>)>) -> Result<Self, IoError> {
        let bad = |message: String| IoError::Content {
            path: name.to_string(),
            message,
        };
        if columns.is_empty() {
            return Err(bad("the record has no column".into()));
        }
        let rows = columns[0].1.len();
        let mut names: Vec<String> = Vec::with_capacity(columns.len());
        let mut data = Vec::with_capacity(columns.len());
        for (n, v) in columns {
            if n.trim().is_empty() {
                return Err(bad(format!("column {} has an empty name", names.len() + 1)));
            }
            if names.contains(&n) {
                return Err(bad(format!("column `{n}` appears twice")));
            }
            if v.len() != rows {
                return Err(bad(format!(
                    "column `{n}` has {} values, column `{}` has {rows}",
                    v.len(),
                    names.first().map(String::as_str).unwrap_or(&n)
                )));
            }
            names.push(n);
            data.push(v);
        }
        Ok(MemorySource {
            name: name.to_string(),
            columns: names,
            data,
        })
    }

    /// Rows (values per column).
    pub fn rows(&self) -> usize {
        self.data.first().map_or(0, Vec::len)
    }
}

impl RecordSource for MemorySource {
    fn name(&self) -> &str {
        &self.name
    }

    fn columns(&self) -> &[String] {
        &self.columns
    }

    fn stream(
        &mut self,
        columns: &[usize],
        f: &mut dyn FnMut(Block<'_>) -> Result<Flow, IoError>,
    ) -> Result<u64, IoError> {
        let names: Vec<&str> = columns.iter().map(|&c| self.columns[c].as_str()).collect();
        let data: Vec<&[f64]> = columns.iter().map(|&c| self.data[c].as_slice()).collect();
        stream_columns(&self.name, &names, &data, self.rows(), f)
    }
}

impl Record {
    /// Read a record in the native layout (`t`, then signal labels) from any source (a
    /// [`MemorySource`], a file opened with [`super::open_source`]) for a detector, as
    /// [`Record::read`] reads a file; `sidecar` is what is known of the record's origin, if
    /// anything.
    ///
    /// # Errors
    /// [`RecordError`] naming the source: no `t` column first, a missing channel, another
    /// sample rate than the detector's, non-finite values, or too short for one window.
    pub fn from_source(
        src: &mut dyn RecordSource,
        sidecar: Option<Sidecar>,
        detector: &Detector,
        options: &ReadOptions,
    ) -> Result<Record, RecordError> {
        let name = src.name().to_string();
        let content = |message: String| RecordError::Content {
            path: name.clone(),
            message,
        };
        check_native(src)?;
        let labels = src.columns()[1..].to_vec();
        let view = options
            .view
            .or(sidecar.as_ref().and_then(|s| s.view))
            .unwrap_or(View::True);
        let rate = detector.calibration.rate_hz;
        let found = probe_rate(src, TimeBase::Column(0))?;
        if ((found - rate) / rate).abs() > 1e-6 {
            return Err(content(format!(
                "sample rate {found} Hz does not match the detector's {rate} Hz (it was calibrated at that rate)"
            )));
        }
        let window_s = options.window_s.unwrap_or(detector.calibration.window_s);
        let settings = EvidenceSettings {
            view,
            window_s,
            rate_hz: rate,
            speed_rpm: options
                .speed_rpm
                .or(sidecar.as_ref().and_then(|s| s.speed_rpm)),
        };
        let mut sink =
            EvidenceSink::new(detector, &labels, settings).map_err(|e| content(e.to_string()))?;
        let idx = native_columns(src, sink.labels())?;
        let t = stream_samples(src, TimeBase::Column(0), &idx, &mut sink)?;
        let evidence = sink.finish();
        if evidence.windows.rows.is_empty() {
            return Err(content(format!(
                "{} samples ({:.3} s) are too little data for one window of {} s",
                t.samples,
                t.samples as f64 / t.rate_hz,
                window_s
            )));
        }
        Ok(Record {
            path: PathBuf::from(name),
            labels,
            sidecar,
            notes: Vec::new(),
            evidence,
        })
    }
}
