//! A saved detector: networks, normalisations, definitions, calibration, signatures, the rig it
//! was trained for (and its hash), training settings and seed, and the tool version; with a
//! checksum so that a truncated or edited file is refused.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::signature::SignatureTable;
use crate::residual::{CorrRef, TrainedNetwork, TrainingSettings};
use crate::rig::{Rig, fingerprint};
use crate::simulation::View;

/// The file format's name.
pub const DETECTOR_FORMAT: &str = "ambfdi-detector";
/// The file format's version.
pub const DETECTOR_FORMAT_VERSION: u32 = 2;

/// Errors loading a detector.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DetectorError {
    /// Not JSON, truncated, or missing fields.
    #[error("the detector file is corrupt or truncated: {0}")]
    Corrupt(String),
    /// Another format or version.
    #[error("{0}")]
    Format(String),
    /// The checksum does not match the content.
    #[error(
        "the detector file was edited or damaged after it was written (checksum {stored} stored, {actual} computed)"
    )]
    Checksum {
        /// Stored checksum.
        stored: String,
        /// Checksum of the content.
        actual: String,
    },
    /// The detector does not fit a rig or data.
    #[error("{0}")]
    Mismatch(String),
}

/// One healthy calibration record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrationRecord {
    /// Noise level (%).
    pub noise_percent: f64,
    /// Seed of the simulation.
    pub seed: u64,
    /// Which unbalance it used (`nominal` or `random k`).
    pub unbalance: String,
    /// MSD (%) per network.
    pub msd: BTreeMap<String, f64>,
}

/// Thresholds and what they were calibrated on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// Sample rate of the calibration records (Hz); data must match it.
    pub rate_hz: f64,
    /// Window length (s).
    pub window_s: f64,
    /// Windows per record.
    pub windows: usize,
    /// Margin on the largest healthy MSD.
    pub margin: f64,
    /// Lowest threshold (%).
    pub floor_percent: f64,
    /// The healthy records.
    pub records: Vec<CalibrationRecord>,
    /// Threshold (%) per network: `max(margin * max healthy MSD, floor)`.
    pub thresholds: BTreeMap<String, f64>,
    /// Healthy output level per network at the nominal operating point (for the level variant).
    pub healthy_level: BTreeMap<String, f64>,
    /// Thresholds at speeds across the band (healthy records at each, its corners included); a
    /// record between two of them takes the larger (empty: `thresholds` at every speed).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub band: Vec<SpeedThresholds>,
}

/// Thresholds calibrated at one speed of the band.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpeedThresholds {
    /// Speed (rpm).
    pub rpm: f64,
    /// Threshold (%) per network.
    pub thresholds: BTreeMap<String, f64>,
}

impl Calibration {
    /// The threshold (%) of a network at `rpm`: at a calibrated speed (within 2 % of the band's
    /// step) its own, between two the larger of theirs, outside the band's calibrated speeds the
    /// nearest; `thresholds` without a band calibration.
    pub fn threshold_at(&self, name: &str, rpm: f64) -> Option<f64> {
        let base = self.thresholds.get(name).copied();
        if self.band.is_empty() || !rpm.is_finite() {
            return base;
        }
        let at = |s: &SpeedThresholds| s.thresholds.get(name).copied();
        // A measured speed (keyphasor) is a calibrated one within 2 % of the band's step.
        let step = self
            .band
            .windows(2)
            .map(|w| (w[1].rpm - w[0].rpm).abs())
            .fold(f64::INFINITY, f64::min);
        let snap = if step.is_finite() { 0.02 * step } else { 1e-6 };
        if let Some(s) = self
            .band
            .iter()
            .filter(|s| (s.rpm - rpm).abs() <= snap)
            .min_by(|a, b| (a.rpm - rpm).abs().total_cmp(&(b.rpm - rpm).abs()))
        {
            return at(s).or(base);
        }
        let lo = self
            .band
            .iter()
            .filter(|s| s.rpm < rpm)
            .max_by(|a, b| a.rpm.total_cmp(&b.rpm));
        let hi = self
            .band
            .iter()
            .filter(|s| s.rpm > rpm)
            .min_by(|a, b| a.rpm.total_cmp(&b.rpm));
        [lo, hi]
            .into_iter()
            .flatten()
            .filter_map(at)
            .reduce(f64::max)
            .or(base)
    }
}

/// Nominal parameters of an AMB axis (for estimates).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AxisNominal {
    /// Axis label.
    pub axis: String,
    /// ks (V/m).
    pub sensor_gain: f64,
    /// ib (A).
    pub bias_current: f64,
    /// kp (A/V).
    pub amplifier_gain: f64,
}

/// A trained detector.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Detector {
    /// [`DETECTOR_FORMAT`].
    pub format: String,
    /// [`DETECTOR_FORMAT_VERSION`].
    pub format_version: u32,
    /// ambfdi version that wrote it.
    pub tool_version: String,
    /// Rig name.
    pub rig_name: String,
    /// Fingerprint of the rig.
    pub rig_hash: String,
    /// The rig the detector was trained for.
    pub rig: Rig,
    /// Measured signals.
    pub measured: Vec<String>,
    /// Training settings (seed included).
    pub training: TrainingSettings,
    /// Nominal parameters of the AMB axes.
    pub axes: Vec<AxisNominal>,
    /// Trained networks.
    pub networks: Vec<TrainedNetwork>,
    /// Thresholds.
    pub calibration: Calibration,
    /// Fault signatures, one table per view.
    pub signatures: Vec<SignatureTable>,
    /// Active diagnosis by test-signal injection, when the detector was trained with it.
    #[serde(default)]
    pub active: Option<super::active::ActiveDetector>,
    /// RMS of each channel the detector reads, on the healthy model at its nominal excitation
    /// (30 % noise), in the true view: the reference of the records' plausibility check.
    pub expected_rms: BTreeMap<String, f64>,
    /// Fingerprint of everything above.
    pub checksum: String,
}

impl Detector {
    /// The checksum of the content (the `checksum` field blank).
    fn content_checksum(&self) -> String {
        let mut copy = self.clone();
        copy.checksum = String::new();
        fingerprint(serde_json::to_string(&copy).unwrap_or_default().as_bytes())
    }

    /// Seal the detector (set the checksum).
    pub fn seal(&mut self) {
        self.checksum = self.content_checksum();
    }

    /// Serialise (sealed) to pretty JSON.
    pub fn to_json(&self) -> String {
        let mut d = self.clone();
        d.seal();
        let mut s = serde_json::to_string_pretty(&d).unwrap_or_default();
        s.push('\n');
        s
    }

    /// Parse and verify a detector file's text.
    ///
    /// # Errors
    /// [`DetectorError`] for corrupt JSON, another format or version, or a checksum mismatch.
    pub fn from_json(text: &str) -> Result<Detector, DetectorError> {
        let v: serde_json::Value =
            serde_json::from_str(text).map_err(|e| DetectorError::Corrupt(e.to_string()))?;
        if v.get("format").and_then(|f| f.as_str()) != Some(DETECTOR_FORMAT) {
            return Err(DetectorError::Format(format!(
                "not an ambfdi detector file (expected \"format\": \"{DETECTOR_FORMAT}\")"
            )));
        }
        let ver = v
            .get("format_version")
            .and_then(|f| f.as_u64())
            .unwrap_or(0);
        if ver != DETECTOR_FORMAT_VERSION as u64 {
            return Err(DetectorError::Format(format!(
                "detector format version {ver}; this ambfdi reads version {DETECTOR_FORMAT_VERSION}"
            )));
        }
        let d: Detector =
            serde_json::from_value(v).map_err(|e| DetectorError::Corrupt(e.to_string()))?;
        if d.rig.hash() != d.rig_hash {
            return Err(DetectorError::Corrupt(format!(
                "the stored rig's hash {} differs from the recorded {}",
                d.rig.hash(),
                d.rig_hash
            )));
        }
        let actual = d.content_checksum();
        if actual != d.checksum {
            return Err(DetectorError::Checksum {
                stored: d.checksum.clone(),
                actual,
            });
        }
        for n in &d.networks {
            n.model
                .validate()
                .map_err(|e| DetectorError::Corrupt(format!("network {}: {e}", n.spec.name)))?;
            if n.model.n_inputs() != n.spec.inputs.len() {
                return Err(DetectorError::Corrupt(format!(
                    "network {}: {} inputs defined, the model takes {}",
                    n.spec.name,
                    n.spec.inputs.len(),
                    n.model.n_inputs()
                )));
            }
            if !d.calibration.thresholds.contains_key(&n.spec.name) {
                return Err(DetectorError::Corrupt(format!(
                    "network {} has no threshold",
                    n.spec.name
                )));
            }
        }
        Ok(d)
    }

    /// Every correlation the networks read, without repetition.
    pub fn correlations(&self) -> Vec<CorrRef> {
        let mut v: Vec<CorrRef> = Vec::new();
        for n in &self.networks {
            for c in n.spec.correlations() {
                if !v.contains(&c) {
                    v.push(c);
                }
            }
        }
        v
    }

    /// Every channel the networks read, in first-use order.
    pub fn channels(&self) -> Vec<String> {
        let mut v: Vec<String> = Vec::new();
        for c in self.correlations() {
            for l in [c.a, c.b] {
                if !v.contains(&l) {
                    v.push(l);
                }
            }
        }
        v
    }

    /// The speed band (rpm) the detector covers: its training range.
    pub fn speed_band(&self) -> [f64; 2] {
        self.training.speed_range(&self.rig)
    }

    /// The lowest sample rate (Hz) at which a record resolves what the detector reads: four times
    /// its highest test line (so the lines sit well below the Nyquist frequency and the replayed
    /// controller and the velocity stencil stay within their `(w h)^4` error at them), and at
    /// least 2 kHz for the passive networks.
    pub fn min_rate_hz(&self) -> f64 {
        let top = self
            .active
            .as_ref()
            .and_then(|a| {
                let period_s = a.design.period as f64 / a.design.rate_hz;
                a.bins.iter().max().map(|m| *m as f64 / period_s)
            })
            .unwrap_or(0.0);
        (4.0 * top).max(2000.0)
    }

    /// Every channel a record should hold: the networks' and the test-signal rows'.
    pub fn record_channels(&self) -> Vec<String> {
        let mut v = self.channels();
        if let Some(a) = &self.active {
            for c in a.channels() {
                if !v.contains(&c) {
                    v.push(c);
                }
            }
        }
        v
    }

    /// The signature table of a view.
    pub fn signature(&self, view: View) -> Option<&SignatureTable> {
        self.signatures.iter().find(|s| s.view == view)
    }

    /// A network by name.
    pub fn network(&self, name: &str) -> Option<&TrainedNetwork> {
        self.networks.iter().find(|n| n.spec.name == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_record_between_calibrated_speeds_takes_the_larger_threshold() {
        let band = |rpm: f64, t: f64| SpeedThresholds {
            rpm,
            thresholds: BTreeMap::from([("A4".to_string(), t)]),
        };
        let c = Calibration {
            rate_hz: 1e4,
            window_s: 4.0,
            windows: 8,
            margin: 3.0,
            floor_percent: 0.5,
            records: vec![],
            thresholds: BTreeMap::from([("A4".to_string(), 0.5)]),
            healthy_level: BTreeMap::new(),
            band: vec![band(2700.0, 17.0), band(2850.0, 1.6), band(3000.0, 0.5)],
        };
        assert_eq!(c.threshold_at("A4", 3000.0), Some(0.5));
        // A keyphasor's 2999.9 rpm is the calibrated 3000 rpm.
        assert_eq!(c.threshold_at("A4", 2999.9), Some(0.5));
        assert_eq!(c.threshold_at("A4", 2900.0), Some(1.6));
        assert_eq!(c.threshold_at("A4", 2750.0), Some(17.0));
        assert_eq!(c.threshold_at("A4", 2600.0), Some(17.0));
        assert_eq!(c.threshold_at("A4", 3100.0), Some(0.5));
        assert_eq!(c.threshold_at("A1", 3100.0), None);
    }
}
