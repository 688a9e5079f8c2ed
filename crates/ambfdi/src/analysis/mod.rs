//! Analyses of the closed loop: modal, Campbell, harmonic response and covariance.
//! Each is a plain function returning a plain result struct.

mod campbell;
mod covariance;
mod harmonic;
mod lowest;
mod modal;
mod test_signal_design;

pub use campbell::{CampbellPoint, CampbellResult, campbell, speed_range};
pub use covariance::{Covariance, covariance, lyapunov_solver, noise_input, unit_noise_covariance};
pub use harmonic::{
    UnbalanceSweep, harmonic_correlation, harmonic_state, harmonic_state_balanced,
    unbalance_response, unbalance_sweep,
};
pub use lowest::{LowestModes, LowestModesSettings, lowest_modes};
pub use modal::{
    ModalResult, ModalSettings, Mode, ModeShape, Whirl, modal_analysis, modes_from_pairs,
    undamped_frequencies,
};
pub use test_signal_design::{
    InjectionDesign, design_injection, injection_correlation, zoh_factor,
};

use crate::closed_loop::ClosedLoopError;

/// Errors of an analysis.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    /// The model could not be built or is unstable.
    #[error(transparent)]
    ClosedLoop(#[from] ClosedLoopError),
    /// An eigen-solver failure.
    #[error("eigen-decomposition failed: {0}")]
    Eigen(String),
    /// A linear solve failed.
    #[error("linear algebra: {0}")]
    Linalg(String),
    /// Bad settings.
    #[error("{0}")]
    Settings(String),
}
