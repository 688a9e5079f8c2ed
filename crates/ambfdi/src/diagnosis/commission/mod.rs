//! Commissioning (beyond the paper; issue 12): the machine's healthy state learned from its own
//! healthy records. Per axis the baseline of every parameter the test-signal rows estimate, with
//! its interval; the networks' thresholds recalibrated on those records together with the model's;
//! a loud warning, naming the axis, when a baseline is beyond physical tolerance of the model (the
//! records were not healthy, or the model is far off). Diagnosis with the commissioned detector
//! reports faults as changes from this state, in absolute units (`nominal x estimate / baseline`).

mod update;

pub use update::{FIT_NAMES, FitParameter, FittedParameter, ModelUpdate, update_model};

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::DiagnosisError;
use super::active::{ActiveBaseline, AxisBaseline, estimate_of, fit_active_at};
use super::detector::{CalibrationRecord, Detector};
use super::evidence::Evidence;
use super::msd::network_msd;
use crate::fault::FaultKind;
use crate::residual::active::{AxisFit, Estimate};
use crate::rig::rpm_to_rad_s;
use crate::simulation::View;

/// Settings of commissioning.
///
/// | name | default | unit | range |
/// |---|---|---|---|
/// | `tolerance_bias_current` | 0.10 | relative | > 0 |
/// | `tolerance_sensor_gain` | 0.05 | relative | > 0 |
/// | `tolerance_amplifier_gain` | 0.10 | relative | > 0 |
/// | `margin` | 3 | factor on the largest MSD of the healthy records | >= 1 |
///
/// The tolerances are what a healthy machine may differ from its model by (a model a few per cent
/// off moves the bias-current fit by about as much); a baseline beyond them warns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CommissionSettings {
    /// Largest healthy deviation of the bias current from the model's.
    pub tolerance_bias_current: f64,
    /// Largest healthy deviation of the sensor gain.
    pub tolerance_sensor_gain: f64,
    /// Largest healthy deviation of the amplifier gain.
    pub tolerance_amplifier_gain: f64,
    /// Factor on the largest MSD of the healthy records.
    pub margin: f64,
    /// Model parameters fitted to the healthy injected records before the baseline (none: the
    /// baseline absorbs the model's error).
    pub fit: Vec<FitParameter>,
}

impl Default for CommissionSettings {
    fn default() -> Self {
        CommissionSettings {
            tolerance_bias_current: 0.10,
            tolerance_sensor_gain: 0.05,
            tolerance_amplifier_gain: 0.10,
            margin: 3.0,
            fit: vec![],
        }
    }
}

/// One commissioned parameter of one axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BaselineEntry {
    /// Axis label.
    pub axis: String,
    /// `bias_current`, `sensor_gain`, `amplifier_gain`, `kz`, `input_gain`.
    pub parameter: String,
    /// Estimate (SI).
    pub estimate: f64,
    /// 95 % interval.
    pub interval: [f64; 2],
    /// Unit.
    pub unit: String,
    /// The model's value, when it has one.
    pub nominal: Option<f64>,
}

/// A baseline far from the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CommissionWarning {
    /// Axis label (or network name for a passive residual).
    pub axis: String,
    /// Parameter or network.
    pub parameter: String,
    /// What was found.
    pub message: String,
}

impl std::fmt::Display for CommissionWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "WARNING at {}: {}", self.axis, self.message)
    }
}

/// The outcome of commissioning.
#[derive(Debug, Clone)]
pub struct Commissioning {
    /// The commissioned detector (sealed).
    pub detector: Detector,
    /// Per axis and parameter.
    pub baseline: Vec<BaselineEntry>,
    /// Thresholds (%) per network after recalibration.
    pub thresholds: BTreeMap<String, f64>,
    /// Records used.
    pub records: usize,
    /// Loud warnings.
    pub warnings: Vec<CommissionWarning>,
    /// Model updating, when asked for.
    pub update: Option<ModelUpdate>,
}

/// Inverse-variance mean of estimates, its standard deviation widened by the scatter between
/// records when they disagree more than their own deviations allow (Birge ratio).
fn combine(v: &[Estimate]) -> Estimate {
    let w: Vec<f64> = v.iter().map(|e| 1.0 / e.sd.max(1e-300).powi(2)).collect();
    let sw: f64 = w.iter().sum();
    let mean = v
        .iter()
        .zip(w.iter())
        .map(|(e, w)| e.value * w)
        .sum::<f64>()
        / sw;
    let mut sd = (1.0 / sw).sqrt();
    if v.len() > 1 {
        let chi: f64 = v
            .iter()
            .zip(w.iter())
            .map(|(e, w)| (e.value - mean).powi(2) * w)
            .sum();
        sd *= (chi / (v.len() - 1) as f64).max(1.0).sqrt();
    }
    Estimate { value: mean, sd }
}

/// The commissioned values of one axis from its fits in every record.
fn axis_baseline(fits: &[&AxisFit], view: View, nominal: [f64; 3]) -> AxisBaseline {
    let pick = |f: &dyn Fn(&AxisFit) -> Estimate| -> Estimate {
        combine(&fits.iter().map(|x| f(x)).collect::<Vec<_>>())
    };
    let sensor = |x: &AxisFit| estimate_of(x, FaultKind::SensorGain, view).unwrap_or(x.ks);
    let kp: Vec<Estimate> = fits.iter().filter_map(|x| x.kp).collect();
    AxisBaseline {
        axis: fits[0].axis,
        bias_current: pick(&|x| x.bias_current),
        sensor_gain: pick(&sensor),
        amplifier_gain: (kp.len() == fits.len()).then(|| combine(&kp)),
        kz: pick(&|x| x.kz),
        gain: pick(&|x| x.gain),
        nominal_bias_current: nominal[0],
        nominal_sensor_gain: nominal[1],
        nominal_amplifier_gain: nominal[2],
    }
}

/// The table rows of an axis's baseline.
fn entries(b: &AxisBaseline, current: bool) -> Vec<BaselineEntry> {
    let row = |p: &str, e: &Estimate, unit: &str, nominal: Option<f64>| BaselineEntry {
        axis: b.axis.label(),
        parameter: p.into(),
        estimate: e.value,
        interval: [e.value - 1.96 * e.sd, e.value + 1.96 * e.sd],
        unit: unit.into(),
        nominal,
    };
    let mut v = vec![
        row(
            "bias_current",
            &b.bias_current,
            "A",
            Some(b.nominal_bias_current),
        ),
        row(
            "sensor_gain",
            &b.sensor_gain,
            "V/m",
            Some(b.nominal_sensor_gain),
        ),
    ];
    if let Some(k) = &b.amplifier_gain {
        v.push(row(
            "amplifier_gain",
            k,
            "A/V",
            Some(b.nominal_amplifier_gain),
        ));
    }
    v.push(row("kz", &b.kz, "N/m", None));
    v.push(row(
        if current { "ki" } else { "ki_kp" },
        &b.gain,
        if current { "N/A" } else { "N/V" },
        None,
    ));
    v
}

/// Warnings for an axis whose baseline is beyond physical tolerance of the model.
fn warnings(b: &AxisBaseline, s: &CommissionSettings) -> Vec<CommissionWarning> {
    let mut v = Vec::new();
    let mut check = |name: &str, e: &Estimate, nominal: f64, tol: f64, unit: &str| {
        let dev = (e.value - nominal) / nominal;
        if dev.abs() > tol {
            v.push(CommissionWarning {
                axis: b.axis.label(),
                parameter: name.into(),
                message: format!(
                    "the {name} of the healthy records is {:.5} {unit}, {:+.1} % from the model's {:.5} {unit} (a healthy machine stays within {:.0} %): the records are probably not healthy at {} (or the model is far off); do not commission on them",
                    e.value,
                    100.0 * dev,
                    nominal,
                    100.0 * tol,
                    b.axis
                ),
            });
        }
    };
    check(
        "bias current",
        &b.bias_current,
        b.nominal_bias_current,
        s.tolerance_bias_current,
        "A",
    );
    check(
        "sensor gain",
        &b.sensor_gain,
        b.nominal_sensor_gain,
        s.tolerance_sensor_gain,
        "V/m",
    );
    if let Some(k) = &b.amplifier_gain {
        check(
            "amplifier gain",
            k,
            b.nominal_amplifier_gain,
            s.tolerance_amplifier_gain,
            "A/V",
        );
    }
    v
}

/// Commission a detector on healthy records of the machine.
///
/// # Errors
/// [`DiagnosisError::Data`] for no records, records in different views, records without the
/// test-signal lines a detector with test signals needs, or too few periods.
pub fn commission(
    detector: &Detector,
    records: &[Evidence],
    settings: &CommissionSettings,
) -> Result<Commissioning, DiagnosisError> {
    let Some(first) = records.first() else {
        return Err(DiagnosisError::Data(
            "commissioning needs at least one healthy record".into(),
        ));
    };
    let view = first.settings.view;
    if records.iter().any(|r| r.settings.view != view) {
        return Err(DiagnosisError::Data(
            "the commissioning records are read in different views".into(),
        ));
    }
    let mut out = detector.clone();
    let mut baseline = Vec::new();
    let mut warned = Vec::new();
    let mut update = None;
    if let Some(ad) = &detector.active {
        let speed =
            |r: &Evidence| rpm_to_rad_s(r.settings.speed_rpm.unwrap_or(detector.rig.speed_rpm()));
        if !settings.fit.is_empty() {
            let recs: Vec<(&crate::correlation::LineSpectra, f64)> = records
                .iter()
                .filter_map(|r| r.spectra.as_ref().map(|s| (s, speed(r))))
                .collect();
            update = Some(update_model(ad, &detector.rig, &recs, &settings.fit)?);
        }
        let model_rig = update.as_ref().map(|u| &u.rig).unwrap_or(&detector.rig);
        let mut fits: Vec<Vec<AxisFit>> = Vec::new();
        let mut periods = 0;
        let mut speeds = Vec::new();
        for (i, r) in records.iter().enumerate() {
            let spec = r.spectra.as_ref().ok_or_else(|| {
                DiagnosisError::Data(format!(
                    "commissioning record {} has no test-signal lines; the detector injects test signals",
                    i + 1
                ))
            })?;
            let rpm = r.settings.speed_rpm.unwrap_or(detector.rig.speed_rpm());
            let (f, p) = fit_active_at(ad, model_rig, spec, rpm_to_rad_s(rpm))?;
            fits.push(f);
            periods += p;
            speeds.push(rpm);
        }
        let injected: Vec<_> = ad.design.signals.iter().map(|s| s.axis).collect();
        let mut axes = Vec::new();
        for (a, id) in ad.model.axes.iter().enumerate() {
            if !injected.contains(id) {
                continue;
            }
            let per: Vec<&AxisFit> = fits.iter().map(|f| &f[a]).collect();
            let b = axis_baseline(&per, view, [ad.model.ib[a], ad.model.ks[a], ad.model.kp[a]]);
            baseline.extend(entries(&b, per[0].current_measured));
            warned.extend(warnings(&b, settings));
            axes.push(b);
        }
        if let Some(o) = out.active.as_mut() {
            o.baseline = Some(ActiveBaseline {
                axes,
                view,
                periods,
                speeds_rpm: speeds,
                rig: update.as_ref().map(|u| u.rig.clone()),
            });
        }
    }
    let thresholds = recalibrate(&mut out, records, settings, &mut warned)?;
    out.seal();
    Ok(Commissioning {
        detector: out,
        baseline,
        thresholds,
        records: records.len(),
        warnings: warned,
        update,
    })
}

/// Thresholds of the networks: the model's, or the margin times the largest MSD of the healthy
/// records when that is larger (a machine off its model reads higher MSDs); a record above the
/// model's threshold by more than the margin warns.
fn recalibrate(
    d: &mut Detector,
    records: &[Evidence],
    settings: &CommissionSettings,
    warned: &mut Vec<CommissionWarning>,
) -> Result<BTreeMap<String, f64>, DiagnosisError> {
    for (i, r) in records.iter().enumerate() {
        if d.networks.is_empty() {
            break;
        }
        let mut msd = BTreeMap::new();
        let scale = (r.settings.window_s / d.calibration.window_s).sqrt();
        for n in &d.networks {
            let m = network_msd(n, &r.windows, 1.0).map_err(DiagnosisError::Data)?;
            // To the calibration window (MSD falls as 1/sqrt(T)).
            msd.insert(n.spec.name.clone(), m.msd_percent * scale);
        }
        d.calibration.records.push(CalibrationRecord {
            noise_percent: 0.0,
            seed: 0,
            unbalance: format!("commissioning record {} (measured)", i + 1),
            msd,
        });
    }
    let n_model = d.calibration.records.len()
        - if d.networks.is_empty() {
            0
        } else {
            records.len()
        };
    for n in &d.networks {
        let name = &n.spec.name;
        let model = d.calibration.thresholds.get(name).copied().unwrap_or(0.0);
        let worst = d.calibration.records[n_model..]
            .iter()
            .filter_map(|r| r.msd.get(name))
            .copied()
            .fold(0.0, f64::max);
        if worst > settings.margin * model {
            warned.push(CommissionWarning {
                axis: name.clone(),
                parameter: name.clone(),
                message: format!(
                    "network {name} reads {worst:.2} % on the healthy records, above {:.0} x its model threshold {model:.2} %: the records are probably not healthy",
                    settings.margin
                ),
            });
        }
        let t = model.max(settings.margin * worst);
        d.calibration.thresholds.insert(name.clone(), t);
        for b in d.calibration.band.iter_mut() {
            if let Some(v) = b.thresholds.get_mut(name) {
                *v = v.max(settings.margin * worst);
            }
        }
    }
    Ok(d.calibration.thresholds.clone())
}
