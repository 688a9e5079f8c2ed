//! Active diagnosis (beyond the paper; method.md section 11): test signals on chosen AMB axes, the
//! plant, controller and amplifier rows at the test lines, per-axis estimates of the sensor gain,
//! bias current and amplifier gain with intervals, decided with physical tolerances, and a
//! signature table computed from the model that says which faults stay indistinguishable in
//! which measurement view.

mod baseline;
mod build;
mod decide;
mod speed;
mod trend;

pub use baseline::{ActiveBaseline, AxisBaseline};
pub use build::{build_active, build_active_from, simulate_active};
pub use decide::{decide, diagnose_active, estimate_of};
pub use speed::{diagnose_active_at, fit_active_at};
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
/// | `harmonics` | 3 | running-speed harmonics removed (1x .. `harmonics` x) | >= 1 |
/// | `harmonic_clearance_hz` | 1.5 | Hz: test lines this close to a removed harmonic are dropped | >= 0 |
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
    /// Running-speed harmonics (1x, 2x, ...) removed from every period at the record's speed.
    #[serde(
        default = "default_harmonics",
        skip_serializing_if = "is_default_harmonics"
    )]
    pub harmonics: usize,
    /// Test lines within this distance (Hz) of a removed harmonic are dropped for the record.
    #[serde(
        default = "default_clearance",
        skip_serializing_if = "is_default_clearance"
    )]
    pub harmonic_clearance_hz: f64,
}

fn default_harmonics() -> usize {
    3
}

fn default_clearance() -> f64 {
    1.5
}

// The defaults are left out of a detector file, so that files written before these settings
// existed keep their checksum (and read with the defaults).
fn is_default_harmonics(v: &usize) -> bool {
    *v == default_harmonics()
}

fn is_default_clearance(v: &f64) -> bool {
    *v == default_clearance()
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
            harmonics: default_harmonics(),
            harmonic_clearance_hz: default_clearance(),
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
    /// The running speed the line model and the harmonic removal were evaluated at (rpm).
    #[serde(default)]
    pub speed_rpm: f64,
    /// Test lines dropped for this record because a running-speed harmonic lies within
    /// `harmonic_clearance_hz` of them (Hz).
    #[serde(default)]
    pub dropped_lines_hz: Vec<f64>,
    /// Growth of the estimates' intervals from the dropped lines (the largest ratio, over axes and
    /// parameters, of the model-predicted standard deviation without them to that with all lines;
    /// 1 when none is dropped).
    #[serde(default = "one")]
    pub interval_growth: f64,
    /// Whether the decision is relative to a commissioned baseline (estimates then read
    /// `nominal x estimate / baseline`).
    #[serde(default)]
    pub commissioned: bool,
}

fn one() -> f64 {
    1.0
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
        if !self.dropped_lines_hz.is_empty() {
            let l: Vec<String> = self
                .dropped_lines_hz
                .iter()
                .map(|f| format!("{f:.0}"))
                .collect();
            write!(
                f,
                " {} test line{} within {} Hz of the running-speed harmonics at {:.0} rpm dropped ({} Hz; intervals x{:.3}).",
                l.len(),
                if l.len() > 1 { "s" } else { "" },
                self.settings.harmonic_clearance_hz,
                self.speed_rpm,
                l.join(", "),
                self.interval_growth
            )?;
        }
        if self.commissioned {
            write!(f, " Relative to the commissioned baseline.")?;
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
    /// The machine's commissioned healthy state, when it was commissioned.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub baseline: Option<ActiveBaseline>,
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
        Ok(LineSpectrumSink::with_harmonics(
            labels,
            period,
            self.bins.clone(),
            rate_hz,
            &self.harmonics(omega_run),
        ))
    }

    /// The running-speed harmonics removed at `omega_run` (rad/s): 1x .. `harmonics` x.
    pub fn harmonics(&self, omega_run: f64) -> Vec<f64> {
        (1..=self.settings.harmonics.max(1))
            .map(|k| k as f64 * omega_run)
            .collect()
    }

    /// Indices of the lines kept at `omega_run` (rad/s): those farther than
    /// `harmonic_clearance_hz` from every removed harmonic.
    pub fn kept_lines(&self, omega_run: f64) -> Vec<usize> {
        let clear = 2.0 * std::f64::consts::PI * self.settings.harmonic_clearance_hz;
        let h = self.harmonics(omega_run);
        (0..self.model.omega.len())
            .filter(|&l| h.iter().all(|w| (self.model.omega[l] - w).abs() > clear))
            .collect()
    }

    /// The signature table of a view.
    pub fn signature(&self, view: View) -> Option<&ActiveSignatureTable> {
        self.signatures.iter().find(|s| s.view == view)
    }
}
