//! Which signals the detector measures.

use serde::{Deserialize, Serialize};

use crate::closed_loop::ClosedLoop;

/// A set of measured states, by label.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeasurementSet {
    /// Measured state labels.
    pub labels: Vec<String>,
}

impl MeasurementSet {
    /// The default: every AMB axis's displacement and velocity, every controller state, and the
    /// extra displacement sensors named in `extra` (the reference rig: y3 and z3, as paper
    /// Table 1's R(z3, z4) implies).
    pub fn default_for(cl: &ClosedLoop, extra: &[String]) -> Self {
        let mut labels = Vec::new();
        for ax in cl.axes() {
            labels.push(ax.id.label());
            labels.push(format!("d{}", ax.id.label()));
        }
        for e in extra {
            if !labels.contains(e) {
                labels.push(e.clone());
            }
        }
        for ax in cl.axes() {
            for s in ax.controller.state_labels() {
                labels.push(format!("{s}_{}", ax.id.label()));
            }
        }
        MeasurementSet { labels }
    }

    /// A boolean mask over the closed loop's states.
    pub fn mask(&self, cl: &ClosedLoop) -> Vec<bool> {
        cl.state_labels()
            .iter()
            .map(|l| self.labels.contains(l))
            .collect()
    }
}
