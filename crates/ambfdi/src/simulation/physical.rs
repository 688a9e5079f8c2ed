//! The physical signals a real AMB machine logs (method.md section 12), as typed values: sensor
//! outputs, displacement probes, coil control currents, amplifier commands and test signals, each
//! named `kind:place` (`sensor:z1`, `displacement:y3`), always in SI units (V, m, A).

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::bearing::AxisId;

/// A physical signal of a recorded machine.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Physical {
    /// `sensor:<axis>`: the position-sensor output the controller reads, `v = ks_actual x` (V).
    Sensor(AxisId),
    /// `displacement:<dof>`: a probe reading the true displacement of a DOF (`y3`, `z4`) (m).
    Displacement(String),
    /// `current:<axis>`: the coil control current, the perturbation about the bias,
    /// `i = kp_actual (u + d)` (A).
    Current(AxisId),
    /// `command:<axis>`: the amplifier command, the controller's output `u` (V).
    Command(AxisId),
    /// `test:<axis>`: the test signal injected into the amplifier command `d` (V).
    Test(AxisId),
}

/// The SI unit of a physical signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SiUnit {
    /// Volt.
    Volt,
    /// Metre.
    Metre,
    /// Ampere.
    Ampere,
}

impl SiUnit {
    /// `V`, `m`, `A`.
    pub fn symbol(self) -> &'static str {
        match self {
            SiUnit::Volt => "V",
            SiUnit::Metre => "m",
            SiUnit::Ampere => "A",
        }
    }
}

impl Physical {
    /// The kinds, as written before the colon.
    pub const KINDS: [&'static str; 5] = ["sensor", "displacement", "current", "command", "test"];

    /// Parse `kind:place`; `None` when the text is not of that form or names no such kind or
    /// place (the place is checked for form only: `z1`, `y3`).
    pub fn parse(s: &str) -> Option<Physical> {
        let (kind, place) = s.trim().split_once(':')?;
        let place = place.trim();
        let axis = || AxisId::parse(place);
        match kind.trim() {
            "sensor" => axis().map(Physical::Sensor),
            "current" => axis().map(Physical::Current),
            "command" => axis().map(Physical::Command),
            "test" => axis().map(Physical::Test),
            "displacement" => axis().map(|a| Physical::Displacement(a.label())),
            _ => None,
        }
    }

    /// Its SI unit.
    pub fn unit(&self) -> SiUnit {
        match self {
            Physical::Sensor(_) | Physical::Command(_) | Physical::Test(_) => SiUnit::Volt,
            Physical::Displacement(_) => SiUnit::Metre,
            Physical::Current(_) => SiUnit::Ampere,
        }
    }

    /// The AMB axis it belongs to (not for a probe).
    pub fn axis(&self) -> Option<AxisId> {
        match self {
            Physical::Sensor(a)
            | Physical::Current(a)
            | Physical::Command(a)
            | Physical::Test(a) => Some(*a),
            Physical::Displacement(_) => None,
        }
    }
}

impl fmt::Display for Physical {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Physical::Sensor(a) => write!(f, "sensor:{a}"),
            Physical::Displacement(d) => write!(f, "displacement:{d}"),
            Physical::Current(a) => write!(f, "current:{a}"),
            Physical::Command(a) => write!(f, "command:{a}"),
            Physical::Test(a) => write!(f, "test:{a}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for s in [
            "sensor:z1",
            "displacement:y3",
            "current:z4",
            "command:y1",
            "test:z1",
        ] {
            assert_eq!(Physical::parse(s).unwrap().to_string(), s);
        }
        assert_eq!(Physical::parse("sensor:q1"), None);
        assert_eq!(Physical::parse("pressure:z1"), None);
        assert_eq!(Physical::parse("z1"), None);
        assert_eq!(Physical::parse("sensor:z1").unwrap().unit(), SiUnit::Volt);
    }
}
