//! A rig: rotor, bearings, operating speed and excitation together; the object every analysis
//! of a machine starts from.

use serde::{Deserialize, Serialize};

use crate::bearing::{AxisId, Bearing};
use crate::closed_loop::{ClosedLoop, ClosedLoopError};
use crate::excitation::Excitation;
use crate::rotor::{Direction, Rotor};

/// rpm to rad/s.
pub fn rpm_to_rad_s(rpm: f64) -> f64 {
    rpm * std::f64::consts::PI / 30.0
}

/// rad/s to rpm.
pub fn rad_s_to_rpm(w: f64) -> f64 {
    w * 30.0 / std::f64::consts::PI
}

/// A complete machine description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rig {
    /// A name for reports.
    pub name: String,
    /// The rotor.
    pub rotor: Rotor,
    /// Bearings in file order.
    pub bearings: Vec<Bearing>,
    /// Operating speed (rad/s).
    pub speed: f64,
    /// Unbalance and noise.
    pub excitation: Excitation,
}

impl Rig {
    /// The closed loop at the operating speed.
    ///
    /// # Errors
    /// As [`ClosedLoop::build`].
    pub fn closed_loop(&self) -> Result<ClosedLoop, ClosedLoopError> {
        self.closed_loop_at(self.speed)
    }

    /// The closed loop at another speed (rad/s).
    ///
    /// # Errors
    /// As [`ClosedLoop::build`].
    pub fn closed_loop_at(&self, speed: f64) -> Result<ClosedLoop, ClosedLoopError> {
        ClosedLoop::build(&self.rotor, &self.bearings, speed)
    }

    /// Operating speed in rpm.
    pub fn speed_rpm(&self) -> f64 {
        rad_s_to_rpm(self.speed)
    }

    /// AMB axes in closed-loop state order (y axes by node, then z axes by node).
    pub fn amb_axes(&self) -> Vec<AxisId> {
        let mut v: Vec<AxisId> = self
            .bearings
            .iter()
            .filter_map(|b| match b {
                Bearing::Magnetic(m) => Some(m.node),
                Bearing::Linear(_) => None,
            })
            .flat_map(|node| Direction::BOTH.map(|direction| AxisId { direction, node }))
            .collect();
        v.sort();
        v
    }

    /// The same rig at another speed (rad/s).
    pub fn with_speed(&self, speed: f64) -> Rig {
        Rig {
            speed,
            ..self.clone()
        }
    }
}

/// FNV-1a 64-bit hash of bytes, as 16 hex digits (a fingerprint, not a security measure).
pub fn fingerprint(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

impl Rig {
    /// A fingerprint of the whole rig (its canonical JSON form).
    pub fn hash(&self) -> String {
        fingerprint(serde_json::to_string(self).unwrap_or_default().as_bytes())
    }
}
