//! Turning a parsed rig file into validated model objects, with errors that name the entry and key.

use super::schema::{BearingT, ControllerT, RigFile, ShaftT};
use super::{ConfigError, num};
use crate::bearing::{AmbAxisParams, Bearing, LinearBearing, MagneticBearing};
use crate::controller::{PidLeadDesign, StateSpace, TransferFunction};
use crate::excitation::{Excitation, Noise, Unbalance};
use crate::rig::{Rig, rpm_to_rad_s};
use crate::rotor::{Disc, Rotor, RotorOptions, ShaftElement};

/// The highest operating speed (rpm): ten times the fastest rotors built.
pub const MAX_SPEED_RPM: f64 = 1.0e6;

/// The most shaft elements of a rig file (a dense modal analysis of the closed loop grows with
/// the cube of its states: about 10 s at this size on one core).
pub const MAX_ELEMENTS: usize = 200;

/// The most states of a controller (`state-space` or `transfer-function`).
pub const MAX_CONTROLLER_ORDER: usize = 20;

/// The most states of a rig's closed loop (8 per node, and each AMB's controllers).
pub const MAX_STATES: usize = 2000;

fn invalid(place: impl Into<String>, msg: impl Into<String>) -> ConfigError {
    ConfigError::Invalid {
        place: place.into(),
        message: msg.into(),
    }
}

fn positive(place: &str, key: &str, v: f64, unit: &str) -> Result<f64, ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(
            place,
            format!("{key} = {} {unit} must be finite and positive", num(v)),
        ))
    }
}

fn non_negative(place: &str, key: &str, v: f64, unit: &str) -> Result<f64, ConfigError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(invalid(
            place,
            format!("{key} = {} {unit} must be finite and >= 0", num(v)),
        ))
    }
}

fn node_index(place: &str, node: i64, n_nodes: usize) -> Result<usize, ConfigError> {
    if node < 1 || node as usize > n_nodes {
        return Err(ConfigError::NoSuchNode {
            place: place.to_string(),
            node,
            n_nodes,
        });
    }
    Ok(node as usize - 1)
}

/// Build the rig of a parsed file.
///
/// # Errors
/// [`ConfigError::Invalid`] naming the table entry and key; [`ConfigError::NoSuchNode`] for a node
/// the shaft does not have.
pub fn build_rig(file: &RigFile) -> Result<Rig, ConfigError> {
    let elements = shaft_elements(file)?;
    let n_nodes = elements.len() + 1;
    let discs = discs(file, n_nodes)?;
    let beta = file
        .damping
        .as_ref()
        .and_then(|d| d.structural_beta)
        .unwrap_or(0.0);
    non_negative("[damping]", "structural_beta", beta, "s")?;
    let opts = file.options.clone().unwrap_or_default();
    let options = RotorOptions {
        shaft_rotary_inertia: opts.shaft_rotary_inertia.unwrap_or(false),
        shaft_gyroscopics: opts.shaft_gyroscopics.unwrap_or(false),
    };
    let rotor =
        Rotor::new(elements, discs, beta, options).map_err(|e| invalid("rotor", e.to_string()))?;
    let bearings = bearings(file, n_nodes)?;
    let states = 8 * n_nodes
        + bearings
            .iter()
            .map(|b| match b {
                Bearing::Magnetic(m) => 2 * m.controller.order(),
                Bearing::Linear(_) => 0,
            })
            .sum::<usize>();
    if states > MAX_STATES {
        return Err(invalid(
            "[[shaft]] and [[bearing]]",
            format!(
                "{} elements and their controllers give a closed loop of {states} states, more than the limit of {MAX_STATES}",
                n_nodes - 1
            ),
        ));
    }
    let speed = rpm_to_rad_s(speed_rpm(file)?);
    let unbalances = unbalances(file, &rotor, n_nodes)?;
    let noise = noise(file, &unbalances, speed)?;
    let name = file
        .rig
        .as_ref()
        .and_then(|r| r.name.clone())
        .unwrap_or_else(|| "unnamed rig".into());
    Ok(Rig {
        name,
        rotor,
        bearings,
        speed,
        excitation: Excitation { unbalances, noise },
    })
}

/// `[material]` and the `[[shaft]]` entries: the shaft elements in order, repeats expanded.
fn shaft_elements(file: &RigFile) -> Result<Vec<ShaftElement>, ConfigError> {
    let material = file.material.as_ref().ok_or_else(|| {
        invalid(
            "[material]",
            "the table is missing (youngs_modulus, density)",
        )
    })?;
    positive(
        "[material]",
        "youngs_modulus",
        material.youngs_modulus,
        "Pa",
    )?;
    positive("[material]", "density", material.density, "kg/m^3")?;
    if file.shaft.is_empty() {
        return Err(invalid("[[shaft]]", "at least one shaft element is needed"));
    }
    let mut elements = Vec::new();
    for (i, s) in file.shaft.iter().enumerate() {
        let place = format!("[[shaft]] entry {}", i + 1);
        let e = shaft_element(&place, s, material.youngs_modulus, material.density)?;
        let repeat = s.repeat.unwrap_or(1);
        if repeat < 1 {
            return Err(invalid(&place, format!("repeat = {repeat} must be >= 1")));
        }
        let total = (elements.len() as i64).saturating_add(repeat);
        if total > MAX_ELEMENTS as i64 {
            return Err(invalid(
                &place,
                format!(
                    "repeat = {repeat} makes {total} shaft elements in all, more than the limit of {MAX_ELEMENTS}"
                ),
            ));
        }
        for _ in 0..repeat {
            elements.push(e.clone());
        }
    }
    Ok(elements)
}

/// The `[[disc]]` entries.
fn discs(file: &RigFile, n_nodes: usize) -> Result<Vec<Disc>, ConfigError> {
    let mut discs = Vec::new();
    for (i, d) in file.disc.iter().enumerate() {
        let place = format!("[[disc]] entry {}", i + 1);
        let node = node_index(&place, d.node, n_nodes)?;
        discs.push(Disc {
            node,
            mass: non_negative(&place, "mass", d.mass, "kg")?,
            diametral_inertia: non_negative(
                &place,
                "diametral_inertia",
                d.diametral_inertia.unwrap_or(0.0),
                "kg m^2",
            )?,
            polar_inertia: non_negative(
                &place,
                "polar_inertia",
                d.polar_inertia.unwrap_or(0.0),
                "kg m^2",
            )?,
        });
    }
    Ok(discs)
}

/// The `[[bearing]]` entries, at most one magnetic bearing per node.
fn bearings(file: &RigFile, n_nodes: usize) -> Result<Vec<Bearing>, ConfigError> {
    let mut bearings = Vec::new();
    for (i, b) in file.bearing.iter().enumerate() {
        let place = format!("[[bearing]] entry {}", i + 1);
        bearings.push(bearing(&place, b, n_nodes)?);
    }
    let mut amb_nodes: Vec<usize> = Vec::new();
    for (i, b) in bearings.iter().enumerate() {
        if let Bearing::Magnetic(m) = b {
            if amb_nodes.contains(&m.node) {
                return Err(invalid(
                    format!("[[bearing]] entry {}", i + 1),
                    format!("a second magnetic bearing on node {}", m.node + 1),
                ));
            }
            amb_nodes.push(m.node);
        }
    }
    Ok(bearings)
}

/// `[operation] speed_rpm`.
fn speed_rpm(file: &RigFile) -> Result<f64, ConfigError> {
    let speed_rpm = file
        .operation
        .as_ref()
        .map(|o| o.speed_rpm)
        .ok_or_else(|| invalid("[operation]", "the table is missing (speed_rpm)"))?;
    if !(speed_rpm.is_finite() && (0.0..=MAX_SPEED_RPM).contains(&speed_rpm)) {
        return Err(invalid(
            "[operation]",
            format!(
                "speed_rpm = {} rpm must be finite, >= 0 and at most {MAX_SPEED_RPM:e}",
                num(speed_rpm)
            ),
        ));
    }
    Ok(speed_rpm)
}

/// The `[[unbalance]]` entries; without them, 0.1 g at 25 mm on every disc.
fn unbalances(
    file: &RigFile,
    rotor: &Rotor,
    n_nodes: usize,
) -> Result<Vec<Unbalance>, ConfigError> {
    let Some(list) = &file.unbalance else {
        return Ok(rotor
            .discs
            .iter()
            .map(|d| Unbalance {
                node: d.node,
                mass: 1.0e-4,
                radius: 0.025,
                phase: 0.0,
            })
            .collect());
    };
    let mut v = Vec::new();
    for (i, u) in list.iter().enumerate() {
        let place = format!("[[unbalance]] entry {}", i + 1);
        let node = node_index(&place, u.node, n_nodes)?;
        let phase_deg = u.phase_deg.unwrap_or(0.0);
        if !phase_deg.is_finite() {
            return Err(invalid(
                &place,
                format!("phase_deg = {} is not finite", num(phase_deg)),
            ));
        }
        v.push(Unbalance {
            node,
            mass: non_negative(&place, "mass", u.mass, "kg")?,
            radius: non_negative(&place, "radius", u.radius.unwrap_or(0.025), "m")?,
            phase: phase_deg.to_radians(),
        });
    }
    Ok(v)
}

/// The `[noise]` table; the reference force defaults to the largest RMS unbalance force at the
/// operating speed.
fn noise(file: &RigFile, unbalances: &[Unbalance], speed: f64) -> Result<Noise, ConfigError> {
    let noise_t = file.noise.clone().unwrap_or_default();
    let reference_force_rms = match noise_t.reference_force_rms {
        Some(f) => positive("[noise]", "reference_force_rms", f, "N")?,
        None => {
            let f = unbalances
                .iter()
                .map(|u| u.amplitude(speed).norm() / 2f64.sqrt())
                .fold(0.0, f64::max);
            if f > 0.0 {
                f
            } else {
                // No unbalance, or zero speed: fall back to the reference rig's force.
                0.17447
            }
        }
    };
    Ok(Noise {
        level_percent: non_negative(
            "[noise]",
            "level_percent",
            noise_t.level_percent.unwrap_or(30.0),
            "%",
        )?,
        reference_force_rms,
        correlation_time: positive(
            "[noise]",
            "correlation_time",
            noise_t.correlation_time.unwrap_or(1e-4),
            "s",
        )?,
        intensity: match noise_t.intensity {
            Some(w) => Some(non_negative("[noise]", "intensity", w, "N^2 s")?),
            None => None,
        },
    })
}

fn shaft_element(
    place: &str,
    s: &ShaftT,
    e_default: f64,
    rho_default: f64,
) -> Result<ShaftElement, ConfigError> {
    let length = positive(place, "length", s.length, "m")?;
    let e = positive(
        place,
        "youngs_modulus",
        s.youngs_modulus.unwrap_or(e_default),
        "Pa",
    )?;
    let rho = positive(place, "density", s.density.unwrap_or(rho_default), "kg/m^3")?;
    match (s.outer_diameter, s.area, s.area_moment) {
        (Some(d), None, None) => {
            let d = positive(place, "outer_diameter", d, "m")?;
            let di = non_negative(
                place,
                "inner_diameter",
                s.inner_diameter.unwrap_or(0.0),
                "m",
            )?;
            if di >= d {
                return Err(invalid(
                    place,
                    format!("inner_diameter = {di} m must be smaller than outer_diameter = {d} m"),
                ));
            }
            Ok(ShaftElement::tube(length, d, di, e, rho))
        }
        (None, Some(a), Some(i)) => {
            if s.inner_diameter.is_some() {
                return Err(invalid(
                    place,
                    "inner_diameter goes with outer_diameter, not with area",
                ));
            }
            Ok(ShaftElement {
                length,
                area: positive(place, "area", a, "m^2")?,
                area_moment: positive(place, "area_moment", i, "m^4")?,
                youngs_modulus: e,
                density: rho,
                stiffness_factor: 1.0,
            })
        }
        _ => Err(invalid(
            place,
            "give either outer_diameter (and inner_diameter), or both area and area_moment",
        )),
    }
}

fn bearing(place: &str, b: &BearingT, n_nodes: usize) -> Result<Bearing, ConfigError> {
    let node = node_index(place, b.node, n_nodes)?;
    let linear_keys = [
        ("k", b.k.is_some()),
        ("kyy", b.kyy.is_some()),
        ("kzz", b.kzz.is_some()),
        ("c", b.c.is_some()),
        ("cyy", b.cyy.is_some()),
        ("czz", b.czz.is_some()),
    ];
    let amb_keys = [
        ("ki", b.ki.is_some()),
        ("km", b.km.is_some()),
        ("bias_current", b.bias_current.is_some()),
        ("air_gap", b.air_gap.is_some()),
        ("sensor_gain", b.sensor_gain.is_some()),
        ("amplifier_gain", b.amplifier_gain.is_some()),
        ("controller", b.controller.is_some()),
    ];
    match b.kind.as_str() {
        "linear" => {
            if let Some((k, _)) = amb_keys.iter().find(|(_, set)| *set) {
                return Err(invalid(
                    place,
                    format!("key `{k}` belongs to kind = \"amb\", not \"linear\""),
                ));
            }
            let pick = |both: Option<f64>,
                        one: Option<f64>,
                        name: &str,
                        unit: &str|
             -> Result<f64, ConfigError> {
                let v = one.or(both).unwrap_or(0.0);
                non_negative(place, name, v, unit)
            };
            if b.k.is_some() && (b.kyy.is_some() || b.kzz.is_some()) {
                return Err(invalid(place, "give k, or kyy and kzz, not both"));
            }
            if b.c.is_some() && (b.cyy.is_some() || b.czz.is_some()) {
                return Err(invalid(place, "give c, or cyy and czz, not both"));
            }
            Ok(Bearing::Linear(LinearBearing {
                node,
                kyy: pick(b.k, b.kyy, "kyy", "N/m")?,
                kzz: pick(b.k, b.kzz, "kzz", "N/m")?,
                cyy: pick(b.c, b.cyy, "cyy", "N s/m")?,
                czz: pick(b.c, b.czz, "czz", "N s/m")?,
            }))
        }
        "amb" => {
            if let Some((k, _)) = linear_keys.iter().find(|(_, set)| *set) {
                return Err(invalid(
                    place,
                    format!("key `{k}` belongs to kind = \"linear\", not \"amb\""),
                ));
            }
            let need = |v: Option<f64>, name: &str| {
                v.ok_or_else(|| {
                    invalid(
                        place,
                        format!("key `{name}` is required for kind = \"amb\""),
                    )
                })
            };
            let ib = positive(
                place,
                "bias_current",
                need(b.bias_current, "bias_current")?,
                "A",
            )?;
            let g = positive(place, "air_gap", need(b.air_gap, "air_gap")?, "m")?;
            let km = match (b.ki, b.km) {
                (Some(ki), None) => {
                    AmbAxisParams::km_from_ki(positive(place, "ki", ki, "N/A")?, ib, g)
                }
                (None, Some(km)) => positive(place, "km", km, "N m^2/A^2")?,
                (Some(ki), Some(km)) => {
                    let km = positive(place, "km", km, "N m^2/A^2")?;
                    let implied = 4.0 * km * ib / (g * g);
                    if (implied - ki).abs() > 1e-6 * ki.abs() {
                        return Err(invalid(
                            place,
                            format!(
                                "ki = {ki} N/A and km = {km} N m^2/A^2 disagree: Eq. 3 gives ki = 4 km ib/g^2 = {implied:.6} N/A; give one of them"
                            ),
                        ));
                    }
                    km
                }
                (None, None) => return Err(invalid(place, "give ki (N/A) or km (N m^2/A^2)")),
            };
            let ks = need(b.sensor_gain, "sensor_gain")?;
            let kp = need(b.amplifier_gain, "amplifier_gain")?;
            let params = AmbAxisParams {
                km,
                bias_current: ib,
                air_gap: g,
                sensor_gain: ks,
                amplifier_gain: kp,
            };
            derived_gains(place, b, &params)?;
            // The place is added once, by `invalid`.
            params.validate(place).map_err(|e| {
                let m = e.to_string();
                let m = m.strip_prefix(&format!("{place}: ")).unwrap_or(&m);
                invalid(place, m)
            })?;
            let (controller, kind) = controller(place, b.controller.as_ref(), &params)?;
            Ok(Bearing::Magnetic(MagneticBearing::new(
                node, params, controller, &kind,
            )))
        }
        other => Err(invalid(
            place,
            format!("kind = \"{other}\" is not a bearing kind (use \"linear\" or \"amb\")"),
        )),
    }
}

/// The gains that follow from the keys written (km or ki, bias_current, air_gap) must be finite
/// and non-zero: an error names the keys as written, not the derived value alone.
fn derived_gains(place: &str, b: &BearingT, p: &AmbAxisParams) -> Result<(), ConfigError> {
    let (km, ki, kz) = (p.km, p.ki(), p.kz());
    let usable = |v: f64| v.is_finite() && v > 0.0;
    if usable(km) && usable(ki) && usable(kz) {
        return Ok(());
    }
    let written = match (b.ki, b.km) {
        (Some(k), _) => format!("ki = {} N/A", num(k)),
        (None, Some(k)) => format!("km = {} N m^2/A^2", num(k)),
        (None, None) => String::new(),
    };
    Err(invalid(
        place,
        format!(
            "{written}, bias_current = {} A and air_gap = {} m give km = {km:e} N m^2/A^2, ki = {ki:e} N/A and kz = {kz:e} N/m (paper Eq. 3), which are not usable numbers; check their sizes and units (air_gap in metres, e.g. 1.0e-3)",
            num(p.bias_current),
            num(p.air_gap)
        ),
    ))
}

/// The controller of an AMB entry (`controller = "reference"`, or a table of kind `pid`,
/// `state-space` or `transfer-function`) and its kind.
fn controller(
    place: &str,
    value: Option<&toml::Value>,
    params: &AmbAxisParams,
) -> Result<(StateSpace, String), ConfigError> {
    let cplace = format!("{place}, controller");
    let design_gain = params.ki() * params.amplifier_gain.abs() * params.sensor_gain.abs();
    let table = controller_table(&cplace, value)?;
    let kind = match &table.kind {
        Some(k) => k.clone(),
        None if table.a.is_some() => "state-space".into(),
        None if table.num.is_some() => "transfer-function".into(),
        None => "pid".into(),
    };
    let (pid_keys, ss_keys, tf_keys) = (pid_keys(&table), ss_keys(&table), tf_keys(&table));
    let reject = |keys: &[(&str, bool)], k: &str| -> Result<(), ConfigError> {
        if let Some((name, _)) = keys.iter().find(|(_, s)| *s) {
            return Err(invalid(
                &cplace,
                format!("key `{name}` does not belong to kind = \"{k}\""),
            ));
        }
        Ok(())
    };
    let err = |e: crate::controller::ControllerError| invalid(&cplace, e.to_string());
    let ss = match kind.as_str() {
        "reference" => {
            reject(&pid_keys, &kind)?;
            reject(&ss_keys, &kind)?;
            reject(&tf_keys, &kind)?;
            PidLeadDesign::reference(design_gain)
                .realise()
                .map_err(err)?
        }
        "pid" => {
            reject(&ss_keys, &kind)?;
            reject(&tf_keys, &kind)?;
            pid_design(&table, design_gain).realise().map_err(err)?
        }
        "state-space" => {
            reject(&pid_keys, &kind)?;
            reject(&tf_keys, &kind)?;
            state_space(&cplace, &table)?
        }
        "transfer-function" => {
            reject(&pid_keys, &kind)?;
            reject(&ss_keys, &kind)?;
            let num = table
                .num
                .clone()
                .ok_or_else(|| invalid(&cplace, "key `num` is required"))?;
            let den = table
                .den
                .clone()
                .ok_or_else(|| invalid(&cplace, "key `den` is required"))?;
            if den.len() > MAX_CONTROLLER_ORDER + 1 || num.len() > MAX_CONTROLLER_ORDER + 1 {
                return Err(invalid(
                    &cplace,
                    format!(
                        "num has {} and den {} coefficients: a controller of more than {MAX_CONTROLLER_ORDER} states is not supported",
                        num.len(),
                        den.len()
                    ),
                ));
            }
            TransferFunction::new(num, den)
                .and_then(|tf| tf.realise())
                .map_err(err)?
        }
        other => {
            return Err(invalid(
                &cplace,
                format!(
                    "kind = \"{other}\" is not a controller kind (reference, pid, state-space, transfer-function)"
                ),
            ));
        }
    };
    Ok((ss, kind))
}

/// The controller value as a table: absent means `reference`, a string is the kind.
fn controller_table(cplace: &str, value: Option<&toml::Value>) -> Result<ControllerT, ConfigError> {
    match value {
        None => Ok(ControllerT {
            kind: Some("reference".into()),
            ..Default::default()
        }),
        Some(toml::Value::String(s)) => Ok(ControllerT {
            kind: Some(s.clone()),
            ..Default::default()
        }),
        Some(v @ toml::Value::Table(_)) => {
            ControllerT::deserialize_value(v).map_err(|e| invalid(cplace, e))
        }
        Some(other) => Err(invalid(
            cplace,
            format!(
                "expected \"reference\" or a table, found {}",
                other.type_str()
            ),
        )),
    }
}

/// The keys of kind `pid`, each with whether the table sets it.
fn pid_keys(t: &ControllerT) -> [(&'static str, bool); 11] {
    [
        ("kp", t.kp.is_some()),
        ("kd", t.kd.is_some()),
        ("ki", t.ki.is_some()),
        ("derivative_filter_hz", t.derivative_filter_hz.is_some()),
        ("lead_zero_hz", t.lead_zero_hz.is_some()),
        ("lead_pole_hz", t.lead_pole_hz.is_some()),
        ("lead_zero_damping", t.lead_zero_damping.is_some()),
        ("lead_pole_damping", t.lead_pole_damping.is_some()),
        ("lowpass_hz", t.lowpass_hz.is_some()),
        ("lowpass_damping", t.lowpass_damping.is_some()),
        ("design_gain", t.design_gain.is_some()),
    ]
}

/// The keys of kind `state-space`.
fn ss_keys(t: &ControllerT) -> [(&'static str, bool); 4] {
    [
        ("a", t.a.is_some()),
        ("b", t.b.is_some()),
        ("c", t.c.is_some()),
        ("d", t.d.is_some()),
    ]
}

/// The keys of kind `transfer-function`.
fn tf_keys(t: &ControllerT) -> [(&'static str, bool); 2] {
    [("num", t.num.is_some()), ("den", t.den.is_some())]
}

/// Kind `pid`: the reference design with the table's values in place of its own.
fn pid_design(t: &ControllerT, design_gain: f64) -> PidLeadDesign {
    let r = PidLeadDesign::reference(design_gain);
    PidLeadDesign {
        kp: t.kp.unwrap_or(r.kp),
        kd: t.kd.unwrap_or(r.kd),
        ki: t.ki.unwrap_or(r.ki),
        derivative_filter_hz: t.derivative_filter_hz.unwrap_or(r.derivative_filter_hz),
        lead_zero_hz: t.lead_zero_hz.unwrap_or(r.lead_zero_hz),
        lead_pole_hz: t.lead_pole_hz.unwrap_or(r.lead_pole_hz),
        lead_zero_damping: t.lead_zero_damping.unwrap_or(r.lead_zero_damping),
        lead_pole_damping: t.lead_pole_damping.unwrap_or(r.lead_pole_damping),
        lowpass_hz: t.lowpass_hz.unwrap_or(r.lowpass_hz),
        lowpass_damping: t.lowpass_damping.unwrap_or(r.lowpass_damping),
        design_gain: t.design_gain.unwrap_or(r.design_gain),
    }
}

/// Kind `state-space`: `a` (rows of a square Ac), `b`, `c` and optionally `d`.
fn state_space(cplace: &str, t: &ControllerT) -> Result<StateSpace, ConfigError> {
    let a =
        t.a.clone()
            .ok_or_else(|| invalid(cplace, "key `a` (rows of Ac) is required"))?;
    let k = a.len();
    if k > MAX_CONTROLLER_ORDER {
        return Err(invalid(
            cplace,
            format!(
                "a has {k} rows: a controller of more than {MAX_CONTROLLER_ORDER} states is not supported"
            ),
        ));
    }
    if let Some((i, r)) = a.iter().enumerate().find(|(_, r)| r.len() != k) {
        return Err(invalid(
            cplace,
            format!(
                "a: row {} has {} entries, expected {k} (a square matrix)",
                i + 1,
                r.len()
            ),
        ));
    }
    let b =
        t.b.clone()
            .ok_or_else(|| invalid(cplace, "key `b` (Bc) is required"))?;
    let c =
        t.c.clone()
            .ok_or_else(|| invalid(cplace, "key `c` (Cc) is required"))?;
    let am = nalgebra::DMatrix::from_fn(k, k, |i, j| a[i][j]);
    StateSpace::new(
        am,
        nalgebra::DVector::from_vec(b),
        nalgebra::DVector::from_vec(c),
        t.d.unwrap_or(0.0),
    )
    .map_err(|e| {
        invalid(
            cplace,
            crate::controller::ControllerError::from(e).to_string(),
        )
    })
}

impl ControllerT {
    fn deserialize_value(v: &toml::Value) -> Result<ControllerT, String> {
        use serde::Deserialize;
        ControllerT::deserialize(v.clone()).map_err(|e| e.to_string().trim().to_string())
    }
}
