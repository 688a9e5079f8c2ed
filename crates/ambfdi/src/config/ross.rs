//! Rotors saved by ROSS (`rotor.save("r.toml")` or `.json`) as rig files: shaft elements, discs,
//! linear bearings and magnetic bearings, with the list of what the rig file cannot carry.
//!
//! ROSS's lateral axes x, y are ambfdi's y, z (ambfdi's x is the shaft axis); ROSS numbers nodes
//! from 0, rig files from 1.

use std::fmt::Write as _;

use serde_json::Value;

use super::ConfigError;

/// Vacuum permeability (H/m), as ROSS uses it (4 pi 1e-7).
const MU0: f64 = 4.0 * std::f64::consts::PI * 1e-7;

/// A ROSS rotor converted to a rig file.
#[derive(Debug, Clone, PartialEq)]
pub struct RossConversion {
    /// The rig file (TOML), which [`super::parse`] reads.
    pub toml: String,
    /// What was not carried over, or carried over approximately.
    pub notes: Vec<String>,
}

fn invalid(place: &str, message: impl Into<String>) -> ConfigError {
    ConfigError::Invalid {
        place: place.to_string(),
        message: message.into(),
    }
}

/// A number of a ROSS element (a scalar or the first of a list).
fn num(el: &Value, key: &str) -> Option<f64> {
    match el.get(key)? {
        Value::Array(a) => a.first().and_then(Value::as_f64),
        v => v.as_f64(),
    }
}

/// All numbers of a key (a scalar or a list).
fn nums(el: &Value, key: &str) -> Vec<f64> {
    match el.get(key) {
        Some(Value::Array(a)) => a.iter().filter_map(Value::as_f64).collect(),
        Some(v) => v.as_f64().into_iter().collect(),
        None => Vec::new(),
    }
}

fn flag(el: &Value, key: &str) -> bool {
    el.get(key).and_then(Value::as_bool).unwrap_or(false)
}

fn need(el: &Value, key: &str, place: &str) -> Result<f64, ConfigError> {
    num(el, key).ok_or_else(|| invalid(place, format!("the ROSS element has no number `{key}`")))
}

/// The elements of a ROSS file by kind, in the file's order: `(key, element)`.
struct Elements<'a> {
    shafts: Vec<(&'a str, &'a Value)>,
    disks: Vec<(&'a str, &'a Value)>,
    bearings: Vec<(&'a str, &'a Value)>,
}

fn elements<'a>(
    doc: &'a Value,
    source: &str,
    notes: &mut Vec<String>,
) -> Result<Elements<'a>, ConfigError> {
    let obj = doc.as_object().ok_or_else(|| {
        invalid(
            source,
            "not a ROSS rotor file (expected a table of elements)",
        )
    })?;
    let mut e = Elements {
        shafts: Vec::new(),
        disks: Vec::new(),
        bearings: Vec::new(),
    };
    for (key, el) in obj {
        let class = key.split('_').next().unwrap_or("");
        match class {
            "ShaftElement" | "ShaftElement6DoF" => e.shafts.push((key, el)),
            "DiskElement" | "DiskElement6DoF" => e.disks.push((key, el)),
            "BearingElement" | "MagneticBearingElement" | "BearingElement6DoF"
            | "BallBearingElement" | "RollerBearingElement" | "SealElement"
            | "BearingFluidFlow" => e.bearings.push((key, el)),
            "parameters" | "ross" | "" => {}
            _ if key.starts_with('_') => {}
            other => notes.push(format!(
                "`{key}`: ROSS element class `{other}` is not carried over (ambfdi knows shaft elements, discs and bearings)"
            )),
        }
    }
    if e.shafts.is_empty() {
        return Err(invalid(
            source,
            "the ROSS file has no ShaftElement (is it a file written by ROSS's Rotor.save?)",
        ));
    }
    Ok(e)
}

/// Convert a ROSS rotor file's text (`json` true for a `.json` file) to a rig file.
///
/// # Errors
/// [`ConfigError`] for text that does not parse, a file without shaft elements, elements that
/// do not join end to end, or a missing number.
pub fn from_ross(text: &str, json: bool, source: &str) -> Result<RossConversion, ConfigError> {
    let doc: Value = if json {
        serde_json::from_str(text).map_err(|e| invalid(source, format!("JSON: {e}")))?
    } else {
        toml::from_str(text).map_err(|e| invalid(source, format!("TOML: {}", e.message())))?
    };
    let mut notes = vec![
        "ROSS's axial and torsional degrees of freedom (ambfdi models the lateral ones; ROSS's axial and torsional modes have no counterpart)".to_string(),
    ];
    let els = elements(&doc, source, &mut notes)?;
    let mut out = String::new();
    let version = doc
        .get("ross_version")
        .and_then(Value::as_str)
        .unwrap_or("unknown");
    let _ = writeln!(
        out,
        "# Rig file converted by `ambfdi rig from-ross` from {source} (ROSS {version}).\n# ROSS x, y -> ambfdi y, z; ROSS node n -> node n + 1.\n"
    );
    let name = std::path::Path::new(source)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "ross".into());
    let _ = writeln!(out, "[rig]\nname = {:?}\n", format!("{name} (from ROSS)"));
    shaft_tables(&els.shafts, source, &mut out, &mut notes)?;
    for (key, d) in &els.disks {
        let place = format!("{source}: `{key}`");
        let n = need(d, "n", &place)?;
        let _ = writeln!(
            out,
            "[[disc]]\nnode = {}\nmass = {:e}\ndiametral_inertia = {:e}\npolar_inertia = {:e}\n",
            n as i64 + 1,
            need(d, "m", &place)?,
            need(d, "Id", &place)?,
            need(d, "Ip", &place)?
        );
    }
    let mut any_amb = false;
    for (key, b) in &els.bearings {
        any_amb |= bearing_table(key, b, source, &mut out, &mut notes)?;
    }
    let _ = writeln!(
        out,
        "[operation]\nspeed_rpm = 0.0            # ROSS files hold no operating speed: set it\n"
    );
    if !any_amb {
        notes.push(
            "the rotor has no magnetic bearing: ambfdi can model it (modes, covariances, simulations) but a detector needs AMB axes".into(),
        );
    }
    if !notes.is_empty() {
        out.push_str("# Not carried over from ROSS (or carried over approximately):\n");
        for n in &notes {
            let _ = writeln!(out, "# - {n}");
        }
    }
    Ok(RossConversion { toml: out, notes })
}

/// `[material]`, `[options]`, `[damping]` and the `[[shaft]]` entries.
fn shaft_tables(
    shafts: &[(&str, &Value)],
    source: &str,
    out: &mut String,
    notes: &mut Vec<String>,
) -> Result<(), ConfigError> {
    let mut list: Vec<(i64, &str, &Value)> = Vec::with_capacity(shafts.len());
    for (key, s) in shafts {
        let n = num(s, "n")
            .ok_or_else(|| invalid(&format!("{source}: `{key}`"), "no element number `n`"))?;
        list.push((n as i64, key, s));
    }
    list.sort_by_key(|(n, _, _)| *n);
    let first = list[0].0;
    for (i, (n, key, _)) in list.iter().enumerate() {
        if *n != first + i as i64 {
            return Err(invalid(
                &format!("{source}: `{key}`"),
                format!(
                    "element n = {n} does not follow n = {}: ambfdi's shaft is one line of elements joined end to end",
                    first + i as i64 - 1
                ),
            ));
        }
    }
    if first != 0 {
        notes.push(format!(
            "the first shaft element is n = {first}: nodes are renumbered from 1 at its left end"
        ));
    }
    let mat = |s: &Value, k: &str| {
        s.get("material")
            .and_then(|m| m.get(k))
            .and_then(Value::as_f64)
    };
    let (e0, rho0) = (mat(list[0].2, "E"), mat(list[0].2, "rho"));
    let (Some(e0), Some(rho0)) = (e0, rho0) else {
        return Err(invalid(
            &format!("{source}: `{}`", list[0].1),
            "the element has no material with E and rho",
        ));
    };
    let _ = writeln!(
        out,
        "[material]\nyoungs_modulus = {e0:e}\ndensity = {rho0:e}\n"
    );
    let count = |k: &str| list.iter().filter(|(_, _, s)| flag(s, k)).count();
    let all = list.len();
    let (rot, gyro, shear) = (
        count("rotary_inertia"),
        count("gyroscopic"),
        count("shear_effects"),
    );
    let _ = writeln!(
        out,
        "[options]\nshaft_rotary_inertia = {}\nshaft_gyroscopics = {}\n",
        2 * rot > all,
        2 * gyro > all
    );
    for (k, c) in [("rotary_inertia", rot), ("gyroscopic", gyro)] {
        if c != 0 && c != all {
            notes.push(format!(
                "{c} of {all} shaft elements have {k} = true: the rig file sets it for the whole shaft ({})",
                2 * c > all
            ));
        }
    }
    if shear > 0 {
        notes.push(format!(
            "Timoshenko shear (shear_effects = true on {shear} of {all} shaft elements) is not carried over: ambfdi's shaft element is Euler-Bernoulli, so bending frequencies of short, thick elements come out higher than ROSS's"
        ));
    }
    let betas: Vec<f64> = list
        .iter()
        .map(|(_, _, s)| num(s, "beta").unwrap_or(0.0))
        .collect();
    if list
        .iter()
        .any(|(_, _, s)| num(s, "alpha").unwrap_or(0.0) != 0.0)
    {
        notes.push("mass-proportional shaft damping (alpha) is not carried over".into());
    }
    if betas.iter().any(|b| *b != betas[0]) {
        notes.push("stiffness-proportional damping (beta) differs between elements: the first element's is used for the whole shaft".into());
    }
    let _ = writeln!(out, "[damping]\nstructural_beta = {:e}\n", betas[0]);
    for (n, key, s) in &list {
        let place = format!("{source}: `{key}`");
        let (idl, odl) = (need(s, "idl", &place)?, need(s, "odl", &place)?);
        let (idr, odr) = (num(s, "idr").unwrap_or(idl), num(s, "odr").unwrap_or(odl));
        if idl != idr || odl != odr {
            notes.push(format!(
                "shaft element n = {n} is tapered ({odl}..{odr} m outside, {idl}..{idr} m inside): a uniform element of the mean diameters is used"
            ));
        }
        for k in ["axial_force", "torque"] {
            if num(s, k).unwrap_or(0.0) != 0.0 {
                notes.push(format!("shaft element n = {n}: {k} is not carried over"));
            }
        }
        let _ = write!(
            out,
            "[[shaft]]                    # ROSS `{key}`\nlength = {:e}\nouter_diameter = {:e}\ninner_diameter = {:e}\n",
            need(s, "L", &place)?,
            0.5 * (odl + odr),
            0.5 * (idl + idr)
        );
        let (e, rho) = (mat(s, "E").unwrap_or(e0), mat(s, "rho").unwrap_or(rho0));
        if e != e0 {
            let _ = writeln!(out, "youngs_modulus = {e:e}");
        }
        if rho != rho0 {
            let _ = writeln!(out, "density = {rho:e}");
        }
        out.push('\n');
    }
    Ok(())
}

/// One `[[bearing]]` entry; whether it is an AMB.
fn bearing_table(
    key: &str,
    b: &Value,
    source: &str,
    out: &mut String,
    notes: &mut Vec<String>,
) -> Result<bool, ConfigError> {
    let place = format!("{source}: `{key}`");
    let node = need(b, "n", &place)? as i64 + 1;
    if b.get("n_link").is_some_and(|v| !v.is_null()) {
        notes.push(format!(
            "`{key}`: the link to another node (n_link, a support or a pedestal) is not carried over; the bearing is grounded"
        ));
    }
    if b.get("g0").is_some() {
        amb_table(key, b, node, &place, out, notes)?;
        return Ok(true);
    }
    let first = |k: &str| nums(b, k);
    for k in ["kxy", "kyx", "cxy", "cyx", "mxx", "myy", "mxy", "myx"] {
        if first(k).iter().any(|v| *v != 0.0) {
            notes.push(format!(
                "`{key}`: {k} is not carried over (rig-file bearings are diagonal springs and dampers)"
            ));
        }
    }
    if first("kxx").len() > 1 {
        notes.push(format!(
            "`{key}`: frequency-dependent coefficients: the values at the first frequency are used"
        ));
    }
    let _ = writeln!(
        out,
        "[[bearing]]                  # ROSS `{key}` (kxx, kyy -> kyy, kzz)\nnode = {node}\nkind = \"linear\"\nkyy = {:e}\nkzz = {:e}\ncyy = {:e}\nczz = {:e}\n",
        num(b, "kxx").unwrap_or(0.0),
        num(b, "kyy").or(num(b, "kxx")).unwrap_or(0.0),
        num(b, "cxx").unwrap_or(0.0),
        num(b, "cyy").or(num(b, "cxx")).unwrap_or(0.0),
    );
    Ok(false)
}

/// A ROSS MagneticBearingElement as an `amb` bearing with a `pid` controller.
fn amb_table(
    key: &str,
    b: &Value,
    node: i64,
    place: &str,
    out: &mut String,
    notes: &mut Vec<String>,
) -> Result<(), ConfigError> {
    let g0 = need(b, "g0", place)?;
    let i0s = nums(b, "i0");
    let i0 = *i0s
        .first()
        .ok_or_else(|| invalid(place, "the ROSS element has no number `i0`"))?;
    let ag = need(b, "ag", place)?;
    let nw = need(b, "nw", place)?;
    // ROSS's default pole angle, 22.5 degrees.
    let alpha = num(b, "alpha").unwrap_or(std::f64::consts::FRAC_PI_8);
    let k_amp = num(b, "k_amp").unwrap_or(1.0);
    let k_sense = num(b, "k_sense").unwrap_or(1.0);
    for k in ["i0", "k_amp", "k_sense"] {
        let v = nums(b, k);
        if v.iter().any(|x| *x != v[0]) {
            notes.push(format!(
                "`{key}`: {k} differs between the axes ({v:?}): the x axis's is used for both"
            ));
        }
    }
    // ROSS (Schweitzer & Maslen p. 343): ki = 4 i0 cos(alpha) mu0 nw^2 ag / (4 g0^2).
    let ki = i0 * alpha.cos() * MU0 * nw * nw * ag / (g0 * g0);
    let gain = ki * k_amp.abs() * k_sense.abs();
    let n_f = num(b, "n_f").unwrap_or(10_000.0);
    if b.get("controller_transfer_function_num")
        .is_some_and(|v| !v.is_null())
    {
        notes.push(format!(
            "`{key}`: its controller transfer function is not carried over; the PID gains are"
        ));
    }
    notes.push(format!(
        "`{key}`: ROSS's AMB is the PID kp + ki/s + kd s/(1 + s/n_f) on the sensor signal; the rig file carries it as kind = \"pid\" (gains in N/m: ROSS's times ki k_amp k_sense = {gain:.6e} N/V) with the lead neutral and ambfdi's low-pass at 5 n_f; the amplifier gain is negative, ambfdi's sign for negative feedback"
    ));
    let _ = writeln!(
        out,
        "[[bearing]]                  # ROSS `{key}` (MagneticBearingElement)\nnode = {node}\nkind = \"amb\"\nki = {ki:e}                 # N/A, ROSS's 4 i0 cos(alpha) mu0 nw^2 ag / (4 g0^2)\nbias_current = {i0:e}\nair_gap = {g0:e}\nsensor_gain = {:e}\namplifier_gain = {:e}\ncontroller = {{ kind = \"pid\", kp = {:e}, kd = {:e}, ki = {:e}, derivative_filter_hz = {:e}, lead_zero_hz = 1000.0, lead_pole_hz = 1000.0, lead_zero_damping = 0.7, lead_pole_damping = 0.7, lowpass_hz = {:e}, design_gain = {gain:e} }}\n",
        k_sense.abs(),
        -k_amp.abs(),
        num(b, "kp_pid").unwrap_or(0.0) * gain,
        num(b, "kd_pid").unwrap_or(0.0) * gain,
        num(b, "ki_pid").unwrap_or(0.0) * gain,
        n_f / (2.0 * std::f64::consts::PI),
        5.0 * n_f / (2.0 * std::f64::consts::PI),
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const ROSS: &str = r#"
ross_version = "2.3.0"
[parameters]
["ShaftElement_Shaft Element 1"]
L = 0.25
idl = 0.0
odl = 0.05
n = 1
shear_effects = true
rotary_inertia = false
gyroscopic = false
alpha = 0.0
beta = 0.0
["ShaftElement_Shaft Element 0"]
L = 0.25
idl = 0.0
odl = 0.05
n = 0
shear_effects = true
alpha = 0.0
beta = 0.0
["DiskElement_Disk 0"]
n = 1
m = 32.5
Id = 0.178
Ip = 0.329
["BearingElement_Bearing 0"]
n = 0
kxx = [1e6]
kyy = [1.2e6]
cxx = [0]
["BearingElement_Bearing 1"]
n = 2
kxx = [1e6]
kyy = [1.2e6]
cxx = [0]
kxy = [5.0]
["ShaftElement_Shaft Element 0".material]
rho = 7810.0
E = 211e9
["ShaftElement_Shaft Element 1".material]
rho = 7810.0
E = 211e9
"#;

    #[test]
    fn a_ross_rotor_becomes_a_rig_file_with_its_notes() {
        let c = from_ross(ROSS, false, "r.toml").unwrap();
        let cfg = super::super::parse(&c.toml, "converted").unwrap();
        assert_eq!(cfg.rig.rotor.elements.len(), 2);
        assert_eq!(cfg.rig.rotor.discs.len(), 1);
        assert_eq!(cfg.rig.bearings.len(), 2);
        assert!(c.notes.iter().any(|n| n.contains("Timoshenko")));
        assert!(c.notes.iter().any(|n| n.contains("kxy")));
        assert!(from_ross("x = 1", false, "bad.toml").is_err());
    }
}
