//! Controllers per bearing axis: state space, transfer functions and the reference design
//! (paper Eq. 4; method.md section 3).

mod design;
mod transfer_function;

pub use crate::linalg::{StateSpace, StateSpaceError};
pub use design::PidLeadDesign;
pub use transfer_function::{TransferFunction, poly_mul};

/// Errors in a controller description.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControllerError {
    /// A bad state-space description.
    #[error("controller {0}")]
    StateSpace(#[from] StateSpaceError),
    /// A bad transfer function.
    #[error("controller transfer function: {0}")]
    TransferFunction(String),
    /// A bad design parameter.
    #[error("controller design: {0}")]
    Design(String),
}
