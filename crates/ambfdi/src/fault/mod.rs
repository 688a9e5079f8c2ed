//! Faults and their injection into a rig: sensor gain, bias current, amplifier gain (per AMB
//! axis), shaft stiffness (per element) and unbalance (per disc), with one text grammar
//! (`sensor-gain:z1=16000`, `bias-current:z1=0.25,z4=0.25`, `unbalance:3=0.0002@90`).

mod grammar;

pub use grammar::{format_faults, parse_fault};

use serde::{Deserialize, Serialize};

use crate::bearing::{AxisId, Bearing};
use crate::rig::Rig;

/// Errors describing or applying a fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FaultError {
    /// A fault that does not parse.
    #[error("fault `{text}`: {reason}")]
    Syntax {
        /// The text.
        text: String,
        /// Why.
        reason: String,
    },
    /// A fault that does not fit the rig or is not physical.
    #[error("fault {fault}: {reason}")]
    Invalid {
        /// The fault in the grammar.
        fault: String,
        /// Why.
        reason: String,
    },
    /// An electrical fault on an axis that is not an AMB axis of the rig.
    #[error(
        "fault {fault}: `{axis}` is not an AMB axis of this rig (AMB axes: {})",
        join(amb_axes)
    )]
    NotAnAmbAxis {
        /// The fault in the grammar.
        fault: String,
        /// The axis.
        axis: AxisId,
        /// The rig's AMB axes.
        amb_axes: Vec<AxisId>,
    },
    /// A shaft-stiffness fault on an element the rotor does not have.
    #[error("fault {fault}: element {element} does not exist (elements 1..={n_elements})")]
    NoSuchElement {
        /// The fault in the grammar.
        fault: String,
        /// 1-based element.
        element: usize,
        /// Number of elements.
        n_elements: usize,
    },
    /// An unbalance fault on a node without a disc.
    #[error("fault {fault}: node {node} carries no disc")]
    NoDisc {
        /// The fault in the grammar.
        fault: String,
        /// 1-based node.
        node: usize,
    },
}

/// `z1, z4`.
fn join(axes: &[AxisId]) -> String {
    axes.iter()
        .map(|a| a.label())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The kinds of fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FaultKind {
    /// Sensor gain ks of an axis (V/m).
    SensorGain,
    /// Bias current ib of an axis (A); ki and kz follow (method.md section 2).
    BiasCurrent,
    /// Power-amplifier gain kp of an axis (A/V).
    AmplifierGain,
    /// Factor on EI of a shaft element.
    ShaftStiffness,
    /// Unbalance of a disc (mass and phase).
    Unbalance,
}

impl FaultKind {
    /// All kinds.
    pub const ALL: [FaultKind; 5] = [
        FaultKind::SensorGain,
        FaultKind::BiasCurrent,
        FaultKind::AmplifierGain,
        FaultKind::ShaftStiffness,
        FaultKind::Unbalance,
    ];

    /// The grammar's name.
    pub fn name(self) -> &'static str {
        match self {
            FaultKind::SensorGain => "sensor-gain",
            FaultKind::BiasCurrent => "bias-current",
            FaultKind::AmplifierGain => "amplifier-gain",
            FaultKind::ShaftStiffness => "shaft-stiffness",
            FaultKind::Unbalance => "unbalance",
        }
    }

    /// From the grammar's name.
    pub fn from_name(s: &str) -> Option<FaultKind> {
        FaultKind::ALL.into_iter().find(|k| k.name() == s)
    }

    /// Sensor, amplifier and bearing (bias-current) faults are electrical; the others mechanical.
    pub fn is_electrical(self) -> bool {
        matches!(
            self,
            FaultKind::SensorGain | FaultKind::BiasCurrent | FaultKind::AmplifierGain
        )
    }

    /// SI unit of the fault's value.
    pub fn unit(self) -> Unit {
        match self {
            FaultKind::SensorGain => Unit::VoltPerMetre,
            FaultKind::BiasCurrent => Unit::Ampere,
            FaultKind::AmplifierGain => Unit::AmperePerVolt,
            FaultKind::ShaftStiffness => Unit::Factor,
            FaultKind::Unbalance => Unit::Kilogram,
        }
    }

    /// Words for prose (`sensor gain`).
    pub fn words(self) -> &'static str {
        match self {
            FaultKind::SensorGain => "sensor gain",
            FaultKind::BiasCurrent => "bias current",
            FaultKind::AmplifierGain => "amplifier gain",
            FaultKind::ShaftStiffness => "shaft stiffness",
            FaultKind::Unbalance => "unbalance",
        }
    }
}

impl std::fmt::Display for FaultKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The SI unit of a fault's value (serialised as its symbol).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Unit {
    /// Sensor gain.
    #[serde(rename = "V/m")]
    VoltPerMetre,
    /// Bias current.
    #[serde(rename = "A")]
    Ampere,
    /// Amplifier gain.
    #[serde(rename = "A/V")]
    AmperePerVolt,
    /// A factor (on EI): no unit.
    #[serde(rename = "")]
    Factor,
    /// Unbalance mass.
    #[serde(rename = "kg")]
    Kilogram,
}

impl Unit {
    /// The symbol.
    pub fn symbol(self) -> &'static str {
        match self {
            Unit::VoltPerMetre => "V/m",
            Unit::Ampere => "A",
            Unit::AmperePerVolt => "A/V",
            Unit::Factor => "",
            Unit::Kilogram => "kg",
        }
    }

    /// Decimals that show a value of this unit to about 0.01 % of its nominal size.
    pub fn decimals(self) -> usize {
        match self {
            Unit::VoltPerMetre => 0,
            Unit::Ampere | Unit::AmperePerVolt | Unit::Factor => 4,
            Unit::Kilogram => 6,
        }
    }
}

impl std::fmt::Display for Unit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.symbol())
    }
}

impl Location {
    /// Parse a location label for a fault kind: an axis (`z1`) for the electrical kinds, a
    /// 1-based element or node number otherwise.
    pub fn parse_for(kind: FaultKind, s: &str) -> Option<Location> {
        match kind {
            FaultKind::SensorGain | FaultKind::BiasCurrent | FaultKind::AmplifierGain => {
                AxisId::parse(s).map(Location::Axis)
            }
            FaultKind::ShaftStiffness => {
                let n: usize = s.trim().parse().ok()?;
                n.checked_sub(1).map(Location::Element)
            }
            FaultKind::Unbalance => {
                let n: usize = s.trim().parse().ok()?;
                n.checked_sub(1).map(Location::Node)
            }
        }
    }
}

/// Where a fault is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Location {
    /// An AMB axis.
    Axis(AxisId),
    /// A shaft element (0-based).
    Element(usize),
    /// A node (0-based), for unbalance.
    Node(usize),
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Location::Axis(a) => write!(f, "{a}"),
            Location::Element(e) => write!(f, "{}", e + 1),
            Location::Node(n) => write!(f, "{}", n + 1),
        }
    }
}

/// One fault: a kind at a location with its new value (absolute, SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Fault {
    /// The kind.
    pub kind: FaultKind,
    /// The location.
    pub location: Location,
    /// The new value: V/m, A, A/V, a factor on EI, or kg for unbalance.
    pub value: f64,
    /// Phase (rad) for unbalance; 0 otherwise.
    pub phase: f64,
}

impl Fault {
    /// The fault in the grammar, e.g. `sensor-gain:z1=16000`.
    pub fn to_grammar(&self) -> String {
        format_faults(std::slice::from_ref(self))
    }
}

/// Apply faults to a copy of a rig.
///
/// # Errors
/// [`FaultError::Invalid`] for two faults of one kind at one location (the second would silently
/// replace the first);
/// [`FaultError::NotAnAmbAxis`], [`FaultError::NoSuchElement`] or [`FaultError::NoDisc`] for a
/// location the rig lacks; [`FaultError::Invalid`] for a non-physical value.
pub fn apply(rig: &Rig, faults: &[Fault]) -> Result<Rig, FaultError> {
    for (i, f) in faults.iter().enumerate() {
        if let Some(g) = faults[..i]
            .iter()
            .find(|g| g.kind == f.kind && g.location == f.location)
        {
            return Err(FaultError::Invalid {
                fault: f.to_grammar(),
                reason: format!(
                    "{} already sets the {} at {}: give one value per location",
                    g.to_grammar(),
                    f.kind.words(),
                    f.location
                ),
            });
        }
    }
    let mut out = rig.clone();
    for f in faults {
        let invalid = |reason: String| FaultError::Invalid {
            fault: f.to_grammar(),
            reason,
        };
        match (f.kind, f.location) {
            (
                FaultKind::SensorGain | FaultKind::BiasCurrent | FaultKind::AmplifierGain,
                Location::Axis(axis),
            ) => {
                let mb = out
                    .bearings
                    .iter_mut()
                    .find_map(|b| match b {
                        Bearing::Magnetic(m) if m.node == axis.node => Some(m),
                        _ => None,
                    })
                    .ok_or_else(|| FaultError::NotAnAmbAxis {
                        fault: f.to_grammar(),
                        axis,
                        amb_axes: rig.amb_axes(),
                    })?;
                let p = mb.axis_mut(axis.direction);
                match f.kind {
                    FaultKind::SensorGain => {
                        if !(f.value.is_finite() && f.value != 0.0) {
                            return Err(invalid(format!(
                                "sensor gain {} V/m must be finite and non-zero",
                                f.value
                            )));
                        }
                        p.sensor_gain = f.value;
                    }
                    FaultKind::BiasCurrent => {
                        if !(f.value.is_finite() && f.value > 0.0) {
                            return Err(invalid(format!(
                                "bias current {} A must be finite and positive",
                                f.value
                            )));
                        }
                        p.bias_current = f.value;
                    }
                    _ => {
                        if !(f.value.is_finite() && f.value != 0.0) {
                            return Err(invalid(format!(
                                "amplifier gain {} A/V must be finite and non-zero",
                                f.value
                            )));
                        }
                        p.amplifier_gain = f.value;
                    }
                }
            }
            (FaultKind::ShaftStiffness, Location::Element(e)) => {
                let n = out.rotor.elements.len();
                let el =
                    out.rotor
                        .elements
                        .get_mut(e)
                        .ok_or_else(|| FaultError::NoSuchElement {
                            fault: f.to_grammar(),
                            element: e + 1,
                            n_elements: n,
                        })?;
                if !(f.value.is_finite() && f.value > 0.0) {
                    return Err(invalid(format!(
                        "stiffness factor {} must be finite and positive",
                        f.value
                    )));
                }
                el.stiffness_factor = f.value;
            }
            (FaultKind::Unbalance, Location::Node(node)) => {
                if !out.rotor.discs.iter().any(|d| d.node == node) {
                    return Err(FaultError::NoDisc {
                        fault: f.to_grammar(),
                        node: node + 1,
                    });
                }
                if !(f.value.is_finite() && f.value >= 0.0 && f.phase.is_finite()) {
                    return Err(invalid(format!(
                        "unbalance mass {} kg must be finite and >= 0",
                        f.value
                    )));
                }
                let radius = out
                    .excitation
                    .unbalances
                    .iter()
                    .find(|u| u.node == node)
                    .map(|u| u.radius)
                    .unwrap_or(0.025);
                out.excitation.unbalances.retain(|u| u.node != node);
                out.excitation
                    .unbalances
                    .push(crate::excitation::Unbalance {
                        node,
                        mass: f.value,
                        radius,
                        phase: f.phase,
                    });
                out.excitation.unbalances.sort_by_key(|u| u.node);
            }
            (kind, loc) => {
                return Err(invalid(format!(
                    "{} cannot be located at {loc:?}",
                    kind.name()
                )));
            }
        }
    }
    Ok(out)
}
