//! Subcommands of the `ambfdi` binary.

mod args;
mod bench;
mod commission;
mod detector;
#[cfg(feature = "nats")]
mod fleet;
mod guard;
mod interrupt;
mod model;
mod monitor;
mod options;
mod output;
mod progress;
mod report;
mod rig_check;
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
    interrupt::install();
    // `print!` panics when standard output fails (a full disk, a closed descriptor): that one
    // panic is an error of the run, reported like any other, not a crash.
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if stdout_failure(info.payload()).is_none() {
            default_hook(info);
        }
    }));
    let res = match std::panic::catch_unwind(run) {
        Ok(r) => r.and_then(|code| flush_stdout().map(|()| code)),
        Err(payload) => match stdout_failure(payload.as_ref()) {
            Some(m) => Err(anyhow::anyhow!(m)),
            None => std::panic::resume_unwind(payload),
        },
    };
    match res {
        Ok(code) => std::process::ExitCode::from(code),
        Err(e) => {
            eprintln!("error: {}", error_text(&e));
            std::process::ExitCode::from(2)
        }
    }
}

/// The message of a panic of `print!` on a failed standard output.
fn stdout_failure(payload: &(dyn std::any::Any + Send)) -> Option<String> {
    let text = payload
        .downcast_ref::<String>()
        .map(|s| s.as_str())
        .or_else(|| payload.downcast_ref::<&str>().copied())?;
    text.strip_prefix("failed printing to stdout: ")
        .map(|e| format!("cannot write to standard output: {e}"))
}

fn flush_stdout() -> Result<()> {
    use std::io::Write;
    std::io::stdout()
        .flush()
        .map_err(|e| anyhow::anyhow!("cannot write to standard output: {e}"))
}

/// An error and its causes, each said once: a cause already in the text is left out, and one
/// that repeats the text so far replaces it.
pub fn error_text(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let c = cause.to_string();
        if c.is_empty() || out.contains(&c) {
            continue;
        }
        if out.is_empty() || c.contains(&out) {
            out = c;
        } else {
            out = format!("{out}: {c}");
        }
    }
    out
}

/// Parse the command line and run the subcommand; the exit code (0, or the verdict of
/// `detect --exit-status`).
pub fn run() -> Result<u8> {
    let cli = Cli::parse();
    let done = |r: Result<()>| r.map(|()| 0);
    match cli.command {
        Command::Rig(a) => done(rig_check::rig(a)),
        Command::Model(a) => done(model::model(a)),
        Command::Campbell(a) => done(model::campbell(a)),
        Command::Covariance(a) => done(signals::covariance_cmd(a)),
        Command::Simulate(a) => done(signals::simulate_cmd(a)),
        Command::Correlate(a) => done(signals::correlate_cmd(a)),
        Command::Train(a) => done(detector::train_cmd(a)),
        Command::Equations(a) => done(detector::equations_cmd(a)),
        Command::Detect(a) => detector::detect_cmd(a),
        Command::Monitor(a) => done(monitor::monitor_cmd(a)),
        Command::Publish(a) => done(publish_cmd(a)),
        Command::Commission(a) => done(commission::commission_cmd(a)),
        Command::Reproduce(a) => done(study::reproduce_cmd(a)),
        Command::Bench(a) => done(bench::bench_cmd(a)),
        Command::Report(a) => done(report::report_cmd(a)),
    }
}

/// `publish`: the `nats` feature's, or an error saying it is off.
fn publish_cmd(a: args::PublishArgs) -> Result<()> {
    #[cfg(feature = "nats")]
    return fleet::publish_cmd(a);
    #[cfg(not(feature = "nats"))]
    {
        let _ = a;
        Err(no_nats())
    }
}

/// The error of a NATS option in a build without the `nats` feature.
#[cfg(not(feature = "nats"))]
pub(crate) fn no_nats() -> anyhow::Error {
    anyhow::anyhow!(
        "this ambfdi was built without NATS support: build it with `cargo build --release -p ambfdi-cli --features nats`"
    )
}

#[cfg(test)]
mod tests {
    use super::error_text;

    #[test]
    fn each_cause_is_said_once() {
        let source = std::io::Error::new(std::io::ErrorKind::NotFound, "No such file (os error 2)");
        let e = anyhow::Error::new(ambfdi::config::ConfigError::Io {
            path: "x.toml".into(),
            source,
        });
        assert_eq!(
            error_text(&e),
            "cannot read rig file x.toml: No such file (os error 2)"
        );
        let e = anyhow::anyhow!("x.toml: [[bearing]] entry 2: bad").context("x.toml");
        assert_eq!(error_text(&e), "x.toml: [[bearing]] entry 2: bad");
        let e = anyhow::anyhow!("inner").context("outer");
        assert_eq!(error_text(&e), "outer: inner");
    }
}
