//! Command-line arguments (clap derive).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

/// Model-based fault detection and isolation for flexible rotors on active magnetic bearings.
#[derive(Debug, Parser)]
#[command(name = "ambfdi", version, about, long_about = None)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print the embedded default rig file, or check a rig file.
    Rig(RigArgs),
    /// Build the closed loop and report its stability and modes.
    Model(ModelArgs),
    /// Modes over a range of speeds.
    Campbell(CampbellArgs),
    /// Stationary correlations (Lyapunov + harmonic).
    Covariance(CovarianceArgs),
    /// Time-domain simulation to CSV.
    Simulate(SimulateArgs),
    /// Windowed correlations of a CSV record.
    Correlate(CorrelateArgs),
    /// Train a detector (networks, thresholds, signatures) on the healthy model.
    Train(TrainArgs),
    /// Print the compatibility equations of the bearing axes.
    Equations(EquationsArgs),
    /// Diagnose a recorded CSV file with a trained detector.
    Detect(DetectArgs),
    /// The paper's study (Tables 3-5) on the embedded rig, published values beside ours.
    Reproduce(ReproduceArgs),
    /// Measure the speed figures (model, Lyapunov, simulation, training, study) on this machine.
    Bench(BenchArgs),
    /// Figures and an HTML page: the rig, its modes, its detector and (with --data) a diagnosis.
    Report(ReportArgs),
}

/// `ambfdi bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Shorter runs (skips the dense 1600-state eigen-solve and the 1000-state Lyapunov solve).
    #[arg(long)]
    pub quick: bool,
}

/// `ambfdi report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    #[command(flatten)]
    pub config: ConfigArg,
    /// A detector written by `ambfdi train` (its rig is used when --config is absent); one is
    /// trained for the report when absent.
    #[arg(long, value_name = "D.json")]
    pub detector: Option<std::path::PathBuf>,
    /// A record (CSV in the `simulate` format) to diagnose and show.
    #[arg(long, value_name = "F.csv")]
    pub data: Option<std::path::PathBuf>,
    /// Measurement view of the record's bearing displacements (and of the simulated ones):
    /// `true` or `sensor`; default: the record's sidecar's, else `true`.
    #[arg(long)]
    pub view: Option<String>,
    /// Window length (s) for the record; the calibration window when absent.
    #[arg(long, allow_negative_numbers = true, value_name = "S")]
    pub window: Option<f64>,
    /// Seed of the short simulations shown (and of the training, when one is trained).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output directory: index.html and every figure as SVG and PNG.
    #[arg(long, value_name = "DIR")]
    pub out: std::path::PathBuf,
}

/// `ambfdi train`.
#[derive(Debug, Args)]
pub struct TrainArgs {
    #[command(flatten)]
    pub config: ConfigArg,
    /// Seed of the training set, the restarts and the calibration records.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Number of training samples.
    #[arg(long)]
    pub samples: Option<usize>,
    #[command(flatten)]
    pub inject: InjectArgs,
    /// Output detector file (JSON).
    #[arg(long, value_name = "detector.json")]
    pub out: std::path::PathBuf,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `ambfdi equations`.
#[derive(Debug, Args)]
pub struct EquationsArgs {
    #[command(flatten)]
    pub config: ConfigArg,
    /// One axis (e.g. z1); all AMB axes when absent.
    #[arg(long)]
    pub axis: Option<String>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `ambfdi detect`.
#[derive(Debug, Args)]
pub struct DetectArgs {
    /// The detector file written by `ambfdi train`.
    #[arg(long, value_name = "D.json")]
    pub detector: std::path::PathBuf,
    /// The record (CSV in the `simulate` format).
    #[arg(long, value_name = "F.csv")]
    pub data: std::path::PathBuf,
    /// Measurement view of the record's bearing displacements: `true` or `sensor`; default: the
    /// record's sidecar's, else `true`.
    #[arg(long)]
    pub view: Option<String>,
    /// Window length (s); the calibration window when absent.
    #[arg(long, allow_negative_numbers = true, value_name = "S")]
    pub window: Option<f64>,
    /// Running speed of the record (rpm); default: the record's sidecar's, else the detector rig's.
    #[arg(long, allow_negative_numbers = true, value_name = "RPM")]
    pub speed: Option<f64>,
    /// Check the detector against this rig file.
    #[arg(long, value_name = "FILE")]
    pub config: Option<std::path::PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `ambfdi reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Master seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Windows per case.
    #[arg(long, default_value_t = 8)]
    pub windows: usize,
    /// Print the machine-readable form.
    #[arg(long)]
    pub json: bool,
    /// Write reproduce.md and reproduce.json into this directory.
    #[arg(long, value_name = "DIR")]
    pub out: Option<std::path::PathBuf>,
    /// Save the trained detector to this file as well.
    #[arg(long, value_name = "D.json")]
    pub save_detector: Option<std::path::PathBuf>,
    /// Write the report (index.html and every figure as SVG and PNG) into this directory.
    #[arg(long, value_name = "DIR")]
    pub report: Option<std::path::PathBuf>,
}

/// `ambfdi covariance`.
#[derive(Debug, Args)]
pub struct CovarianceArgs {
    #[command(flatten)]
    pub config: ConfigArg,
    /// Speed (rpm).
    #[arg(long, allow_negative_numbers = true, value_name = "RPM")]
    pub speed: Option<f64>,
    /// Noise level (% of the reference unbalance force).
    #[arg(long, allow_negative_numbers = true, value_name = "PCT")]
    pub noise: Option<f64>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `ambfdi simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub config: ConfigArg,
    /// Duration (s).
    #[arg(
        long,
        allow_negative_numbers = true,
        default_value_t = 4.0,
        value_name = "S"
    )]
    pub duration: f64,
    /// Sample rate (Hz).
    #[arg(
        long,
        allow_negative_numbers = true,
        default_value_t = 10000.0,
        value_name = "HZ"
    )]
    pub rate: f64,
    /// Noise level (%).
    #[arg(long, allow_negative_numbers = true, value_name = "PCT")]
    pub noise: Option<f64>,
    /// Speed (rpm).
    #[arg(long, allow_negative_numbers = true, value_name = "RPM")]
    pub speed: Option<f64>,
    /// Seed of the random generator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// `all`, or a comma-separated list of state labels (default: y, z at every node, bearing
    /// velocities, controller states).
    #[arg(long, value_name = "all|LIST")]
    pub channels: Option<String>,
    /// Measurement view of the bearing displacements: `true` or `sensor`.
    #[arg(long, default_value = "true")]
    pub view: String,
    /// A fault, e.g. `sensor-gain:z1=16000` (repeatable; added to the rig file's [[fault]]).
    #[arg(long = "fault", value_name = "KIND:LOC=VALUE")]
    pub faults: Vec<String>,
    #[command(flatten)]
    pub inject: InjectArgs,
    /// Output record, in the format of its extension: .csv, .mat (MATLAB level 5), .h5
    /// (HDF5), .parquet (with the `parquet` feature); a `.meta.json` sidecar is written beside it.
    #[arg(long, value_name = "F.csv|F.mat|F.h5|F.parquet")]
    pub out: std::path::PathBuf,
    /// Record format instead of the extension's: csv, mat, mat73 (MATLAB v7.3), h5, parquet.
    #[arg(long, value_name = "FORMAT")]
    pub format: Option<String>,
}

/// `ambfdi correlate`.
#[derive(Debug, Args)]
pub struct CorrelateArgs {
    /// The CSV record (header `t,<channels>`).
    #[arg(long, value_name = "F.csv")]
    pub data: std::path::PathBuf,
    /// Window length (s).
    #[arg(
        long,
        allow_negative_numbers = true,
        default_value_t = 4.0,
        value_name = "S"
    )]
    pub window: f64,
    /// Channels to use (comma-separated; default all).
    #[arg(long, value_name = "LIST")]
    pub channels: Option<String>,
    /// Also lagged correlations up to this lag (s), by FFT (JSON output).
    #[arg(long, allow_negative_numbers = true, value_name = "S")]
    pub max_lag: Option<f64>,
    /// Pairs for the lagged correlations, `a:b,c:d` (default: each channel with itself).
    #[arg(long, value_name = "a:b,...")]
    pub pairs: Option<String>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Test-signal injection options (active diagnosis, beyond the paper).
#[derive(Debug, Args, Clone, Default)]
pub struct InjectArgs {
    /// Inject the test signals of method.md section 11 into these AMB axes, e.g. `z1,z4`
    /// (overrides the rig file's [injection] axes).
    #[arg(long, value_name = "AXES", value_delimiter = ',')]
    pub inject: Vec<String>,
    /// Size of the test signals: % of the RMS unbalance vibration at each injected axis.
    #[arg(long, allow_negative_numbers = true, value_name = "PCT")]
    pub inject_level: Option<f64>,
}

/// The rig file option shared by all subcommands.
#[derive(Debug, Args, Clone)]
pub struct ConfigArg {
    /// Rig file (TOML); the embedded reference rig when absent.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
}

/// `ambfdi rig`.
#[derive(Debug, Args)]
pub struct RigArgs {
    /// `default` prints the embedded rig file; `check` parses a rig file and summarises it;
    /// `from-ross ROTOR.toml|.json` converts a rotor saved by ROSS (`rotor.save`) to a rig file.
    #[arg(value_parser = ["default", "check", "from-ross"])]
    pub action: String,
    /// The ROSS rotor file (`from-ross`).
    #[arg(value_name = "ROTOR.toml|.json")]
    pub file: Option<PathBuf>,
    /// Write the converted rig file here instead of printing it (`from-ross`).
    #[arg(long, value_name = "RIG.toml")]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub config: ConfigArg,
}

/// `ambfdi model`.
#[derive(Debug, Args)]
pub struct ModelArgs {
    #[command(flatten)]
    pub config: ConfigArg,
    /// Speed (rpm); the rig's operating speed when absent.
    #[arg(long, allow_negative_numbers = true, value_name = "RPM")]
    pub speed: Option<f64>,
    /// Print JSON instead of a readable summary.
    #[arg(long)]
    pub json: bool,
    /// Write the matrices (M, C, K, G, A, B) as JSON to this file.
    #[arg(long, value_name = "FILE")]
    pub export: Option<PathBuf>,
}

/// `ambfdi campbell`.
#[derive(Debug, Args)]
pub struct CampbellArgs {
    #[command(flatten)]
    pub config: ConfigArg,
    /// Speed range FROM:TO:STEP (rpm).
    #[arg(long, value_name = "FROM:TO:STEP")]
    pub speeds: String,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}
