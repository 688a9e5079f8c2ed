//! The fault grammar: `KIND:LOC=VALUE[,LOC=VALUE...]`, absolute SI values; unbalance values are
//! `MASS@PHASE_DEG` (kg, degrees).

use super::{Fault, FaultError, FaultKind, Location};
use crate::bearing::AxisId;

/// Parse one fault argument into one or more faults.
///
/// # Errors
/// [`FaultError::Syntax`] quoting the text and the reason.
pub fn parse_fault(text: &str) -> Result<Vec<Fault>, FaultError> {
    let syntax = |reason: String| FaultError::Syntax {
        text: text.to_string(),
        reason,
    };
    let (kind_s, rest) = text
        .split_once(':')
        .ok_or_else(|| syntax("expected KIND:LOCATION=VALUE, e.g. sensor-gain:z1=16000".into()))?;
    let kind = FaultKind::from_name(kind_s.trim()).ok_or_else(|| {
        syntax(format!(
            "unknown kind `{}` (sensor-gain, bias-current, amplifier-gain, shaft-stiffness, unbalance)",
            kind_s.trim()
        ))
    })?;
    let mut out = Vec::new();
    for part in rest.split(',') {
        let (loc_s, val_s) = part
            .split_once('=')
            .ok_or_else(|| syntax(format!("`{part}` is not LOCATION=VALUE")))?;
        let loc_s = loc_s.trim();
        let location =
            match kind {
                FaultKind::SensorGain | FaultKind::BiasCurrent | FaultKind::AmplifierGain => {
                    Location::Axis(AxisId::parse(loc_s).ok_or_else(|| {
                        syntax(format!("`{loc_s}` is not an axis such as z1 or y4"))
                    })?)
                }
                FaultKind::ShaftStiffness | FaultKind::Unbalance => {
                    let n: usize = loc_s.parse().ok().filter(|n| *n >= 1).ok_or_else(|| {
                        syntax(format!("`{loc_s}` is not a 1-based element or node number"))
                    })?;
                    if kind == FaultKind::ShaftStiffness {
                        Location::Element(n - 1)
                    } else {
                        Location::Node(n - 1)
                    }
                }
            };
        let num = |s: &str| -> Result<f64, FaultError> {
            let v: f64 = s
                .trim()
                .parse()
                .map_err(|_| syntax(format!("`{}` is not a number", s.trim())))?;
            if !v.is_finite() {
                return Err(syntax(format!("`{}` is not finite", s.trim())));
            }
            Ok(v)
        };
        let (value, phase) = if kind == FaultKind::Unbalance {
            let (m, p) = val_s.split_once('@').unwrap_or((val_s, "0"));
            (num(m)?, num(p)?.to_radians())
        } else {
            (num(val_s)?, 0.0)
        };
        out.push(Fault {
            kind,
            location,
            value,
            phase,
        });
    }
    Ok(out)
}

fn value_text(f: &Fault) -> String {
    if f.kind == FaultKind::Unbalance {
        let deg = f.phase.to_degrees();
        let deg = if (deg - deg.round()).abs() < 1e-9 {
            deg.round()
        } else {
            deg
        };
        format!("{}@{}", f.value, deg)
    } else {
        format!("{}", f.value)
    }
}

/// Faults in the grammar, grouped by kind in order of first appearance:
/// `bias-current:z1=0.25,z4=0.25`; several kinds are joined by a space.
pub fn format_faults(faults: &[Fault]) -> String {
    let mut kinds: Vec<FaultKind> = Vec::new();
    for f in faults {
        if !kinds.contains(&f.kind) {
            kinds.push(f.kind);
        }
    }
    kinds
        .iter()
        .map(|k| {
            let parts: Vec<String> = faults
                .iter()
                .filter(|f| f.kind == *k)
                .map(|f| format!("{}={}", f.location, value_text(f)))
                .collect();
            format!("{}:{}", k.name(), parts.join(","))
        })
        .collect::<Vec<_>>()
        .join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips() {
        for text in [
            "sensor-gain:z1=16000",
            "bias-current:z1=0.25,z4=0.25",
            "amplifier-gain:y1=-0.2",
            "shaft-stiffness:2=0.8",
            "unbalance:3=0.0002@90",
        ] {
            let f = parse_fault(text).unwrap();
            assert_eq!(format_faults(&f), text);
        }
    }

    #[test]
    fn errors_quote_the_text() {
        for bad in [
            "sensor-gain",
            "gain:z1=1",
            "sensor-gain:q1=3",
            "sensor-gain:z1=abc",
            "shaft-stiffness:0=0.8",
        ] {
            let e = parse_fault(bad).unwrap_err().to_string();
            assert!(e.contains(bad), "{e}");
        }
    }
}
