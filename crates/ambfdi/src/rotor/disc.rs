//! Rigid disc: mass on both translations, diametral inertia on both slopes, polar inertia in the
//! gyroscopic matrix (method.md section 1).

use serde::{Deserialize, Serialize};

use super::RotorError;

/// A rigid disc at one node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Disc {
    /// 0-based node index.
    pub node: usize,
    /// Mass md (kg), >= 0.
    pub mass: f64,
    /// Diametral moment of inertia Id (kg m^2), >= 0.
    pub diametral_inertia: f64,
    /// Polar moment of inertia Ip (kg m^2), >= 0.
    pub polar_inertia: f64,
}

impl Disc {
    /// Check that the properties are finite and non-negative and the node exists.
    ///
    /// # Errors
    /// [`RotorError::InvalidDisc`] naming the property and value, or [`RotorError::NoSuchNode`].
    pub fn validate(&self, index: usize, n_nodes: usize) -> Result<(), RotorError> {
        if self.node >= n_nodes {
            return Err(RotorError::NoSuchNode {
                what: format!("disc {}", index + 1),
                node: self.node + 1,
                n_nodes,
            });
        }
        let fields = [
            ("mass", self.mass),
            ("diametral_inertia", self.diametral_inertia),
            ("polar_inertia", self.polar_inertia),
        ];
        for (name, v) in fields {
            if !(v.is_finite() && v >= 0.0) {
                return Err(RotorError::InvalidDisc {
                    index: index + 1,
                    field: name,
                    value: v,
                });
            }
        }
        Ok(())
    }
}
