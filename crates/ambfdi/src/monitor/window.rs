//! One window of a stream through the diagnosis: a fresh [`EvidenceSink`] per window (so memory
//! stays bounded by one window's sums), the window's [`Evidence`] diagnosed by
//! [`diagnose`] exactly as a record is, and the residuals the sequential test reads taken from
//! that diagnosis.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::MonitorError;
use crate::diagnosis::active::active_trend;
use crate::diagnosis::{Detector, Diagnosis, Evidence, EvidenceSettings, EvidenceSink, diagnose};
use crate::simulation::{SampleSink, SimulationError};

/// The residuals of one window the sequential test reads, by name: per network `A4c` the signed
/// relative error `(R_meas - R_pred) / R_meas` (the MSD of the window is its magnitude), and per
/// injected axis and parameter `active:z1:bias-current` the relative deviation of the
/// test-signal fit from nominal `(p_fit - p_nom) / p_nom`.
pub fn window_residuals(
    detector: &Detector,
    evidence: &Evidence,
    diagnosis: &Diagnosis,
) -> Vec<(String, f64)> {
    let mut v = Vec::new();
    if let Some(p) = &diagnosis.passive {
        for (name, d) in &p.details {
            v.push((name.clone(), 1.0 - d.ratio_mean));
        }
    }
    if let (Some(ad), Some(spectra), Some(active)) =
        (&detector.active, &evidence.spectra, &diagnosis.active)
        && let Ok(blocks) = active_trend(ad, spectra, active.view, spectra.periods.len())
    {
        for e in blocks.iter().flat_map(|b| b.estimates.iter()) {
            v.push((
                format!("active:{}:{}", e.axis.label(), e.kind.name()),
                e.deviation_percent / 100.0,
            ));
        }
    }
    v
}

/// The shift (relative) a residual's chart is tuned to, for windows of `window_s`: a network's
/// MSD threshold (%, scaled to the window as [`diagnose`] scales it), a fit's physical tolerance.
pub fn residual_shift(detector: &Detector, name: &str, window_s: f64) -> Option<f64> {
    let c = &detector.calibration;
    if let Some(t) = c.thresholds.get(name) {
        let scale = (c.window_s / window_s).sqrt();
        return Some((t * scale).max(c.floor_percent) / 100.0);
    }
    let ad = detector.active.as_ref()?;
    let s = &ad.settings;
    match name.rsplit(':').next()? {
        "sensor-gain" => Some(s.tolerance_sensor_gain),
        "bias-current" => Some(s.tolerance_bias_current),
        "amplifier-gain" => Some(s.tolerance_amplifier_gain),
        _ => None,
    }
}

/// A window done: where it lies in the stream, its evidence and its diagnosis.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct WindowDone {
    /// Index of the window (0-based, over the stream).
    pub index: u64,
    /// Its first sample (of the stream).
    pub first_sample: u64,
    /// Samples in it.
    pub samples: u64,
    /// The window's evidence.
    pub evidence: Evidence,
    /// The diagnosis of the window alone.
    pub diagnosis: Diagnosis,
    /// MSD (%) per network.
    pub msd: BTreeMap<String, f64>,
    /// The residuals of [`window_residuals`].
    pub residuals: Vec<(String, f64)>,
}

/// Cuts a stream of samples into windows and diagnoses each: a [`SampleSink`] whose channels
/// are [`WindowEvaluator::labels`]; finished windows wait in [`WindowEvaluator::take`].
pub struct WindowEvaluator {
    detector: Detector,
    available: Vec<String>,
    settings: EvidenceSettings,
    sink: EvidenceSink,
    window: u64,
    in_window: u64,
    next_sample: u64,
    first_sample: u64,
    index: u64,
    breaks: u64,
    done: Vec<WindowDone>,
    error: Option<MonitorError>,
}

impl WindowEvaluator {
    /// An evaluator for `detector` on a stream whose channels are `available`.
    ///
    /// # Errors
    /// [`MonitorError::Diagnosis`] when the stream lacks a channel the detector reads, or the
    /// window is shorter than two samples.
    pub fn new(
        detector: &Detector,
        available: &[String],
        settings: EvidenceSettings,
    ) -> Result<Self, MonitorError> {
        let sink = EvidenceSink::new(detector, available, settings)?;
        let window = (settings.window_s * settings.rate_hz).round() as u64;
        Ok(WindowEvaluator {
            detector: detector.clone(),
            available: available.to_vec(),
            settings,
            sink,
            window,
            in_window: 0,
            next_sample: 0,
            first_sample: 0,
            index: 0,
            breaks: 0,
            done: Vec::new(),
            error: None,
        })
    }

    /// The channels to feed, in order.
    pub fn labels(&self) -> &[String] {
        self.sink.labels()
    }

    /// Samples per window.
    pub fn window_samples(&self) -> u64 {
        self.window
    }

    /// The settings windows are read with.
    pub fn settings(&self) -> EvidenceSettings {
        self.settings
    }

    /// Samples still to come before the current window closes.
    pub fn to_boundary(&self) -> u64 {
        self.window - self.in_window
    }

    /// At a window boundary (no sample of the next window seen yet): the next window's index
    /// and its first sample; `None` inside a window.
    pub fn position(&self) -> Option<(u64, u64)> {
        (self.in_window == 0).then_some((self.index, self.next_sample))
    }

    /// Go on from a boundary: the next window is `index` and starts at sample `first_sample`
    /// (a resumed stream, method.md section 14.1).
    ///
    /// # Errors
    /// [`MonitorError::Settings`] inside a window.
    pub fn resume_at(&mut self, index: u64, first_sample: u64) -> Result<(), MonitorError> {
        if self.in_window != 0 {
            return Err(MonitorError::Settings(format!(
                "cannot resume at window {index}: {} samples of a window already seen",
                self.in_window
            )));
        }
        self.index = index;
        self.next_sample = first_sample;
        self.first_sample = first_sample;
        Ok(())
    }

    /// Breaks seen (each dropped the window it fell in).
    pub fn breaks(&self) -> u64 {
        self.breaks
    }

    /// The windows finished since the last call.
    ///
    /// # Errors
    /// The first failure of a window's diagnosis.
    pub fn take(&mut self) -> Result<Vec<WindowDone>, MonitorError> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        Ok(std::mem::take(&mut self.done))
    }

    fn fresh(&self) -> Result<EvidenceSink, MonitorError> {
        Ok(EvidenceSink::new(
            &self.detector,
            &self.available,
            self.settings,
        )?)
    }

    fn close(&mut self) -> Result<(), MonitorError> {
        let fresh = self.fresh()?;
        let sink = std::mem::replace(&mut self.sink, fresh);
        let evidence = sink.finish();
        let diagnosis = diagnose(&self.detector, &evidence)?;
        let msd = diagnosis
            .passive
            .as_ref()
            .map(|p| p.msd.clone())
            .unwrap_or_default();
        let residuals = window_residuals(&self.detector, &evidence, &diagnosis);
        self.done.push(WindowDone {
            index: self.index,
            first_sample: self.first_sample,
            samples: self.in_window,
            evidence,
            diagnosis,
            msd,
            residuals,
        });
        self.index += 1;
        self.in_window = 0;
        self.first_sample = self.next_sample;
        Ok(())
    }

    fn record(&mut self, r: Result<(), MonitorError>) -> Result<(), SimulationError> {
        if let Err(e) = r {
            let msg = e.to_string();
            self.error.get_or_insert(e);
            return Err(SimulationError::Settings(msg));
        }
        Ok(())
    }
}

impl SampleSink for WindowEvaluator {
    fn accept(&mut self, _k: u64, t: f64, y: &[f64]) -> Result<(), SimulationError> {
        let k = self.in_window;
        self.sink.accept(k, t, y)?;
        self.in_window += 1;
        self.next_sample += 1;
        if self.in_window == self.window {
            let r = self.close();
            self.record(r)?;
        }
        Ok(())
    }

    fn discontinuity(&mut self) -> Result<(), SimulationError> {
        self.breaks += 1;
        let r = self.fresh().map(|s| self.sink = s);
        self.record(r)?;
        self.in_window = 0;
        self.first_sample = self.next_sample;
        Ok(())
    }

    fn accept_block(
        &mut self,
        _k0: u64,
        rate: f64,
        b: usize,
        y: &[f64],
    ) -> Result<(), SimulationError> {
        let nch = y.len().checked_div(b).unwrap_or(0);
        let mut s0 = 0usize;
        let mut part = Vec::new();
        while s0 < b {
            let room = (self.window - self.in_window) as usize;
            let len = room.min(b - s0);
            part.clear();
            for c in 0..nch {
                part.extend_from_slice(&y[c * b + s0..c * b + s0 + len]);
            }
            self.sink.accept_block(self.in_window, rate, len, &part)?;
            self.in_window += len as u64;
            self.next_sample += len as u64;
            s0 += len;
            if self.in_window == self.window {
                let r = self.close();
                self.record(r)?;
            }
        }
        Ok(())
    }
}
