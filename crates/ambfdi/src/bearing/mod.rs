//! Bearings: linear supports and active magnetic bearings (paper Eq. 1-3; method.md section 2).

mod amb;
mod linear;

pub use amb::{AmbAxisParams, MagneticBearing};
pub use linear::LinearBearing;

use serde::{Deserialize, Serialize};

use crate::rotor::Direction;

/// Errors in a bearing description.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BearingError {
    /// A bad AMB parameter.
    #[error("{what}: {field} = {value} {reason}")]
    InvalidAmb {
        /// Which bearing.
        what: String,
        /// The parameter.
        field: &'static str,
        /// The bad value.
        value: f64,
        /// Why it is bad.
        reason: &'static str,
    },
    /// A bad linear-bearing coefficient.
    #[error("{what}: {field} = {value} must be finite and non-negative")]
    InvalidLinear {
        /// Which bearing.
        what: String,
        /// The coefficient.
        field: &'static str,
        /// The bad value.
        value: f64,
    },
}

/// A bearing of either kind.
#[allow(clippy::large_enum_variant)] // a handful per rig
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Bearing {
    /// A linear spring-damper.
    Linear(LinearBearing),
    /// An active magnetic bearing.
    Magnetic(MagneticBearing),
}

impl Bearing {
    /// The 0-based node the bearing sits on.
    pub fn node(&self) -> usize {
        match self {
            Bearing::Linear(b) => b.node,
            Bearing::Magnetic(b) => b.node,
        }
    }
}

/// An actuation axis: a direction at a node (`z1` is z at node 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct AxisId {
    /// Direction (sorted y before z).
    pub direction: Direction,
    /// 0-based node.
    pub node: usize,
}

impl AxisId {
    /// The label, e.g. `z1` (node 1-based).
    pub fn label(&self) -> String {
        format!("{}{}", self.direction.letter(), self.node + 1)
    }

    /// Parse a label such as `z1` or `y4` (1-based node).
    pub fn parse(s: &str) -> Option<AxisId> {
        let s = s.trim();
        let (dir, rest) = match s.chars().next()? {
            'y' | 'Y' => (Direction::Y, &s[1..]),
            'z' | 'Z' => (Direction::Z, &s[1..]),
            _ => return None,
        };
        let node: usize = rest.parse().ok()?;
        if node == 0 {
            return None;
        }
        Some(AxisId {
            direction: dir,
            node: node - 1,
        })
    }
}

impl std::fmt::Display for AxisId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.label())
    }
}
