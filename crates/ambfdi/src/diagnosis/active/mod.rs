//! Active diagnosis (beyond the paper; method.md section 11): test signals on chosen AMB axes, the
//! plant, controller and amplifier rows at the test lines, per-axis estimates of the sensor gain,
//! bias current and amplifier gain with intervals, decided with physical tolerances, and a
//! signature table computed from the model that says which faults stay indistinguishable in
//! which measurement view.

mod build;
mod decide;
mod trend;

pub use build::{build_active, build_active_from, simulate_active};
pub use decide::{decide, diagnose_active};
pub use trend::{ActiveBlock, BlockEstimate, active_trend};

use serde::{Deserialize, Serialize};

use super::verdict::{DiagnosedFault, Status};
use crate::analysis::InjectionDesign;
use crate::bearing::AxisId;
use crate::correlation::LineSpectrumSink;
use crate::fault::{Fault, FaultKind};
use crate::residual::active::{AxisFit, LineModel, LineNoise, active_channels};
use crate::simulation::{ChannelKind, View};

/// Decision settings of active diagnosis.
///
/// | name | default | unit | range |
/// |---|---|---|---|
/// | `tolerance_sensor_gain` | 0.01 | relative | > 0 |
/// | `tolerance_bias_current` | 0.03 | relative | > 0 |
/// | `tolerance_amplifier_gain` | 0.03 | relative | > 0 |
/// | `significance` | 4 | standard deviations | > 0 |
/// | `misfit` | 25 | whitened chi-square improvement a plant hypothesis needs | > 0 |
/// | `distinguish` | 9 | chi-square difference that tells two hypotheses apart | > 0 |
///
/// Faults are decided on physical tolerances (method.md section 11: |d ib| > 3 %, |d ks| > 1 %),
/// not on a percentile taken at one noise level, and must also be significant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActiveSettings {
    /// Relative change of ks that counts as a fault.
    pub tolerance_sensor_gain: f64,
    /// Relative change of ib that counts as a fault.
    pub tolerance_bias_current: f64,
    /// Relative change of kp that counts as a fault.
    pub tolerance_amplifier_gain: f64,
    /// The change must also exceed this many standard deviations.
    pub significance: f64,
    /// A plant-row hypothesis must lower the whitened chi-square by this much.
    pub misfit: f64,
    /// Hypotheses closer than this in chi-square cannot be told apart.
    pub distinguish: f64,
}

impl Default for ActiveSettings {
    fn default() -> Self {
        ActiveSettings {
            tolerance_sensor_gain: 0.01,
            tolerance_bias_current: 0.03,
            tolerance_amplifier_gain: 0.03,
            significance: 4.0,
            misfit: 25.0,
            distinguish: 9.0,
        }
    }
}

/// The findings at one axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AxisFinding {
    /// The axis.
    pub axis: AxisId,
    /// The fits.
    pub fit: AxisFit,
    /// Fault kinds found at the axis (several: ambiguous).
    pub kinds: Vec<FaultKind>,
    /// One estimate per kind.
    pub faults: Vec<DiagnosedFault>,
    /// Parameter fits beyond their tolerance (relative deviation %, tolerance %).
    pub exceeded: Vec<super::verdict::Exceedance>,
}

/// The outcome of active diagnosis of a record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActiveDiagnosis {
    /// Verdict of the test-signal rows alone (healthy, fault or ambiguous).
    pub status: Status,
    /// Faults found (an ambiguous axis lists every candidate, each with its estimate).
    pub faults: Vec<DiagnosedFault>,
    /// Per-axis findings.
    pub axes: Vec<AxisFinding>,
    /// Whole periods of the test signal used.
    pub periods: usize,
    /// The view the record was read in.
    pub view: View,
    /// The decision settings used.
    pub settings: ActiveSettings,
}

impl std::fmt::Display for ActiveDiagnosis {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let axes: Vec<String> = self.axes.iter().map(|a| a.axis.label()).collect();
        if self.faults.is_empty() {
            write!(
                f,
                "Active: no sensor-gain, bias-current or amplifier-gain fault at {} (tolerances {:.0} %, {:.0} %, {:.0} %, {} sigma).",
                axes.join(", "),
                100.0 * self.settings.tolerance_sensor_gain,
                100.0 * self.settings.tolerance_bias_current,
                100.0 * self.settings.tolerance_amplifier_gain,
                self.settings.significance
            )?;
        } else {
            let found: Vec<String> = self.faults.iter().map(|x| x.to_string()).collect();
            write!(f, "Active: {}.", found.join("; "))?;
        }
        for a in self.axes.iter().filter(|a| a.kinds.len() > 1) {
            let kinds: Vec<&str> = a.kinds.iter().map(|k| k.words()).collect();
            write!(
                f,
                " At {} the test signal cannot tell apart {} in the {} view.",
                a.axis,
                kinds.join(" and "),
                self.view.name()
            )?;
        }
        Ok(())
    }
}

/// One candidate fault of the active signature table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActiveSignatureEntry {
    /// The test fault.
    pub test_fault: Fault,
    /// Kind.
    pub kind: FaultKind,
    /// Axis.
    pub axis: AxisId,
    /// What noise-free active diagnosis of the fault concludes (with the healthy noise of a window).
    pub found: Vec<DiagnosedFault>,
    /// The other faults the diagnosis cannot tell it from.
    pub indistinguishable_from: Vec<DiagnosedFault>,
}

/// Model-computed active signatures for one view.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActiveSignatureTable {
    /// The view.
    pub view: View,
    /// Entries.
    pub entries: Vec<ActiveSignatureEntry>,
}

/// Everything active diagnosis needs, stored in a detector.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ActiveDetector {
    /// The designed test signals.
    pub design: InjectionDesign,
    /// Line bins (all signals).
    pub bins: Vec<usize>,
    /// The nominal model at the lines.
    pub model: LineModel,
    /// Healthy residual variances of one calibration window (30 % noise), for model signatures.
    pub noise: LineNoise,
    /// Calibration window (s).
    pub window_s: f64,
    /// Decision settings.
    pub settings: ActiveSettings,
    /// Model-computed signatures, one table per view.
    pub signatures: Vec<ActiveSignatureTable>,
}

impl ActiveDetector {
    /// Channels a record must hold.
    pub fn channels(&self) -> Vec<String> {
        let inj: Vec<AxisId> = self.design.signals.iter().map(|s| s.axis).collect();
        active_channels(&self.model, &inj)
    }

    /// Channels without which active diagnosis cannot run (the coil currents are optional).
    pub fn required_channels(&self) -> Vec<String> {
        self.channels()
            .into_iter()
            .filter(|c| ChannelKind::of(c) != Some(ChannelKind::CoilCurrent))
            .collect()
    }

    /// A sink that collects the line spectra of a record whose channels are `labels`, sampled at
    /// `rate_hz` (the test signal's period must be a whole number of its samples).
    ///
    /// # Errors
    /// [`super::DiagnosisError::Data`] when the period is not a whole number of samples at that rate, or
    /// a test line is not below the record's Nyquist frequency.
    pub fn sink(
        &self,
        labels: Vec<String>,
        rate_hz: f64,
        omega_run: f64,
    ) -> Result<LineSpectrumSink, super::DiagnosisError> {
        let period_s = self.design.period as f64 / self.design.rate_hz;
        let n = period_s * rate_hz;
        let period = n.round() as usize;
        if (n - period as f64).abs() > 1e-6 * n.max(1.0) || period < 2 {
            return Err(super::DiagnosisError::Data(format!(
                "the test signal's period of {period_s} s is not a whole number of samples at {rate_hz} Hz ({n} samples)"
            )));
        }
        let top = self.bins.iter().copied().max().unwrap_or(0);
        if 2 * top >= period {
            return Err(super::DiagnosisError::Data(format!(
                "the highest test line, {} Hz, is not below the Nyquist frequency of a record at {rate_hz} Hz",
                top as f64 / period_s
            )));
        }
        Ok(LineSpectrumSink::new(
            labels,
            period,
            self.bins.clone(),
            rate_hz,
            omega_run,
        ))
    }

    /// The signature table of a view.
    pub fn signature(&self, view: View) -> Option<&ActiveSignatureTable> {
        self.signatures.iter().find(|s| s.view == view)
    }
}
