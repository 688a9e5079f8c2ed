//! Controllers per bearing axis: state space, transfer functions and the reference design
//! (paper Eq. 4; method.md section 3).

mod design;
mod state_space;
mod transfer_function;

pub use design::PidLeadDesign;
pub use state_space::StateSpace;
pub use transfer_function::{TransferFunction, poly_mul};

/// Errors in a controller description.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControllerError {
    /// Inconsistent matrix sizes.
    #[error("controller state space: {0}")]
    Shape(String),
    /// NaN or infinite entries.
    #[error("controller {0} contain NaN or infinite values")]
    NotFinite(String),
    /// A bad transfer function.
    #[error("controller transfer function: {0}")]
    TransferFunction(String),
    /// A bad design parameter.
    #[error("controller design: {0}")]
    Design(String),
}
