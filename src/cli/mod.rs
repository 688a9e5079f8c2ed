//! Subcommands of the `ambfdi` binary.

mod args;
mod model;
mod output;
mod progress;
mod signals;

use anyhow::Result;
use clap::Parser;

pub use args::{Cli, Command};

/// Parse the command line and run the subcommand.
pub fn run() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Rig(a) => model::rig(a),
        Command::Model(a) => model::model(a),
        Command::Campbell(a) => model::campbell(a),
        Command::Covariance(a) => signals::covariance_cmd(a),
        Command::Simulate(a) => signals::simulate_cmd(a),
        Command::Correlate(a) => signals::correlate_cmd(a),
        Command::Reproduce(a) => model::model(a),
    }
}
