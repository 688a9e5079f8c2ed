//! Output channels of a simulation: linear combinations of states, in the "true" or the "sensor"
//! measurement view (method.md section 9).

use serde::{Deserialize, Serialize};

use super::SimulationError;
use crate::closed_loop::ClosedLoop;
use crate::rotor::DofKind;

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
/// [`SimulationError::Channel`] for an unknown label or a duplicate.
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
/// [`SimulationError::Channel`] for an unknown label, a duplicate, or `d_` of an axis without a signal.
pub fn build_channels_injected(
    cl: &ClosedLoop,
    labels: &[String],
    view: View,
    injected: &[crate::bearing::AxisId],
) -> Result<Vec<Channel>, SimulationError> {
    let mut out: Vec<Channel> = Vec::new();
    for label in labels {
        if out.iter().any(|c| &c.label == label) {
            return Err(SimulationError::Channel(format!(
                "channel `{label}` is listed twice"
            )));
        }
        if let Some(axis) = label.strip_prefix("d_") {
            let idx = injected
                .iter()
                .position(|a| a.label() == axis)
                .ok_or_else(|| {
                    SimulationError::Channel(format!(
                        "`{label}`: no test signal is injected into `{axis}` (injected: {})",
                        if injected.is_empty() {
                            "none".to_string()
                        } else {
                            injected
                                .iter()
                                .map(|a| a.label())
                                .collect::<Vec<_>>()
                                .join(", ")
                        }
                    ))
                })?;
            out.push(Channel {
                label: label.clone(),
                weights: vec![],
                injected: Some((idx, 1.0)),
            });
            continue;
        }
        let mut injected_part = None;
        let weights = if let Some(axis) = label
            .strip_prefix("u_")
            .or_else(|| label.strip_prefix("i_"))
        {
            let current = label.starts_with("i_");
            let ax = cl
                .axes()
                .iter()
                .find(|a| a.id.label() == axis)
                .ok_or_else(|| {
                    SimulationError::Channel(format!("`{label}`: no AMB axis `{axis}`"))
                })?;
            let mut w: Vec<(usize, f64)> = ax
                .controller
                .c
                .iter()
                .enumerate()
                .filter(|(_, c)| **c != 0.0)
                .map(|(k, c)| (ax.state_offset + k, *c))
                .collect();
            if ax.controller.d != 0.0 {
                w.push((ax.dof, ax.controller.d * ax.params.sensor_gain));
            }
            if current {
                let kp = ax.params.amplifier_gain;
                w.iter_mut().for_each(|(_, v)| *v *= kp);
                injected_part = injected
                    .iter()
                    .position(|a| a.label() == axis)
                    .map(|i| (i, kp));
            }
            w
        } else {
            let i = cl.state_index(label).ok_or_else(|| {
                SimulationError::Channel(format!(
                    "`{label}` is not a state of this rig (e.g. {}, {}, {})",
                    cl.state_labels()[0],
                    cl.state_labels()[cl.n_dof()],
                    cl.state_labels().last().map(String::as_str).unwrap_or("")
                ))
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
            vec![(i, gain)]
        };
        out.push(Channel {
            label: label.clone(),
            weights,
            injected: injected_part,
        });
    }
    Ok(out)
}
