//! Excitation of the rotor: rotating unbalance and white-noise forces (method.md section 5).

mod noise;
pub mod test_signal;
mod unbalance;

pub use noise::{Noise, force_intensity};
pub use test_signal::{InjectionSettings, SignalKind, TestSignal};
pub use unbalance::{Unbalance, unbalance_forces};

use serde::{Deserialize, Serialize};

/// Errors in an excitation description.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExcitationError {
    /// A bad value.
    #[error("{0}")]
    Invalid(String),
}

/// Unbalance plus noise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Excitation {
    /// Unbalances.
    pub unbalances: Vec<Unbalance>,
    /// White noise.
    pub noise: Noise,
}
