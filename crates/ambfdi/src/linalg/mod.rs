//! Linear algebra for the rotor models (f64; nalgebra types at every public API, faer kernels
//! inside: faer is used nowhere else in the library).
//!
//! * [`balance`](mod@balance): diagonal power-of-two scaling `A_b = D^{-1} A D` (LAPACK `dgebal`).
//! * [`eigen`](mod@eigen): dense eigen-decomposition (faer's QR algorithm), balanced or as is.
//! * [`lyapunov`](mod@lyapunov): `A P + P A^T + Q = 0` by Bartels & Stewart on the real Schur
//!   form (`schur`: Hessenberg + Francis QR as in LAPACK `dlahqr`, its SIMD kernels in `simd`;
//!   `sylvester`: the blocked quasi-triangular solve), or by the sign-function iteration.
//! * [`expm`](mod@expm): `e^A`, Van Loan's exact noise discretisation, zero-order hold.
//! * [`arnoldi`](mod@arnoldi): shift-invert Arnoldi with Krylov-Schur restarts (`krylov`: its
//!   Gram-Schmidt), for the lowest modes of large models.
//! * [`sparse`](mod@sparse): sparse matrices and faer's sparse LU (the shift-invert solves).
//! * [`dense`](mod@dense): complex LU solves and inverses, minimum-norm least squares and block
//!   products on faer, for the modules above `linalg`.
//!
//! Results are deterministic: bit-identical for any rayon thread count. Routines that run in
//! parallel take a [`Parallelism`] (default: the rayon pool the call runs in, which the host
//! program chooses); nothing here sets a global (faer's `set_global_parallelism` is never called,
//! nor any faer API that reads it). The only `unsafe` code is in `simd`, with its safety argument.
#![deny(unsafe_code)]

pub mod arnoldi;
pub mod balance;
pub mod dense;
pub mod eigen;
pub mod error;
pub mod expm;
mod faer_bridge;
mod krylov;
pub mod lyapunov;
mod parallelism;
mod schur;
#[allow(unsafe_code)]
mod simd;
pub mod sparse;
pub mod state_space;
mod sylvester;

pub use balance::{Balancing, balance};
pub use eigen::{EigenDecomposition, eigen, eigenpairs};
pub use error::LinalgError;
pub use expm::{
    expm, expm_balanced, van_loan, van_loan_balanced, zoh, zoh_balanced, zoh_input,
    zoh_input_balanced,
};
pub use lyapunov::{
    LyapunovSolution, LyapunovSolver, lyapunov, lyapunov_balanced, lyapunov_residual,
    lyapunov_residual_with, lyapunov_sign, lyapunov_sign_balanced, lyapunov_sign_with,
};
pub use parallelism::Parallelism;
pub use state_space::{StateSpace, StateSpaceError};

use nalgebra::DMatrix;

/// Errors unless `a` is square.
pub(crate) fn check_square(what: &'static str, a: &DMatrix<f64>) -> Result<usize, LinalgError> {
    if a.nrows() != a.ncols() {
        return Err(LinalgError::NotSquare {
            what,
            rows: a.nrows(),
            cols: a.ncols(),
        });
    }
    Ok(a.nrows())
}

/// Errors unless `a` has exactly `rows` x `cols` entries.
pub(crate) fn check_shape(
    what: &'static str,
    a: &DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), LinalgError> {
    if a.nrows() != rows || a.ncols() != cols {
        return Err(LinalgError::DimensionMismatch {
            what,
            expected_rows: rows,
            expected_cols: cols,
            rows: a.nrows(),
            cols: a.ncols(),
        });
    }
    Ok(())
}

/// Errors on the first NaN/inf entry (column-major order).
pub(crate) fn check_finite(what: &'static str, a: &DMatrix<f64>) -> Result<(), LinalgError> {
    let n = a.nrows().max(1);
    match a.as_slice().iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(k) => Err(LinalgError::NonFinite {
            what,
            row: k % n,
            col: k / n,
            value: a.as_slice()[k],
        }),
    }
}

/// Errors unless `q` is symmetric to within `sqrt(eps) * max|q|` (then the symmetric part is used).
pub(crate) fn check_symmetric(what: &'static str, q: &DMatrix<f64>) -> Result<(), LinalgError> {
    let n = q.nrows();
    let amax = q.as_slice().iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let tol = f64::EPSILON.sqrt() * amax;
    for j in 0..n {
        for i in 0..j {
            let diff = (q[(i, j)] - q[(j, i)]).abs();
            if diff > tol {
                return Err(LinalgError::NotSymmetric {
                    what,
                    row: i,
                    col: j,
                    diff,
                    tol,
                });
            }
        }
    }
    Ok(())
}

/// Frobenius norm (sequential, deterministic).
pub(crate) fn fro(a: &DMatrix<f64>) -> f64 {
    let amax = a.as_slice().iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if amax == 0.0 || !amax.is_finite() {
        return amax;
    }
    let s: f64 = a.as_slice().iter().map(|v| (v / amax) * (v / amax)).sum();
    amax * s.sqrt()
}

/// Replaces `a` by `(a + a^T) / 2`.
pub(crate) fn symmetrize(a: &mut DMatrix<f64>) {
    let n = a.nrows();
    for j in 0..n {
        for i in 0..j {
            let v = 0.5 * (a[(i, j)] + a[(j, i)]);
            a[(i, j)] = v;
            a[(j, i)] = v;
        }
    }
}

/// Seeded test matrices shared by the unit tests of this module.
#[cfg(test)]
pub(crate) mod testutil {
    use nalgebra::DMatrix;
    use rand::SeedableRng;
    use rand::rngs::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    /// `n x m` standard normal matrix.
    pub fn randn(n: usize, m: usize, rng: &mut ChaCha8Rng) -> DMatrix<f64> {
        DMatrix::from_fn(n, m, |_, _| StandardNormal.sample(rng))
    }

    /// `G/sqrt(n) - (max Re lambda + 0.5) I` for standard normal `G`: stable, ||A|| ~ sqrt(n).
    pub fn random_stable(n: usize, seed: u64) -> DMatrix<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let g = randn(n, n, &mut rng) / (n as f64).sqrt();
        let shift = g
            .complex_eigenvalues()
            .iter()
            .fold(f64::NEG_INFINITY, |m, z| m.max(z.re));
        &g - DMatrix::identity(n, n) * (shift + 0.5)
    }

    /// Rotor-like: `n/2` oscillators `[[0, 1], [-w^2, -2 z w]]` (w log-spaced 10..1e4 rad/s,
    /// z log-spaced 0.002..0.05), mixed by `S = I + 0.3 G/sqrt(n)`, then states scaled by
    /// `10^(-5..5)`: `A = D^{-1} S M S^{-1} D`; returns `(A, D)`. `n` must be even.
    pub fn rotor_like(n: usize, seed: u64) -> (DMatrix<f64>, Vec<f64>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let m = n / 2;
        let mut blk = DMatrix::zeros(n, n);
        for k in 0..m {
            let t = if m > 1 {
                k as f64 / (m - 1) as f64
            } else {
                0.0
            };
            let w = 10f64.powf(1.0 + 3.0 * t);
            let z = 0.002 * 25f64.powf(((k * 7) % m) as f64 / m.max(2) as f64);
            blk[(2 * k, 2 * k + 1)] = 1.0;
            blk[(2 * k + 1, 2 * k)] = -w * w;
            blk[(2 * k + 1, 2 * k + 1)] = -2.0 * z * w;
        }
        let s = DMatrix::identity(n, n) + randn(n, n, &mut rng) * (0.3 / (n as f64).sqrt());
        let sinv = s
            .clone()
            .try_inverse()
            .expect("well-conditioned similarity");
        let mixed = &s * blk * sinv;
        let d: Vec<f64> = (0..n)
            .map(|i| 10f64.powf(-5.0 + 10.0 * ((i * 37) % n) as f64 / (n - 1).max(1) as f64))
            .collect();
        (
            DMatrix::from_fn(n, n, |i, j| mixed[(i, j)] * d[j] / d[i]),
            d,
        )
    }

    /// `B B^T` for a standard normal `n x r` matrix `B` (exactly symmetric).
    pub fn low_rank_q(n: usize, r: usize, seed: u64) -> DMatrix<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let b = randn(n, r, &mut rng);
        let mut q = &b * b.transpose();
        super::symmetrize(&mut q);
        q
    }
}
