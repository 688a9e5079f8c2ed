//! Reports: the study's tables as Markdown, and the report an engineer looks at and files with a
//! maintenance ticket: one self-contained HTML page (figures inline as SVG, PNG copies as data
//! URIs, a print stylesheet) that opens with a record's verdict, what to do and the evidence
//! (spectra, trends), then the rig, its stability and modes, the detector and the study; the
//! figures are also written beside it as SVG and PNG files. A layer on top of the numerical
//! modules: the physics it shows comes from the library.

mod advice;
mod evidence;
mod figures;
mod html;
mod index;
pub mod markdown;
mod record;
mod sections;

use std::path::{Path, PathBuf};

pub use advice::{advice, headline};
pub use evidence::{RecordEvidence, per_window_json, record_figures};
pub use figures::{
    ModelData, bearing_channels, default_demo_fault, model_data, model_figures, network_names,
    signature_figures, study_figures, trace_from_sink,
};
pub use html::{escape, num};
pub use index::page;
pub use markdown::{study_markdown, study_table_text};

use crate::plot::{Amplitude, Figure, PlotError, Trace};
use ambfdi::analysis::AnalysisError;
use ambfdi::closed_loop::ClosedLoopError;
use ambfdi::diagnosis::{Detector, Diagnosis};
use ambfdi::fault::{Fault, FaultError};
use ambfdi::record::{IoError, write_atomic};
use ambfdi::rig::Rig;
use ambfdi::simulation::{SimulationError, View};
use ambfdi::study::StudyResult;

/// Errors of building or writing a report.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The model could not be built or is unstable.
    #[error(transparent)]
    ClosedLoop(#[from] ClosedLoopError),
    /// An analysis failed.
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    /// A simulation failed.
    #[error(transparent)]
    Simulation(#[from] SimulationError),
    /// The comparison fault does not fit the rig.
    #[error(transparent)]
    Fault(#[from] FaultError),
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A file could not be written.
    #[error(transparent)]
    Io(#[from] IoError),
    /// Bad settings.
    #[error("{0}")]
    Settings(String),
}

/// Settings of a report.
///
/// | name | default | unit | range |
/// |---|---|---|---|
/// | `seed` | 1 | - | any (the short simulations) |
/// | `campbell_speeds` | 49 | - | 2..=400 |
/// | `campbell_max_factor` | 1.2 | x operating speed | > 0 |
/// | `max_frequency_hz` | 1000 | Hz | > 0 |
/// | `sweep_speeds` | 120 | - | 2..=2000 |
/// | `modes` | 6 | - | 1..=6 |
/// | `signal_seconds` | 0.1 | s | > 0, <= 10 |
/// | `noise_percent` | the rig's | % | >= 0 |
/// | `demo_fault` | sensor gain of the first z axis at 16/19 | - | faults of the rig |
/// | `view` | true | - | true, sensor |
/// | `amplitude` | 0-pk | - | 0-pk, pk-pk (vibration amplitudes) |
/// | `spectrum_max_hz` | 500 | Hz | > 0 |
/// | `spectrum_segment_s` | 0.8 | s | > 0 (Welch segments, half overlapping) |
#[derive(Debug, Clone, PartialEq)]
pub struct ReportSettings {
    /// Seed of the short simulations of the signal figures.
    pub seed: u64,
    /// Speeds of the Campbell diagram.
    pub campbell_speeds: usize,
    /// Top of the speed range of the Campbell diagram and the unbalance sweep, times the
    /// operating speed.
    pub campbell_max_factor: f64,
    /// Highest frequency of the Campbell diagram (Hz).
    pub max_frequency_hz: f64,
    /// Speeds of the unbalance sweep.
    pub sweep_speeds: usize,
    /// Mode shapes drawn.
    pub modes: usize,
    /// Length of the signal figures (s).
    pub signal_seconds: f64,
    /// Noise of the short simulations (%); the rig's when `None`.
    pub noise_percent: Option<f64>,
    /// The fault of the comparison simulation; [`default_demo_fault`] when `None`.
    pub demo_fault: Option<Vec<Fault>>,
    /// Measurement view of the simulated displacements.
    pub view: View,
    /// Vibration amplitudes 0-peak or peak-to-peak.
    pub amplitude: Amplitude,
    /// Top of the spectra's frequency axis (Hz).
    pub spectrum_max_hz: f64,
    /// Length of a segment of the averaged spectra (s).
    pub spectrum_segment_s: f64,
}

impl Default for ReportSettings {
    fn default() -> Self {
        ReportSettings {
            seed: 1,
            campbell_speeds: 49,
            campbell_max_factor: 1.2,
            max_frequency_hz: 1000.0,
            sweep_speeds: 120,
            modes: 6,
            signal_seconds: 0.1,
            noise_percent: None,
            demo_fault: None,
            view: View::True,
            amplitude: Amplitude::ZeroPeak,
            spectrum_max_hz: 500.0,
            spectrum_segment_s: 0.8,
        }
    }
}

impl ReportSettings {
    /// Check the settings.
    ///
    /// # Errors
    /// [`ReportError::Settings`] naming the setting.
    pub fn validate(&self) -> Result<(), ReportError> {
        let bad = |m: String| Err(ReportError::Settings(m));
        if !(2..=400).contains(&self.campbell_speeds) {
            return bad(format!(
                "report: campbell_speeds = {} must be 2..=400",
                self.campbell_speeds
            ));
        }
        if !(2..=2000).contains(&self.sweep_speeds) {
            return bad(format!(
                "report: sweep_speeds = {} must be 2..=2000",
                self.sweep_speeds
            ));
        }
        if !(1..=6).contains(&self.modes) {
            return bad(format!("report: modes = {} must be 1..=6", self.modes));
        }
        if !(self.campbell_max_factor.is_finite() && self.campbell_max_factor > 0.0) {
            return bad(format!(
                "report: campbell_max_factor = {} must be positive",
                self.campbell_max_factor
            ));
        }
        if !(self.max_frequency_hz.is_finite() && self.max_frequency_hz > 0.0) {
            return bad(format!(
                "report: max_frequency_hz = {} must be positive",
                self.max_frequency_hz
            ));
        }
        if !(self.signal_seconds.is_finite()
            && self.signal_seconds > 0.0
            && self.signal_seconds <= 10.0)
        {
            return bad(format!(
                "report: signal_seconds = {} must be in (0, 10] s",
                self.signal_seconds
            ));
        }
        for (name, v) in [
            ("spectrum_max_hz", self.spectrum_max_hz),
            ("spectrum_segment_s", self.spectrum_segment_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("report: {name} = {v} must be positive"));
            }
        }
        if let Some(p) = self.noise_percent.filter(|p| !(p.is_finite() && *p >= 0.0)) {
            return bad(format!("report: noise = {p} % must be >= 0"));
        }
        Ok(())
    }
}

/// A record diagnosed for the report (`ambfdi report --data`).
#[derive(Debug, Clone)]
pub struct RecordSection {
    /// The record's name (its file name).
    pub name: String,
    /// The detector's diagnosis of it.
    pub diagnosis: Diagnosis,
    /// Its first samples at the bearings, when it has the bearing channels.
    pub trace: Option<Trace>,
    /// A remark for the page (e.g. why the signals are not shown).
    pub note: Option<String>,
    /// The evidence window by window and the record's spectra.
    pub evidence: RecordEvidence,
}

/// What a report is made of.
#[derive(Debug, Clone)]
pub struct ReportInput<'a> {
    /// The rig.
    pub rig: &'a Rig,
    /// Where the rig came from (a file name or `<default rig>`).
    pub rig_source: String,
    /// The detector (the study's, a saved one, or one trained for the report).
    pub detector: &'a Detector,
    /// The study, for `reproduce --report`.
    pub study: Option<&'a StudyResult>,
    /// A diagnosed record, for `report --data`.
    pub record: Option<RecordSection>,
    /// Settings.
    pub settings: ReportSettings,
    /// The command line that made the report (shown on the page).
    pub command: String,
}

/// A report in memory: the page and its figures.
#[derive(Debug, Clone)]
pub struct Report {
    /// `index.html`.
    pub html: String,
    /// The figures (inline in the page, and each written as `name.svg` and `name.png`).
    pub figures: Vec<Figure>,
    /// The model data behind the figures.
    pub model: ModelData,
    /// The record's diagnosis as JSON (the document of `detect --json`, with the per-window
    /// values under `per_window`), when there is one.
    pub diagnosis_json: Option<String>,
}

/// A diagnosis as JSON: its typed fields, and its prose (from `Display`) as `text`.
pub fn diagnosis_json(d: &Diagnosis) -> serde_json::Value {
    let mut v = serde_json::to_value(d).unwrap_or(serde_json::Value::Null);
    if let Some(o) = v.as_object_mut() {
        o.insert("text".into(), serde_json::Value::String(d.to_string()));
    }
    v
}

/// Pretty JSON text with a trailing newline.
pub fn json_text(v: &serde_json::Value) -> String {
    let mut s = serde_json::to_string_pretty(v).unwrap_or_else(|_| "null".into());
    s.push('\n');
    s
}

/// Build a report: compute the model's data, draw every figure and write the page, in memory.
/// `progress` is called with the name of each stage.
///
/// # Errors
/// Any failure of the analyses, simulations or figures.
pub fn build_report(input: &ReportInput, progress: &dyn Fn(&str)) -> Result<Report, ReportError> {
    progress("model");
    let model = model_data(
        input.rig,
        input.detector,
        &input.settings,
        input.record.as_ref().and_then(|r| r.trace.as_ref()),
    )?;
    progress("figures");
    let (mut figures, mut notes) = model_figures(input.rig, &model, &input.settings)?;
    figures.extend(signature_figures(input.detector)?);
    if let Some(s) = input.study {
        figures.extend(study_figures(s)?);
    }
    let (record_figs, record_notes) = record_figures(input, &model)?;
    figures.extend(record_figs);
    notes.extend(record_notes);
    progress("page");
    let html = page(input, &model, &figures, &notes);
    Ok(Report {
        html,
        figures,
        model,
        diagnosis_json: input.record.as_ref().map(|r| {
            let mut v = diagnosis_json(&r.diagnosis);
            if let Some(o) = v.as_object_mut() {
                o.insert("per_window".into(), per_window_json(r));
            }
            json_text(&v)
        }),
    })
}

/// Write a report into `dir` (created if needed): every figure as SVG and PNG (copies of what the
/// page holds inline), `diagnosis.json`, then `index.html`, each file atomically. An earlier `index.html` is removed first, so that a failure
/// leaves no page pointing at a mixture of old and new figures. Returns the files written.
///
/// # Errors
/// [`ReportError::Io`] naming the file.
pub fn write_report(dir: &Path, report: &Report) -> Result<Vec<PathBuf>, ReportError> {
    let os = |path: &Path, source: std::io::Error| IoError::Os {
        path: path.display().to_string(),
        source,
    };
    let created = !dir.exists();
    std::fs::create_dir_all(dir).map_err(|e| os(dir, e))?;
    let mut written = Vec::new();
    let res = write_files(dir, report, &mut written);
    if res.is_err() && created {
        // A failed report leaves no directory of its own behind, empty or half full.
        for p in &written {
            let _ = std::fs::remove_file(p);
        }
        let _ = std::fs::remove_dir(dir);
    }
    res.map(|()| written)
}

fn write_files(dir: &Path, report: &Report, written: &mut Vec<PathBuf>) -> Result<(), ReportError> {
    let os = |path: &Path, source: std::io::Error| IoError::Os {
        path: path.display().to_string(),
        source,
    };
    let index = dir.join("index.html");
    match std::fs::remove_file(&index) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(os(&index, e).into()),
    }
    for f in &report.figures {
        for (name, bytes) in [(f.svg_file(), f.svg.as_bytes()), (f.png_file(), &f.png[..])] {
            let p = dir.join(name);
            write_atomic(&p, bytes)?;
            written.push(p);
        }
    }
    if let Some(j) = &report.diagnosis_json {
        let p = dir.join("diagnosis.json");
        write_atomic(&p, j.as_bytes())?;
        written.push(p);
    }
    write_atomic(&index, report.html.as_bytes())?;
    written.push(index);
    Ok(())
}
