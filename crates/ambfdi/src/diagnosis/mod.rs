//! Detection and diagnosis: the MSD index, thresholds calibrated on healthy simulations, the fault
//! signature table, isolation, active diagnosis by test signals, saved detectors, and the one path
//! from a record's evidence to a typed [`Diagnosis`] (method.md sections 8-11).

pub mod active;
mod calibrate;
mod commission;
mod detector;
mod diagnose;
mod evidence;
mod isolate;
mod merge;
mod msd;
mod outcome;
mod passive;
mod record;
mod signature;
mod train;
mod trend;
mod verdict;

pub use calibrate::{
    CalibrationSettings, HealthyJob, HealthyRecord, band_jobs, band_speeds, calibrate,
    calibrate_band, calibrate_band_on, calibrate_on, calibration_jobs, healthy_jobs,
    healthy_records, simulate_grouped, simulate_healthy,
};
pub use commission::{
    BaselineEntry, CommissionSettings, CommissionWarning, Commissioning, FIT_NAMES, FitParameter,
    FittedParameter, ModelUpdate, commission, update_model,
};
pub use detector::{
    AxisNominal, Calibration, CalibrationRecord, DETECTOR_FORMAT, DETECTOR_FORMAT_VERSION,
    Detector, DetectorError, SpeedThresholds,
};
pub use diagnose::{IMPLAUSIBLE_RATIO, SATURATED_FRACTION, diagnose};
pub use evidence::{
    ChannelSummary, Evidence, EvidenceSettings, EvidenceSink, channel_labels, channel_pairs,
};
pub use isolate::{Isolation, isolate};
pub use merge::{Merged, merge};
pub use msd::{NetworkMsd, WindowValues, network_msd};
pub use outcome::{Diagnosis, RecordSummary};
pub use passive::{PassiveEvidence, passive, passive_at, t975};
pub use record::{
    RecordSettings, simulate_evidence, simulate_windows, simulate_windows_derived,
    simulate_windows_with,
};
pub use signature::{
    POSSIBLE, STRONG, SignatureEntry, SignatureTable, TEST_AMPLIFIER_GAIN, TEST_BIAS_CURRENT,
    TEST_SENSOR_GAIN, TEST_SHAFT_STIFFNESS, analytic_msd, analytic_values, candidate_faults,
    signature_table,
};
pub use train::{DetectorSettings, Stage, train_detector};
pub use trend::window_msd;
pub use verdict::{
    BlindSpot, DataProblem, DiagnosedFault, Estimate, Exceedance, Hypothesis, Note, Remedy,
    ResidualId, Source, Status,
};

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
    /// A fault that does not fit the rig.
    #[error(transparent)]
    Fault(#[from] crate::fault::FaultError),
    /// Bad settings.
    #[error("{0}")]
    Settings(String),
    /// Bad or insufficient data.
    #[error("{0}")]
    Data(String),
}
