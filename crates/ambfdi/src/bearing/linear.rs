//! A linear bearing: stiffness and damping per direction added to K and C.

use serde::{Deserialize, Serialize};

use super::BearingError;

/// Linear spring-damper support at one node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinearBearing {
    /// 0-based node.
    pub node: usize,
    /// Stiffness in y (N/m).
    pub kyy: f64,
    /// Stiffness in z (N/m).
    pub kzz: f64,
    /// Damping in y (N s/m).
    pub cyy: f64,
    /// Damping in z (N s/m).
    pub czz: f64,
}

impl LinearBearing {
    /// Check the coefficients are finite and non-negative.
    ///
    /// # Errors
    /// [`BearingError::InvalidLinear`] naming the coefficient.
    pub fn validate(&self, what: &str) -> Result<(), BearingError> {
        for (name, v) in [
            ("kyy", self.kyy),
            ("kzz", self.kzz),
            ("cyy", self.cyy),
            ("czz", self.czz),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(BearingError::InvalidLinear {
                    what: what.to_string(),
                    field: name,
                    value: v,
                });
            }
        }
        Ok(())
    }
}
