//! Subcommands of the `ambfdi` binary.

mod args;
mod bench;
mod detector;
mod model;
mod output;
mod progress;
mod report;
mod signals;
mod study;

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
        Command::Train(a) => detector::train_cmd(a),
        Command::Equations(a) => detector::equations_cmd(a),
        Command::Detect(a) => detector::detect_cmd(a),
        Command::Reproduce(a) => study::reproduce_cmd(a),
        Command::Bench(a) => bench::bench_cmd(a),
        Command::Report(a) => report::report_cmd(a),
    }
}
