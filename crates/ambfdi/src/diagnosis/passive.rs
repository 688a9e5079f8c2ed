//! The passive evidence of a record: the MSD of every network over its windows against the
//! thresholds (scaled to the window length), isolation on the signature table of the view, and
//! the sensor-gain estimate the controller networks allow in the true view (method.md section 10).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::DiagnosisError;
use super::detector::Detector;
use super::isolate::{Isolation, isolate};
use super::msd::{NetworkMsd, WindowValues, network_msd};
use super::verdict::{DiagnosedFault, Estimate, Source};
use crate::fault::{FaultKind, Location};
use crate::residual::NetworkKind;
use crate::simulation::View;

/// Student-t 97.5 % quantile for `dof` degrees of freedom (two-sided 95 % intervals).
pub fn t975(dof: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    if dof == 0 {
        f64::NAN
    } else if dof <= 30 {
        T[dof - 1]
    } else {
        1.96
    }
}

/// The passive networks' numbers for one record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PassiveEvidence {
    /// MSD (%) per network.
    pub msd: BTreeMap<String, f64>,
    /// The level variant (%) per network (paper Eq. 15 read literally).
    pub level: BTreeMap<String, f64>,
    /// Thresholds used (%), scaled to the window length.
    pub thresholds: BTreeMap<String, f64>,
    /// Per-network details.
    pub details: BTreeMap<String, NetworkMsd>,
    /// Windows used.
    pub windows: usize,
    /// Window length (s).
    pub window_s: f64,
}

/// Apply the networks of a detector to the windows of a record and isolate.
///
/// # Errors
/// [`DiagnosisError::Data`] when the windows lack a correlation of a network or are empty, or the
/// detector has no signature table for the view.
pub fn passive(
    detector: &Detector,
    values: &WindowValues,
    view: View,
    window_s: f64,
) -> Result<(PassiveEvidence, Isolation), DiagnosisError> {
    passive_at(detector, values, view, window_s, detector.rig.speed_rpm())
}

/// As [`passive`] for a record at `rpm`: the thresholds calibrated at that speed of the band.
///
/// # Errors
/// As [`passive`].
pub fn passive_at(
    detector: &Detector,
    values: &WindowValues,
    view: View,
    window_s: f64,
    rpm: f64,
) -> Result<(PassiveEvidence, Isolation), DiagnosisError> {
    if values.rows.is_empty() {
        return Err(DiagnosisError::Data(
            "no complete window to evaluate".into(),
        ));
    }
    let scale = (detector.calibration.window_s / window_s).sqrt();
    let mut ev = PassiveEvidence {
        msd: BTreeMap::new(),
        level: BTreeMap::new(),
        thresholds: BTreeMap::new(),
        details: BTreeMap::new(),
        windows: values.rows.len(),
        window_s,
    };
    for n in &detector.networks {
        let name = &n.spec.name;
        let lvl = detector
            .calibration
            .healthy_level
            .get(name)
            .copied()
            .unwrap_or(f64::NAN);
        let m = network_msd(n, values, lvl).map_err(DiagnosisError::Data)?;
        ev.msd.insert(name.clone(), m.msd_percent);
        ev.level.insert(name.clone(), m.level_percent);
        let t = detector
            .calibration
            .threshold_at(name, rpm)
            .unwrap_or(detector.calibration.thresholds[name]);
        ev.thresholds.insert(
            name.clone(),
            (t * scale).max(detector.calibration.floor_percent),
        );
        ev.details.insert(name.clone(), m);
    }
    let table = detector.signature(view).ok_or_else(|| {
        DiagnosisError::Data(format!(
            "the detector has no signature table for the {} view",
            view.name()
        ))
    })?;
    let mut iso = isolate(&ev.msd, &ev.thresholds, table, 2);
    if view == View::True {
        for f in iso.explanations.iter_mut().flatten() {
            if f.kind == FaultKind::SensorGain {
                f.estimate = sensor_gain_estimate(detector, &ev, f);
            }
        }
    }
    Ok((ev, iso))
}

/// True view: the controller network of the axis predicts R(q,q) scaled by ks_actual/ks_nominal
/// (method.md section 10), so the mean ratio over windows estimates the sensor gain.
fn sensor_gain_estimate(
    detector: &Detector,
    ev: &PassiveEvidence,
    f: &DiagnosedFault,
) -> Option<Estimate> {
    let Location::Axis(axis) = f.location else {
        return None;
    };
    let net = detector
        .networks
        .iter()
        .find(|n| n.spec.kind == NetworkKind::Controller && n.spec.axis == Some(axis))?;
    let nominal = detector.axes.iter().find(|a| a.axis == axis.label())?;
    let d = ev.details.get(&net.spec.name)?;
    let half = t975(d.windows.saturating_sub(1)) * d.ratio_sd / (d.windows as f64).sqrt();
    let ks = nominal.sensor_gain;
    Some(Estimate {
        value: ks * d.ratio_mean,
        interval: [ks * (d.ratio_mean - half), ks * (d.ratio_mean + half)],
        unit: FaultKind::SensorGain.unit(),
        source: Source::Passive,
    })
}
