//! Simulated records reduced to windowed correlations: what calibration, the study and the tests
//! feed the detector.

use serde::{Deserialize, Serialize};

use super::DiagnosisError;
use super::detector::Detector;
use super::evidence::{Evidence, EvidenceSettings, EvidenceSink, channel_labels, channel_pairs};
use super::msd::WindowValues;
use crate::correlation::WindowedCorrelation;
use crate::residual::CorrRef;
use crate::rig::Rig;
use crate::simulation::{Derivation, DerivingSink, RunOptions, SimulationPlan, View, run};

/// How to simulate a record.
///
/// | name | default | unit | range |
/// |---|---|---|---|
/// | `rate_hz` | 10000 | Hz | > 0 |
/// | `window_s` | 4 | s | > 0 |
/// | `windows` | 8 | - | >= 1 |
/// | `seed` | 1 | - | any |
/// | `view` | true | - | true, sensor |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RecordSettings {
    /// Sample rate (Hz).
    pub rate_hz: f64,
    /// Window (s).
    pub window_s: f64,
    /// Number of windows.
    pub windows: usize,
    /// Seed.
    pub seed: u64,
    /// Measurement view.
    pub view: View,
}

impl Default for RecordSettings {
    fn default() -> Self {
        RecordSettings {
            rate_hz: 10_000.0,
            window_s: 4.0,
            windows: 8,
            seed: 1,
            view: View::True,
        }
    }
}

impl RecordSettings {
    /// Samples per window, after checking the settings describe a record.
    fn window_samples(&self) -> Result<u64, DiagnosisError> {
        if !(self.window_s.is_finite() && self.window_s > 0.0 && self.windows >= 1) {
            return Err(DiagnosisError::Settings(format!(
                "a record needs windows >= 1 of positive length (got {} of {} s)",
                self.windows, self.window_s
            )));
        }
        Ok((self.window_s * self.rate_hz).round() as u64)
    }

    /// Simulate `lead` samples then the record's windows from a stationary start into `sink`.
    fn run(
        &self,
        plan: &SimulationPlan,
        lead: u64,
        sink: &mut dyn crate::simulation::SampleSink,
    ) -> Result<(), DiagnosisError> {
        let n = self.window_samples()? * self.windows as u64;
        let options = RunOptions {
            seed: self.seed,
            n_samples: lead + n,
            stationary_start: true,
        };
        run(plan, options, sink, &mut |_| {})?;
        Ok(())
    }
}

/// Simulate a record of a (possibly faulty) rig and return its windowed correlations.
///
/// # Errors
/// An unstable loop, bad settings, or a simulation failure.
pub fn simulate_windows(
    rig: &Rig,
    correlations: &[CorrRef],
    s: &RecordSettings,
) -> Result<WindowValues, DiagnosisError> {
    simulate_windows_with(rig, correlations, s, &[])
}

/// As [`simulate_windows`], with test signals added to the amplifier commands of their axes.
///
/// # Errors
/// As [`simulate_windows`].
pub fn simulate_windows_with(
    rig: &Rig,
    correlations: &[CorrRef],
    s: &RecordSettings,
    signals: &[crate::excitation::TestSignal],
) -> Result<WindowValues, DiagnosisError> {
    let window = s.window_samples()?;
    let cl = rig.closed_loop()?;
    let labels = channel_labels(correlations);
    let plan =
        SimulationPlan::with_injection(&cl, &rig.excitation, &labels, s.view, s.rate_hz, signals)?;
    let pairs = channel_pairs(&labels, correlations)?;
    let mut acc = WindowedCorrelation::new(labels, pairs, window)?;
    s.run(&plan, 0, &mut acc)?;
    Ok(WindowValues {
        correlations: correlations.to_vec(),
        rows: acc.windows.iter().map(|w| w.values.clone()).collect(),
    })
}

/// Simulate a record of a (possibly faulty) rig as a detector reads it: its networks' channels
/// and, when the detector has test signals, the signals injected and their channels; reduced to
/// the evidence [`super::diagnose`] takes, through the same sink a recorded file goes through.
///
/// # Errors
/// An unstable loop, bad settings, or a simulation failure.
pub fn simulate_evidence(
    detector: &Detector,
    rig: &Rig,
    s: &RecordSettings,
) -> Result<Evidence, DiagnosisError> {
    s.window_samples()?;
    let cl = rig.closed_loop()?;
    let signals = detector
        .active
        .as_ref()
        .map(|a| a.design.signals.clone())
        .unwrap_or_default();
    let mut labels = detector.record_channels();
    if labels.is_empty() {
        labels = detector.channels();
    }
    let settings = EvidenceSettings {
        view: s.view,
        window_s: s.window_s,
        rate_hz: s.rate_hz,
        // A simulated record runs at its rig's speed; say so when it is not the detector's.
        speed_rpm: ((rig.speed - detector.rig.speed).abs() > 1e-9 * detector.rig.speed)
            .then(|| rig.speed_rpm()),
    };
    let mut sink = EvidenceSink::new(detector, &labels, settings)?;
    let plan = SimulationPlan::with_injection(
        &cl,
        &rig.excitation,
        sink.labels(),
        s.view,
        s.rate_hz,
        &signals,
    )?;
    s.run(&plan, 0, &mut sink)?;
    Ok(sink.finish())
}

/// As [`simulate_windows_with`], through the path a recorded machine takes: the sensor outputs
/// (and probes) are simulated, and the displacements, velocities and controller states are
/// derived from them as from a real record (`simulation::Derivation`), so that thresholds
/// calibrated on these windows hold for derived signals.
///
/// # Errors
/// As [`simulate_windows_with`], and a channel the physical signals cannot give.
pub fn simulate_windows_derived(
    rig: &Rig,
    correlations: &[CorrRef],
    s: &RecordSettings,
    signals: &[crate::excitation::TestSignal],
) -> Result<WindowValues, DiagnosisError> {
    let window = s.window_samples()?;
    let cl = rig.closed_loop()?;
    let labels = channel_labels(correlations);
    // The physical signals: every AMB axis's sensor output, and probes for the other DOFs read.
    let mut sim_labels: Vec<String> = cl
        .axes()
        .iter()
        .map(|a| format!("sensor:{}", a.id))
        .collect();
    let mut inputs = sim_labels.clone();
    for l in &labels {
        let is_dof = cl.state_index(l).is_some_and(|i| i < cl.n_dof());
        let is_axis = cl.axes().iter().any(|a| a.id.label() == *l);
        if is_dof && !is_axis {
            sim_labels.push(format!("displacement:{l}"));
            inputs.push(l.clone());
        }
    }
    let plan = Derivation::plan(&cl, &inputs, &labels, s.rate_hz)?;
    let pairs = channel_pairs(&labels, correlations)?;
    let mut acc = WindowedCorrelation::new(labels, pairs, window)?;
    let lead = plan.discard() as u64 + 4;
    let sim = SimulationPlan::with_injection(
        &cl,
        &rig.excitation,
        &sim_labels,
        s.view,
        s.rate_hz,
        signals,
    )?;
    {
        let mut sink = DerivingSink::new(plan, &mut acc);
        s.run(&sim, lead, &mut sink)?;
        sink.finish()?;
    }
    acc.finish();
    Ok(WindowValues {
        correlations: correlations.to_vec(),
        rows: acc.windows.iter().map(|w| w.values.clone()).collect(),
    })
}
