//! Time-domain simulation of the closed loop: exact discretisation, a fast modal stepper, a dense
//! reference stepper, output channels and streaming sinks (method.md section 6).

mod channels;
mod dense;
mod discretise;
mod modal;
mod plan;
mod run;
mod stepper;

pub use channels::{Channel, ChannelKind, View, build_channels, default_channel_labels};
pub use dense::DenseStepper;
pub use discretise::{Discretisation, psd_factor};
pub use modal::ModalBasis;
pub use plan::{NOISE_FACTOR_TOLERANCE, NOISE_RANK_CUTOFF, PlanInfo, SimulationPlan};
pub use run::{FanOut, RunOptions, SampleSink, VecSink, run};
pub use stepper::{BLOCK, BlockStepper};

use crate::analysis::AnalysisError;
use crate::closed_loop::ClosedLoopError;

/// Errors of a simulation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimulationError {
    /// The model is unstable or could not be built.
    #[error(transparent)]
    ClosedLoop(#[from] ClosedLoopError),
    /// An analysis step failed.
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    /// A bad channel.
    #[error("channel: {0}")]
    Channel(String),
    /// Bad settings.
    #[error("{0}")]
    Settings(String),
    /// A numerical failure.
    #[error("linear algebra: {0}")]
    Linalg(String),
    /// A sink failed.
    #[error("{0}")]
    Sink(String),
}
