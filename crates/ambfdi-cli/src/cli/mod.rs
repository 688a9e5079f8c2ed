//! Subcommands of the `ambfdi` binary.

mod args;
mod bench;
mod detector;
mod model;
mod output;
mod progress;
mod report;
mod ross;
mod signals;
mod study;

use anyhow::Result;
use clap::Parser;

pub use args::{Cli, Command};

/// The binary's entry point: run, print an error chain, exit 2 on error.
pub fn main() -> std::process::ExitCode {
    // Behave like other Unix tools when the reader of stdout goes away (`ambfdi ... | head`).
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}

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
