//! The rig file's `[detector]`, `[measurement]`, `[[network]]` and `[[fault]]` tables, turned into
//! library settings.

use super::{ConfigError, RigConfig};
use crate::bearing::AxisId;
use crate::diagnosis::DetectorSettings;
use crate::fault::{Fault, FaultKind, Location};
use crate::residual::{CorrRef, NetworkKind, NetworkSpec};

fn invalid(place: impl Into<String>, msg: impl Into<String>) -> ConfigError {
    ConfigError::Invalid {
        place: place.into(),
        message: msg.into(),
    }
}

/// Detector settings from a rig file (defaults where the tables are silent).
///
/// # Errors
/// [`ConfigError::Invalid`] naming the table and key.
pub fn detector_settings(cfg: &RigConfig) -> Result<DetectorSettings, ConfigError> {
    detector_settings_of(cfg).map_err(|e| e.in_file(&cfg.source_name))
}

fn detector_settings_of(cfg: &RigConfig) -> Result<DetectorSettings, ConfigError> {
    let mut s = DetectorSettings::default();
    if let Some(m) = &cfg.file.measurement {
        s.measured_extra = m.extra.clone().unwrap_or_default();
    }
    if let Some(d) = &cfg.file.detector {
        let t = &mut s.training;
        if let Some(n) = d.samples {
            let max = crate::residual::MAX_TRAINING_SAMPLES as i64;
            if !(10..=max).contains(&n) {
                return Err(invalid(
                    "[detector]",
                    format!("samples = {n} must be in 10..={max}"),
                ));
            }
            t.samples = n as usize;
        }
        if let Some(h) = d.hidden {
            if !(1..=1000).contains(&h) {
                return Err(invalid(
                    "[detector]",
                    format!("hidden = {h} must be in 1..=1000"),
                ));
            }
            t.network.n_hidden = h as usize;
        }
        if let Some(seed) = d.seed {
            t.seed = seed;
            t.network.lm.seed = seed;
            s.calibration.seed = seed;
        }
        if let Some(g) = d.error_goal {
            if !(g.is_finite() && g > 0.0) {
                return Err(invalid(
                    "[detector]",
                    format!("error_goal = {g} must be positive"),
                ));
            }
            t.network.lm.error_goal = g;
        }
        if let Some(r) = d.unbalance_mass {
            t.unbalance_mass = r;
        }
        if let Some(r) = d.speed_rpm {
            t.speed_rpm = Some(r);
        }
        if let Some(r) = d.noise_percent {
            t.noise_percent = r;
        }
        if let Some(b) = d.single_point {
            t.single_point = b;
        }
        s.no_paper_networks = !d.paper_networks.unwrap_or(true);
        t.validate()
            .map_err(|e| invalid("[detector]", e.to_string()))?;
    }
    s.injection = injection_settings(cfg, &[], None)?;
    if cfg.file.detector.as_ref().and_then(|d| d.active) == Some(false) {
        s.injection = None;
    }
    for (i, n) in cfg.file.network.iter().enumerate() {
        let place = format!("[[network]] entry {} ({})", i + 1, n.name);
        let parse = |txt: &str| CorrRef::parse(txt).map_err(|e| invalid(&place, e.to_string()));
        let inputs: Result<Vec<CorrRef>, ConfigError> = n.inputs.iter().map(|x| parse(x)).collect();
        s.user_networks.push(NetworkSpec {
            name: n.name.clone(),
            inputs: inputs?,
            output: parse(&n.output)?,
            axis: None,
            kind: NetworkKind::User,
        });
    }
    Ok(s)
}

/// The faults of the `[[fault]]` tables.
///
/// # Errors
/// [`ConfigError::Invalid`] naming the entry and key.
pub fn faults(cfg: &RigConfig) -> Result<Vec<Fault>, ConfigError> {
    faults_of(cfg).map_err(|e| e.in_file(&cfg.source_name))
}

fn faults_of(cfg: &RigConfig) -> Result<Vec<Fault>, ConfigError> {
    let mut out = Vec::new();
    for (i, f) in cfg.file.fault.iter().enumerate() {
        let place = format!("[[fault]] entry {}", i + 1);
        let kind = FaultKind::from_name(&f.kind).ok_or_else(|| {
            invalid(
                &place,
                format!(
                    "kind = \"{}\" is not a fault kind (sensor-gain, bias-current, amplifier-gain, shaft-stiffness, unbalance)",
                    f.kind
                ),
            )
        })?;
        let need = |v: Option<f64>, key: &str| {
            v.ok_or_else(|| invalid(&place, format!("key `{key}` is required")))
        };
        let (location, value, phase) = match kind {
            FaultKind::SensorGain | FaultKind::BiasCurrent | FaultKind::AmplifierGain => {
                let a = f
                    .axis
                    .as_deref()
                    .ok_or_else(|| invalid(&place, "key `axis` (e.g. \"z1\") is required"))?;
                let axis = AxisId::parse(a).ok_or_else(|| {
                    invalid(&place, format!("axis = \"{a}\" is not an axis such as z1"))
                })?;
                (Location::Axis(axis), need(f.value, "value")?, 0.0)
            }
            FaultKind::ShaftStiffness => {
                let e = f
                    .element
                    .ok_or_else(|| invalid(&place, "key `element` is required"))?;
                if e < 1 {
                    return Err(invalid(&place, format!("element = {e} must be >= 1")));
                }
                (
                    Location::Element(e as usize - 1),
                    need(f.value, "value")?,
                    0.0,
                )
            }
            FaultKind::Unbalance => {
                let n = f
                    .node
                    .ok_or_else(|| invalid(&place, "key `node` is required"))?;
                if n < 1 {
                    return Err(invalid(&place, format!("node = {n} must be >= 1")));
                }
                (
                    Location::Node(n as usize - 1),
                    need(f.mass, "mass")?,
                    f.phase_deg.unwrap_or(0.0).to_radians(),
                )
            }
        };
        if let Some(j) = out
            .iter()
            .position(|g: &Fault| g.kind == kind && g.location == location)
        {
            return Err(invalid(
                &place,
                format!(
                    "a second {kind} fault on {location} ([[fault]] entry {} has one): give one value per location",
                    j + 1
                ),
            ));
        }
        out.push(Fault {
            kind,
            location,
            value,
            phase,
        });
    }
    Ok(out)
}

/// Test-signal settings: the `[injection]` table, overridden by command-line axes and level.
/// `None` when neither asks for an injection (or the table says `enabled = false`).
///
/// # Errors
/// [`ConfigError::Invalid`] naming the key, [`ConfigError::NotAnAmbAxis`] for an axis without an
/// AMB, [`ConfigError::UnknownSignalKind`] for a signal kind that does not exist.
pub fn injection_settings(
    cfg: &RigConfig,
    cli_axes: &[String],
    cli_level: Option<f64>,
) -> Result<Option<crate::excitation::InjectionSettings>, ConfigError> {
    injection_settings_of(cfg, cli_axes, cli_level).map_err(|e| e.in_file(&cfg.source_name))
}

fn injection_settings_of(
    cfg: &RigConfig,
    cli_axes: &[String],
    cli_level: Option<f64>,
) -> Result<Option<crate::excitation::InjectionSettings>, ConfigError> {
    use crate::excitation::{InjectionSettings, SignalKind};
    let table = cfg.file.injection.clone();
    let enabled = table
        .as_ref()
        .map(|t| t.enabled.unwrap_or(true))
        .unwrap_or(false);
    if !enabled && cli_axes.is_empty() {
        return Ok(None);
    }
    let place = if cli_axes.is_empty() {
        "[injection]"
    } else {
        "--inject"
    };
    let t = table.unwrap_or_default();
    let axis_names: Vec<String> = if !cli_axes.is_empty() {
        cli_axes.to_vec()
    } else {
        t.axes.clone().unwrap_or_else(|| {
            cfg.rig
                .amb_axes()
                .iter()
                .filter(|a| a.direction == crate::rotor::Direction::Z)
                .map(|a| a.label())
                .collect()
        })
    };
    let amb = cfg.rig.amb_axes();
    let mut axes = Vec::new();
    for n in &axis_names {
        let a = AxisId::parse(n)
            .ok_or_else(|| invalid(place, format!("axis `{n}` is not an axis such as z1")))?;
        if !amb.contains(&a) {
            return Err(ConfigError::NotAnAmbAxis {
                place: place.to_string(),
                axis: a,
                text: n.clone(),
                amb_axes: amb,
            });
        }
        axes.push(a);
    }
    let mut s = InjectionSettings::multisine(axes);
    if let Some(k) = &t.signal {
        s.signal = SignalKind::parse(k).ok_or_else(|| ConfigError::UnknownSignalKind {
            place: "[injection]".into(),
            kind: k.clone(),
        })?;
    }
    if let Some(v) = t.level_percent {
        s.level_percent = v;
    }
    if let Some(v) = cli_level {
        s.level_percent = v;
    }
    if let Some(v) = t.spacing_hz {
        s.spacing_hz = v;
    }
    if let Some(v) = t.max_hz {
        s.max_hz = v;
    }
    if let Some(v) = t.flat_below_hz {
        s.flat_below_hz = v;
    }
    if let Some(v) = t.seed {
        s.seed = v;
    }
    s.validate().map_err(|e| {
        let m = e.to_string();
        invalid(place, m.strip_prefix("injection: ").unwrap_or(&m))
    })?;
    Ok(Some(s))
}

/// The `[simulation]` table: defaults of `simulate` (rate 10 kHz, 4 s, seed 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationDefaults {
    /// Sample rate (Hz).
    pub rate_hz: f64,
    /// Duration (s).
    pub duration_s: f64,
    /// Seed.
    pub seed: u64,
}

/// The `[simulation]` table's values, checked; the defaults where it is silent.
///
/// # Errors
/// [`ConfigError::Invalid`] naming the file, the key and the value.
pub fn simulation_defaults(cfg: &RigConfig) -> Result<SimulationDefaults, ConfigError> {
    let t = cfg.file.simulation.clone().unwrap_or_default();
    let place = format!("{}: [simulation]", cfg.source_name);
    let positive = |key: &str, v: f64, unit: &str| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(invalid(
                &place,
                format!(
                    "{key} = {} {unit} must be finite and positive",
                    super::num(v)
                ),
            ))
        }
    };
    Ok(SimulationDefaults {
        rate_hz: positive("rate_hz", t.rate_hz.unwrap_or(10_000.0), "Hz")?,
        duration_s: positive("duration_s", t.duration_s.unwrap_or(4.0), "s")?,
        seed: t.seed.unwrap_or(1),
    })
}
