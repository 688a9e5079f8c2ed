//! Analyses of the closed loop: modal, Campbell (with mode tracks, crossings and separation
//! margins), harmonic response, covariance and the model's spectrum.
//! Each is a plain function returning a plain result struct.

mod campbell;
mod covariance;
mod harmonic;
mod lowest;
mod modal;
mod shape;
mod spectrum;
mod test_signal_design;
mod tracking;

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
pub use shape::{ShapeKind, shape_kind};
pub use spectrum::{LineSource, ModelSpectrum, SpectralLine, model_spectrum, noise_psd};
pub use test_signal_design::{
    InjectionDesign, design_injection, injection_correlation, injection_lines, zoh_factor,
};
pub use tracking::{
    Crossing, ModeTrack, SeparationMargin, TrackPoint, crossings, separation_margin, track_modes,
};

use crate::bearing::AxisId;
use crate::closed_loop::ClosedLoopError;
use crate::excitation::ExcitationError;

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
    /// Bad excitation or injection settings.
    #[error(transparent)]
    Excitation(#[from] ExcitationError),
    /// A test signal asked for on an axis that is not an AMB axis.
    #[error("injection: `{0}` is not an AMB axis of this rig")]
    NotAnAmbAxis(AxisId),
    /// A state label the loop does not have.
    #[error("no state `{0}`")]
    NoSuchState(String),
    /// The mass matrix is not positive definite.
    #[error("eigen-decomposition failed: mass matrix is not positive definite")]
    SingularMass,
    /// `j Omega I - A` is singular: Omega is an eigenvalue of the loop on the imaginary axis.
    #[error("linear algebra: (j Omega I - A) is singular at Omega = {omega} rad/s")]
    SingularAtFrequency {
        /// The frequency (rad/s).
        omega: f64,
    },
}
