//! Subcommands of the `ambfdi` binary.

mod args;
mod bench;
mod detector;
mod model;
mod options;
mod output;
mod progress;
mod report;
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
        Ok(code) => std::process::ExitCode::from(code),
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}

/// Parse the command line and run the subcommand; the exit code (0, or the verdict of
/// `detect --exit-status`).
pub fn run() -> Result<u8> {
    let cli = Cli::parse();
    let done = |r: Result<()>| r.map(|()| 0);
    match cli.command {
        Command::Rig(a) => done(model::rig(a)),
        Command::Model(a) => done(model::model(a)),
        Command::Campbell(a) => done(model::campbell(a)),
        Command::Covariance(a) => done(signals::covariance_cmd(a)),
        Command::Simulate(a) => done(signals::simulate_cmd(a)),
        Command::Correlate(a) => done(signals::correlate_cmd(a)),
        Command::Train(a) => done(detector::train_cmd(a)),
        Command::Equations(a) => done(detector::equations_cmd(a)),
        Command::Detect(a) => detector::detect_cmd(a),
        Command::Reproduce(a) => done(study::reproduce_cmd(a)),
        Command::Bench(a) => done(bench::bench_cmd(a)),
        Command::Report(a) => done(report::report_cmd(a)),
    }
}
