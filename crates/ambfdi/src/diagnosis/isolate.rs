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
