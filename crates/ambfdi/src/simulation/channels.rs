//! Output channels of a simulation: linear combinations of states, in the "true" or the "sensor"
//! measurement view (method.md section 9).

use serde::{Deserialize, Serialize};

use super::SimulationError;
use super::physical::Physical;
use crate::bearing::AxisId;
use crate::closed_loop::ClosedLoop;
use crate::rotor::DofKind;

/// The channels of an AMB axis that are not states: the one place their labels (`u_z1`, `i_z1`,
/// `d_z1`) are written and read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ChannelKind {
    /// `u_<axis>`: the amplifier command, the controller output (V).
    Command,
    /// `i_<axis>`: the coil-current perturbation `kp (u + d)` (A).
    CoilCurrent,
    /// `d_<axis>`: the test signal injected into the amplifier command (V).
    TestSignal,
}

impl ChannelKind {
    /// All kinds.
    pub const ALL: [ChannelKind; 3] = [
        ChannelKind::Command,
        ChannelKind::CoilCurrent,
        ChannelKind::TestSignal,
    ];

    /// The label's prefix: `u_`, `i_` or `d_`.
    pub fn prefix(self) -> &'static str {
        match self {
            ChannelKind::Command => "u_",
            ChannelKind::CoilCurrent => "i_",
            ChannelKind::TestSignal => "d_",
        }
    }

    /// The channel's label for an axis, e.g. `u_z1`.
    pub fn label(self, axis: AxisId) -> String {
        format!("{}{axis}", self.prefix())
    }

    /// Split a label into its kind and the axis part after the prefix (`u_z1` -> `(Command,
    /// "z1")`), whether or not that part names an axis; `None` for a label of no kind (a state).
    pub fn parse(label: &str) -> Option<(ChannelKind, &str)> {
        ChannelKind::ALL
            .into_iter()
            .find_map(|k| label.strip_prefix(k.prefix()).map(|axis| (k, axis)))
    }

    /// The kind of a label, if it has one.
    pub fn of(label: &str) -> Option<ChannelKind> {
        ChannelKind::parse(label).map(|(k, _)| k)
    }
}

/// What the measured displacement of a bearing axis is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum View {
    /// The rotor's true displacement (the paper's Simulink study).
    #[default]
    True,
    /// The sensor's output divided by the nominal gain: `(ks_actual / ks_nominal) x`.
    Sensor,
}

impl View {
    /// Parse `true` or `sensor`.
    pub fn parse(s: &str) -> Option<View> {
        match s {
            "true" => Some(View::True),
            "sensor" => Some(View::Sensor),
            _ => None,
        }
    }

    /// `true` or `sensor`.
    pub fn name(self) -> &'static str {
        match self {
            View::True => "true",
            View::Sensor => "sensor",
        }
    }
}

/// One output channel `y = sum w_i x_i`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Channel {
    /// Label: a state label such as `z1`, `dz1`, `xc3_z1`; `u_z1` the amplifier command (controller
    /// output, V); `i_z1` the coil-current perturbation `kp (u + d)` (A); `d_z1` the injected test
    /// signal (V).
    pub label: String,
    /// Non-zero weights on states.
    pub weights: Vec<(usize, f64)>,
    /// The part of an injected test signal in the channel: `(signal index, gain)`; `d_<axis>`
    /// records the signal (gain 1), `i_<axis>` the coil current `kp (u + d)` (gain kp).
    #[serde(default)]
    pub injected: Option<(usize, f64)>,
}

/// The default channels: y and z at every node, the velocities of the bearing axes, and every
/// controller state (what the default detector reads, and a little more).
pub fn default_channel_labels(cl: &ClosedLoop) -> Vec<String> {
    let n_nodes = cl.n_dof() / 4;
    let mut v = Vec::new();
    for kind in [DofKind::Y, DofKind::Z] {
        for node in 0..n_nodes {
            v.push(format!("{}{}", kind.prefix(), node + 1));
        }
    }
    for ax in cl.axes() {
        v.push(format!("d{}", ax.id.label()));
    }
    for ax in cl.axes() {
        for s in ax.controller.state_labels() {
            v.push(format!("{s}_{}", ax.id.label()));
        }
    }
    v
}

/// Build channels from labels in a measurement view.
///
/// # Errors
/// [`SimulationError::NotAState`] (or another channel variant) for an unknown label,
/// [`SimulationError::DuplicateChannel`] for a duplicate.
pub fn build_channels(
    cl: &ClosedLoop,
    labels: &[String],
    view: View,
) -> Result<Vec<Channel>, SimulationError> {
    build_channels_injected(cl, labels, view, &[])
}

/// As [`build_channels`], with `d_<axis>` channels for the injected test signals of `injected`.
///
/// # Errors
/// As [`build_channels`], and [`SimulationError::NoTestSignal`] for `d_` of an axis without a signal.
pub fn build_channels_injected(
    cl: &ClosedLoop,
    labels: &[String],
    view: View,
    injected: &[AxisId],
) -> Result<Vec<Channel>, SimulationError> {
    let mut out: Vec<Channel> = Vec::new();
    for label in labels {
        if out.iter().any(|c| &c.label == label) {
            return Err(SimulationError::DuplicateChannel(label.clone()));
        }
        let channel = match (Physical::parse(label), ChannelKind::parse(label)) {
            (Some(p), _) => physical_channel(cl, label, &p, injected)?,
            (None, Some((ChannelKind::TestSignal, axis))) => {
                test_signal_channel(label, axis, injected)?
            }
            (None, Some((kind, axis))) => command_channel(cl, label, kind, axis, injected)?,
            (None, None) => state_channel(cl, label, view)?,
        };
        out.push(channel);
    }
    Ok(out)
}

/// A physical signal of method.md section 12: `sensor:<axis>` (`ks_actual x`, V),
/// `displacement:<dof>` (the true displacement, m), `current:`, `command:`, `test:` (as `i_`, `u_`,
/// `d_`).
fn physical_channel(
    cl: &ClosedLoop,
    label: &str,
    p: &Physical,
    injected: &[AxisId],
) -> Result<Channel, SimulationError> {
    let axis_label = |a: &AxisId| a.label();
    let mut ch = match p {
        Physical::Sensor(a) => {
            let ax = cl.axes().iter().find(|x| x.id == *a).ok_or_else(|| {
                SimulationError::NoSuchAxis {
                    label: label.to_string(),
                    axis: a.label(),
                }
            })?;
            Channel {
                label: label.to_string(),
                weights: vec![(ax.dof, ax.params.sensor_gain)],
                injected: None,
            }
        }
        Physical::Displacement(dof) => state_channel(cl, dof, View::True)?,
        Physical::Current(a) => command_channel(
            cl,
            label,
            ChannelKind::CoilCurrent,
            &axis_label(a),
            injected,
        )?,
        Physical::Command(a) => {
            command_channel(cl, label, ChannelKind::Command, &axis_label(a), injected)?
        }
        Physical::Test(a) => test_signal_channel(label, &axis_label(a), injected)?,
    };
    ch.label = label.to_string();
    Ok(ch)
}

/// `d_<axis>`: the injected test signal itself (gain 1).
fn test_signal_channel(
    label: &str,
    axis: &str,
    injected: &[AxisId],
) -> Result<Channel, SimulationError> {
    let idx = injected
        .iter()
        .position(|a| a.label() == axis)
        .ok_or_else(|| SimulationError::NoTestSignal {
            label: label.to_string(),
            axis: axis.to_string(),
            injected: injected.to_vec(),
        })?;
    Ok(Channel {
        label: label.to_string(),
        weights: vec![],
        injected: Some((idx, 1.0)),
    })
}

/// `u_<axis>` (the controller output `Cc xc + Dc ks x`) or `i_<axis>` (`kp` times it, plus
/// `kp d` when a test signal is injected into the axis).
fn command_channel(
    cl: &ClosedLoop,
    label: &str,
    kind: ChannelKind,
    axis: &str,
    injected: &[AxisId],
) -> Result<Channel, SimulationError> {
    let ax = cl
        .axes()
        .iter()
        .find(|a| a.id.label() == axis)
        .ok_or_else(|| SimulationError::NoSuchAxis {
            label: label.to_string(),
            axis: axis.to_string(),
        })?;
    let mut weights: Vec<(usize, f64)> = ax
        .controller
        .c
        .iter()
        .enumerate()
        .filter(|(_, c)| **c != 0.0)
        .map(|(k, c)| (ax.state_offset + k, *c))
        .collect();
    if ax.controller.d != 0.0 {
        weights.push((ax.dof, ax.controller.d * ax.params.sensor_gain));
    }
    let mut injected_part = None;
    if kind == ChannelKind::CoilCurrent {
        let kp = ax.params.amplifier_gain;
        weights.iter_mut().for_each(|(_, v)| *v *= kp);
        injected_part = injected
            .iter()
            .position(|a| a.label() == axis)
            .map(|i| (i, kp));
    }
    Ok(Channel {
        label: label.to_string(),
        weights,
        injected: injected_part,
    })
}

/// A state, in the sensor view scaled by the actual/nominal sensor gain where it is the
/// displacement or velocity of a sensed axis.
fn state_channel(cl: &ClosedLoop, label: &str, view: View) -> Result<Channel, SimulationError> {
    let i = cl.state_index(label).ok_or_else(|| {
        let states = cl.state_labels();
        SimulationError::NotAState {
            label: label.to_string(),
            examples: [
                states[0].clone(),
                states[cl.n_dof()].clone(),
                states.last().cloned().unwrap_or_default(),
            ],
        }
    })?;
    let mut gain = 1.0;
    if view == View::Sensor {
        // Displacement and velocity of a sensed axis carry the actual/nominal sensor gain.
        let dof = if i < cl.n_dof() {
            Some(i)
        } else if i < 2 * cl.n_dof() {
            Some(i - cl.n_dof())
        } else {
            None
        };
        if let Some(ax) = dof.and_then(|d| cl.axes().iter().find(|a| a.dof == d)) {
            gain = ax.params.sensor_gain / ax.nominal.sensor_gain;
        }
    }
    Ok(Channel {
        label: label.to_string(),
        weights: vec![(i, gain)],
        injected: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn channel_labels_round_trip() {
        let z1 = AxisId::parse("z1").unwrap();
        for (kind, label) in [
            (ChannelKind::Command, "u_z1"),
            (ChannelKind::CoilCurrent, "i_z1"),
            (ChannelKind::TestSignal, "d_z1"),
        ] {
            assert_eq!(kind.label(z1), label);
            assert_eq!(ChannelKind::parse(label), Some((kind, "z1")));
            assert_eq!(ChannelKind::of(label), Some(kind));
        }
        assert_eq!(
            ChannelKind::parse("u_x9"),
            Some((ChannelKind::Command, "x9"))
        );
        for state in ["z1", "dz1", "xc3_z1"] {
            assert_eq!(ChannelKind::parse(state), None);
        }
    }
}
