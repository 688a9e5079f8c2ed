//! Online monitoring (beyond the paper; method.md section 14): a stream of samples cut into
//! windows, each window diagnosed by the one diagnosis path ([`crate::diagnosis::diagnose`]),
//! and a sequential decision over the windows: Page's two-sided CUSUM (Page 1954) on every
//! residual, standardized by its healthy distribution, with thresholds from a target mean time
//! between false alarms (the run length of normal increments by Brook & Evans' Markov chain;
//! Basseville & Nikiforov 1993 for the method). Alarms name
//! the fault from the diagnosis of the windows since the estimated change; an alarm clears when
//! every chart is back at rest.

mod baseline;
mod csv_stream;
mod cusum;
mod false_alarm;
mod stream;
mod window;

pub use baseline::{Baseline, BaselineSettings, ResidualBaseline, healthy_baseline};
pub use csv_stream::{CsvStream, StreamRow};
pub use cusum::{
    Cusum, normal_arl0, normal_tail, normal_threshold, siegmund_arl0, siegmund_threshold,
};
pub use false_alarm::{FalseAlarms, HealthyDraw, false_alarms};
pub use stream::{
    AlarmReport, Chart, ClearReport, Monitor, MonitorEvent, MonitorSettings, MonitorState,
    Standing, WindowReport, charts,
};
pub use window::{WindowDone, WindowEvaluator, residual_shift, window_residuals};

use crate::diagnosis::DiagnosisError;
use crate::simulation::SimulationError;

/// Errors of the monitor.
#[derive(Debug, Clone, thiserror::Error)]
pub enum MonitorError {
    /// A window could not be diagnosed, or the stream does not fit the detector.
    #[error(transparent)]
    Diagnosis(#[from] DiagnosisError),
    /// The healthy baseline's simulation failed.
    #[error(transparent)]
    Simulation(#[from] SimulationError),
    /// The loop could not be built.
    #[error(transparent)]
    ClosedLoop(#[from] crate::closed_loop::ClosedLoopError),
    /// No healthy baseline.
    #[error("healthy baseline: {0}")]
    Baseline(String),
    /// Bad settings.
    #[error("{0}")]
    Settings(String),
    /// The stream itself: malformed, non-finite, out of order (naming the stream and line).
    #[error("{name}: line {line}: {message}")]
    Stream {
        /// The stream's name.
        name: String,
        /// The line (1-based, the header is line 1).
        line: u64,
        /// What is wrong.
        message: String,
    },
    /// Reading the stream failed.
    #[error("{name}: {message}")]
    Io {
        /// The stream's name.
        name: String,
        /// The failure.
        message: String,
    },
    /// The consumer of the events failed.
    #[error("output: {0}")]
    Output(String),
}
