//! A recorded file read for a detector: its channels streamed into the detector's evidence sink,
//! with what its metadata sidecar says (view, rig), so that [`crate::diagnosis::diagnose`] can
//! take it directly.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::csv_out::metadata_path;
use super::native::{read_header, read_samples};
use super::{IoError, RecordError};
use crate::diagnosis::{Detector, Evidence, EvidenceSettings, EvidenceSink};
use crate::simulation::View;

/// How to read a record.
///
/// | name | default | unit | range |
/// |---|---|---|---|
/// | `view` | the sidecar's, else `true` | - | true, sensor |
/// | `window_s` | the detector's calibration window | s | >= 2 samples |
/// | `speed_rpm` | the detector rig's speed | rpm | > 0 |
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ReadOptions {
    /// The view the displacements are in (overrides the sidecar).
    pub view: Option<View>,
    /// Window (s).
    pub window_s: Option<f64>,
    /// Running speed of the record (rpm).
    pub speed_rpm: Option<f64>,
}

/// What a record's metadata sidecar (`F.meta.json`, written by `ambfdi simulate`) says.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Sidecar {
    /// The view of its displacements.
    pub view: Option<View>,
    /// Fingerprint of the rig it was simulated on.
    pub rig_hash: Option<String>,
    /// Name of that rig.
    pub rig: Option<String>,
    /// Its running speed (rpm).
    pub speed_rpm: Option<f64>,
}

impl Sidecar {
    /// Read the sidecar of a record, if there is one that parses.
    pub fn of(record: &Path) -> Option<Sidecar> {
        let text = std::fs::read_to_string(metadata_path(record)).ok()?;
        let v: serde_json::Value = serde_json::from_str(&text).ok()?;
        let rig = v.get("rig");
        Some(Sidecar {
            view: v.get("view").and_then(|x| x.as_str()).and_then(View::parse),
            rig_hash: rig
                .and_then(|r| r.get("hash"))
                .and_then(|x| x.as_str())
                .map(String::from),
            rig: rig
                .and_then(|r| r.get("name"))
                .and_then(|x| x.as_str())
                .map(String::from),
            speed_rpm: rig
                .and_then(|r| r.get("speed_rpm"))
                .and_then(|x| x.as_f64()),
        })
    }
}

/// A remark on how a record was read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "note", rename_all = "kebab-case")]
pub enum ReadNote {
    /// The sidecar names another view than the one used.
    ViewOverridden {
        /// The sidecar's view.
        sidecar: View,
        /// The view used.
        used: View,
    },
    /// The record was simulated on another rig than the detector's (or the same rig changed).
    OtherRig {
        /// The record's rig name.
        record_rig: String,
        /// Its fingerprint.
        record_hash: String,
        /// The detector's rig name.
        detector_rig: String,
        /// Its fingerprint.
        detector_hash: String,
    },
}

impl std::fmt::Display for ReadNote {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReadNote::ViewOverridden { sidecar, used } => write!(
                f,
                "the record's sidecar says it is in the {} view; it is diagnosed in the {} view as asked",
                sidecar.name(),
                used.name()
            ),
            ReadNote::OtherRig {
                record_rig,
                record_hash,
                detector_rig,
                detector_hash,
            } => write!(
                f,
                "the record's sidecar says it was simulated on rig `{record_rig}` (hash {record_hash}), the detector was trained for `{detector_rig}` (hash {detector_hash}): the diagnosis treats the difference as the machine's"
            ),
        }
    }
}

/// A record read for a detector.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Record {
    /// The file.
    pub path: PathBuf,
    /// Every channel the file holds.
    pub labels: Vec<String>,
    /// What its sidecar says.
    pub sidecar: Option<Sidecar>,
    /// Remarks on how it was read.
    pub notes: Vec<ReadNote>,
    /// What the detector takes from it.
    pub evidence: Evidence,
}

impl AsRef<Evidence> for Record {
    fn as_ref(&self) -> &Evidence {
        &self.evidence
    }
}

impl Record {
    /// Read a CSV record (`t,<channels>`) for a detector: the channels its networks and test-signal
    /// rows read, windowed at its calibration window (or `options.window_s`).
    ///
    /// ```
    /// use ambfdi::diagnosis::{Status, diagnose, train_detector};
    /// use ambfdi::record::{CsvWriter, ReadOptions, Record};
    /// use ambfdi::simulation::{RunOptions, SimulationPlan, View, run};
    /// let cfg = ambfdi::config::load(None)?;
    /// let mut settings = ambfdi::config::detector_settings(&cfg)?;
    /// settings.training.samples = 60;
    /// settings.training.candidates = 1;
    /// let detector = train_detector(&cfg.rig, &settings, &|_| {})?;
    /// // Write 8 s of the healthy machine as a CSV file, then read it back for the detector.
    /// let path = std::env::temp_dir().join(format!("ambfdi-doc-{}.csv", std::process::id()));
    /// let labels = detector.channels();
    /// let plan = SimulationPlan::new(&cfg.rig.closed_loop()?, &cfg.rig.excitation, &labels, View::True, 1e4)?;
    /// let mut csv = CsvWriter::create(&path, &labels)?;
    /// run(&plan, RunOptions { seed: 3, n_samples: 80_000, stationary_start: true }, &mut csv, &mut |_| {})?;
    /// csv.finish()?;
    /// let record = Record::read(&path, &detector, &ReadOptions::default())?;
    /// assert_eq!(record.evidence.windows.rows.len(), 2);
    /// assert_eq!(diagnose(&detector, &record)?.status, Status::Healthy);
    /// # std::fs::remove_file(&path)?;
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    ///
    /// # Errors
    /// [`RecordError`] naming the file: unreadable, malformed, a missing channel, another sample
    /// rate than the detector's, or too short for one window.
    pub fn read(
        path: &Path,
        detector: &Detector,
        options: &ReadOptions,
    ) -> Result<Record, RecordError> {
        let named = |e: crate::diagnosis::DiagnosisError| RecordError::Content {
            path: path.display().to_string(),
            message: e.to_string(),
        };
        let sidecar = Sidecar::of(path);
        let sidecar_view = sidecar.as_ref().and_then(|s| s.view);
        let view = options.view.or(sidecar_view).unwrap_or(View::True);
        let mut notes = Vec::new();
        if let Some(h) = sidecar.as_ref().and_then(|s| s.rig_hash.as_ref())
            && *h != detector.rig_hash
        {
            notes.push(ReadNote::OtherRig {
                record_rig: sidecar
                    .as_ref()
                    .and_then(|s| s.rig.clone())
                    .unwrap_or_default(),
                record_hash: h.clone(),
                detector_rig: detector.rig_name.clone(),
                detector_hash: detector.rig_hash.clone(),
            });
        }
        if let Some(sv) = sidecar_view.filter(|v| *v != view) {
            notes.push(ReadNote::ViewOverridden {
                sidecar: sv,
                used: view,
            });
        }
        let probe = read_header(path)?;
        let rate = detector.calibration.rate_hz;
        if ((probe.rate_hz - rate) / rate).abs() > 1e-6 {
            return Err(RecordError::Content {
                path: path.display().to_string(),
                message: format!(
                    "sample rate {} Hz does not match the detector's {} Hz (it was calibrated at that rate)",
                    probe.rate_hz, rate
                ),
            });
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
        let mut sink = EvidenceSink::new(detector, &probe.labels, settings).map_err(named)?;
        let columns = sink.labels().to_vec();
        let info = read_samples(path, Some(&columns), &mut sink)?;
        let evidence = sink.finish();
        if evidence.windows.rows.is_empty() {
            return Err(RecordError::Content {
                path: path.display().to_string(),
                message: format!(
                    "{} samples ({:.3} s) are too little data for one window of {} s",
                    info.samples,
                    info.samples as f64 / info.rate_hz,
                    window_s
                ),
            });
        }
        Ok(Record {
            path: path.to_path_buf(),
            labels: probe.labels,
            sidecar,
            notes,
            evidence,
        })
    }
}

impl From<IoError> for RecordError {
    fn from(e: IoError) -> Self {
        RecordError::Io(e)
    }
}
