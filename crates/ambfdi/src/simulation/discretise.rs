//! Exact zero-order-hold discretisation of the balanced closed loop: `Phi = e^{A h}` and the
//! noise covariance `Qd` by Van Loan (1978) (method.md section 6).

use nalgebra::{DMatrix, SymmetricEigen};

use super::SimulationError;
use crate::linalg::{Balancing, balance, expm, van_loan};

/// A discretised closed loop, kept in balanced coordinates `x = D x_b`.
#[derive(Debug, Clone)]
pub struct Discretisation {
    /// Step (s).
    pub h: f64,
    /// The balancing.
    pub balancing: Balancing,
    /// Balanced state matrix `A_b = D^-1 A D`.
    pub a_b: DMatrix<f64>,
    /// `Phi_b = e^{A_b h}`.
    pub phi_b: DMatrix<f64>,
    /// `Qd_b` for the balanced noise input `D^-1 Q D^-1`.
    pub qd_b: DMatrix<f64>,
}

impl Discretisation {
    /// Discretise `x' = A x + w`, `E[w w^T] = Q delta`, with step `h`.
    ///
    /// # Errors
    /// [`SimulationError::Linalg`] for a failed exponential or bad shapes.
    pub fn new(a: &DMatrix<f64>, q: &DMatrix<f64>, h: f64) -> Result<Self, SimulationError> {
        let lin = |e: crate::linalg::LinalgError| SimulationError::Linalg(e.to_string());
        let (a_b, balancing) = balance(a).map_err(lin)?;
        let q_b = balancing.to_balanced_sym(q).map_err(lin)?;
        let (phi_b, qd_b) = if q_b.iter().all(|v| *v == 0.0) {
            (
                expm(&(&a_b * h)).map_err(lin)?,
                DMatrix::zeros(a.nrows(), a.nrows()),
            )
        } else {
            van_loan(&a_b, &q_b, h).map_err(lin)?
        };
        Ok(Discretisation {
            h,
            balancing,
            a_b,
            phi_b,
            qd_b,
        })
    }

    /// `Phi` in physical coordinates.
    pub fn phi(&self) -> DMatrix<f64> {
        let d = &self.balancing.scale;
        DMatrix::from_fn(self.phi_b.nrows(), self.phi_b.ncols(), |i, j| {
            self.phi_b[(i, j)] * d[i] / d[j]
        })
    }

    /// `Qd` in physical coordinates.
    pub fn qd(&self) -> DMatrix<f64> {
        let d = &self.balancing.scale;
        DMatrix::from_fn(self.qd_b.nrows(), self.qd_b.ncols(), |i, j| {
            self.qd_b[(i, j)] * d[i] * d[j]
        })
    }
}

/// A factor `L` (n x r) with `L L^T ~= S` for a symmetric positive semi-definite `S`, keeping the
/// eigen-directions with eigenvalue above `cutoff * max eigenvalue` (the rest carry no variance
/// worth a random number).
pub fn psd_factor(s: &DMatrix<f64>, cutoff: f64) -> DMatrix<f64> {
    let n = s.nrows();
    if n == 0 || s.iter().all(|v| *v == 0.0) {
        return DMatrix::zeros(n, 0);
    }
    let sym = (s + s.transpose()) * 0.5;
    let e = SymmetricEigen::new(sym);
    let max = e.eigenvalues.iter().cloned().fold(0.0, f64::max);
    let mut idx: Vec<usize> = (0..n)
        .filter(|&i| e.eigenvalues[i] > cutoff * max)
        .collect();
    // Largest first, so that truncation studies drop the smallest directions.
    idx.sort_by(|&a, &b| e.eigenvalues[b].total_cmp(&e.eigenvalues[a]));
    DMatrix::from_fn(n, idx.len(), |i, k| {
        e.eigenvectors[(i, idx[k])] * e.eigenvalues[idx[k]].sqrt()
    })
}
