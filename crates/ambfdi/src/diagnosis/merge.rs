//! Passive and active evidence together, once: the test-signal rows decide the electrical faults
//! at the axes they excite (with estimates); the passive networks speak for everything else. The
//! result is every minimal explanation of the record.

use super::active::ActiveDiagnosis;
use super::isolate::Isolation;
use super::verdict::{DiagnosedFault, Hypothesis, Note};
use crate::bearing::AxisId;
use crate::fault::Location;

/// The merged explanations.
#[derive(Debug, Clone, PartialEq)]
pub struct Merged {
    /// Every minimal explanation.
    pub hypotheses: Vec<Hypothesis>,
    /// Residuals over their thresholds that no candidate explains.
    pub unexplained: bool,
    /// Remarks (faults the passive networks point at that the test signal does not confirm).
    pub notes: Vec<Note>,
}

/// Whether the test signal decides faults of this kind at this location.
fn covered(f: &DiagnosedFault, injected: &[AxisId]) -> bool {
    matches!(f.location, Location::Axis(a) if injected.contains(&a)) && f.kind.is_electrical()
}

/// The narrower-interval estimate of two findings of the same fault.
fn narrower(a: &DiagnosedFault, b: &DiagnosedFault) -> DiagnosedFault {
    let w = |x: &DiagnosedFault| x.estimate.map_or(f64::INFINITY, |e| e.width());
    if w(b) < w(a) { b.clone() } else { a.clone() }
}

/// Every choice of one alternative per axis with active findings.
fn active_choices(active: &ActiveDiagnosis) -> Vec<Vec<DiagnosedFault>> {
    let mut out: Vec<Vec<DiagnosedFault>> = vec![vec![]];
    for axis in active.axes.iter().filter(|a| !a.faults.is_empty()) {
        let mut next = Vec::new();
        for prefix in &out {
            for alt in &axis.faults {
                let mut v = prefix.clone();
                v.push(alt.clone());
                next.push(v);
            }
        }
        out = next;
    }
    out
}

fn sorted_keys(h: &[DiagnosedFault]) -> Vec<String> {
    let mut k: Vec<String> = h.iter().map(|f| f.key()).collect();
    k.sort();
    k
}

/// Merge the passive isolation and the active diagnosis (either may be absent).
pub fn merge(
    passive: Option<&Isolation>,
    active: Option<&ActiveDiagnosis>,
    injected: &[AxisId],
) -> Merged {
    let mut notes = Vec::new();
    let passive_sets: Vec<Vec<DiagnosedFault>> = match passive {
        Some(iso) if !iso.explanations.is_empty() => iso.explanations.clone(),
        _ => vec![vec![]],
    };
    let unexplained =
        passive.is_some_and(|iso| !iso.exceeded.is_empty() && iso.explanations.is_empty());
    let choices = match active {
        Some(a) => active_choices(a),
        None => vec![vec![]],
    };
    let mut hypotheses: Vec<Vec<DiagnosedFault>> = Vec::new();
    for set in &passive_sets {
        for choice in &choices {
            let mut h: Vec<DiagnosedFault> = choice.clone();
            for f in set {
                if active.is_some() && covered(f, injected) {
                    match h.iter_mut().find(|x| x.same_as(f)) {
                        Some(x) => *x = narrower(x, f),
                        None => {
                            let note = Note::PassiveNotConfirmed { fault: f.clone() };
                            if !notes.contains(&note) {
                                notes.push(note);
                            }
                            h.push(f.clone());
                        }
                    }
                } else if !h.iter().any(|x| x.same_as(f)) {
                    h.push(f.clone());
                }
            }
            if !h.is_empty() && !hypotheses.iter().any(|x| sorted_keys(x) == sorted_keys(&h)) {
                hypotheses.push(h);
            }
        }
    }
    // Keep the minimal explanations: drop any that contains another.
    let keys: Vec<Vec<String>> = hypotheses.iter().map(|h| sorted_keys(h)).collect();
    let minimal: Vec<Hypothesis> = hypotheses
        .iter()
        .enumerate()
        .filter(|(i, _)| {
            !keys.iter().enumerate().any(|(j, k)| {
                j != *i && k.len() < keys[*i].len() && k.iter().all(|x| keys[*i].contains(x))
            })
        })
        .map(|(_, h)| Hypothesis { faults: h.clone() })
        .collect();
    Merged {
        hypotheses: minimal,
        unexplained,
        notes,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagnosis::active::{ActiveSettings, AxisFinding};
    use crate::diagnosis::verdict::{Estimate, Exceedance, ResidualId, Source, Status};
    use crate::fault::FaultKind;
    use crate::residual::active::AxisFit;
    use crate::simulation::View;

    fn axis(s: &str) -> AxisId {
        AxisId::parse(s).unwrap()
    }

    fn fault(kind: FaultKind, a: &str, est: Option<(f64, f64)>) -> DiagnosedFault {
        DiagnosedFault {
            kind,
            location: Location::Axis(axis(a)),
            estimate: est.map(|(v, w)| Estimate {
                value: v,
                interval: [v - w, v + w],
                unit: kind.unit(),
                source: Source::Active,
            }),
        }
    }

    fn placeholder_fit(axis: AxisId) -> AxisFit {
        let e = crate::residual::active::Estimate {
            value: 0.0,
            sd: 0.0,
        };
        AxisFit {
            axis,
            current_measured: false,
            plant_chi2: 0.0,
            controller_chi2: 0.0,
            amplifier_chi2: None,
            ks: e,
            kp: None,
            kz: e,
            gain: e,
            bias_current: e,
            amplifier_gain_plant: None,
            sensor_gain_plant: e,
            chi2_hypotheses: [0.0; 4],
        }
    }

    fn finding(a: &str, faults: Vec<DiagnosedFault>) -> AxisFinding {
        AxisFinding {
            axis: axis(a),
            fit: placeholder_fit(axis(a)),
            kinds: faults.iter().map(|f| f.kind).collect(),
            faults,
            exceeded: vec![],
        }
    }

    fn active(axes: Vec<AxisFinding>) -> ActiveDiagnosis {
        let faults: Vec<DiagnosedFault> = axes.iter().flat_map(|a| a.faults.clone()).collect();
        ActiveDiagnosis {
            status: if faults.is_empty() {
                Status::Healthy
            } else {
                Status::Fault
            },
            faults,
            axes,
            periods: 20,
            view: View::True,
            settings: ActiveSettings::default(),
            speed_rpm: 3000.0,
            dropped_lines_hz: vec![],
            interval_growth: 1.0,
            commissioned: false,
        }
    }

    fn iso(explanations: Vec<Vec<DiagnosedFault>>, exceeded: &[&str]) -> Isolation {
        Isolation {
            exceeded: exceeded
                .iter()
                .map(|n| Exceedance {
                    residual: ResidualId::Network {
                        name: n.to_string(),
                    },
                    value: 10.0,
                    threshold: 1.0,
                })
                .collect(),
            strength: if exceeded.is_empty() {
                None
            } else {
                Some(10.0)
            },
            explanations,
        }
    }

    #[test]
    fn nothing_found_gives_no_hypothesis() {
        let m = merge(
            Some(&iso(vec![], &[])),
            Some(&active(vec![finding("z1", vec![]), finding("z4", vec![])])),
            &[axis("z1"), axis("z4")],
        );
        assert!(m.hypotheses.is_empty());
        assert!(!m.unexplained);
        assert!(m.notes.is_empty());
    }

    #[test]
    fn an_active_finding_the_passive_networks_cannot_see_is_the_explanation() {
        let bias = fault(FaultKind::BiasCurrent, "z1", Some((0.25, 0.001)));
        let m = merge(
            Some(&iso(vec![], &[])),
            Some(&active(vec![
                finding("z1", vec![bias.clone()]),
                finding("z4", vec![]),
            ])),
            &[axis("z1"), axis("z4")],
        );
        assert_eq!(m.hypotheses.len(), 1);
        assert_eq!(m.hypotheses[0].faults, vec![bias]);
    }

    #[test]
    fn a_confirmed_passive_fault_keeps_the_narrower_estimate() {
        let passive_ks = DiagnosedFault {
            estimate: Some(Estimate {
                value: 16001.0,
                interval: [15990.0, 16012.0],
                unit: FaultKind::SensorGain.unit(),
                source: Source::Passive,
            }),
            ..fault(FaultKind::SensorGain, "z4", None)
        };
        let active_ks = fault(FaultKind::SensorGain, "z4", Some((16000.0, 50.0)));
        let m = merge(
            Some(&iso(vec![vec![passive_ks.clone()]], &["A4c"])),
            Some(&active(vec![
                finding("z1", vec![]),
                finding("z4", vec![active_ks]),
            ])),
            &[axis("z1"), axis("z4")],
        );
        assert_eq!(m.hypotheses.len(), 1);
        assert_eq!(m.hypotheses[0].faults, vec![passive_ks]);
        assert!(m.notes.is_empty());
    }

    #[test]
    fn an_unconfirmed_passive_electrical_fault_is_noted_and_kept() {
        let ks = fault(FaultKind::SensorGain, "z1", None);
        let m = merge(
            Some(&iso(vec![vec![ks.clone()]], &["A1c"])),
            Some(&active(vec![finding("z1", vec![]), finding("z4", vec![])])),
            &[axis("z1"), axis("z4")],
        );
        assert_eq!(m.hypotheses.len(), 1);
        assert_eq!(
            m.notes,
            vec![Note::PassiveNotConfirmed { fault: ks.clone() }]
        );
    }

    #[test]
    fn passive_faults_elsewhere_join_the_active_ones() {
        let shaft = DiagnosedFault::new(FaultKind::ShaftStiffness, Location::Element(1));
        let bias = fault(FaultKind::BiasCurrent, "z4", Some((0.2, 0.001)));
        let m = merge(
            Some(&iso(vec![vec![shaft.clone()]], &["A1"])),
            Some(&active(vec![
                finding("z1", vec![]),
                finding("z4", vec![bias.clone()]),
            ])),
            &[axis("z1"), axis("z4")],
        );
        assert_eq!(m.hypotheses.len(), 1);
        assert_eq!(
            sorted_keys(&m.hypotheses[0].faults),
            sorted_keys(&[shaft, bias])
        );
    }

    #[test]
    fn an_ambiguous_axis_gives_one_hypothesis_per_kind() {
        let ks = fault(FaultKind::SensorGain, "z4", Some((16000.0, 30.0)));
        let ib = fault(FaultKind::BiasCurrent, "z4", Some((0.26, 0.002)));
        let m = merge(
            None,
            Some(&active(vec![
                finding("z1", vec![]),
                finding("z4", vec![ks.clone(), ib.clone()]),
            ])),
            &[axis("z1"), axis("z4")],
        );
        assert_eq!(m.hypotheses.len(), 2);
        assert_eq!(m.hypotheses[0].faults, vec![ks]);
        assert_eq!(m.hypotheses[1].faults, vec![ib]);
    }

    #[test]
    fn non_minimal_explanations_are_dropped() {
        let ks = fault(FaultKind::SensorGain, "z1", Some((16000.0, 30.0)));
        let shaft = DiagnosedFault::new(FaultKind::ShaftStiffness, Location::Element(0));
        // Passive: sensor z1 | shaft 1; active confirms sensor z1.
        let m = merge(
            Some(&iso(vec![vec![ks.clone()], vec![shaft]], &["A1", "A1c"])),
            Some(&active(vec![
                finding("z1", vec![ks.clone()]),
                finding("z4", vec![]),
            ])),
            &[axis("z1"), axis("z4")],
        );
        assert_eq!(m.hypotheses.len(), 1, "{:?}", m.hypotheses);
        assert_eq!(m.hypotheses[0].faults, vec![ks]);
    }

    #[test]
    fn unexplained_passive_residuals_are_flagged() {
        let m = merge(Some(&iso(vec![], &["A4"])), None, &[]);
        assert!(m.unexplained);
        assert!(m.hypotheses.is_empty());
    }

    #[test]
    fn without_test_signals_passive_electrical_faults_stand() {
        let ks = fault(FaultKind::SensorGain, "z1", None);
        let m = merge(Some(&iso(vec![vec![ks.clone()]], &["A1c"])), None, &[]);
        assert_eq!(m.hypotheses, vec![Hypothesis { faults: vec![ks] }]);
        assert!(m.notes.is_empty());
    }
}
