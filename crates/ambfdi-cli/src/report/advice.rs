//! What to do about a diagnosis, in a maintenance ticket's words: a headline from the typed
//! verdict, and the actions for each fault kind found (its estimate against the nominal from the
//! detector), for the fault kinds the residuals cannot see, for an unusable record and for one
//! taken outside the detector's envelope. Words only: every number comes from the diagnosis.

use ambfdi::diagnosis::Detector;
use ambfdi::diagnosis::{DataProblem, DiagnosedFault, Diagnosis, Note, Remedy, Status};
use ambfdi::fault::{FaultKind, Location};

use super::html::num;

/// The nominal value of a fault's parameter on the detector's rig, in the estimate's unit.
pub(super) fn nominal(d: &Detector, f: &DiagnosedFault) -> Option<f64> {
    match (f.kind, f.location) {
        (
            FaultKind::SensorGain | FaultKind::BiasCurrent | FaultKind::AmplifierGain,
            Location::Axis(a),
        ) => {
            let n = d.axes.iter().find(|x| x.axis == a.label())?;
            Some(match f.kind {
                FaultKind::SensorGain => n.sensor_gain,
                FaultKind::BiasCurrent => n.bias_current,
                _ => n.amplifier_gain,
            })
        }
        (FaultKind::ShaftStiffness, _) => Some(1.0),
        (FaultKind::Unbalance, Location::Node(node)) => d
            .rig
            .excitation
            .unbalances
            .iter()
            .find(|u| u.node == node)
            .map(|u| u.mass),
        _ => None,
    }
}

/// `84 %`: an estimate as a share of its nominal value.
pub(super) fn share(d: &Detector, f: &DiagnosedFault) -> Option<String> {
    let e = f.estimate?;
    let n = nominal(d, f)?;
    (n != 0.0).then(|| format!("{} %", num(100.0 * e.value / n, 3)))
}

/// A value in a fault's unit: `19000 V/m`, `0.307 A`.
fn value(f: &DiagnosedFault, v: f64) -> String {
    let unit = f.kind.unit().symbol();
    if unit.is_empty() {
        num(v, 4)
    } else {
        format!("{} {unit}", num(v, 5))
    }
}

/// The action for one fault.
fn fault_action(d: &Detector, f: &DiagnosedFault) -> String {
    let at = f.location;
    let reads = match (f.estimate, nominal(d, f), share(d, f)) {
        (Some(_), Some(n), Some(pct)) => Some((pct, value(f, n))),
        _ => None,
    };
    match f.kind {
        FaultKind::SensorGain => match reads {
            Some((pct, nom)) => format!(
                "The {at} probe reads {pct} of its nominal {nom}: check the probe, its target surface and its cable, then recalibrate it."
            ),
            None => format!(
                "The {at} displacement probe: check the probe, its target surface and its cable, then recalibrate it."
            ),
        },
        FaultKind::BiasCurrent => match reads {
            Some((pct, nom)) => format!(
                "The {at} bias current is {pct} of its nominal {nom}: check the amplifier's bias-current supply, the {at} coil and its connector."
            ),
            None => format!(
                "The {at} bias current: check the amplifier's bias-current supply, the {at} coil and its connector."
            ),
        },
        FaultKind::AmplifierGain => match reads {
            Some((pct, nom)) => format!(
                "The {at} power amplifier gives {pct} of its nominal gain {nom}: check the power amplifier (gain setting, current loop, supply)."
            ),
            None => format!(
                "The {at} power amplifier: check its gain setting, current loop and supply."
            ),
        },
        FaultKind::ShaftStiffness => {
            let e = match at {
                Location::Element(e) => {
                    format!("element {} (between nodes {} and {})", e + 1, e + 1, e + 2)
                }
                other => format!("element {other}"),
            };
            match reads {
                Some((pct, _)) => format!(
                    "The shaft's bending stiffness on {e} is {pct} of nominal: stop and inspect the shaft there for a crack (dye penetrant, magnetic particle or ultrasonic) before running on."
                ),
                None => format!(
                    "The shaft's bending stiffness on {e}: stop and inspect the shaft there for a crack before running on."
                ),
            }
        }
        FaultKind::Unbalance => format!(
            "The unbalance at the disc on node {at} has changed: balance the rotor at that disc (trial weight and influence coefficients)."
        ),
    }
}

/// What would let the detector see the kinds it is blind to, as actions: one per remedy, naming
/// every kind it would reveal.
fn remedy_actions(d: &Diagnosis) -> Vec<String> {
    let mut by: Vec<(Remedy, Vec<&str>)> = Vec::new();
    for b in d.blind_spots.iter().filter(|b| b.remedy != Remedy::None) {
        match by.iter_mut().find(|(r, _)| *r == b.remedy) {
            Some((_, kinds)) => kinds.push(b.kind.words()),
            None => by.push((b.remedy, vec![b.kind.words()])),
        }
    }
    by.into_iter()
        .map(|(r, kinds)| format!("To rule out {} faults as well: {r}.", kinds.join(" and ")))
        .collect()
}

/// The action for a data problem.
fn data_action(p: &DataProblem) -> String {
    match p {
        DataProblem::Dead { channel, .. } => format!(
            "Channel {channel} is constant: check its sensor, cable and acquisition channel, then record again."
        ),
        DataProblem::Saturated { channel, .. } => format!(
            "Channel {channel} saturates: widen the acquisition range or lower its gain, then record again."
        ),
        DataProblem::Implausible {
            channel,
            rms,
            expected_rms,
        } => format!(
            "Channel {channel} reads {} times the RMS the model predicts: check its units (m, V, A expected) and the channel map, then record again.",
            num(rms / expected_rms, 3)
        ),
        DataProblem::BeyondAirGap {
            channel,
            rms,
            air_gap,
        } => format!(
            "Channel {channel} moves {} m RMS, beyond the bearing's {} m air gap: check its units and sensitivity in the channel map (a displacement in m, a sensor output in V), then record again.",
            num(*rms, 3),
            num(*air_gap, 3)
        ),
        DataProblem::NotComputable { residual } => format!(
            "Residual {residual} cannot be computed: check the channels it reads (zero or missing values), then record again."
        ),
    }
}

/// The verdict in one line: the status and, for a fault, what and how much.
pub fn headline(d: &Diagnosis, detector: &Detector) -> String {
    let fault = |f: &DiagnosedFault| {
        let mut s = format!("{} {}", f.kind.words(), f.location);
        if let Some(e) = f.estimate {
            let dec = e.unit.decimals();
            s.push_str(&format!(
                ": {:.dec$} {} [{:.dec$}, {:.dec$}]",
                e.value, e.unit, e.interval[0], e.interval[1]
            ));
            if let Some(p) = share(detector, f) {
                s.push_str(&format!(", {p} of nominal"));
            }
        }
        s
    };
    match d.status {
        Status::Healthy => "Healthy: no residual exceeds its threshold.".into(),
        Status::Fault => format!(
            "Fault: {}.",
            d.hypotheses
                .first()
                .map(|h| h.faults.iter().map(fault).collect::<Vec<_>>().join(" + "))
                .unwrap_or_default()
        ),
        Status::Ambiguous if d.hypotheses.is_empty() => {
            "Abnormal: residuals over their thresholds that no candidate fault explains.".into()
        }
        Status::Ambiguous => format!(
            "Abnormal, ambiguous between {}.",
            d.hypotheses
                .iter()
                .map(|h| h.faults.iter().map(fault).collect::<Vec<_>>().join(" + "))
                .collect::<Vec<_>>()
                .join(" | ")
        ),
        Status::Inconclusive => {
            "Inconclusive: the residuals in use see no fault kind in this view.".into()
        }
        Status::OutOfEnvelope => {
            "Out of envelope: the record was taken outside the conditions the detector covers."
                .into()
        }
        Status::Unusable => format!(
            "Unusable record: {}.",
            d.data_problems
                .iter()
                .map(|p| p.to_string())
                .collect::<Vec<_>>()
                .join("; ")
        ),
    }
}

/// What to do, in order.
pub fn advice(d: &Diagnosis, detector: &Detector) -> Vec<String> {
    let mut out = Vec::new();
    let remedies = || remedy_actions(d);
    match d.status {
        Status::Healthy => {
            out.push(
                "No action on the machine: keep recording at these conditions and watch the trend."
                    .into(),
            );
            out.extend(remedies());
        }
        Status::Fault => {
            for f in d
                .hypotheses
                .first()
                .map(|h| h.faults.as_slice())
                .unwrap_or_default()
            {
                out.push(fault_action(detector, f));
            }
        }
        Status::Ambiguous if d.hypotheses.is_empty() => {
            out.push("Residuals exceed their thresholds but no candidate fault of this detector explains them: check the record's conditions (speed, view, channel map), then the machine; a fault of a kind or place the detector does not model is possible.".into());
        }
        Status::Ambiguous => {
            out.push(
                "The evidence does not tell these explanations apart; check each in turn:".into(),
            );
            for f in d.candidates() {
                out.push(fault_action(detector, f));
            }
            out.push("Test signals at the axes concerned (ambfdi train --inject AXES, and record with them on) tell sensor and actuator faults apart.".into());
        }
        Status::Inconclusive => {
            out.push("No verdict is possible with this detector in this view.".into());
            out.extend(remedies());
        }
        Status::OutOfEnvelope => {
            let band = detector.speed_band();
            let speed = d.notes.iter().find_map(|n| match n {
                Note::Speed { rpm, .. } => Some(*rpm),
                _ => None,
            });
            out.push(format!(
                "Record again within the detector's envelope: {}-{} rpm{}, at {} Hz; or train a detector for these conditions (ambfdi train with the rig's speed).",
                num(band[0], 5),
                num(band[1], 5),
                speed
                    .map(|s| format!(" (this record: {} rpm)", num(s, 5)))
                    .unwrap_or_default(),
                num(detector.calibration.rate_hz, 5)
            ));
        }
        Status::Unusable => out.extend(d.data_problems.iter().map(data_action)),
    }
    out
}
