//! The fleet file: which detector (and which channel map) watches which machine.
//!
//! ```toml
//! # The detector of every machine not listed below (optional: without it only the listed
//! # machines are watched).
//! default_detector = "detectors/rig.json"
//! # Target mean time between false alarms (h) of each machine's monitor (default 1000).
//! false_alarm_hours = 1000.0
//!
//! [machine.pump-1]
//! detector = "detectors/pump.json"   # optional: the default detector when absent
//! map = "maps/pump-1.toml"           # optional: the channel map of its sample blocks
//! ```
//!
//! Relative paths are relative to the fleet file's directory.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use ambfdi::diagnosis::Detector;
use ambfdi::record::ChannelMap;
use serde::Deserialize;

use crate::names::check_machine;

/// Errors of a fleet file, naming the file, the key and the value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read fleet file {path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        message: String,
    },
    /// TOML syntax, a wrong type or an unknown key.
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// The parser's message (with the line).
        message: String,
    },
    /// A value that parses but is not acceptable.
    #[error("{path}: {key} = {value:?}: {message}")]
    Invalid {
        /// The file.
        path: String,
        /// The key (`machine.pump-1.detector`).
        key: String,
        /// Its value.
        value: String,
        /// What is wrong.
        message: String,
    },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FleetFile {
    default_detector: Option<String>,
    false_alarm_hours: Option<f64>,
    #[serde(default)]
    machine: BTreeMap<String, MachineEntry>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MachineEntry {
    detector: Option<String>,
    map: Option<String>,
}

/// What watches one machine.
#[derive(Debug, Clone)]
pub struct MachineSetup {
    /// The detector.
    pub detector: Arc<Detector>,
    /// Its file, for messages.
    pub detector_path: PathBuf,
    /// The channel map of the machine's blocks (none: the blocks' labels are native labels).
    pub map: Option<Arc<ChannelMap>>,
}

/// A fleet: a setup per listed machine and one for every other machine.
#[derive(Debug, Clone)]
pub struct FleetConfig {
    /// The setup of machines not listed, if any.
    pub default: Option<MachineSetup>,
    /// The listed machines.
    pub machines: BTreeMap<String, MachineSetup>,
    /// Target mean time between false alarms (h).
    pub false_alarm_hours: f64,
}

impl FleetConfig {
    /// Every machine watched by `detector` (`ambfdi monitor --detector D.json`).
    ///
    /// # Errors
    /// [`ConfigError::Io`] / [`ConfigError::Invalid`] for a detector that cannot be read.
    pub fn single(detector: &Path, false_alarm_hours: f64) -> Result<FleetConfig, ConfigError> {
        let d = load_detector(detector, "", "--detector")?;
        Ok(FleetConfig {
            default: Some(MachineSetup {
                detector: Arc::new(d),
                detector_path: detector.to_path_buf(),
                map: None,
            }),
            machines: BTreeMap::new(),
            false_alarm_hours,
        })
    }

    /// Read a fleet file (and every detector and map it names).
    ///
    /// # Errors
    /// [`ConfigError`] naming the file, the key and the value.
    pub fn load(path: &Path) -> Result<FleetConfig, ConfigError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Io {
            path: name.clone(),
            message: e.to_string(),
        })?;
        let file: FleetFile = toml::from_str(&text).map_err(|e| ConfigError::Parse {
            path: name.clone(),
            message: e.to_string().trim_end().to_string(),
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let invalid = |key: String, value: String, message: String| ConfigError::Invalid {
            path: name.clone(),
            key,
            value,
            message,
        };
        let hours = file.false_alarm_hours.unwrap_or(1000.0);
        if !(hours.is_finite() && hours > 0.0) {
            return Err(invalid(
                "false_alarm_hours".into(),
                hours.to_string(),
                "expected a positive number of hours".into(),
            ));
        }
        let mut detectors: BTreeMap<PathBuf, Arc<Detector>> = BTreeMap::new();
        let mut detector = |value: &str, key: String| -> Result<(PathBuf, Arc<Detector>), _> {
            let p = dir.join(value);
            if let Some(d) = detectors.get(&p) {
                return Ok((p, d.clone()));
            }
            let d = Arc::new(load_detector(&p, &name, &key)?);
            detectors.insert(p.clone(), d.clone());
            Ok((p, d))
        };
        let default = match &file.default_detector {
            Some(v) => {
                let (p, d) = detector(v, "default_detector".into())?;
                Some(MachineSetup {
                    detector: d,
                    detector_path: p,
                    map: None,
                })
            }
            None => None,
        };
        if default.is_none() && file.machine.is_empty() {
            return Err(invalid(
                "default_detector".into(),
                String::new(),
                "the file names no detector: give `default_detector` or `[machine.NAME]` tables"
                    .into(),
            ));
        }
        let mut machines = BTreeMap::new();
        for (m, e) in &file.machine {
            check_machine(m)
                .map_err(|x| invalid(format!("machine.{m}"), m.clone(), x.to_string()))?;
            let (detector_path, d) = match (&e.detector, &default) {
                (Some(v), _) => detector(v, format!("machine.{m}.detector"))?,
                (None, Some(s)) => (s.detector_path.clone(), s.detector.clone()),
                (None, None) => {
                    return Err(invalid(
                        format!("machine.{m}.detector"),
                        String::new(),
                        "no detector for this machine and no `default_detector`".into(),
                    ));
                }
            };
            let map = match &e.map {
                Some(v) => {
                    let p = dir.join(v);
                    let map = ChannelMap::load(&p).map_err(|x| {
                        invalid(format!("machine.{m}.map"), v.clone(), x.to_string())
                    })?;
                    Some(Arc::new(map))
                }
                None => None,
            };
            machines.insert(
                m.clone(),
                MachineSetup {
                    detector: d,
                    detector_path,
                    map,
                },
            );
        }
        Ok(FleetConfig {
            default,
            machines,
            false_alarm_hours: hours,
        })
    }

    /// The setup of `machine`, if the fleet watches it.
    pub fn setup(&self, machine: &str) -> Option<&MachineSetup> {
        self.machines.get(machine).or(self.default.as_ref())
    }

    /// Whether the fleet watches machines it does not list (a default detector).
    pub fn watches_any(&self) -> bool {
        self.default.is_some()
    }
}

/// A detector file (`file`/`key` name where it was given, for messages).
fn load_detector(path: &Path, file: &str, key: &str) -> Result<Detector, ConfigError> {
    let value = path.display().to_string();
    let wrap = |message: String| {
        if file.is_empty() {
            ConfigError::Io {
                path: value.clone(),
                message,
            }
        } else {
            ConfigError::Invalid {
                path: file.to_string(),
                key: key.to_string(),
                value: value.clone(),
                message,
            }
        }
    };
    let text = std::fs::read_to_string(path).map_err(|e| wrap(format!("cannot read: {e}")))?;
    Detector::from_json(&text).map_err(|e| wrap(format!("not a detector: {e}")))
}
