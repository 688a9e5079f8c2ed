//! Typed errors of the `linalg` module.

use thiserror::Error;

/// Errors returned by the dense linear-algebra routines of this module.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LinalgError {
    /// A matrix that must be square is not.
    #[error("{what}: matrix must be square, got {rows}x{cols}")]
    NotSquare {
        /// The operation and operand concerned.
        what: &'static str,
        /// Rows of the offending matrix.
        rows: usize,
        /// Columns of the offending matrix.
        cols: usize,
    },
    /// Two operands have incompatible sizes.
    #[error("{what}: expected a {expected_rows}x{expected_cols} matrix, got {rows}x{cols}")]
    DimensionMismatch {
        /// The operation and operand concerned.
        what: &'static str,
        /// Rows required.
        expected_rows: usize,
        /// Columns required.
        expected_cols: usize,
        /// Rows of the offending matrix.
        rows: usize,
        /// Columns of the offending matrix.
        cols: usize,
    },
    /// An input entry is NaN or infinite.
    #[error("{what}: non-finite entry {value} at ({row}, {col})")]
    NonFinite {
        /// The operation and operand concerned.
        what: &'static str,
        /// Row index of the entry.
        row: usize,
        /// Column index of the entry.
        col: usize,
        /// The offending value.
        value: f64,
    },
    /// A matrix that must be symmetric is not (beyond rounding).
    #[error(
        "{what}: matrix is not symmetric: |M[{row},{col}] - M[{col},{row}]| = {diff:e} exceeds {tol:e}"
    )]
    NotSymmetric {
        /// The operation and operand concerned.
        what: &'static str,
        /// Row index of the entry.
        row: usize,
        /// Column index of the entry.
        col: usize,
        /// `|M[row,col] - M[col,row]|`.
        diff: f64,
        /// Tolerance that was exceeded (or not reached).
        tol: f64,
    },
    /// A step size or scalar parameter is invalid.
    #[error("{what}: invalid step/parameter {value} (must be finite and >= 0)")]
    InvalidParameter {
        /// The operation and operand concerned.
        what: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The real Schur (QR) iteration did not converge.
    #[error(
        "real Schur decomposition of a {n}x{n} matrix did not converge within {max_sweeps} QR sweeps (also after a deterministic orthogonal re-start)"
    )]
    SchurNoConvergence {
        /// Matrix dimension.
        n: usize,
        /// QR sweeps allowed.
        max_sweeps: usize,
    },
    /// The Schur factor has an invalid structure (two consecutive non-zero sub-diagonal entries).
    #[error("real Schur form of a {n}x{n} matrix is not quasi-triangular at row {row}")]
    SchurStructure {
        /// Matrix dimension.
        n: usize,
        /// Row index of the entry.
        row: usize,
    },
    /// The Lyapunov/Sylvester operator is (numerically) singular: lambda_i + lambda_j ~ 0.
    #[error(
        "Lyapunov operator is singular: eigenvalues {li_re:e}{li_im:+e}i and {lj_re:e}{lj_im:+e}i give |lambda_i + lambda_j| = {sum:e} <= tolerance {tol:e}"
    )]
    SingularLyapunov {
        /// Real part of `lambda_i`.
        li_re: f64,
        /// Imaginary part of `lambda_i`.
        li_im: f64,
        /// Real part of `lambda_j`.
        lj_re: f64,
        /// Imaginary part of `lambda_j`.
        lj_im: f64,
        /// `|lambda_i + lambda_j|`.
        sum: f64,
        /// Tolerance that was exceeded (or not reached).
        tol: f64,
    },
    /// A matrix that must be invertible is (numerically) singular.
    #[error("{what}: matrix is singular to working precision (pivot {pivot:e} at step {step})")]
    Singular {
        /// The operation and operand concerned.
        what: &'static str,
        /// Elimination step of the failing pivot.
        step: usize,
        /// Magnitude of the pivot.
        pivot: f64,
    },
    /// The sign-function iteration needs a stable (Hurwitz) matrix.
    #[error(
        "{what}: matrix is not stable: sign-function iteration converged to a matrix with ||S + I||_F = {distance:e} (eigenvalues in the right half-plane)"
    )]
    NotStable {
        /// The operation and operand concerned.
        what: &'static str,
        /// `||S + I||_F` of the converged sign iterate `S`.
        distance: f64,
    },
    /// An iteration did not converge.
    #[error(
        "{what}: no convergence after {iterations} iterations (last change {change:e}, tolerance {tol:e})"
    )]
    NoConvergence {
        /// The operation and operand concerned.
        what: &'static str,
        /// Iterations performed.
        iterations: usize,
        /// Last change between iterates.
        change: f64,
        /// Tolerance that was exceeded (or not reached).
        tol: f64,
    },
    /// A computed result contains NaN or infinite entries (overflow).
    #[error("{what}: result is not finite (overflow), input 1-norm {norm:e}")]
    NonFiniteResult {
        /// The operation and operand concerned.
        what: &'static str,
        /// 1-norm (or Frobenius norm) of the input.
        norm: f64,
    },
}
