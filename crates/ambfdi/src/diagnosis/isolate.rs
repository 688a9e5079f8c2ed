//! Isolation: the exceeded thresholds read against the signature table, giving every minimal set
//! of candidate faults that explains them (none, one, or several).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::signature::{SignatureEntry, SignatureTable};
use super::verdict::{DiagnosedFault, Exceedance, ResidualId};

/// What the passive residuals say: the networks over their thresholds and the minimal sets of
/// candidate faults that explain them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Isolation {
    /// Networks over their thresholds.
    pub exceeded: Vec<Exceedance>,
    /// The smallest MSD/threshold among them.
    pub strength: Option<f64>,
    /// Every minimal explanation (empty when nothing is exceeded, or when nothing explains it).
    pub explanations: Vec<Vec<DiagnosedFault>>,
}

/// Isolate from the per-network MSD and thresholds with a signature table; explanations of up to
/// `max_faults` simultaneous faults are searched, the smallest first.
pub fn isolate(
    msd: &BTreeMap<String, f64>,
    thresholds: &BTreeMap<String, f64>,
    table: &SignatureTable,
    max_faults: usize,
) -> Isolation {
    let exceeded: Vec<String> = msd
        .iter()
        .filter(|(n, v)| thresholds.get(*n).is_some_and(|t| **v > *t))
        .map(|(n, _)| n.clone())
        .collect();
    let exceedances: Vec<Exceedance> = exceeded
        .iter()
        .map(|n| Exceedance {
            residual: ResidualId::Network { name: n.clone() },
            value: msd[n],
            threshold: thresholds[n],
        })
        .collect();
    if exceeded.is_empty() {
        return Isolation {
            exceeded: exceedances,
            strength: None,
            explanations: vec![],
        };
    }
    let strength = exceeded
        .iter()
        .filter_map(|n| Some(msd.get(n)? / thresholds.get(n)?))
        .fold(f64::INFINITY, f64::min);
    // A candidate can take part if every network it clearly moves is exceeded.
    let usable: Vec<&SignatureEntry> = table
        .entries
        .iter()
        .filter(|e| !e.strong.is_empty() && e.strong.iter().all(|r| exceeded.contains(r)))
        .collect();
    // A set explains the record if every exceeded network is one the set can move, and each member
    // clearly moves a network that no other member could.
    let mut explanations: Vec<Vec<DiagnosedFault>> = Vec::new();
    for size in 1..=max_faults.max(1) {
        combos(&usable, size, &mut |set: &[&SignatureEntry]| {
            let explained = exceeded
                .iter()
                .all(|n| set.iter().any(|e| e.possible.contains(n)));
            let needed = exceeded
                .iter()
                .any(|n| set.iter().any(|e| e.strong.contains(n)));
            // Each member must be needed: it clearly moves a network no other member moves.
            let minimal = set.iter().all(|e| {
                e.strong.iter().any(|n| {
                    !set.iter()
                        .any(|o| !std::ptr::eq(*o, *e) && o.possible.contains(n))
                })
            });
            if explained && needed && minimal {
                explanations.push(
                    set.iter()
                        .map(|e| DiagnosedFault::new(e.kind, e.location))
                        .collect(),
                );
            }
        });
        if !explanations.is_empty() {
            break;
        }
    }
    Isolation {
        exceeded: exceedances,
        strength: Some(strength),
        explanations,
    }
}

/// Call `f` on every combination of `size` items.
fn combos<'a>(items: &[&'a SignatureEntry], size: usize, f: &mut dyn FnMut(&[&'a SignatureEntry])) {
    fn rec<'a>(
        items: &[&'a SignatureEntry],
        size: usize,
        start: usize,
        cur: &mut Vec<&'a SignatureEntry>,
        f: &mut dyn FnMut(&[&'a SignatureEntry]),
    ) {
        if cur.len() == size {
            f(cur);
            return;
        }
        for i in start..items.len() {
            cur.push(items[i]);
            rec(items, size, i + 1, cur, f);
            cur.pop();
        }
    }
    rec(items, size, 0, &mut Vec::new(), f);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bearing::AxisId;
    use crate::fault::{FaultKind, Location};
    use crate::simulation::View;

    fn entry(kind: FaultKind, loc: Location, strong: &[&str], possible: &[&str]) -> SignatureEntry {
        let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        SignatureEntry {
            kind,
            location: loc,
            test_fault: String::new(),
            stable: true,
            msd: BTreeMap::new(),
            responds: names(possible),
            strong: names(strong),
            possible: names(possible),
        }
    }

    fn axis(s: &str) -> Location {
        Location::Axis(AxisId::parse(s).unwrap())
    }

    /// Sensor faults move their controller network strongly and the mechanical one possibly; a
    /// stiffness fault of element 1 moves both mechanical networks; bias current moves nothing.
    fn table() -> SignatureTable {
        SignatureTable {
            view: View::True,
            entries: vec![
                entry(FaultKind::SensorGain, axis("z1"), &["A1c"], &["A1c", "A1"]),
                entry(FaultKind::SensorGain, axis("z4"), &["A4c"], &["A4c", "A4"]),
                entry(
                    FaultKind::ShaftStiffness,
                    Location::Element(0),
                    &["A1", "A4"],
                    &["A1", "A4"],
                ),
                entry(
                    FaultKind::ShaftStiffness,
                    Location::Element(2),
                    &["A4"],
                    &["A4"],
                ),
                entry(FaultKind::BiasCurrent, axis("z1"), &[], &[]),
            ],
        }
    }

    fn values(over: &[&str]) -> (BTreeMap<String, f64>, BTreeMap<String, f64>) {
        let mut msd = BTreeMap::new();
        let mut th = BTreeMap::new();
        for n in ["A1", "A4", "A1c", "A4c"] {
            msd.insert(n.to_string(), if over.contains(&n) { 5.0 } else { 0.1 });
            th.insert(n.to_string(), 1.0);
        }
        (msd, th)
    }

    fn keys(iso: &Isolation) -> Vec<Vec<String>> {
        iso.explanations
            .iter()
            .map(|e| e.iter().map(|f| f.key()).collect())
            .collect()
    }

    #[test]
    fn nothing_exceeded_explains_nothing() {
        let (m, t) = values(&[]);
        let iso = isolate(&m, &t, &table(), 2);
        assert!(iso.exceeded.is_empty() && iso.explanations.is_empty());
        assert_eq!(iso.strength, None);
    }

    #[test]
    fn one_controller_network_is_one_sensor_fault() {
        let (m, t) = values(&["A1c", "A1"]);
        let iso = isolate(&m, &t, &table(), 2);
        assert_eq!(keys(&iso), vec![vec!["sensor-gain:z1".to_string()]]);
        assert_eq!(iso.exceeded.len(), 2);
        assert!((iso.strength.unwrap() - 5.0).abs() < 1e-12);
    }

    #[test]
    fn two_controller_networks_are_two_simultaneous_sensor_faults() {
        let (m, t) = values(&["A1c", "A4c"]);
        let iso = isolate(&m, &t, &table(), 2);
        assert_eq!(
            keys(&iso),
            vec![vec![
                "sensor-gain:z1".to_string(),
                "sensor-gain:z4".to_string()
            ]]
        );
        // With at most one fault, nothing explains it.
        assert!(isolate(&m, &t, &table(), 1).explanations.is_empty());
    }

    #[test]
    fn a_pattern_two_candidates_explain_is_ambiguous() {
        let (m, t) = values(&["A4"]);
        let iso = isolate(&m, &t, &table(), 2);
        assert_eq!(keys(&iso), vec![vec!["shaft-stiffness:3".to_string()]]);
        let (m, t) = values(&["A1", "A4"]);
        let iso = isolate(&m, &t, &table(), 2);
        assert_eq!(iso.explanations.len(), 1, "{:?}", keys(&iso));
        assert_eq!(keys(&iso)[0], vec!["shaft-stiffness:1".to_string()]);
        let mut amb = table();
        amb.entries.push(entry(
            FaultKind::ShaftStiffness,
            Location::Element(1),
            &["A1", "A4"],
            &["A1", "A4"],
        ));
        let iso = isolate(&m, &t, &amb, 2);
        assert_eq!(iso.explanations.len(), 2, "{:?}", keys(&iso));
    }

    #[test]
    fn a_pattern_no_candidate_gives_is_not_isolable() {
        let (m, t) = values(&["A4c", "A1"]);
        let mut only_z1 = table();
        only_z1.entries.retain(|e| e.location == axis("z1"));
        let iso = isolate(&m, &t, &only_z1, 2);
        assert!(!iso.exceeded.is_empty() && iso.explanations.is_empty());
    }
}
