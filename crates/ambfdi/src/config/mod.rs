//! The rig file (TOML): parsing with unknown-key detection, and building the model objects.
//! This layer sits on top of the numerical modules; nothing below it knows about files.

mod build;
mod detector;
mod ross;
pub mod schema;
mod update;

pub use build::{MAX_CONTROLLER_ORDER, MAX_ELEMENTS, MAX_SPEED_RPM, MAX_STATES, build_rig};
pub use detector::{
    SimulationDefaults, detector_settings, faults, injection_settings, simulation_defaults,
};
pub use ross::{RossConversion, from_ross};
pub use schema::RigFile;
pub use update::updated_rig_file;

use std::path::Path;

use crate::bearing::AxisId;
use crate::rig::Rig;

/// The embedded default rig (the paper's reference rig, method.md sections 1-5).
pub const DEFAULT_RIG: &str = include_str!("../../rigs/reference.toml");

/// Errors reading a rig file.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read rig file {path}: {source}")]
    Io {
        /// Path.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// TOML syntax, a wrong type, or an unknown key.
    #[error("{source_name}, line {line}{table}: {message}")]
    Parse {
        /// File name.
        source_name: String,
        /// 1-based line.
        line: usize,
        /// `, in table [x]` or empty.
        table: String,
        /// What is wrong.
        message: String,
    },
    /// A value that parses but is not acceptable.
    #[error("{place}: {message}")]
    Invalid {
        /// Table entry and key.
        place: String,
        /// What is wrong.
        message: String,
    },
    /// A node the shaft does not have.
    #[error("{place}: node = {node} does not exist: the shaft has nodes 1..={n_nodes}")]
    NoSuchNode {
        /// Table entry.
        place: String,
        /// The 1-based node as given.
        node: i64,
        /// Number of nodes of the shaft.
        n_nodes: usize,
    },
    /// An injection axis that is not an AMB axis of the rig.
    #[error(
        "{place}: `{text}` is not an AMB axis of this rig (AMB axes: {})",
        join_axes(amb_axes)
    )]
    NotAnAmbAxis {
        /// `[injection]` or `--inject`.
        place: String,
        /// The axis.
        axis: AxisId,
        /// The axis as written.
        text: String,
        /// The rig's AMB axes.
        amb_axes: Vec<AxisId>,
    },
    /// A test-signal kind that does not exist.
    #[error("{place}: signal = \"{kind}\" is not multisine, noise or prbs")]
    UnknownSignalKind {
        /// The file and `[injection]`.
        place: String,
        /// The kind as written.
        kind: String,
    },
}

impl ConfigError {
    /// The error with the file named in front of its place (once; a command-line place such as
    /// `--inject` is left as it is).
    pub fn in_file(self, source_name: &str) -> ConfigError {
        let named = |place: String| {
            if place.starts_with("--") || place.starts_with(source_name) {
                place
            } else {
                format!("{source_name}: {place}")
            }
        };
        match self {
            ConfigError::Invalid { place, message } => ConfigError::Invalid {
                place: named(place),
                message,
            },
            ConfigError::NoSuchNode {
                place,
                node,
                n_nodes,
            } => ConfigError::NoSuchNode {
                place: named(place),
                node,
                n_nodes,
            },
            ConfigError::NotAnAmbAxis {
                place,
                axis,
                text,
                amb_axes,
            } => ConfigError::NotAnAmbAxis {
                place: named(place),
                axis,
                text,
                amb_axes,
            },
            ConfigError::UnknownSignalKind { place, kind } => ConfigError::UnknownSignalKind {
                place: named(place),
                kind,
            },
            other => other,
        }
    }
}

/// A number of the rig file as a person writes it: `1e308`, not 309 digits.
pub(crate) fn num(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-5..1e15).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// `z1, z4`.
fn join_axes(axes: &[AxisId]) -> String {
    axes.iter()
        .map(|a| a.label())
        .collect::<Vec<_>>()
        .join(", ")
}

/// A parsed rig file: the rig and the raw tables that later stages interpret.
#[derive(Debug, Clone)]
pub struct RigConfig {
    /// Where it came from (`<default rig>` or a path).
    pub source_name: String,
    /// The TOML text.
    pub text: String,
    /// The raw parsed file.
    pub file: RigFile,
    /// The built rig.
    pub rig: Rig,
}

/// Parse rig-file text.
///
/// ```
/// let text = ambfdi::config::DEFAULT_RIG.replace("speed_rpm = 3000.0", "speed_rpm = 2500.0");
/// let cfg = ambfdi::config::parse(&text, "my-rig.toml")?;
/// assert!((cfg.rig.speed_rpm() - 2500.0).abs() < 1e-9);
/// let err = ambfdi::config::parse("[material]\ndensty = 7850.0\n", "bad.toml").unwrap_err();
/// assert!(err.to_string().contains("bad.toml, line 2"), "{err}");
/// # Ok::<(), ambfdi::config::ConfigError>(())
/// ```
///
/// # Errors
/// [`ConfigError::Parse`] with the line and table for syntax errors, wrong types and unknown keys;
/// [`ConfigError::Invalid`] and [`ConfigError::NoSuchNode`] for bad values.
pub fn parse(text: &str, source_name: &str) -> Result<RigConfig, ConfigError> {
    let file: RigFile = toml::from_str(text).map_err(|e| {
        let offset = e.span().map(|s| s.start).unwrap_or(0).min(text.len());
        let line = text[..offset].matches('\n').count() + 1;
        let table = enclosing_table(text, offset)
            .map(|t| format!(", in table {t}"))
            .unwrap_or_default();
        ConfigError::Parse {
            source_name: source_name.to_string(),
            line,
            table,
            message: e.message().trim().replace("unknown field", "unknown key"),
        }
    })?;
    let rig = build_rig(&file).map_err(|e| e.in_file(source_name))?;
    Ok(RigConfig {
        source_name: source_name.to_string(),
        text: text.to_string(),
        file,
        rig,
    })
}

/// Load a rig file, or the embedded default when `path` is `None`.
///
/// # Errors
/// As [`parse`], plus [`ConfigError::Io`].
pub fn load(path: Option<&Path>) -> Result<RigConfig, ConfigError> {
    match path {
        None => parse(DEFAULT_RIG, "<default rig>"),
        Some(p) => parse(&read_bounded(p)?, &p.display().to_string()),
    }
}

/// The largest rig file read (bytes): the reference rig is 4 kB.
pub const MAX_RIG_FILE_BYTES: u64 = 16 << 20;

/// A rig file's text, reading at most [`MAX_RIG_FILE_BYTES`] (so that `/dev/zero` or a huge file
/// is an error, not all the memory).
///
/// # Errors
/// [`ConfigError::Io`], or [`ConfigError::Invalid`] for a larger file.
pub fn read_bounded(p: &Path) -> Result<String, ConfigError> {
    use std::io::Read;
    let io = |source| ConfigError::Io {
        path: p.display().to_string(),
        source,
    };
    let mut text = String::new();
    std::fs::File::open(p)
        .map_err(io)?
        .take(MAX_RIG_FILE_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(io)?;
    if text.len() as u64 > MAX_RIG_FILE_BYTES {
        return Err(ConfigError::Invalid {
            place: p.display().to_string(),
            message: format!("more than {} MiB: not a rig file", MAX_RIG_FILE_BYTES >> 20),
        });
    }
    Ok(text)
}

/// The `[table]` or `[[array]]` header in force at byte `offset`.
fn enclosing_table(text: &str, offset: usize) -> Option<String> {
    let before = &text[..offset];
    let start_of_line = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
    // A header on the offending line itself counts (e.g. an unknown table name).
    let upto = text[start_of_line..]
        .find('\n')
        .map(|i| start_of_line + i)
        .unwrap_or(text.len());
    text[..upto].lines().rev().find_map(|l| {
        let t = l.trim();
        if t.starts_with('[') {
            let end = t.rfind(']')?;
            Some(t[..=end].to_string())
        } else {
            None
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_rig_parses() {
        let cfg = parse(DEFAULT_RIG, "default").unwrap();
        assert_eq!(cfg.rig.rotor.n_nodes(), 4);
        assert_eq!(cfg.rig.amb_axes().len(), 4);
        assert!((cfg.rig.excitation.noise.reference_force_rms - 0.17447).abs() < 1e-5);
    }

    #[test]
    fn unknown_key_names_key_and_table() {
        let text = DEFAULT_RIG.replacen("repeat = 3", "repeat = 3\nlenght = 2.0", 1);
        let err = parse(&text, "t.toml").unwrap_err().to_string();
        assert!(err.contains("lenght"), "{err}");
        assert!(err.contains("[[shaft]]"), "{err}");
    }

    #[test]
    fn negative_length_is_named() {
        let text = DEFAULT_RIG.replacen("length = 0.15", "length = -0.15", 1);
        let err = parse(&text, "t.toml").unwrap_err().to_string();
        assert!(err.contains("length = -0.15"), "{err}");
    }

    #[test]
    fn inconsistent_ki_and_km() {
        let text = DEFAULT_RIG.replacen("ki = 8.0 ", "ki = 8.0\nkm = 1.0e-5 ", 1);
        let err = parse(&text, "t.toml").unwrap_err().to_string();
        assert!(err.contains("disagree"), "{err}");
    }
}
