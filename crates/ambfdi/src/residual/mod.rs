//! Residual generators: compatibility equations derived from the closed-loop structure (paper
//! Eq. 13), the networks of paper Table 1 that map their unmeasured terms, and the training set.

pub mod active;
mod axis_equations;
mod compatibility;
mod corr_ref;
mod measurement;
mod network;
mod structure;
mod training;

pub use axis_equations::AxisEquations;
pub use compatibility::{
    CorrelationSet, Equation, Quantity, Residual, RowKind, Status, Term, derive, quantity_label,
};
pub use measurement::MeasurementSet;
pub use network::{CorrRef, NetworkKind, NetworkSpec, paper_name, paper_networks};
pub use structure::DescriptorForm;
pub use training::{
    MAX_TRAINING_SAMPLES, TrainedNetwork, TrainingReport, TrainingSet, TrainingSettings,
    analytic_correlations, correlation_set, generate_training_set, input_scale, msd_percent,
    train_networks,
};

use crate::analysis::AnalysisError;
use crate::bearing::AxisId;
use crate::closed_loop::ClosedLoopError;
use crate::linalg::LinalgError;

/// Errors of the residual layer.
#[derive(Debug, Clone, thiserror::Error)]
pub enum ResidualError {
    /// A bad network or equation specification.
    #[error("{0}")]
    Spec(String),
    /// Bad settings.
    #[error("{0}")]
    Settings(String),
    /// An axis that is not an AMB axis of the loop.
    #[error("`{0}` is not an AMB axis of this rig")]
    NotAnAmbAxis(AxisId),
    /// A correlation of a signal that is not a state of the loop.
    #[error("{correlation}: `{signal}` is not a state of this rig")]
    UnknownSignal {
        /// The correlation.
        correlation: CorrRef,
        /// Its signal that is not a state.
        signal: String,
    },
    /// A network that reads a signal that is not measured.
    #[error("network {network}: {correlation} uses `{signal}`, which is not measured")]
    NotMeasured {
        /// Network name.
        network: String,
        /// The correlation.
        correlation: CorrRef,
        /// Its signal that is not measured.
        signal: String,
    },
    /// A training set without a correlation a network reads.
    #[error("training set lacks {0}")]
    MissingCorrelation(CorrRef),
    /// A record without a channel the active residuals read.
    #[error("the data lack the channel `{0}`")]
    MissingChannel(String),
    /// A record too short for active diagnosis.
    #[error(
        "active diagnosis needs at least 3 whole periods of the test signal, the record holds {periods}"
    )]
    TooFewPeriods {
        /// Whole periods in the record.
        periods: usize,
    },
    /// A singular matrix at a line of the test signals.
    #[error("the {what} is singular at {omega} rad/s")]
    Singular {
        /// The matrix: `rotor's dynamic stiffness` or `reduced compliance`.
        what: &'static str,
        /// The line (rad/s).
        omega: f64,
    },
    /// A numerical failure.
    #[error(transparent)]
    Linalg(#[from] LinalgError),
    /// The model is unstable or could not be built.
    #[error(transparent)]
    ClosedLoop(#[from] ClosedLoopError),
    /// An analysis failed.
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    /// Training failed.
    #[error("network {network}: {message}")]
    Training {
        /// Network name.
        network: String,
        /// What failed.
        message: String,
    },
}
