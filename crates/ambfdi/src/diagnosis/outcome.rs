//! The outcome of diagnosing a record: the verdict with its typed parts, the passive and active
//! evidence behind it, and what was read; its prose comes from `Display`.

use std::fmt;

use serde::{Deserialize, Serialize};

use super::active::ActiveDiagnosis;
use super::passive::PassiveEvidence;
use super::verdict::{
    BlindSpot, DataProblem, DiagnosedFault, Exceedance, Hypothesis, Note, Remedy, Status,
};
use crate::simulation::View;

/// What was read of the record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecordSummary {
    /// The view its displacements are in.
    pub view: View,
    /// Sample rate (Hz).
    pub rate_hz: f64,
    /// Window (s).
    pub window_s: f64,
    /// Whole windows used.
    pub windows: usize,
    /// Samples read.
    pub samples: u64,
    /// Samples after the last whole window (not used).
    pub leftover_samples: u64,
    /// The running speed (rpm) the record was diagnosed at.
    pub speed_rpm: f64,
}

/// The diagnosis of a record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Diagnosis {
    /// The verdict.
    pub status: Status,
    /// The faults every explanation shares (for `fault`: the explanation), with estimates.
    pub faults: Vec<DiagnosedFault>,
    /// Every explanation (one for `fault`, several for `ambiguous`).
    pub hypotheses: Vec<Hypothesis>,
    /// Residuals over their thresholds.
    pub exceeded: Vec<Exceedance>,
    /// The weakest evidence: the smallest value/threshold among the exceeded networks.
    pub strength: Option<f64>,
    /// Fault kinds the residuals in use cannot see in this view.
    pub blind_spots: Vec<BlindSpot>,
    /// Problems with the record's data.
    pub data_problems: Vec<DataProblem>,
    /// Remarks.
    pub notes: Vec<Note>,
    /// The passive networks' numbers (absent when the record could not be used or the detector
    /// has no networks).
    pub passive: Option<PassiveEvidence>,
    /// The test-signal rows' findings (absent without test signals).
    pub active: Option<ActiveDiagnosis>,
    /// What was read.
    pub record: RecordSummary,
}

impl Diagnosis {
    /// Every fault of every hypothesis, once.
    pub fn candidates(&self) -> Vec<&DiagnosedFault> {
        let mut v: Vec<&DiagnosedFault> = Vec::new();
        for h in &self.hypotheses {
            for f in &h.faults {
                if !v.iter().any(|x| x.same_as(f)) {
                    v.push(f);
                }
            }
        }
        v
    }
}

fn list<T: fmt::Display>(items: &[T], sep: &str) -> String {
    items
        .iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(sep)
}

impl fmt::Display for Diagnosis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.status {
            Status::Healthy => write!(f, "Healthy: no residual exceeds its threshold.")?,
            Status::Fault => write!(f, "Fault: {}.", list(&self.hypotheses[0].faults, "; "))?,
            Status::Ambiguous if self.hypotheses.is_empty() => write!(
                f,
                "Abnormal, not isolable: no candidate fault explains the residuals over their thresholds."
            )?,
            Status::Ambiguous => write!(
                f,
                "Abnormal, ambiguous: the residuals cannot tell apart {}.",
                list(&self.hypotheses, " | ")
            )?,
            Status::Inconclusive => write!(
                f,
                "Inconclusive: the residuals in use see no fault kind in this view."
            )?,
            Status::OutOfEnvelope => write!(
                f,
                "Out of envelope: the record was taken outside the conditions the detector covers; no verdict."
            )?,
            Status::Unusable => write!(f, "Unusable record: {}.", list(&self.data_problems, "; "))?,
        }
        if !self.exceeded.is_empty() {
            write!(f, " Evidence: {}", list(&self.exceeded, ", "))?;
            if let Some(s) = self.strength {
                write!(f, "; weakest evidence {s:.1}x its threshold")?;
            }
            write!(f, ".")?;
        }
        if !self.blind_spots.is_empty() {
            let kinds: Vec<&str> = self.blind_spots.iter().map(|b| b.kind.words()).collect();
            write!(
                f,
                " The residuals in use cannot see {} faults at any location, so this verdict does not rule them out",
                kinds.join(" or ")
            )?;
            write!(f, ".")?;
            let mut remedies: Vec<(Remedy, Vec<&str>)> = Vec::new();
            for b in self.blind_spots.iter().filter(|b| b.remedy != Remedy::None) {
                match remedies.iter_mut().find(|(r, _)| *r == b.remedy) {
                    Some((_, kinds)) => kinds.push(b.kind.words()),
                    None => remedies.push((b.remedy, vec![b.kind.words()])),
                }
            }
            for (r, kinds) in remedies {
                let s = r.to_string();
                let mut c = s.chars();
                let first = c
                    .next()
                    .map(|x| x.to_uppercase().to_string())
                    .unwrap_or_default();
                write!(
                    f,
                    " To see {} faults: {first}{}.",
                    kinds.join(", "),
                    c.as_str()
                )?;
            }
        }
        if self.status != Status::Unusable && !self.data_problems.is_empty() {
            write!(f, " Data: {}.", list(&self.data_problems, "; "))?;
        }
        for n in &self.notes {
            let s = n.to_string();
            let mut c = s.chars();
            if let Some(first) = c.next() {
                write!(f, " {}{}.", first.to_uppercase(), c.as_str())?;
            }
        }
        Ok(())
    }
}
