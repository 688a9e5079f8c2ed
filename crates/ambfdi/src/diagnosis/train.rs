//! Training a detector on the healthy model: equations, networks, training set, Levenberg–Marquardt,
//! threshold calibration and signature tables, sealed into a [`Detector`].

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::DiagnosisError;
use super::calibrate::{
    CalibrationSettings, HealthyJob, HealthyRecord, band_jobs, band_speeds, calibrate_band_on,
    calibrate_on, calibration_jobs, healthy_jobs, simulate_grouped,
};
use super::detector::{AxisNominal, DETECTOR_FORMAT, DETECTOR_FORMAT_VERSION, Detector};
use super::msd::network_msd;
use super::signature::signature_table;
use crate::bearing::Bearing;
use crate::closed_loop::ClosedLoop;
use crate::residual::{
    AxisEquations, CorrRef, MeasurementSet, NetworkSpec, TrainedNetwork, TrainingSettings,
    generate_training_set, paper_networks, train_networks,
};
use crate::rig::Rig;
use crate::simulation::View;

/// Of each network's candidates, the one with the lowest worst-case MSD on the selection's
/// healthy records (the first candidate when there are none), its index and MSD in its report.
fn select_candidates(
    specs: &[NetworkSpec],
    candidates: &[Vec<TrainedNetwork>],
    selection: &[HealthyRecord],
) -> Result<Vec<TrainedNetwork>, DiagnosisError> {
    let mut networks = Vec::new();
    for (i, spec) in specs.iter().enumerate() {
        let mut best: Option<(f64, usize)> = None;
        for (c, cand) in candidates.iter().enumerate() {
            let mut worst: f64 = 0.0;
            for r in selection {
                let m = network_msd(&cand[i], &r.values, 1.0).map_err(DiagnosisError::Data)?;
                worst = worst.max(m.msd_percent);
            }
            if best.is_none_or(|b| worst < b.0) {
                best = Some((worst, c));
            }
        }
        let (worst, c) = best.unwrap_or((f64::NAN, 0));
        let mut n = candidates[c][i].clone();
        debug_assert_eq!(n.spec.name, spec.name);
        n.report.candidate = c;
        n.report.selection_msd_percent = worst;
        networks.push(n);
    }
    Ok(networks)
}

/// The healthy records training simulates: two at 30 % noise for the candidates' selection (when
/// there are several candidates), the calibration's, and the band's speed by speed.
struct HealthyPlan {
    speeds: Vec<f64>,
    selection: Vec<HealthyJob>,
    calibration: Vec<HealthyJob>,
    band: Vec<Vec<HealthyJob>>,
}

impl HealthyPlan {
    fn new(rig: &Rig, settings: &DetectorSettings) -> HealthyPlan {
        let (ts, cal) = (&settings.training, &settings.calibration);
        let speeds = if cal.band_points >= 2 {
            band_speeds(ts.speed_range(rig), cal.band_points)
        } else {
            Vec::new()
        };
        let selection = if ts.candidates > 1 {
            healthy_jobs(rig, cal, &[30.0], 2, ts.unbalance_mass, 0x5E1E)
        } else {
            Vec::new()
        };
        HealthyPlan {
            calibration: calibration_jobs(rig, cal, ts.unbalance_mass),
            band: band_jobs(rig, cal, &speeds, [0.05e-3, 0.3e-3]),
            speeds,
            selection,
        }
    }
}

/// Everything a detector is trained with.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DetectorSettings {
    /// Training set and networks.
    pub training: TrainingSettings,
    /// Thresholds.
    pub calibration: CalibrationSettings,
    /// Displacement sensors besides the AMB axes'.
    pub measured_extra: Vec<String>,
    /// Networks defined by the user (added to the paper's).
    pub user_networks: Vec<NetworkSpec>,
    /// Leave out the paper's networks (only the user's).
    pub no_paper_networks: bool,
    /// Test signals for active diagnosis (beyond the paper); none by default.
    pub injection: Option<crate::excitation::InjectionSettings>,
}

/// Stages reported to a progress callback.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Analytic training samples (one call per sample).
    Samples,
    /// Networks trained.
    Networks,
    /// Calibration records simulated.
    Calibration,
    /// Signature tables computed.
    Signatures,
}

/// Train a detector for a rig.
///
/// ```
/// let cfg = ambfdi::config::load(None)?;
/// let mut settings = ambfdi::config::detector_settings(&cfg)?;
/// settings.training.samples = 60;
/// settings.training.candidates = 1;
/// let detector = ambfdi::diagnosis::train_detector(&cfg.rig, &settings, &|_| {})?;
/// assert_eq!(detector.networks.len(), 8); // A1, A4, A1c, A4c and their y twins
/// let text = detector.to_json();
/// let back = ambfdi::diagnosis::Detector::from_json(&text)?;
/// assert_eq!(back.to_json(), text);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// An unstable rig, a bad network definition, or a failed training step.
pub fn train_detector(
    rig: &Rig,
    settings: &DetectorSettings,
    progress: &(dyn Fn(Stage) + Sync),
) -> Result<Detector, DiagnosisError> {
    settings.training.validate()?;
    settings.calibration.validate()?;
    let cl = rig.closed_loop()?;
    cl.require_stable()?;
    let measured = MeasurementSet::default_for(&cl, &settings.measured_extra);
    let (specs, corrs) = network_specs(rig, &cl, settings, &measured)?;
    let tick = || progress(Stage::Samples);
    let ts = &settings.training;
    // With test signals, the detector is trained for the machine as it runs: the periodic
    // response to the signals is part of every correlation the networks read.
    let design = match &settings.injection {
        Some(inj) => Some(crate::analysis::design_injection(
            &cl,
            &rig.excitation,
            inj,
            settings.calibration.rate_hz,
        )?),
        None => None,
    };
    let signals = design
        .as_ref()
        .map(|d| d.signals.clone())
        .unwrap_or_default();
    let train = generate_training_set(rig, &corrs, ts, 0, ts.samples, &tick, &signals)?;
    let validation = generate_training_set(
        rig,
        &corrs,
        ts,
        ts.samples as u64,
        ts.validation_samples,
        &tick,
        &signals,
    )?;
    // Every healthy record training simulates is planned here and simulated in one parallel
    // batch beside the networks' training: none depends on the networks, and each has its own
    // seed and settings, so the values are those of one batch per purpose.
    let cal = &settings.calibration;
    cal.validate()?;
    let plan = HealthyPlan::new(rig, settings);
    let groups: Vec<&[HealthyJob]> = [&plan.selection[..], &plan.calibration[..]]
        .into_iter()
        .chain(plan.band.iter().map(Vec::as_slice))
        .collect();
    // Several candidates per network (their own seeds); keep the one with the lowest worst-case
    // MSD on simulated healthy windows (records distinct from the calibration's).
    let (candidates, healthy) = rayon::join(
        || -> Result<Vec<_>, DiagnosisError> {
            let mut candidates = Vec::new();
            for c in 0..ts.candidates {
                let mut s = ts.clone();
                s.network.lm.seed = ts.network.lm.seed.wrapping_add(7919 * c as u64);
                candidates.push(train_networks(&specs, &train, &validation, &s)?);
            }
            Ok(candidates)
        },
        || simulate_grouped(&groups, &corrs, cal, &signals),
    );
    let (candidates, mut healthy) = (candidates?, healthy?.into_iter());
    let selection: Vec<HealthyRecord> = healthy.next().unwrap_or_default();
    let calibration_records: Vec<HealthyRecord> = healthy.next().unwrap_or_default();
    let band_records: Vec<Vec<HealthyRecord>> = healthy.collect();
    let networks = select_candidates(&specs, &candidates, &selection)?;
    progress(Stage::Networks);
    let mut calibration =
        calibrate_on(rig, &networks, &corrs, cal, &calibration_records, &signals)?;
    // The band's corners: low-vibration speeds and antiresonances the random training set rarely
    // visits; no false alarm anywhere in the band at 0-60 % noise and 0.05-0.3 g per disc.
    if cal.band_points >= 2 {
        calibration.band = calibrate_band_on(
            rig,
            &networks,
            cal,
            &plan.speeds,
            &band_records,
            &calibration,
        )?;
    }
    progress(Stage::Calibration);
    let mut signatures = Vec::new();
    for view in [View::True, View::Sensor] {
        signatures.push(signature_table(
            rig,
            view,
            &networks,
            &corrs,
            &calibration.thresholds,
            &signals,
        )?);
    }
    let active = match design {
        Some(d) => Some(super::active::build_active_from(
            rig,
            d,
            settings.calibration.window_s,
            settings.calibration.seed,
        )?),
        None => None,
    };
    progress(Stage::Signatures);
    let axes = axis_nominals(rig);
    let mut d = Detector {
        format: DETECTOR_FORMAT.into(),
        format_version: DETECTOR_FORMAT_VERSION,
        tool_version: env!("CARGO_PKG_VERSION").into(),
        rig_name: rig.name.clone(),
        rig_hash: rig.hash(),
        rig: rig.clone(),
        measured: measured.labels,
        training: settings.training.clone(),
        axes,
        networks,
        calibration,
        signatures,
        expected_rms: BTreeMap::new(),
        active,
        checksum: String::new(),
    };
    let channels = d.record_channels();
    d.expected_rms = expected_rms(rig, &channels, &signals);
    d.seal();
    Ok(d)
}

/// The networks a detector trains (the paper's per AMB axis, eq. 11-14, and the rig file's own)
/// and every correlation they read, each once.
fn network_specs(
    rig: &Rig,
    cl: &ClosedLoop,
    settings: &DetectorSettings,
    measured: &MeasurementSet,
) -> Result<(Vec<NetworkSpec>, Vec<CorrRef>), DiagnosisError> {
    for l in &settings.measured_extra {
        if cl.state_index(l).is_none() {
            return Err(DiagnosisError::Settings(format!(
                "[measurement] extra: `{l}` is not a state of this rig"
            )));
        }
    }
    let mut specs: Vec<NetworkSpec> = Vec::new();
    if !settings.no_paper_networks {
        for axis in rig.amb_axes() {
            let eqs = AxisEquations::derive(cl, axis, measured)?;
            specs.extend(paper_networks(&eqs, cl));
        }
    }
    for s in &settings.user_networks {
        if specs.iter().any(|x| x.name == s.name) {
            return Err(DiagnosisError::Settings(format!(
                "network name `{}` is used twice",
                s.name
            )));
        }
        specs.push(s.clone());
    }
    if specs.is_empty() {
        return Err(DiagnosisError::Settings(
            "no networks to train (the rig has no AMB axis?)".into(),
        ));
    }
    for s in &specs {
        s.validate(cl, &measured.labels)?;
    }
    let mut corrs: Vec<CorrRef> = Vec::new();
    for s in &specs {
        for c in s.correlations() {
            if !corrs.contains(&c) {
                corrs.push(c);
            }
        }
    }
    Ok((specs, corrs))
}

/// RMS of each channel on the healthy model at its nominal excitation and 30 % noise (true view),
/// with the test signals on: the reference for the records' plausibility check. Channels the model
/// cannot express are left out.
fn expected_rms(
    rig: &Rig,
    channels: &[String],
    signals: &[crate::excitation::TestSignal],
) -> BTreeMap<String, f64> {
    let mut healthy = rig.clone();
    healthy.excitation.noise = healthy.excitation.noise.at_level(30.0);
    let mut out = BTreeMap::new();
    for c in channels {
        let corr = [CorrRef::new(c, c)];
        if let Ok(v) = super::signature::analytic_values(&healthy, View::True, &corr, signals)
            && let Some(ms) = v.first()
            && ms.is_finite()
            && *ms > 0.0
        {
            out.insert(c.clone(), ms.sqrt());
        }
    }
    out
}

impl Detector {
    /// A detector with test signals only (no networks): what the active rows alone conclude.
    pub fn active_only(rig: &Rig, active: super::active::ActiveDetector) -> Detector {
        let signals = active.design.signals.clone();
        let calibration = super::detector::Calibration {
            rate_hz: active.design.rate_hz,
            window_s: active.window_s,
            windows: 1,
            margin: 1.0,
            floor_percent: 0.0,
            records: vec![],
            thresholds: BTreeMap::new(),
            healthy_level: BTreeMap::new(),
            band: vec![],
        };
        let mut d = Detector {
            format: DETECTOR_FORMAT.into(),
            format_version: DETECTOR_FORMAT_VERSION,
            tool_version: env!("CARGO_PKG_VERSION").into(),
            rig_name: rig.name.clone(),
            rig_hash: rig.hash(),
            rig: rig.clone(),
            measured: vec![],
            training: TrainingSettings::default(),
            axes: axis_nominals(rig),
            networks: vec![],
            calibration,
            signatures: vec![],
            expected_rms: BTreeMap::new(),
            active: Some(active),
            checksum: String::new(),
        };
        let channels = d.record_channels();
        d.expected_rms = expected_rms(rig, &channels, &signals);
        d.seal();
        d
    }
}

/// Nominal parameters of every AMB axis.
fn axis_nominals(rig: &Rig) -> Vec<AxisNominal> {
    rig.amb_axes()
        .into_iter()
        .filter_map(|axis| {
            rig.bearings.iter().find_map(|b| match b {
                Bearing::Magnetic(m) if m.node == axis.node => Some(AxisNominal {
                    axis: axis.label(),
                    sensor_gain: m.nominal.sensor_gain,
                    bias_current: m.nominal.bias_current,
                    amplifier_gain: m.nominal.amplifier_gain,
                }),
                _ => None,
            })
        })
        .collect()
}
