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
    TrainedNetwork, TrainingReport, TrainingSet, TrainingSettings, analytic_correlations,
    correlation_set, generate_training_set, input_scale, msd_percent, train_networks,
};

use crate::analysis::AnalysisError;
use crate::closed_loop::ClosedLoopError;

/// Errors of the residual layer.
#[derive(Debug, Clone, thiserror::Error)]
pub enum ResidualError {
    /// A bad network or equation specification.
    #[error("{0}")]
    Spec(String),
    /// Bad settings.
    #[error("{0}")]
    Settings(String),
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
