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
    /// The paper's study on the embedded rig (for now: the model summary).
    Reproduce(ModelArgs),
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
    /// Output CSV file (a `.meta.json` sidecar is written beside it).
    #[arg(long, value_name = "F.csv")]
    pub out: std::path::PathBuf,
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
    /// `default` prints the embedded rig file; `check` parses a rig file and summarises it.
    #[arg(value_parser = ["default", "check"])]
    pub action: String,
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
