//! Typed errors of the `linalg` module.

use thiserror::Error;

/// Errors returned by the dense linear-algebra routines of this module.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LinalgError {
    /// A matrix that must be square is not.
    #[error("{what}: matrix must be square, got {rows}x{cols}")]
    NotSquare {
        what: &'static str,
        rows: usize,
        cols: usize,
    },
    /// Two operands have incompatible sizes.
    #[error("{what}: expected a {expected_rows}x{expected_cols} matrix, got {rows}x{cols}")]
    DimensionMismatch {
        what: &'static str,
        expected_rows: usize,
        expected_cols: usize,
        rows: usize,
        cols: usize,
    },
    /// An input entry is NaN or infinite.
    #[error("{what}: non-finite entry {value} at ({row}, {col})")]
    NonFinite {
        what: &'static str,
        row: usize,
        col: usize,
        value: f64,
    },
    /// A matrix that must be symmetric is not (beyond rounding).
    #[error(
        "{what}: matrix is not symmetric: |M[{row},{col}] - M[{col},{row}]| = {diff:e} exceeds {tol:e}"
    )]
    NotSymmetric {
        what: &'static str,
        row: usize,
        col: usize,
        diff: f64,
        tol: f64,
    },
    /// A step size or scalar parameter is invalid.
    #[error("{what}: invalid step/parameter {value} (must be finite and >= 0)")]
    InvalidParameter { what: &'static str, value: f64 },
    /// The real Schur (QR) iteration did not converge.
    #[error(
        "real Schur decomposition of a {n}x{n} matrix did not converge within {max_sweeps} QR sweeps (also after a deterministic orthogonal re-start)"
    )]
    SchurNoConvergence { n: usize, max_sweeps: usize },
    /// The Schur factor has an invalid structure (two consecutive non-zero sub-diagonal entries).
    #[error("real Schur form of a {n}x{n} matrix is not quasi-triangular at row {row}")]
    SchurStructure { n: usize, row: usize },
    /// The Lyapunov/Sylvester operator is (numerically) singular: lambda_i + lambda_j ~ 0.
    #[error(
        "Lyapunov operator is singular: eigenvalues {li_re:e}{li_im:+e}i and {lj_re:e}{lj_im:+e}i give |lambda_i + lambda_j| = {sum:e} <= tolerance {tol:e}"
    )]
    SingularLyapunov {
        li_re: f64,
        li_im: f64,
        lj_re: f64,
        lj_im: f64,
        sum: f64,
        tol: f64,
    },
    /// A matrix that must be invertible is (numerically) singular.
    #[error("{what}: matrix is singular to working precision (pivot {pivot:e} at step {step})")]
    Singular {
        what: &'static str,
        step: usize,
        pivot: f64,
    },
    /// The sign-function iteration needs a stable (Hurwitz) matrix.
    #[error(
        "{what}: matrix is not stable: sign-function iteration converged to a matrix with ||S + I||_F = {distance:e} (eigenvalues in the right half-plane)"
    )]
    NotStable { what: &'static str, distance: f64 },
    /// An iteration did not converge.
    #[error(
        "{what}: no convergence after {iterations} iterations (last change {change:e}, tolerance {tol:e})"
    )]
    NoConvergence {
        what: &'static str,
        iterations: usize,
        change: f64,
        tol: f64,
    },
    /// A computed result contains NaN or infinite entries (overflow).
    #[error("{what}: result is not finite (overflow), input 1-norm {norm:e}")]
    NonFiniteResult { what: &'static str, norm: f64 },
}
