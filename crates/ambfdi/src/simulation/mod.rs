//! Time-domain simulation of the closed loop: exact discretisation, a fast modal stepper, a dense
//! reference stepper, output channels and streaming sinks (method.md section 6).

mod channels;
mod dense;
mod derive;
mod discretise;
mod modal;
mod physical;
mod plan;
mod run;
mod stepper;
mod switch;

pub use channels::{Channel, ChannelKind, View, build_channels, default_channel_labels};
pub use dense::DenseStepper;
pub use derive::{Derivation, DerivingSink};
pub use discretise::{Discretisation, psd_factor};
pub use modal::ModalBasis;
pub use physical::{Physical, SiUnit};
pub use plan::{NOISE_FACTOR_TOLERANCE, NOISE_RANK_CUTOFF, PlanInfo, SimulationPlan};
pub use run::{FanOut, RunOptions, SampleSink, VecSink, pipelined, run, run_pipelined};
pub use stepper::{BLOCK, BlockStepper};
pub use switch::run_switched;

use crate::analysis::AnalysisError;
use crate::bearing::AxisId;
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
    /// A channel listed twice.
    #[error("channel: channel `{0}` is listed twice")]
    DuplicateChannel(String),
    /// A `d_<axis>` channel of an axis that receives no test signal.
    #[error(
        "channel: `{label}`: no test signal is injected into `{axis}` (injected: {})",
        axis_list(injected)
    )]
    NoTestSignal {
        /// The channel.
        label: String,
        /// The axis part of the label.
        axis: String,
        /// The axes that do receive a test signal.
        injected: Vec<AxisId>,
    },
    /// A `u_<axis>` or `i_<axis>` channel of an axis that is not an AMB axis.
    #[error("channel: `{label}`: no AMB axis `{axis}`")]
    NoSuchAxis {
        /// The channel.
        label: String,
        /// The axis part of the label.
        axis: String,
    },
    /// A label that is neither a state nor an axis channel.
    #[error("channel: `{label}` is not a state of this rig (e.g. {}, {}, {})", examples[0], examples[1], examples[2])]
    NotAState {
        /// The label.
        label: String,
        /// Three state labels of the rig: the first, the first velocity and the last.
        examples: [String; 3],
    },
    /// A channel of the detector that the record's signals cannot give.
    #[error("channel `{channel}` cannot be derived from the record: it needs {needs}")]
    CannotDerive {
        /// The channel.
        channel: String,
        /// What it needs.
        needs: String,
    },
    /// A channel the data do not have.
    #[error("channel: the data have no channel `{0}`")]
    MissingChannel(String),
    /// Bad settings.
    #[error("{0}")]
    Settings(String),
    /// A test signal designed for another sample rate.
    #[error(
        "the test signal of {axis} is designed for {signal_hz} Hz, the simulation runs at {rate_hz} Hz"
    )]
    SignalRate {
        /// The signal's axis.
        axis: AxisId,
        /// The rate the signal was designed for (Hz).
        signal_hz: f64,
        /// The simulation's rate (Hz).
        rate_hz: f64,
    },
    /// A test signal on an axis that is not an AMB axis.
    #[error("test signal on `{0}`, which is not an AMB axis")]
    SignalAxis(AxisId),
    /// A numerical failure.
    #[error("linear algebra: {0}")]
    Linalg(String),
    /// A sink failed.
    #[error("{0}")]
    Sink(String),
}

/// `z1, z4`, or `none`.
fn axis_list(axes: &[AxisId]) -> String {
    if axes.is_empty() {
        "none".to_string()
    } else {
        axes.iter()
            .map(|a| a.label())
            .collect::<Vec<_>>()
            .join(", ")
    }
}
