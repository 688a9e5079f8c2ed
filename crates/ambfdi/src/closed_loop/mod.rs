//! The closed loop of rotor, bearings and controllers in state space (paper Eq. 10-11;
//! method.md section 4): `x = [q; q'; xc(axis 1); xc(axis 2); ...]`, `x' = A x + B f`.

mod assemble;
mod stability;

pub use assemble::{AmbAxis, ClosedLoop, LoopStructure};
pub use stability::Stability;

/// Errors building or checking a closed loop.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClosedLoopError {
    /// A bearing on a node the rotor does not have.
    #[error("bearing {index} is on node {node}, but the rotor has nodes 1..={n_nodes}")]
    NoSuchNode {
        /// 1-based bearing index.
        index: usize,
        /// 1-based node.
        node: usize,
        /// Number of nodes.
        n_nodes: usize,
    },
    /// Two AMBs on the same node.
    #[error("two magnetic bearings act on node {0}; give one bearing per node")]
    DuplicateAmb(usize),
    /// The mass matrix is not positive definite.
    #[error("the mass matrix is not positive definite (a DOF without mass or inertia?)")]
    SingularMass,
    /// The speed is not finite.
    #[error("speed {0} rad/s is not finite")]
    BadSpeed(f64),
    /// The eigen-solver failed.
    #[error("eigenvalue computation failed: {0}")]
    Eigen(String),
    /// The loop is unstable.
    #[error(
        "the closed loop is unstable at {speed_rpm} rpm: eigenvalue {re:.6e} {im:+.6e}j ({hz:.2} Hz) has a non-negative real part ({n_unstable} of {n_states} eigenvalues are not in the open left half-plane)"
    )]
    Unstable {
        /// Speed (rpm).
        speed_rpm: f64,
        /// Real part of the offending eigenvalue (1/s).
        re: f64,
        /// Imaginary part (rad/s).
        im: f64,
        /// |Im| in Hz.
        hz: f64,
        /// Number of eigenvalues with a real part >= -margin (see [`Stability`]).
        n_unstable: usize,
        /// Number of states (eigenvalues).
        n_states: usize,
    },
}
