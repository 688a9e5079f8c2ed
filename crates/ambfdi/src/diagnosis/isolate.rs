//! Isolation: the exceeded thresholds read against the signature table. Healthy; a fault with
//! kind and location; or ambiguous, with the candidates; and a plain statement of the fault kinds
//! the residuals in use cannot see.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::signature::{SignatureEntry, SignatureTable};
use crate::fault::{FaultKind, Location};

/// Verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// No threshold exceeded.
    Healthy,
    /// One explanation.
    Fault,
    /// Several explanations, or none in the table.
    Ambiguous,
}

/// A diagnosed fault.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiagnosedFault {
    /// Kind (`sensor-gain`, ...).
    pub kind: FaultKind,
    /// Axis label (`z1`), element or node number.
    pub axis: String,
    /// Estimated faulty parameter (SI), when the residuals allow it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub estimate: Option<f64>,
    /// Interval of the estimate `[low, high]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub interval: Option<[f64; 2]>,
    /// Unit of the estimate.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
}

/// A diagnosis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Diagnosis {
    /// Verdict.
    pub status: Status,
    /// The fault(s) of the unique explanation (empty unless `fault`).
    pub faults: Vec<DiagnosedFault>,
    /// For `ambiguous`: every minimal explanation, each a list of `kind:location`.
    pub candidates: Vec<Vec<String>>,
    /// Networks over their threshold.
    pub exceeded: Vec<String>,
    /// Weakest evidence: the smallest MSD/threshold among the exceeded networks (how sure).
    pub strength: Option<f64>,
    /// Fault kinds none of the residuals in use can see.
    pub invisible_kinds: Vec<FaultKind>,
    /// A readable account.
    pub text: String,
}

fn location_label(l: &Location) -> String {
    l.to_string()
}

fn entry_label(e: &SignatureEntry) -> String {
    format!("{}:{}", e.kind.name(), location_label(&e.location))
}

/// Isolate from the per-network MSD and thresholds with a signature table; explanations of up to
/// `max_faults` simultaneous faults are searched, the smallest first.
pub fn isolate(
    msd: &BTreeMap<String, f64>,
    thresholds: &BTreeMap<String, f64>,
    table: &SignatureTable,
    max_faults: usize,
) -> Diagnosis {
    let exceeded: Vec<String> = msd
        .iter()
        .filter(|(n, v)| thresholds.get(*n).is_some_and(|t| **v > *t))
        .map(|(n, _)| n.clone())
        .collect();
    let invisible_kinds = table.invisible_kinds();
    let blind_text = if invisible_kinds.is_empty() {
        String::new()
    } else {
        format!(
            " The residuals in use cannot see {} faults at any location (the model gives them no signature), so this verdict does not rule them out.",
            invisible_kinds
                .iter()
                .map(|k| k.name())
                .collect::<Vec<_>>()
                .join(" or ")
        )
    };
    if exceeded.is_empty() {
        return Diagnosis {
            status: Status::Healthy,
            faults: vec![],
            candidates: vec![],
            exceeded,
            strength: None,
            invisible_kinds,
            text: format!("Healthy: no network exceeds its threshold.{blind_text}"),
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
    let mut explanations: Vec<Vec<&SignatureEntry>> = Vec::new();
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
                explanations.push(set.to_vec());
            }
        });
        if !explanations.is_empty() {
            break;
        }
    }
    let over = exceeded
        .iter()
        .map(|n| format!("{n} {:.2} % (threshold {:.2} %)", msd[n], thresholds[n]))
        .collect::<Vec<_>>()
        .join(", ");
    match explanations.len() {
        0 => Diagnosis {
            status: Status::Ambiguous,
            faults: vec![],
            candidates: vec![],
            exceeded,
            strength: Some(strength),
            invisible_kinds,
            text: format!(
                "Abnormal, not isolable: {over}; no fault of up to {max_faults} in the signature table gives this pattern.{blind_text}"
            ),
        },
        1 => {
            let set = &explanations[0];
            let faults: Vec<DiagnosedFault> = set
                .iter()
                .map(|e| DiagnosedFault {
                    kind: e.kind,
                    axis: location_label(&e.location),
                    estimate: None,
                    interval: None,
                    unit: None,
                })
                .collect();
            let names = set
                .iter()
                .map(|e| entry_label(e))
                .collect::<Vec<_>>()
                .join(" and ");
            let kind_note = if set.iter().all(|e| e.kind.is_electrical()) {
                "electrical"
            } else if set.iter().all(|e| !e.kind.is_electrical()) {
                "mechanical (not electrical)"
            } else {
                "mixed electrical and mechanical"
            };
            Diagnosis {
                status: Status::Fault,
                faults,
                candidates: vec![set.iter().map(|e| entry_label(e)).collect()],
                exceeded,
                strength: Some(strength),
                invisible_kinds,
                text: format!(
                    "Fault: {names} ({kind_note}); evidence {over}; weakest evidence {strength:.1}x its threshold.{blind_text}"
                ),
            }
        }
        _ => {
            let cands: Vec<Vec<String>> = explanations
                .iter()
                .map(|s| s.iter().map(|e| entry_label(e)).collect())
                .collect();
            Diagnosis {
                status: Status::Ambiguous,
                faults: vec![],
                candidates: cands.clone(),
                exceeded,
                strength: Some(strength),
                invisible_kinds,
                text: format!(
                    "Abnormal, ambiguous: {over}; the residuals cannot tell apart {}.{blind_text}",
                    cands
                        .iter()
                        .map(|c| c.join(" + "))
                        .collect::<Vec<_>>()
                        .join(" | ")
                ),
            }
        }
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
