//! Excitation of the rotor: rotating unbalance and white-noise forces (method.md section 5).

mod noise;
pub mod test_signal;
mod unbalance;

pub use noise::{Noise, force_intensity};
pub use test_signal::{
    InjectionSettings, MAX_LEVEL_PERCENT, MAX_LINES, MAX_PERIOD_SAMPLES, SignalKind, TestSignal,
};
pub use unbalance::{Unbalance, unbalance_forces};

use serde::{Deserialize, Serialize};

use crate::bearing::AxisId;

/// Errors in an excitation description.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExcitationError {
    /// A bad value.
    #[error("{0}")]
    Invalid(String),
    /// An unbalance on a node the rotor does not have.
    #[error("unbalance {index}: node {node} does not exist (nodes 1..={n_nodes})")]
    NoSuchNode {
        /// 1-based unbalance index.
        index: usize,
        /// 1-based node.
        node: usize,
        /// Number of nodes.
        n_nodes: usize,
    },
    /// An injection without axes.
    #[error("injection: no axis to inject into")]
    NoInjectionAxis,
    /// An injection axis given twice.
    #[error("injection: axis {0} is listed twice")]
    DuplicateInjectionAxis(AxisId),
    /// A line spacing that does not give a whole number (>= 8) of samples per period.
    #[error(
        "injection: spacing_hz = {spacing_hz} Hz at {rate_hz} Hz gives {samples} samples per period; it must be a whole number >= 8"
    )]
    PeriodNotWhole {
        /// Line spacing (Hz).
        spacing_hz: f64,
        /// Sample rate (Hz).
        rate_hz: f64,
        /// Samples per period, `rate / spacing`.
        samples: f64,
    },
    /// A PRBS register length without a primitive polynomial here.
    #[error("prbs: register length {0} not supported (5, 6, 7, 9, 10, 11)")]
    PrbsLength(u32),
}

/// Unbalance plus noise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Excitation {
    /// Unbalances.
    pub unbalances: Vec<Unbalance>,
    /// White noise.
    pub noise: Noise,
}
