//! Network definitions: which measured correlations map to which output (paper Table 1;
//! method.md section 7), and their derivation from the compatibility equations.

use serde::{Deserialize, Serialize};

use super::ResidualError;
use super::axis_equations::AxisEquations;
pub use super::corr_ref::CorrRef;
use crate::bearing::AxisId;
use crate::closed_loop::ClosedLoop;

/// Where a network comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NetworkKind {
    /// The mechanical row of an axis (paper A1, A4).
    Mechanical,
    /// The controller rows of an axis (paper A1c, A4c).
    Controller,
    /// Defined by the user in the rig file.
    User,
}

/// A network: inputs, output, and the axis it watches.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NetworkSpec {
    /// Unique name (`A1`, `A4c`, `A1y`, ...).
    pub name: String,
    /// Input correlations.
    pub inputs: Vec<CorrRef>,
    /// Output correlation.
    pub output: CorrRef,
    /// The axis whose equations it maps.
    pub axis: Option<AxisId>,
    /// Its origin.
    pub kind: NetworkKind,
}

impl NetworkSpec {
    /// Every correlation the network reads (inputs then output).
    pub fn correlations(&self) -> Vec<CorrRef> {
        let mut v = self.inputs.clone();
        v.push(self.output.clone());
        v
    }

    /// Check that every correlation is of measured, existing signals and is not identically zero.
    ///
    /// # Errors
    /// [`ResidualError::Spec`] or [`ResidualError::NotMeasured`] naming the network and the bad
    /// correlation; [`ResidualError::UnknownSignal`] for a signal that is not a state.
    pub fn validate(&self, cl: &ClosedLoop, measured: &[String]) -> Result<(), ResidualError> {
        if self.inputs.is_empty() {
            return Err(ResidualError::Spec(format!(
                "network {}: no inputs",
                self.name
            )));
        }
        let form = super::DescriptorForm::new(cl);
        for c in self.correlations() {
            let (i, j) = c.indices(cl)?;
            for l in [&c.a, &c.b] {
                if !measured.contains(l) {
                    return Err(ResidualError::NotMeasured {
                        network: self.name.clone(),
                        correlation: c.clone(),
                        signal: l.clone(),
                    });
                }
            }
            if form.is_derivative_of(i, j) || form.is_derivative_of(j, i) {
                return Err(ResidualError::Spec(format!(
                    "network {}: {c} is identically zero at zero lag",
                    self.name
                )));
            }
        }
        if self.inputs.contains(&self.output) {
            return Err(ResidualError::Spec(format!(
                "network {}: the output {} is also an input",
                self.name, self.output
            )));
        }
        Ok(())
    }
}

/// Name of the paper-style networks of an axis: `A1`/`A1c` for z axes (as the paper), `A1y`/`A1cy`
/// for their y-axis twins.
pub fn paper_name(axis: AxisId, controller: bool) -> String {
    let c = if controller { "c" } else { "" };
    match axis.direction {
        crate::rotor::Direction::Z => format!("A{}{c}", axis.node + 1),
        crate::rotor::Direction::Y => format!("A{}{c}y", axis.node + 1),
    }
}

/// The networks of paper Table 1 (method.md section 7) for one axis, from its derived equations:
/// - mechanical (A1, A4): output R(q, q); inputs the measured, non-vanishing correlations of the
///   mechanical row other than the output (R(q', q'), R(q_neighbour, q) where that neighbour is
///   measured, R(xc_k, q) for the states in Cc), completed with R(xc_k, q) for the first four
///   controller states as in the paper's table;
/// - controller (A1c, A4c): output R(q, q); inputs every measured, non-vanishing R(xc_k, q) of the
///   controller rows (their R(q', xc_k) terms are left to the network, as in the paper).
pub fn paper_networks(eqs: &AxisEquations, cl: &ClosedLoop) -> Vec<NetworkSpec> {
    let q = eqs.axis.label();
    let out = CorrRef::new(&q, &q);
    let label = |i: usize| cl.state_labels()[i].clone();
    // Mechanical row: measured, non-vanishing correlation terms.
    let mut mech: Vec<CorrRef> = Vec::new();
    let mut neighbours = Vec::new();
    let mut velocity = Vec::new();
    let mut ctrl = Vec::new();
    for t in eqs.mechanical.with_status(super::Status::Measured) {
        if let super::Quantity::Corr(a, b) = t.quantity {
            let (la, lb) = (label(a), label(b));
            let other = if la == q { lb.clone() } else { la.clone() };
            let c = if la == q {
                CorrRef::new(&lb, &la)
            } else {
                CorrRef::new(&la, &lb)
            };
            if c == out || (la == q && lb == q) {
                continue;
            }
            if other.starts_with("xc") {
                ctrl.push(c);
            } else if other.starts_with('d') {
                velocity.push(c);
            } else {
                neighbours.push(c);
            }
        }
    }
    mech.extend(neighbours);
    mech.extend(velocity);
    let ax = cl.axis(eqs.axis);
    if let Some(ax) = ax {
        for k in 1..=ax.controller.order().min(4) {
            let c = CorrRef::new(&format!("xc{k}_{q}"), &q);
            if eqs.is_measured_nonvanishing(&c, cl) && !ctrl.contains(&c) {
                ctrl.push(c);
            }
        }
    }
    ctrl.sort_by(|a, b| a.a.cmp(&b.a));
    mech.extend(ctrl);
    // Controller rows.
    let mut cin: Vec<CorrRef> = Vec::new();
    for eq in &eqs.controller {
        for t in eq.with_status(super::Status::Measured) {
            if let super::Quantity::Corr(a, b) = t.quantity {
                let (la, lb) = (label(a), label(b));
                if la != q && lb != q {
                    continue;
                }
                let c = if la == q {
                    CorrRef::new(&lb, &la)
                } else {
                    CorrRef::new(&la, &lb)
                };
                if c != out && !cin.contains(&c) {
                    cin.push(c);
                }
            }
        }
    }
    cin.sort_by(|a, b| a.a.cmp(&b.a));
    vec![
        NetworkSpec {
            name: paper_name(eqs.axis, false),
            inputs: mech,
            output: out.clone(),
            axis: Some(eqs.axis),
            kind: NetworkKind::Mechanical,
        },
        NetworkSpec {
            name: paper_name(eqs.axis, true),
            inputs: cin,
            output: out,
            axis: Some(eqs.axis),
            kind: NetworkKind::Controller,
        },
    ]
}
