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
    /// The paper's study on the embedded rig (for now: the model summary).
    Reproduce(ModelArgs),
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
    #[arg(long, value_name = "RPM")]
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
