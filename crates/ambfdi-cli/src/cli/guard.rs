//! Checks of the command line made before any work starts: outputs that may be written (a
//! regular file or nothing; never an input of the same run), limits of the work asked for.

use std::path::Path;

use ambfdi::record::{check_output, is_stdout, same_file};
use anyhow::{Result, bail};

/// The largest CSV file `simulate` writes without `--force` (bytes, estimated).
pub const MAX_OUTPUT_BYTES: f64 = 2.0 * (1u64 << 30) as f64;

/// The inputs of a run that reads a rig file, for the outputs' checks.
pub fn config_inputs(c: &super::args::ConfigArg) -> Vec<(&'static str, &Path)> {
    c.config.iter().map(|p| ("--config", p.as_path())).collect()
}

/// Check an output file given as `flag`: a regular file or absent (or `-` where `stream` allows
/// standard output), and none of `inputs`.
pub fn output_file(flag: &str, out: &Path, stream: bool, inputs: &[(&str, &Path)]) -> Result<()> {
    if is_stdout(out) {
        if stream {
            return Ok(());
        }
        bail!("{flag} -: this output cannot be written to standard output; give a file");
    }
    check_output(out).map_err(|e| anyhow::anyhow!("{flag} {e}"))?;
    not_an_input(flag, out, inputs)
}

/// Check an output directory given as `flag`: absent or a directory, and none of `inputs`.
pub fn output_dir(flag: &str, dir: &Path, inputs: &[(&str, &Path)]) -> Result<()> {
    if is_stdout(dir) {
        bail!("{flag} -: a directory of files cannot be written to standard output");
    }
    if let Ok(m) = std::fs::metadata(dir)
        && !m.is_dir()
    {
        bail!(
            "{flag} {}: exists and is not a directory; it is left untouched",
            dir.display()
        );
    }
    // The directory will be created: its nearest existing ancestor must be a directory.
    let mut up = dir.parent();
    while let Some(p) = up.filter(|p| !p.as_os_str().is_empty()) {
        match std::fs::metadata(p) {
            Ok(m) if m.is_dir() => break,
            Ok(_) => bail!(
                "{flag} {}: cannot create the directory: {} is not a directory",
                dir.display(),
                p.display()
            ),
            Err(_) => up = p.parent(),
        }
    }
    not_an_input(flag, dir, inputs)
}

fn not_an_input(flag: &str, out: &Path, inputs: &[(&str, &Path)]) -> Result<()> {
    for (name, input) in inputs {
        if same_file(out, input) {
            bail!(
                "{flag} {} is also the input of {name}: writing it would destroy that input; write the output elsewhere",
                out.display()
            );
        }
    }
    Ok(())
}

/// The size of a CSV record of `samples` rows of `channels` numbers (and the time), estimated
/// from the widest numbers the writer prints (bytes).
pub fn csv_size_estimate(samples: u64, channels: usize) -> f64 {
    samples as f64 * (12.0 + 24.0 * channels as f64)
}

/// `n` in bytes for a person (`8.0 TB`).
pub fn bytes_text(n: f64) -> String {
    let units = ["B", "kB", "MB", "GB", "TB", "PB"];
    let mut v = n;
    let mut u = 0;
    while v >= 1000.0 && u + 1 < units.len() {
        v /= 1000.0;
        u += 1;
    }
    format!("{v:.1} {}", units[u])
}

/// Refuse a `simulate` output larger than [`MAX_OUTPUT_BYTES`] unless `force`.
pub fn output_size(samples: u64, channels: usize, rate: f64, force: bool) -> Result<()> {
    let bytes = csv_size_estimate(samples, channels);
    if bytes > MAX_OUTPUT_BYTES && !force {
        bail!(
            "--duration x --rate x channels: {samples} samples of {channels} channels at {rate} Hz make a CSV file of about {}, more than the {} written without --force; shorten --duration, lower --rate, choose fewer --channels, or add --force if you mean it",
            bytes_text(bytes),
            bytes_text(MAX_OUTPUT_BYTES)
        );
    }
    Ok(())
}

/// The `--config` of a subcommand that takes no rig file: an error that says why.
pub fn no_config(command: &str, config: Option<&Path>, why: &str) -> Result<()> {
    if let Some(c) = config {
        bail!(
            "--config {}: `ambfdi {command}` takes no rig file: {why}",
            c.display()
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_read_well() {
        assert_eq!(bytes_text(999.0), "999.0 B");
        assert_eq!(bytes_text(8.0e12), "8.0 TB");
    }

    #[test]
    fn big_outputs_need_force() {
        assert!(output_size(1_000_000_000, 20, 1e4, false).is_err());
        assert!(output_size(1_000_000_000, 20, 1e4, true).is_ok());
        assert!(output_size(40_000, 20, 1e4, false).is_ok());
    }
}
