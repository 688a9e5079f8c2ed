//! Rotating unbalance: per disc `U = m e Omega^2 exp(j beta)`, `f_y = Re(U e^{j Omega t})`,
//! `f_z = Re(-j U e^{j Omega t})` (forward; method.md section 5).

use nalgebra::{Complex, DVector};
use serde::{Deserialize, Serialize};

use super::ExcitationError;
use crate::rotor::{DofKind, DofMap};

/// An unbalance mass at a node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Unbalance {
    /// 0-based node.
    pub node: usize,
    /// Unbalance mass m (kg), >= 0.
    pub mass: f64,
    /// Radius e (m), >= 0.
    pub radius: f64,
    /// Phase beta (rad).
    pub phase: f64,
}

impl Unbalance {
    /// Complex force amplitude `U = m e Omega^2 e^{j beta}` (N) at speed `omega` (rad/s).
    pub fn amplitude(&self, omega: f64) -> Complex<f64> {
        Complex::from_polar(self.mass * self.radius * omega * omega, self.phase)
    }

    /// Check the unbalance.
    ///
    /// # Errors
    /// [`ExcitationError::NoSuchNode`], or [`ExcitationError::Invalid`] naming the field.
    pub fn validate(&self, index: usize, n_nodes: usize) -> Result<(), ExcitationError> {
        if self.node >= n_nodes {
            return Err(ExcitationError::NoSuchNode {
                index: index + 1,
                node: self.node + 1,
                n_nodes,
            });
        }
        for (name, v) in [("mass", self.mass), ("radius", self.radius)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ExcitationError::Invalid(format!(
                    "unbalance {}: {name} = {v} must be finite and >= 0",
                    index + 1
                )));
            }
        }
        if !self.phase.is_finite() {
            return Err(ExcitationError::Invalid(format!(
                "unbalance {}: phase = {} is not finite",
                index + 1,
                self.phase
            )));
        }
        Ok(())
    }
}

/// The complex generalised-force amplitude F (n_dof) of a set of unbalances at speed `omega`:
/// `f(t) = Re(F e^{j Omega t})`.
pub fn unbalance_forces(
    map: DofMap,
    unbalances: &[Unbalance],
    omega: f64,
) -> DVector<Complex<f64>> {
    let mut f = DVector::from_element(map.n_dof(), Complex::new(0.0, 0.0));
    for u in unbalances {
        let a = u.amplitude(omega);
        f[map.index(DofKind::Y, u.node)] += a;
        f[map.index(DofKind::Z, u.node)] += Complex::new(0.0, -1.0) * a;
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_amplitude_and_rms() {
        let u = Unbalance {
            node: 0,
            mass: 1.0e-4,
            radius: 0.025,
            phase: 0.0,
        };
        let w = 3000.0 * std::f64::consts::PI / 30.0;
        let a = u.amplitude(w).norm();
        assert!((a - 0.24674).abs() < 1e-5);
        assert!((a / 2f64.sqrt() - 0.17447).abs() < 1e-5);
    }

    #[test]
    fn forward_rotation() {
        // f_y = cos(Omega t), f_z = sin(Omega t) for phase 0: z lags y by 90 degrees.
        let map = DofMap { n_nodes: 1 };
        let u = Unbalance {
            node: 0,
            mass: 1.0,
            radius: 1.0,
            phase: 0.0,
        };
        let f = unbalance_forces(map, &[u], 1.0);
        let t = 0.3_f64;
        let e = Complex::from_polar(1.0, t);
        assert!(((f[0] * e).re - t.cos()).abs() < 1e-15);
        assert!(((f[2] * e).re - t.sin()).abs() < 1e-15);
    }
}
