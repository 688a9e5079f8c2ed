//! The fault signature table, computed from the model: for every candidate fault (kind and
//! location, at a test magnitude), the analytic MSD of each network and whether it exceeds the
//! network's threshold.

use std::collections::BTreeMap;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::DiagnosisError;
use super::msd::{WindowValues, network_msd};
use crate::bearing::Bearing;
use crate::excitation::TestSignal;
use crate::fault::{Fault, FaultKind, Location, apply, format_faults};
use crate::residual::{CorrRef, TrainedNetwork, analytic_correlations};
use crate::rig::Rig;
use crate::simulation::{View, build_channels};

/// Test magnitudes of the candidate faults (relative to nominal).
pub const TEST_SENSOR_GAIN: f64 = 0.85;
/// Bias current test factor.
pub const TEST_BIAS_CURRENT: f64 = 0.8;
/// Amplifier gain test factor.
pub const TEST_AMPLIFIER_GAIN: f64 = 0.8;
/// Shaft stiffness test factor.
pub const TEST_SHAFT_STIFFNESS: f64 = 0.8;

/// One candidate fault and the networks it moves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SignatureEntry {
    /// Fault kind.
    pub kind: FaultKind,
    /// Location.
    pub location: Location,
    /// The test fault in the grammar.
    pub test_fault: String,
    /// Whether the faulty loop is stable (an unstable one is detected by its instability).
    pub stable: bool,
    /// Analytic MSD (%) per network under the test fault.
    pub msd: BTreeMap<String, f64>,
    /// Networks whose analytic MSD exceeds their threshold.
    pub responds: Vec<String>,
    /// Networks that exceed it clearly (at least [`STRONG`] times): the fault must move them.
    pub strong: Vec<String>,
    /// Networks within reach of their threshold (at least [`POSSIBLE`] times it): the fault may
    /// move them, depending on the window's scatter.
    pub possible: Vec<String>,
}

/// An analytic MSD at least this many thresholds is a response a record will show.
pub const STRONG: f64 = 2.0;
/// An analytic MSD below this many thresholds is no response.
pub const POSSIBLE: f64 = 0.5;

/// A signature table for one measurement view.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SignatureTable {
    /// The view.
    pub view: View,
    /// One entry per candidate.
    pub entries: Vec<SignatureEntry>,
}

impl SignatureTable {
    /// Candidates no network responds to.
    pub fn invisible(&self) -> Vec<&SignatureEntry> {
        self.entries
            .iter()
            .filter(|e| e.stable && e.responds.is_empty())
            .collect()
    }

    /// Kinds with no visible candidate at any location.
    pub fn invisible_kinds(&self) -> Vec<FaultKind> {
        FaultKind::ALL
            .into_iter()
            .filter(|k| {
                let of_kind: Vec<_> = self.entries.iter().filter(|e| e.kind == *k).collect();
                !of_kind.is_empty() && of_kind.iter().all(|e| e.responds.is_empty())
            })
            .collect()
    }
}

/// The candidate faults of a rig at their test magnitudes.
pub fn candidate_faults(rig: &Rig) -> Vec<Fault> {
    let mut v = Vec::new();
    for axis in rig.amb_axes() {
        let Some(mb) = rig.bearings.iter().find_map(|b| match b {
            Bearing::Magnetic(m) if m.node == axis.node => Some(m),
            _ => None,
        }) else {
            continue;
        };
        let p = mb.axis(axis.direction);
        for (kind, value) in [
            (FaultKind::SensorGain, p.sensor_gain * TEST_SENSOR_GAIN),
            (FaultKind::BiasCurrent, p.bias_current * TEST_BIAS_CURRENT),
            (
                FaultKind::AmplifierGain,
                p.amplifier_gain * TEST_AMPLIFIER_GAIN,
            ),
        ] {
            v.push(Fault {
                kind,
                location: Location::Axis(axis),
                value,
                phase: 0.0,
            });
        }
    }
    for e in 0..rig.rotor.elements.len() {
        v.push(Fault {
            kind: FaultKind::ShaftStiffness,
            location: Location::Element(e),
            value: TEST_SHAFT_STIFFNESS,
            phase: 0.0,
        });
    }
    for d in &rig.rotor.discs {
        let u = rig.excitation.unbalances.iter().find(|u| u.node == d.node);
        let (m, ph) = u.map(|u| (u.mass, u.phase)).unwrap_or((1e-4, 0.0));
        v.push(Fault {
            kind: FaultKind::Unbalance,
            location: Location::Node(d.node),
            value: 2.0 * m.max(1e-5),
            phase: ph + std::f64::consts::FRAC_PI_2,
        });
    }
    v
}

/// Analytic values of correlations of channels (in a view) for a rig at its operating point,
/// with the periodic response to test signals `signals` when there are any.
///
/// # Errors
/// An unstable loop, an unknown channel, or a failed solve.
pub fn analytic_values(
    rig: &Rig,
    view: View,
    correlations: &[CorrRef],
    signals: &[TestSignal],
) -> Result<Vec<f64>, DiagnosisError> {
    let cl = rig.closed_loop()?;
    let (p, _) = analytic_correlations(
        &cl,
        &rig.excitation.unbalances,
        rig.excitation.noise.intensity(),
        signals,
    )?;
    let mut labels: Vec<String> = Vec::new();
    for c in correlations {
        for l in [&c.a, &c.b] {
            if !labels.contains(l) {
                labels.push(l.clone());
            }
        }
    }
    let ch = build_channels(&cl, &labels, view).map_err(|e| DiagnosisError::Data(e.to_string()))?;
    let idx = |l: &str| labels.iter().position(|x| x == l).unwrap_or(0);
    Ok(correlations
        .iter()
        .map(|c| {
            let (a, b) = (&ch[idx(&c.a)], &ch[idx(&c.b)]);
            let mut s = 0.0;
            for &(i, wi) in &a.weights {
                for &(j, wj) in &b.weights {
                    s += wi * wj * p[(i, j)];
                }
            }
            s
        })
        .collect())
}

/// Analytic MSD (%) of each network for a rig (one "window" of infinite length).
///
/// # Errors
/// As [`analytic_values`].
pub fn analytic_msd(
    rig: &Rig,
    view: View,
    networks: &[TrainedNetwork],
    correlations: &[CorrRef],
    signals: &[TestSignal],
) -> Result<BTreeMap<String, f64>, DiagnosisError> {
    let vals = analytic_values(rig, view, correlations, signals)?;
    let wv = WindowValues {
        correlations: correlations.to_vec(),
        rows: vec![vals],
    };
    let mut out = BTreeMap::new();
    for n in networks {
        let m = network_msd(n, &wv, 1.0).map_err(DiagnosisError::Data)?;
        out.insert(n.spec.name.clone(), m.msd_percent);
    }
    Ok(out)
}

/// Compute the signature table of a rig for one view (in parallel over candidates).
///
/// # Errors
/// A failure of the healthy model itself; faulty loops that are unstable are recorded, not errors.
pub fn signature_table(
    rig: &Rig,
    view: View,
    networks: &[TrainedNetwork],
    correlations: &[CorrRef],
    thresholds: &BTreeMap<String, f64>,
    signals: &[TestSignal],
) -> Result<SignatureTable, DiagnosisError> {
    let entries: Result<Vec<SignatureEntry>, DiagnosisError> = candidate_faults(rig)
        .par_iter()
        .map(|f| {
            let faulty = apply(rig, std::slice::from_ref(f))
                .map_err(|e| DiagnosisError::Data(e.to_string()))?;
            let stable = faulty.closed_loop()?.require_stable().is_ok();
            let msd = if stable {
                analytic_msd(&faulty, view, networks, correlations, signals)?
            } else {
                BTreeMap::new()
            };
            let over = |factor: f64| -> Vec<String> {
                msd.iter()
                    .filter(|(n, v)| thresholds.get(*n).is_some_and(|t| **v > factor * *t))
                    .map(|(n, _)| n.clone())
                    .collect()
            };
            let (responds, strong, possible) = (over(1.0), over(STRONG), over(POSSIBLE));
            Ok(SignatureEntry {
                kind: f.kind,
                location: f.location,
                test_fault: format_faults(std::slice::from_ref(f)),
                stable,
                msd,
                responds,
                strong,
                possible,
            })
        })
        .collect();
    Ok(SignatureTable {
        view,
        entries: entries?,
    })
}
