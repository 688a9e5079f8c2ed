//! Active magnetic bearing axes: linearised force `f = kz x + ki i` with
//! `kz = 4 km ib^2 / g^3`, `ki = 4 km ib / g^2` (paper Eq. 2-3; method.md section 2),
//! a sensor `v = ks x` and a power amplifier `i = kp u`.

use serde::{Deserialize, Serialize};

use super::BearingError;
use crate::linalg::StateSpace;
use crate::rotor::Direction;

/// Electrical and magnetic parameters of one actuation axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AmbAxisParams {
    /// Bearing constant km (N m^2/A^2), > 0.
    pub km: f64,
    /// Bias current ib (A), > 0.
    pub bias_current: f64,
    /// Nominal air gap g (m), > 0.
    pub air_gap: f64,
    /// Sensor gain ks (V/m), non-zero.
    pub sensor_gain: f64,
    /// Power-amplifier gain kp (A/V), non-zero (negative in the reference rig).
    pub amplifier_gain: f64,
}

impl AmbAxisParams {
    /// Force/current gain `ki = 4 km ib / g^2` (N/A) (paper Eq. 3).
    pub fn ki(&self) -> f64 {
        4.0 * self.km * self.bias_current / self.air_gap.powi(2)
    }

    /// Negative stiffness `kz = 4 km ib^2 / g^3` (N/m), added as `-kz` to K (paper Eq. 3).
    pub fn kz(&self) -> f64 {
        4.0 * self.km * self.bias_current.powi(2) / self.air_gap.powi(3)
    }

    /// `km` from a force/current gain: `km = ki g^2 / (4 ib)` (inverse of paper Eq. 3).
    pub fn km_from_ki(ki: f64, bias_current: f64, air_gap: f64) -> f64 {
        ki * air_gap * air_gap / (4.0 * bias_current)
    }

    /// Check the parameters are physical.
    ///
    /// # Errors
    /// [`BearingError::InvalidAmb`] naming the parameter and value.
    pub fn validate(&self, what: &str) -> Result<(), BearingError> {
        let positive = [
            ("km", self.km),
            ("bias_current", self.bias_current),
            ("air_gap", self.air_gap),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(BearingError::InvalidAmb {
                    what: what.to_string(),
                    field: name,
                    value: v,
                    reason: "must be finite and positive",
                });
            }
        }
        for (name, v) in [
            ("sensor_gain", self.sensor_gain),
            ("amplifier_gain", self.amplifier_gain),
        ] {
            if !(v.is_finite() && v != 0.0) {
                return Err(BearingError::InvalidAmb {
                    what: what.to_string(),
                    field: name,
                    value: v,
                    reason: "must be finite and non-zero",
                });
            }
        }
        Ok(())
    }
}

/// A radial AMB at one node, acting in y and z, each axis with its own controller copy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MagneticBearing {
    /// 0-based node.
    pub node: usize,
    /// Nominal (design) parameters, the same for y and z; the controller was designed for them.
    pub nominal: AmbAxisParams,
    /// Actual parameters of the y axis (differ from nominal under a fault).
    pub y: AmbAxisParams,
    /// Actual parameters of the z axis.
    pub z: AmbAxisParams,
    /// The controller, the same on both axes.
    pub controller: StateSpace,
    /// How the controller was specified (for reports): `reference`, `pid`, `state-space`, `transfer-function`.
    pub controller_kind: String,
}

impl MagneticBearing {
    /// A healthy bearing: both axes at the nominal parameters.
    pub fn new(
        node: usize,
        nominal: AmbAxisParams,
        controller: StateSpace,
        controller_kind: &str,
    ) -> Self {
        MagneticBearing {
            node,
            y: nominal.clone(),
            z: nominal.clone(),
            nominal,
            controller,
            controller_kind: controller_kind.to_string(),
        }
    }

    /// Actual parameters of one axis.
    pub fn axis(&self, dir: Direction) -> &AmbAxisParams {
        match dir {
            Direction::Y => &self.y,
            Direction::Z => &self.z,
        }
    }

    /// Mutable actual parameters of one axis.
    pub fn axis_mut(&mut self, dir: Direction) -> &mut AmbAxisParams {
        match dir {
            Direction::Y => &mut self.y,
            Direction::Z => &mut self.z,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference() -> AmbAxisParams {
        AmbAxisParams {
            km: AmbAxisParams::km_from_ki(8.0, 0.307, 1.0e-3),
            bias_current: 0.307,
            air_gap: 1.0e-3,
            sensor_gain: 19000.0,
            amplifier_gain: -0.25,
        }
    }

    #[test]
    fn reference_constants() {
        let p = reference();
        assert!((p.km - 6.5147e-6).abs() < 1e-9);
        assert!((p.ki() - 8.0).abs() < 1e-12);
        assert!((p.kz() - 2456.0).abs() < 0.05, "kz = {}", p.kz());
    }

    #[test]
    fn bias_current_scaling() {
        // method.md section 2: ki scales by r, kz by r^2.
        for (ib, ki, kz) in [(0.250, 6.515, 1628.7), (0.204, 5.316, 1084.5)] {
            let mut p = reference();
            p.bias_current = ib;
            assert!((p.ki() - ki).abs() < 5e-4, "ki({ib}) = {}", p.ki());
            assert!((p.kz() - kz).abs() < 0.05, "kz({ib}) = {}", p.kz());
            let r = ib / 0.307;
            assert!((p.ki() / 8.0 - r).abs() < 1e-12);
            assert!((p.kz() / reference().kz() - r * r).abs() < 1e-12);
        }
    }
}
