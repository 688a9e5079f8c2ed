//! The channel map (a contract with the user, method.md section 12): which column of a recorded
//! file is which physical signal, in which unit, where time and speed come from.
//!
//! ```toml
//! time = "Time_s"              # the time column, in s; or instead: rate_hz = 10000.0
//! [speed]                      # exactly one of:
//! keyphasor = "KEYPHASOR"      #   once-per-revolution pulse column
//! # column = "RPM"             #   a speed column in rpm
//! # rpm = 3000.0               #   a fixed speed
//! [[channel]]
//! column = "AMB1_Z_mV"
//! signal = "sensor:z1"         # sensor:, displacement:, current:, command:, test: <axis or dof>
//! unit = "mV"                  # V, mV, uV; m, mm, um, mil; A, mA
//! # scale = 1.0                # multiplies after the unit
//! # sensitivity = 7870.0       # V/m, for a displacement recorded in V or mV
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::simulation::{Physical, SiUnit, View};

/// Errors in a channel map or in applying it to a file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MapError {
    /// The map file could not be read.
    #[error("cannot read channel map {path}: {message}")]
    Io {
        /// The map file.
        path: String,
        /// The OS error.
        message: String,
    },
    /// TOML syntax, a wrong type or an unknown key.
    #[error("{map}, line {line}: {message}")]
    Parse {
        /// The map file.
        map: String,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A value that parses but is not acceptable.
    #[error("{map}: {place}: {message}")]
    Invalid {
        /// The map file.
        map: String,
        /// Where (`[[channel]] 2, signal = "sensor:q1"`).
        place: String,
        /// What is wrong.
        message: String,
    },
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct MapFile {
    time: Option<String>,
    rate_hz: Option<f64>,
    view: Option<String>,
    speed: Option<SpeedT>,
    #[serde(default)]
    channel: Vec<ChannelT>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpeedT {
    keyphasor: Option<String>,
    column: Option<String>,
    rpm: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ChannelT {
    column: String,
    signal: String,
    unit: Option<String>,
    scale: Option<f64>,
    sensitivity: Option<f64>,
}

/// Where a record's time comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum TimeSpec {
    /// A column of times in seconds.
    Column(String),
    /// A fixed sample rate (Hz).
    Rate(f64),
}

/// Where a record's running speed comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum SpeedSpec {
    /// A once-per-revolution pulse column: rising edges through the middle of its range.
    Keyphasor(String),
    /// A column of the speed in rpm.
    Column(String),
    /// A fixed speed (rpm).
    Rpm(f64),
}

/// What one column of the file is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MappedChannel {
    /// The column's name in the file.
    pub column: String,
    /// The signal: a physical signal, or a native label (`z1`, `xc3_z1`) in SI units.
    pub signal: String,
    /// The factor from the file's numbers to SI (unit, scale and sensitivity together).
    pub to_si: f64,
}

/// A parsed channel map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChannelMap {
    /// Where it came from, for messages.
    pub source: String,
    /// Time.
    pub time: TimeSpec,
    /// Speed, if given.
    pub speed: Option<SpeedSpec>,
    /// The view the record's displacements are in (default: sensor).
    pub view: View,
    /// The channels.
    pub channels: Vec<MappedChannel>,
}

/// The factor from `unit` to the SI unit of a signal.
fn unit_factor(unit: &str, si: SiUnit) -> Option<f64> {
    let f = match (si, unit) {
        (SiUnit::Volt, "V") => 1.0,
        (SiUnit::Volt, "mV") => 1e-3,
        (SiUnit::Volt, "uV" | "µV") => 1e-6,
        (SiUnit::Metre, "m") => 1.0,
        (SiUnit::Metre, "mm") => 1e-3,
        (SiUnit::Metre, "um" | "µm") => 1e-6,
        (SiUnit::Metre, "nm") => 1e-9,
        (SiUnit::Metre, "mil") => 25.4e-6,
        (SiUnit::Ampere, "A") => 1.0,
        (SiUnit::Ampere, "mA") => 1e-3,
        _ => return None,
    };
    Some(f)
}

fn units_of(si: SiUnit) -> &'static str {
    match si {
        SiUnit::Volt => "V, mV, uV",
        SiUnit::Metre => "m, mm, um, nm, mil (or V, mV with `sensitivity` in V/m)",
        SiUnit::Ampere => "A, mA",
    }
}

/// The detector's label for a physical signal (`sensor:z1` stays as it is: it must be converted).
fn native_label(p: &Physical) -> String {
    match p {
        Physical::Sensor(a) => format!("sensor:{a}"),
        Physical::Displacement(d) => d.clone(),
        Physical::Current(a) => crate::simulation::ChannelKind::CoilCurrent.label(*a),
        Physical::Command(a) => crate::simulation::ChannelKind::Command.label(*a),
        Physical::Test(a) => crate::simulation::ChannelKind::TestSignal.label(*a),
    }
}

impl ChannelMap {
    /// Read a map file.
    ///
    /// # Errors
    /// [`MapError`] naming the file, line and key.
    pub fn load(path: &Path) -> Result<ChannelMap, MapError> {
        let text = std::fs::read_to_string(path).map_err(|e| MapError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        ChannelMap::parse(&text, &path.display().to_string())
    }

    /// Parse map text; `source` names it in messages.
    ///
    /// ```
    /// let map = ambfdi::record::ChannelMap::parse(
    ///     "rate_hz = 5000.0\n[[channel]]\ncolumn = \"P1\"\nsignal = \"sensor:z1\"\nunit = \"mV\"\n",
    ///     "m.toml",
    /// )?;
    /// assert_eq!(map.channels[0].signal, "sensor:z1");
    /// assert!((map.channels[0].to_si - 1e-3).abs() < 1e-18);
    /// let err = ambfdi::record::ChannelMap::parse(
    ///     "rate_hz = 5000.0\n[[channel]]\ncolumn = \"P1\"\nsignal = \"sensor:q1\"\nunit = \"V\"\n",
    ///     "m.toml",
    /// )
    /// .unwrap_err();
    /// assert!(err.to_string().contains("sensor:q1"), "{err}");
    /// # Ok::<(), ambfdi::record::MapError>(())
    /// ```
    ///
    /// # Errors
    /// [`MapError::Parse`] for syntax, types and unknown keys (with the line);
    /// [`MapError::Invalid`] for an unknown signal or unit, a missing or doubled time, speed or
    /// signal, or a bad number.
    pub fn parse(text: &str, source: &str) -> Result<ChannelMap, MapError> {
        let file: MapFile = toml::from_str(text).map_err(|e| {
            let offset = e.span().map(|s| s.start).unwrap_or(0).min(text.len());
            MapError::Parse {
                map: source.to_string(),
                line: text[..offset].matches('\n').count() + 1,
                message: e.message().trim().replace("unknown field", "unknown key"),
            }
        })?;
        let invalid = |place: String, message: String| MapError::Invalid {
            map: source.to_string(),
            place,
            message,
        };
        let time = match (file.time, file.rate_hz) {
            (Some(c), None) => TimeSpec::Column(c),
            (None, Some(r)) if r.is_finite() && r > 0.0 => TimeSpec::Rate(r),
            (None, Some(r)) => {
                return Err(invalid(
                    format!("rate_hz = {r}"),
                    "the rate must be a positive number of Hz".into(),
                ));
            }
            (Some(_), Some(_)) => {
                return Err(invalid(
                    "time, rate_hz".into(),
                    "give either a time column or a rate, not both".into(),
                ));
            }
            (None, None) => {
                return Err(invalid(
                    "time".into(),
                    "name the time column (time = \"...\", in s) or give rate_hz".into(),
                ));
            }
        };
        let speed = match file.speed {
            None => None,
            Some(s) => Some(match (s.keyphasor, s.column, s.rpm) {
                (Some(k), None, None) => SpeedSpec::Keyphasor(k),
                (None, Some(c), None) => SpeedSpec::Column(c),
                (None, None, Some(r)) if r.is_finite() && r > 0.0 => SpeedSpec::Rpm(r),
                (None, None, Some(r)) => {
                    return Err(invalid(
                        format!("[speed] rpm = {r}"),
                        "the speed must be a positive number of rpm".into(),
                    ));
                }
                _ => {
                    return Err(invalid(
                        "[speed]".into(),
                        "give exactly one of keyphasor, column, rpm".into(),
                    ));
                }
            }),
        };
        let view = match file.view.as_deref() {
            None => View::Sensor,
            Some(v) => View::parse(v).ok_or_else(|| {
                invalid(
                    format!("view = \"{v}\""),
                    "expected \"sensor\" or \"true\"".into(),
                )
            })?,
        };
        let mut channels: Vec<MappedChannel> = Vec::new();
        for (i, c) in file.channel.iter().enumerate() {
            let place = |key: &str, value: &str| {
                format!("[[channel]] {} ({}), {key} = {value}", i + 1, c.column)
            };
            let to_si =
                channel_factor(c).map_err(|(key, value, m)| invalid(place(key, &value), m))?;
            let signal = match Physical::parse(&c.signal) {
                Some(p) => native_label(&p),
                None if looks_native(&c.signal) => c.signal.trim().to_string(),
                None => {
                    return Err(invalid(
                        place("signal", &format!("\"{}\"", c.signal)),
                        format!(
                            "not a signal: expected one of {} followed by `:` and an axis or DOF (e.g. sensor:z1, displacement:y3), or a native label (z1, xc3_z1)",
                            Physical::KINDS.join(", ")
                        ),
                    ));
                }
            };
            if let Some(other) = channels.iter().find(|x| x.signal == signal) {
                return Err(invalid(
                    place("signal", &format!("\"{}\"", c.signal)),
                    format!("the column `{}` is already this signal", other.column),
                ));
            }
            if channels.iter().any(|x| x.column == c.column) {
                return Err(invalid(
                    place("column", &format!("\"{}\"", c.column)),
                    "this column is mapped twice".into(),
                ));
            }
            channels.push(MappedChannel {
                column: c.column.clone(),
                signal,
                to_si,
            });
        }
        if channels.is_empty() {
            return Err(invalid(
                "[[channel]]".into(),
                "the map names no channel".into(),
            ));
        }
        Ok(ChannelMap {
            source: source.to_string(),
            time,
            speed,
            view,
            channels,
        })
    }

    /// The map as TOML text (what [`ChannelMap::parse`] reads back).
    pub fn to_toml(&self, units: &[(&str, &str)]) -> String {
        use std::fmt::Write as _;
        let mut o = String::new();
        match &self.time {
            TimeSpec::Column(c) => {
                let _ = writeln!(o, "time = \"{c}\"");
            }
            TimeSpec::Rate(r) => {
                let _ = writeln!(o, "rate_hz = {r:?}");
            }
        }
        let _ = writeln!(o, "view = \"{}\"", self.view.name());
        match &self.speed {
            Some(SpeedSpec::Keyphasor(k)) => {
                let _ = writeln!(o, "\n[speed]\nkeyphasor = \"{k}\"");
            }
            Some(SpeedSpec::Column(c)) => {
                let _ = writeln!(o, "\n[speed]\ncolumn = \"{c}\"");
            }
            Some(SpeedSpec::Rpm(r)) => {
                let _ = writeln!(o, "\n[speed]\nrpm = {r:?}");
            }
            None => {}
        }
        for c in &self.channels {
            let unit = units
                .iter()
                .find(|(col, _)| *col == c.column)
                .map(|(_, u)| *u);
            let _ = writeln!(
                o,
                "\n[[channel]]\ncolumn = \"{}\"\nsignal = \"{}\"",
                c.column,
                physical_name(&c.signal)
            );
            if let Some(u) = unit {
                let _ = writeln!(o, "unit = \"{u}\"");
            }
        }
        o
    }
}

/// The map's name for a detector label (`i_z1` -> `current:z1`), for writing maps.
fn physical_name(label: &str) -> String {
    use crate::simulation::ChannelKind;
    match ChannelKind::parse(label) {
        Some((ChannelKind::CoilCurrent, a)) => format!("current:{a}"),
        Some((ChannelKind::Command, a)) => format!("command:{a}"),
        Some((ChannelKind::TestSignal, a)) => format!("test:{a}"),
        None if label.contains(':') => label.to_string(),
        None => format!("displacement:{label}"),
    }
}

/// A native label: a state-like name (letters, digits and `_`).
fn looks_native(s: &str) -> bool {
    let s = s.trim();
    !s.is_empty()
        && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        && s.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
}

/// The factor to SI of a channel entry, or the key, value and reason it is wrong.
fn channel_factor(c: &ChannelT) -> Result<f64, (&'static str, String, String)> {
    let scale = c.scale.unwrap_or(1.0);
    if !(scale.is_finite() && scale != 0.0) {
        return Err((
            "scale",
            format!("{scale}"),
            "the scale must be finite and non-zero".into(),
        ));
    }
    let Some(p) = Physical::parse(&c.signal) else {
        // A native label: SI unless a unit says otherwise (checked against every SI unit).
        return match c.unit.as_deref() {
            None => Ok(scale),
            Some(u) => [SiUnit::Volt, SiUnit::Metre, SiUnit::Ampere]
                .into_iter()
                .find_map(|si| unit_factor(u, si))
                .map(|f| f * scale)
                .ok_or_else(|| {
                    (
                        "unit",
                        format!("\"{u}\""),
                        "not a unit this map knows (V, mV, uV, m, mm, um, nm, mil, A, mA)".into(),
                    )
                }),
        };
    };
    let si = p.unit();
    let Some(unit) = c.unit.as_deref() else {
        return Err((
            "unit",
            "(missing)".into(),
            format!("give the unit of {} ({})", p, units_of(si)),
        ));
    };
    if let (SiUnit::Metre, Some(sens)) = (si, c.sensitivity) {
        let volts = unit_factor(unit, SiUnit::Volt).ok_or_else(|| {
            (
                "unit",
                format!("\"{unit}\""),
                "with a sensitivity the unit must be V or mV".into(),
            )
        })?;
        if !(sens.is_finite() && sens > 0.0) {
            return Err((
                "sensitivity",
                format!("{sens}"),
                "the sensitivity must be a positive number of V/m".into(),
            ));
        }
        return Ok(volts / sens * scale);
    }
    if c.sensitivity.is_some() {
        return Err((
            "sensitivity",
            format!("{}", c.sensitivity.unwrap_or_default()),
            "a sensitivity applies only to a displacement recorded in volts".into(),
        ));
    }
    unit_factor(unit, si).map(|f| f * scale).ok_or_else(|| {
        (
            "unit",
            format!("\"{unit}\""),
            format!("not a unit of {p} ({})", units_of(si)),
        )
    })
}
