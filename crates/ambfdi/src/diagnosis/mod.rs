//! Detection and diagnosis: the MSD index, thresholds calibrated on healthy simulations, the fault
//! signature table, isolation, and saved detectors (method.md sections 8-10).

pub mod active;
mod calibrate;
mod detect;
mod detector;
mod isolate;
mod msd;
mod record;
mod signature;
mod train;

pub use calibrate::{CalibrationSettings, HealthyRecord, calibrate, healthy_records};
pub use detect::{Detection, detect};
pub use detector::{
    AxisNominal, Calibration, CalibrationRecord, DETECTOR_FORMAT, DETECTOR_FORMAT_VERSION,
    Detector, DetectorError,
};
pub use isolate::{DiagnosedFault, Diagnosis, Status, isolate};
pub use msd::{NetworkMsd, WindowValues, network_msd};
pub use record::{
    RecordSettings, channel_labels, channel_pairs, simulate_windows, simulate_windows_with,
};
pub use signature::{
    SignatureEntry, SignatureTable, analytic_msd, analytic_values, candidate_faults,
    signature_table,
};
pub use train::{DetectorSettings, Stage, train_detector};

use crate::closed_loop::ClosedLoopError;
use crate::residual::ResidualError;
use crate::simulation::SimulationError;

/// Errors of detection and diagnosis.
#[derive(Debug, Clone, thiserror::Error)]
pub enum DiagnosisError {
    /// The model is unstable or could not be built.
    #[error(transparent)]
    ClosedLoop(#[from] ClosedLoopError),
    /// A residual-layer failure.
    #[error(transparent)]
    Residual(#[from] ResidualError),
    /// A simulation failure.
    #[error(transparent)]
    Simulation(#[from] SimulationError),
    /// A detector file problem.
    #[error(transparent)]
    Detector(#[from] DetectorError),
    /// An analysis failure.
    #[error(transparent)]
    Analysis(#[from] crate::analysis::AnalysisError),
    /// Bad settings.
    #[error("{0}")]
    Settings(String),
    /// Bad or insufficient data.
    #[error("{0}")]
    Data(String),
}
