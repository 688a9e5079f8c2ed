//! Applying a detector to windowed correlations: MSD per network, thresholds, isolation, and the
//! estimates the passive residuals allow.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::DiagnosisError;
use super::detector::Detector;
use super::isolate::{Diagnosis, isolate};
use super::msd::{NetworkMsd, WindowValues, network_msd};
use crate::fault::FaultKind;
use crate::residual::NetworkKind;
use crate::simulation::View;

/// Student-t 97.5 % quantile for `n - 1` degrees of freedom (two-sided 95 % intervals).
fn t975(dof: usize) -> f64 {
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

/// The outcome of applying a detector to a record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    /// MSD (%) per network.
    pub msd: BTreeMap<String, f64>,
    /// The level variant (%) per network (paper Eq. 15 read literally).
    pub level: BTreeMap<String, f64>,
    /// Thresholds used (%), scaled to the window length.
    pub thresholds: BTreeMap<String, f64>,
    /// Per-network details.
    pub details: BTreeMap<String, NetworkMsd>,
    /// The diagnosis.
    pub diagnosis: Diagnosis,
    /// View assumed.
    pub view: View,
    /// Windows used.
    pub windows: usize,
    /// Window length (s).
    pub window_s: f64,
}

/// Apply a detector to windows of a record.
///
/// # Errors
/// [`DiagnosisError::Data`] when the windows lack a correlation of a network or are empty.
pub fn detect(
    detector: &Detector,
    values: &WindowValues,
    view: View,
    window_s: f64,
) -> Result<Detection, DiagnosisError> {
    if values.rows.is_empty() {
        return Err(DiagnosisError::Data(
            "no complete window to evaluate".into(),
        ));
    }
    let scale = (detector.calibration.window_s / window_s).sqrt();
    let mut msd = BTreeMap::new();
    let mut level = BTreeMap::new();
    let mut thresholds = BTreeMap::new();
    let mut details = BTreeMap::new();
    for n in &detector.networks {
        let lvl = detector
            .calibration
            .healthy_level
            .get(&n.spec.name)
            .copied()
            .unwrap_or(f64::NAN);
        let m = network_msd(n, values, lvl).map_err(DiagnosisError::Data)?;
        msd.insert(n.spec.name.clone(), m.msd_percent);
        level.insert(n.spec.name.clone(), m.level_percent);
        let t = detector.calibration.thresholds[&n.spec.name];
        thresholds.insert(
            n.spec.name.clone(),
            (t * scale).max(detector.calibration.floor_percent),
        );
        details.insert(n.spec.name.clone(), m);
    }
    let table = detector.signature(view).ok_or_else(|| {
        DiagnosisError::Data(format!(
            "the detector has no signature table for the {} view",
            view.name()
        ))
    })?;
    let mut diagnosis = isolate(&msd, &thresholds, table, 2);
    // Passive estimate of a sensor gain (true view): the controller network of the axis predicts
    // R(q,q) scaled by ks_actual/ks_nominal (method.md section 10).
    if view == View::True {
        for f in diagnosis.faults.iter_mut() {
            if f.kind != FaultKind::SensorGain {
                continue;
            }
            let net = detector.networks.iter().find(|n| {
                n.spec.kind == NetworkKind::Controller
                    && n.spec.axis.map(|a| a.label()) == Some(f.axis.clone())
            });
            let nominal = detector.axes.iter().find(|a| a.axis == f.axis);
            if let (Some(net), Some(nom)) = (net, nominal) {
                let d = &details[&net.spec.name];
                let half =
                    t975(d.windows.saturating_sub(1)) * d.ratio_sd / (d.windows as f64).sqrt();
                f.estimate = Some(nom.sensor_gain * d.ratio_mean);
                f.interval = Some([
                    nom.sensor_gain * (d.ratio_mean - half),
                    nom.sensor_gain * (d.ratio_mean + half),
                ]);
                f.unit = Some("V/m".into());
            }
        }
        let est: Vec<String> = diagnosis
            .faults
            .iter()
            .filter_map(|f| {
                let (e, i) = (f.estimate?, f.interval?);
                Some(format!(
                    "{} {}: {:.0} {} [{:.0}, {:.0}] (95 %)",
                    f.kind.name(),
                    f.axis,
                    e,
                    f.unit.clone().unwrap_or_default(),
                    i[0],
                    i[1]
                ))
            })
            .collect();
        if !est.is_empty() {
            diagnosis
                .text
                .push_str(&format!(" Estimated: {}.", est.join("; ")));
        }
    }
    if (scale - 1.0).abs() > 1e-9 {
        diagnosis.text.push_str(&format!(
            " (Thresholds scaled by sqrt({} s / {} s) from the calibration window.)",
            detector.calibration.window_s, window_s
        ));
    }
    Ok(Detection {
        msd,
        level,
        thresholds,
        details,
        diagnosis,
        view,
        windows: values.rows.len(),
        window_s,
    })
}
