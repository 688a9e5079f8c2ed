//! The one path from a record's evidence to a diagnosis: data checks, the envelope, the passive
//! networks, the test-signal rows, their merge, the blind spots and the status.

use super::DiagnosisError;
use super::active::{ActiveDiagnosis, diagnose_active_at};
use super::detector::Detector;
use super::evidence::Evidence;
use super::isolate::Isolation;
use super::merge::merge;
use super::outcome::{Diagnosis, RecordSummary};
use super::passive::{PassiveEvidence, passive_at};
use super::verdict::{BlindSpot, DataProblem, DiagnosedFault, Note, Remedy, Status};
use crate::bearing::AxisId;
use crate::fault::FaultKind;
use crate::simulation::View;

/// A channel whose RMS is this many times larger (or smaller) than the healthy model's is
/// implausible for the rig: a units mistake (mm or um read as m, mV as V) or a wrong channel.
pub const IMPLAUSIBLE_RATIO: f64 = 30.0;

/// A channel with more than this fraction of its samples at its extreme values is saturated.
pub const SATURATED_FRACTION: f64 = 0.01;

/// Diagnose a record's evidence with a detector.
///
/// ```
/// use ambfdi::diagnosis::{RecordSettings, Status, diagnose, simulate_evidence, train_detector};
/// let cfg = ambfdi::config::load(None)?;
/// let mut settings = ambfdi::config::detector_settings(&cfg)?;
/// settings.training.samples = 60;
/// settings.training.candidates = 1;
/// let detector = train_detector(&cfg.rig, &settings, &|_| {})?;
/// let healthy = simulate_evidence(&detector, &cfg.rig, &RecordSettings::default())?;
/// let d = diagnose(&detector, &healthy)?;
/// assert_eq!(d.status, Status::Healthy);
/// // The paper's networks cannot see bias-current faults, and the diagnosis says so.
/// assert!(d.blind_spots.iter().any(|b| b.kind == ambfdi::fault::FaultKind::BiasCurrent));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// [`DiagnosisError::Data`] when the evidence lacks what the detector's networks read (no whole
/// window, a missing correlation).
pub fn diagnose<E: AsRef<Evidence> + ?Sized>(
    detector: &Detector,
    evidence: &E,
) -> Result<Diagnosis, DiagnosisError> {
    let evidence = evidence.as_ref();
    let s = &evidence.settings;
    let view = s.view;
    let band = detector.speed_band();
    let speed_rpm = s.speed_rpm.unwrap_or(detector.rig.speed_rpm());
    let record = RecordSummary {
        view,
        rate_hz: s.rate_hz,
        window_s: s.window_s,
        windows: evidence.windows.rows.len(),
        samples: evidence.samples,
        leftover_samples: evidence.leftover_samples,
        speed_rpm,
    };
    let mut out = Diagnosis {
        status: Status::Healthy,
        faults: vec![],
        hypotheses: vec![],
        exceeded: vec![],
        strength: None,
        blind_spots: vec![],
        data_problems: data_problems(detector, evidence),
        notes: vec![],
        passive: None,
        active: None,
        record,
    };
    if s.speed_rpm.is_some() {
        out.notes.push(Note::Speed {
            rpm: speed_rpm,
            band,
        });
    }
    if !out.data_problems.is_empty() {
        out.status = Status::Unusable;
        return Ok(out);
    }
    if !(speed_rpm >= band[0] && speed_rpm <= band[1]) {
        out.status = Status::OutOfEnvelope;
        return Ok(out);
    }
    let (passive_ev, isolation) = if detector.networks.is_empty() {
        (None, None)
    } else {
        let (ev, iso) = passive_at(detector, &evidence.windows, view, s.window_s, speed_rpm)?;
        (Some(ev), Some(iso))
    };
    if let Some(ev) = &passive_ev {
        let bad = not_computable(ev);
        if !bad.is_empty() {
            out.data_problems = bad;
            out.status = Status::Unusable;
            out.passive = passive_ev;
            return Ok(out);
        }
        if (ev.window_s - detector.calibration.window_s).abs() > 1e-9 {
            out.notes.push(Note::ThresholdsScaled {
                from_s: detector.calibration.window_s,
                to_s: ev.window_s,
            });
        }
    }
    let active = match (&detector.active, &evidence.spectra) {
        (Some(ad), Some(spec)) => Some(diagnose_active_at(
            ad,
            &detector.rig,
            spec,
            view,
            crate::rig::rpm_to_rad_s(speed_rpm),
        )?),
        _ => None,
    };
    let injected: Vec<AxisId> = match (&detector.active, &active) {
        (Some(ad), Some(_)) => ad.design.signals.iter().map(|s| s.axis).collect(),
        _ => vec![],
    };
    let merged = merge(isolation.as_ref(), active.as_ref(), &injected);
    out.notes.extend(merged.notes.iter().cloned());
    if let Some(a) = &active {
        if let Some(b) = detector.active.as_ref().and_then(|x| x.baseline.as_ref()) {
            out.notes.push(Note::Commissioned { periods: b.periods });
        }
        if !a.dropped_lines_hz.is_empty() {
            out.notes.push(Note::LinesDropped {
                lines_hz: a.dropped_lines_hz.clone(),
                interval_growth: a.interval_growth,
            });
        }
        for f in a.axes.iter().filter(|f| f.kinds.len() > 1) {
            out.notes.push(Note::Indistinguishable {
                location: f.axis.label(),
                kinds: f.kinds.clone(),
                view,
            });
        }
    }
    out.exceeded = isolation
        .as_ref()
        .map(|i| i.exceeded.clone())
        .unwrap_or_default();
    if let Some(a) = &active {
        out.exceeded
            .extend(a.axes.iter().flat_map(|f| f.exceeded.iter().cloned()));
    }
    out.strength = isolation.as_ref().and_then(|i| i.strength);
    out.blind_spots = blind_spots(detector, view, active.as_ref(), isolation.as_ref());
    out.faults = shared_faults(&merged.hypotheses);
    let unconfirmed = merged
        .notes
        .iter()
        .any(|n| matches!(n, Note::PassiveNotConfirmed { .. }));
    out.status = if merged.hypotheses.len() > 1 || merged.unexplained || unconfirmed {
        Status::Ambiguous
    } else if merged.hypotheses.len() == 1 {
        Status::Fault
    } else if out.exceeded.is_empty() && sees_nothing(detector, view, active.as_ref()) {
        Status::Inconclusive
    } else {
        Status::Healthy
    };
    out.hypotheses = merged.hypotheses;
    out.passive = passive_ev;
    out.active = active;
    Ok(out)
}

/// Faults every hypothesis shares.
fn shared_faults(hypotheses: &[super::verdict::Hypothesis]) -> Vec<DiagnosedFault> {
    let Some(first) = hypotheses.first() else {
        return vec![];
    };
    first
        .faults
        .iter()
        .filter(|f| {
            hypotheses[1..].iter().all(|h| {
                h.faults
                    .iter()
                    .any(|g| g.same_as(f) && g.estimate == f.estimate)
            })
        })
        .cloned()
        .collect()
}

/// Dead, saturated or implausible channels.
fn data_problems(detector: &Detector, evidence: &Evidence) -> Vec<DataProblem> {
    let mut v = Vec::new();
    for c in &evidence.channels {
        if c.samples < 2 {
            continue;
        }
        // The injected test signal is a known periodic signal with exact repeats; only its level is checked.
        let is_test_signal = crate::simulation::ChannelKind::of(&c.label)
            == Some(crate::simulation::ChannelKind::TestSignal);
        if c.max == c.min {
            v.push(DataProblem::Dead {
                channel: c.label.clone(),
                value: c.min,
            });
            continue;
        }
        if !is_test_signal && c.at_extremes > SATURATED_FRACTION {
            v.push(DataProblem::Saturated {
                channel: c.label.clone(),
                fraction: c.at_extremes,
            });
            continue;
        }
        if let Some(gap) = air_gap(detector, &c.label)
            && c.rms > gap
        {
            v.push(DataProblem::BeyondAirGap {
                channel: c.label.clone(),
                rms: c.rms,
                air_gap: gap,
            });
            continue;
        }
        if let Some(&expected) = detector.expected_rms.get(&c.label)
            && expected > 0.0
        {
            let r = c.rms / expected;
            if !(r.is_finite() && r < IMPLAUSIBLE_RATIO && r > 1.0 / IMPLAUSIBLE_RATIO) {
                v.push(DataProblem::Implausible {
                    channel: c.label.clone(),
                    rms: c.rms,
                    expected_rms: expected,
                });
            }
        }
    }
    v
}

/// The air gap of the AMB axis a displacement channel (`z1`) belongs to.
fn air_gap(detector: &Detector, label: &str) -> Option<f64> {
    let axis = AxisId::parse(label)?;
    detector.rig.bearings.iter().find_map(|b| match b {
        crate::bearing::Bearing::Magnetic(m) if m.node == axis.node => {
            Some(m.axis(axis.direction).air_gap)
        }
        _ => None,
    })
}

/// Networks whose MSD is not a finite number.
fn not_computable(ev: &PassiveEvidence) -> Vec<DataProblem> {
    ev.msd
        .iter()
        .filter(|(_, m)| !m.is_finite())
        .map(|(n, _)| DataProblem::NotComputable {
            residual: n.clone(),
        })
        .collect()
}

/// Kinds the test-signal rows see in a view (those whose model-computed active signature finds
/// anything at the axis).
fn active_kinds(detector: &Detector, view: View) -> Vec<FaultKind> {
    let Some(table) = detector.active.as_ref().and_then(|a| a.signature(view)) else {
        return vec![];
    };
    let mut v: Vec<FaultKind> = Vec::new();
    for e in table.entries.iter().filter(|e| !e.found.is_empty()) {
        if !v.contains(&e.kind) {
            v.push(e.kind);
        }
    }
    v
}

/// Kinds the passive networks see in a view.
fn passive_kinds(detector: &Detector, view: View) -> (Vec<FaultKind>, Vec<FaultKind>) {
    match detector.signature(view) {
        Some(t) => {
            let blind = t.invisible_kinds();
            let considered: Vec<FaultKind> = FaultKind::ALL
                .into_iter()
                .filter(|k| t.entries.iter().any(|e| e.kind == *k))
                .collect();
            let seen = considered
                .iter()
                .copied()
                .filter(|k| !blind.contains(k))
                .collect();
            (seen, considered)
        }
        None => (vec![], vec![]),
    }
}

/// The fault kinds neither the networks nor the test-signal rows see in this view.
fn blind_spots(
    detector: &Detector,
    view: View,
    active: Option<&ActiveDiagnosis>,
    isolation: Option<&Isolation>,
) -> Vec<BlindSpot> {
    let (passive_seen, mut considered) = if isolation.is_some() {
        passive_kinds(detector, view)
    } else {
        (vec![], vec![])
    };
    let active_seen = if active.is_some() {
        active_kinds(detector, view)
    } else {
        vec![]
    };
    for k in [
        FaultKind::SensorGain,
        FaultKind::BiasCurrent,
        FaultKind::AmplifierGain,
    ] {
        if !considered.contains(&k) {
            considered.push(k);
        }
    }
    considered.sort();
    considered
        .into_iter()
        .filter(|k| !passive_seen.contains(k) && !active_seen.contains(k))
        .map(|kind| BlindSpot {
            kind,
            remedy: if kind.is_electrical() && active.is_none() {
                Remedy::InjectTestSignals
            } else {
                Remedy::None
            },
        })
        .collect()
}

/// True when the residuals in use see no fault kind at all in this view.
fn sees_nothing(detector: &Detector, view: View, active: Option<&ActiveDiagnosis>) -> bool {
    let (passive_seen, _) = if detector.networks.is_empty() {
        (vec![], vec![])
    } else {
        passive_kinds(detector, view)
    };
    let active_seen = if active.is_some() {
        active_kinds(detector, view)
    } else {
        vec![]
    };
    passive_seen.is_empty() && active_seen.is_empty()
}
