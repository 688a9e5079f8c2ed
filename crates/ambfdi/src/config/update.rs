//! A rig file with the parameters model updating fitted (`commission --fit ... --rig-out`): the
//! source file's values replaced, everything else kept, the result parsed back and checked.

use super::{ConfigError, parse};
use crate::diagnosis::{FitParameter, ModelUpdate};

/// The rig file `text` (named `source`) with the fitted values of `update` in place of its own.
///
/// # Errors
/// [`ConfigError`] when the file does not parse, lacks a key the fit changes (a shaft element with
/// its own Young's modulus, a bearing given by `km`), or the result does not describe the fitted
/// rig.
pub fn updated_rig_file(
    text: &str,
    source: &str,
    update: &ModelUpdate,
) -> Result<String, ConfigError> {
    parse(text, source)?;
    let mut doc: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| ConfigError::Invalid {
            place: source.into(),
            message: e.to_string(),
        })?;
    let bad = |place: &str, message: &str| ConfigError::Invalid {
        place: format!("{source}: {place}"),
        message: message.into(),
    };
    for p in &update.parameters {
        let kind = parameter_of(&p.name);
        match kind {
            Some(FitParameter::YoungsModulus) => {
                let m = doc
                    .get_mut("material")
                    .and_then(|v| v.as_table_mut())
                    .ok_or_else(|| {
                        bad(
                            "[material]",
                            "missing; cannot write the fitted youngs_modulus",
                        )
                    })?;
                m.insert("youngs_modulus".into(), toml::Value::Float(p.value));
            }
            Some(FitParameter::DiscMass(k)) => {
                let d = doc
                    .get_mut("disc")
                    .and_then(|v| v.as_array_mut())
                    .and_then(|a| a.get_mut(k))
                    .and_then(|v| v.as_table_mut())
                    .ok_or_else(|| bad(&format!("[[disc]] {}", k + 1), "missing"))?;
                d.insert("mass".into(), toml::Value::Float(p.value));
            }
            Some(FitParameter::StructuralBeta) => {
                let d = doc
                    .entry("damping")
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()));
                if let Some(t) = d.as_table_mut() {
                    t.insert("structural_beta".into(), toml::Value::Float(p.value));
                }
            }
            Some(FitParameter::Kz) => {
                // kz scaled by f with ki kept: the air gap divided by f (ki given, km follows).
                let f = p.value / p.nominal;
                let bearings = doc
                    .get_mut("bearing")
                    .and_then(|v| v.as_array_mut())
                    .ok_or_else(|| bad("[[bearing]]", "missing"))?;
                for (i, b) in bearings.iter_mut().enumerate() {
                    let Some(t) = b.as_table_mut() else { continue };
                    if t.get("kind").and_then(|k| k.as_str()) != Some("amb") {
                        continue;
                    }
                    if t.contains_key("km") {
                        return Err(bad(
                            &format!("[[bearing]] {}", i + 1),
                            "gives km; the fitted kz is written for bearings given by ki",
                        ));
                    }
                    let g = t
                        .get("air_gap")
                        .and_then(|v| v.as_float())
                        .ok_or_else(|| bad(&format!("[[bearing]] {}", i + 1), "no air_gap"))?;
                    t.insert("air_gap".into(), toml::Value::Float(g / f));
                }
            }
            None => return Err(bad("--fit", &format!("unknown parameter {}", p.name))),
        }
    }
    let out = format!(
        "# {source} updated by `ambfdi commission --fit` on the machine's healthy records\n{}",
        toml::to_string(&doc).map_err(|e| bad("", &e.to_string()))?
    );
    let back = parse(&out, "the updated rig file")?;
    for p in &update.parameters {
        if let Some(k) = parameter_of(&p.name) {
            let v = k.value(&back.rig);
            if ((v - p.value) / p.value).abs() > 1e-9 {
                return Err(bad(
                    &p.name,
                    &format!("the written file gives {v}, the fit {}", p.value),
                ));
            }
        }
    }
    Ok(out)
}

/// The parameter of a fitted name.
fn parameter_of(name: &str) -> Option<FitParameter> {
    match name {
        "youngs_modulus" => Some(FitParameter::YoungsModulus),
        "structural_beta" => Some(FitParameter::StructuralBeta),
        "kz" => Some(FitParameter::Kz),
        _ => name
            .strip_prefix("disc_mass_")
            .and_then(|k| k.parse::<usize>().ok())
            .filter(|k| *k >= 1)
            .map(|k| FitParameter::DiscMass(k - 1)),
    }
}
