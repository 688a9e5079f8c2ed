//! Stability of the closed loop from the eigenvalues of A (method.md section 4: an unstable loop
//! is an error naming the offending eigenvalue).

use nalgebra::Complex;
use serde::{Deserialize, Serialize};

use super::{ClosedLoop, ClosedLoopError};

/// Eigenvalue summary of a closed loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stability {
    /// True when every eigenvalue has a real part below `-margin`.
    pub stable: bool,
    /// The largest real part (1/s).
    pub max_real_part: f64,
    /// The eigenvalue with the largest real part, `[re, im]`.
    pub worst: [f64; 2],
    /// Number of eigenvalues with real part >= -margin.
    pub n_unstable: usize,
    /// The tolerance used: `1e-9 (1 + max |lambda|)`, so that rigid-body (zero) eigenvalues count as unstable.
    pub margin: f64,
}

impl Stability {
    /// Classify a set of eigenvalues.
    pub fn from_eigenvalues(values: &[Complex<f64>]) -> Self {
        let scale = values.iter().map(|v| v.norm()).fold(0.0, f64::max);
        let margin = 1e-9 * (1.0 + scale);
        let mut worst = Complex::new(f64::NEG_INFINITY, 0.0);
        for v in values {
            if v.re > worst.re || (v.re == worst.re && v.im > worst.im) {
                worst = *v;
            }
        }
        if values.is_empty() {
            worst = Complex::new(f64::NEG_INFINITY, 0.0);
        }
        let n_unstable = values.iter().filter(|v| v.re >= -margin).count();
        Stability {
            stable: n_unstable == 0,
            max_real_part: worst.re,
            worst: [worst.re, worst.im.abs()],
            n_unstable,
            margin,
        }
    }
}

impl ClosedLoop {
    /// Eigenvalues of A (balanced before the QR iteration).
    ///
    /// # Errors
    /// [`ClosedLoopError::Eigen`] if the eigen-solver fails.
    pub fn eigenvalues(&self) -> Result<Vec<Complex<f64>>, ClosedLoopError> {
        crate::linalg::eigen(self.a(), false)
            .map(|e| e.values)
            .map_err(ClosedLoopError::Eigen)
    }

    /// Eigenvalue-based stability summary.
    ///
    /// # Errors
    /// [`ClosedLoopError::Eigen`] if the eigen-solver fails.
    pub fn stability(&self) -> Result<Stability, ClosedLoopError> {
        Ok(Stability::from_eigenvalues(&self.eigenvalues()?))
    }

    /// Succeed only for a stable loop.
    ///
    /// # Errors
    /// [`ClosedLoopError::Unstable`] naming the eigenvalue with the largest real part.
    pub fn require_stable(&self) -> Result<Stability, ClosedLoopError> {
        let s = self.stability()?;
        if s.stable {
            return Ok(s);
        }
        Err(ClosedLoopError::Unstable {
            speed_rpm: self.speed() * 30.0 / std::f64::consts::PI,
            re: s.worst[0],
            im: s.worst[1],
            hz: s.worst[1] / (2.0 * std::f64::consts::PI),
            n_unstable: s.n_unstable,
            n_states: self.n_states(),
        })
    }
}
