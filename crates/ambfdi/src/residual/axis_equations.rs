//! The compatibility equations of one bearing axis: its mechanical row and its controller rows.

use serde::{Deserialize, Serialize};

use super::compatibility::{Equation, RowKind, derive};
use super::corr_ref::CorrRef;
use super::structure::DescriptorForm;
use super::{MeasurementSet, ResidualError};
use crate::bearing::AxisId;
use crate::closed_loop::ClosedLoop;

/// Equations of one AMB axis.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct AxisEquations {
    /// The axis.
    pub axis: AxisId,
    /// The mechanical row `(q'_a, q_a)`.
    pub mechanical: Equation,
    /// The controller rows `(xc_k, q_a)`, k = 1..order.
    pub controller: Vec<Equation>,
    /// The measured signals the terms were classified for.
    pub measured: Vec<String>,
}

impl AxisEquations {
    /// Derive the equations of an axis for a measurement set.
    ///
    /// # Errors
    /// [`ResidualError::NotAnAmbAxis`] if the axis is not an AMB axis of the loop.
    pub fn derive(
        cl: &ClosedLoop,
        axis: AxisId,
        measured: &MeasurementSet,
    ) -> Result<Self, ResidualError> {
        let ax = cl.axis(axis).ok_or(ResidualError::NotAnAmbAxis(axis))?;
        let form = DescriptorForm::new(cl);
        let mask = measured.mask(cl);
        let q = ax.dof;
        let dq = cl.n_dof() + ax.dof;
        let mechanical = derive(
            &form,
            dq,
            q,
            &format!("mechanical {axis}"),
            RowKind::Mechanical,
            &mask,
        );
        let controller = (0..ax.controller.order())
            .map(|k| {
                derive(
                    &form,
                    ax.state_offset + k,
                    q,
                    &format!("controller xc{} {axis}", k + 1),
                    RowKind::Controller(k + 1),
                    &mask,
                )
            })
            .collect();
        Ok(AxisEquations {
            axis,
            mechanical,
            controller,
            measured: measured.labels.clone(),
        })
    }

    /// All equations of the axis.
    pub fn all(&self) -> impl Iterator<Item = &Equation> {
        std::iter::once(&self.mechanical).chain(self.controller.iter())
    }

    /// Whether both signals of a correlation are measured and it is not identically zero.
    pub fn is_measured_nonvanishing(&self, c: &CorrRef, cl: &ClosedLoop) -> bool {
        let Ok((i, j)) = c.indices(cl) else {
            return false;
        };
        let form = DescriptorForm::new(cl);
        self.measured.contains(&c.a)
            && self.measured.contains(&c.b)
            && !(form.is_derivative_of(i, j) || form.is_derivative_of(j, i))
    }
}
