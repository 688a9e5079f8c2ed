//! The modal (diagonal) form of the balanced state matrix: `A_b = V diag(lambda) V^{-1}`, with one
//! representative per conjugate pair for the stepper and the full basis for covariance algebra.

use nalgebra::{Complex, DMatrix};

use super::SimulationError;
use crate::linalg::dense::inverse_complex;
use crate::linalg::eigenpairs;

/// Modal transformation of a balanced state matrix: representative eigenpairs (one per
/// conjugate pair, plus the real ones) with weights 2 (pairs) or 1 (real).
#[derive(Debug, Clone)]
pub struct ModalBasis {
    /// Continuous eigenvalues of the representatives.
    pub lambda: Vec<Complex<f64>>,
    /// Representative right eigenvectors (columns), balanced coordinates.
    pub v: DMatrix<Complex<f64>>,
    /// Rows of `V^{-1}` for the representatives.
    pub w: DMatrix<Complex<f64>>,
    /// 2 for a conjugate pair, 1 for a real eigenvalue.
    pub weight: Vec<f64>,
    /// `||V Lambda V^-1 - A_b||_F / ||A_b||_F` of the full reconstruction.
    pub reconstruction_error: f64,
    /// All eigenvalues (representatives followed by their conjugates in place).
    pub lambda_full: Vec<Complex<f64>>,
    /// The full eigenvector matrix.
    pub v_full: DMatrix<Complex<f64>>,
    /// Its inverse.
    pub w_full: DMatrix<Complex<f64>>,
}

impl ModalBasis {
    /// Diagonalise a balanced state matrix.
    ///
    /// # Errors
    /// [`SimulationError::Linalg`] when the eigen-decomposition fails or V is singular.
    pub fn new(a_b: &DMatrix<f64>) -> Result<Self, SimulationError> {
        let n = a_b.nrows();
        let (s, u) = eigenpairs(a_b)
            .map_err(|e| SimulationError::Linalg(format!("eigen-decomposition failed: {e}")))?;
        let scale = s.iter().map(|l| l.norm()).fold(0.0, f64::max).max(1.0);
        // Representatives in a deterministic order: real ones, then Im > 0 by index.
        let mut reps: Vec<(usize, bool)> = Vec::new();
        for (i, l) in s.iter().enumerate() {
            if l.im.abs() <= 1e-13 * scale {
                reps.push((i, true));
            } else if l.im > 0.0 {
                reps.push((i, false));
            }
        }
        let n_real = reps.iter().filter(|r| r.1).count();
        let n_pairs = reps.len() - n_real;
        if n_real + 2 * n_pairs != n {
            return Err(SimulationError::Linalg(format!(
                "eigenvalues do not pair up: {n_real} real and {n_pairs} complex pairs for {n} states"
            )));
        }
        // Full V built from the representatives so that conjugates are exact.
        let mut vfull = DMatrix::from_element(n, n, Complex::new(0.0, 0.0));
        let mut lambda = Vec::new();
        let mut weight = Vec::new();
        let mut col = 0;
        let mut rep_cols = Vec::new();
        for &(i, real) in &reps {
            let l = s[i];
            if real {
                for r in 0..n {
                    vfull[(r, col)] = Complex::new(u[(r, i)].re, 0.0);
                }
                lambda.push(Complex::new(l.re, 0.0));
                weight.push(1.0);
                rep_cols.push(col);
                col += 1;
            } else {
                for r in 0..n {
                    vfull[(r, col)] = u[(r, i)];
                    vfull[(r, col + 1)] = u[(r, i)].conj();
                }
                lambda.push(l);
                weight.push(2.0);
                rep_cols.push(col);
                col += 2;
            }
        }
        let winv = inverse_complex(&vfull);
        if winv.iter().any(|c| !c.re.is_finite() || !c.im.is_finite()) {
            return Err(SimulationError::Linalg(
                "the eigenvector matrix is singular".into(),
            ));
        }
        // Reconstruction check of A_b = V diag(lambda_full) V^-1.
        let mut lam_full = Vec::with_capacity(n);
        for (k, &(_, real)) in reps.iter().enumerate() {
            lam_full.push(lambda[k]);
            if !real {
                lam_full.push(lambda[k].conj());
            }
        }
        let mut vl = vfull.clone();
        for (j, l) in lam_full.iter().enumerate() {
            for i in 0..n {
                vl[(i, j)] *= *l;
            }
        }
        let rec = &vl * &winv;
        let err: f64 = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| (rec[(i, j)] - Complex::new(a_b[(i, j)], 0.0)).norm_sqr())
            .sum::<f64>()
            .sqrt();
        let reconstruction_error = err / a_b.norm().max(f64::MIN_POSITIVE);
        let k = reps.len();
        let v = DMatrix::from_fn(n, k, |i, c| vfull[(i, rep_cols[c])]);
        let w = DMatrix::from_fn(k, n, |c, j| winv[(rep_cols[c], j)]);
        Ok(ModalBasis {
            lambda,
            v,
            w,
            weight,
            reconstruction_error,
            lambda_full: lam_full,
            v_full: vfull,
            w_full: winv,
        })
    }

    /// Number of representative modes.
    pub fn len(&self) -> usize {
        self.lambda.len()
    }

    /// True when there are no modes.
    pub fn is_empty(&self) -> bool {
        self.lambda.is_empty()
    }

    /// Channel covariance `C ΔP C^T` of the stationary response of `x_{k+1} = Phi x_k + v_k`,
    /// `E[v v^T] = u u^T`, for one direction `u` (balanced): `ΔP = V (D o y y^H) V^H`,
    /// `y = V^{-1} u`, `D_ij = 1/(1 - mu_i conj(mu_j))`, `mu = e^{lambda h}` (discrete Stein equation).
    pub fn stationary_channel_covariance(
        &self,
        h: f64,
        c_b: &DMatrix<f64>,
        u: &[f64],
    ) -> DMatrix<f64> {
        StationaryCovariance::new(self, h, c_b).direction(self, u)
    }
}

/// The parts of [`ModalBasis::stationary_channel_covariance`] that do not depend on the
/// direction (`C V` and `D`), computed once for many directions.
pub(crate) struct StationaryCovariance {
    a: DMatrix<Complex<f64>>,
    d: DMatrix<Complex<f64>>,
}

impl StationaryCovariance {
    pub(crate) fn new(basis: &ModalBasis, h: f64, c_b: &DMatrix<f64>) -> Self {
        let n = basis.v_full.nrows();
        let mu: Vec<Complex<f64>> = basis.lambda_full.iter().map(|l| (l * h).exp()).collect();
        let a = c_b.map(|v| Complex::new(v, 0.0)) * &basis.v_full; // nch x n
        let d = DMatrix::from_fn(n, n, |i, j| {
            Complex::new(1.0, 0.0) / (Complex::new(1.0, 0.0) - mu[i] * mu[j].conj())
        });
        StationaryCovariance { a, d }
    }

    /// `C ΔP C^T` for the direction `u`.
    pub(crate) fn direction(&self, basis: &ModalBasis, u: &[f64]) -> DMatrix<f64> {
        let n = basis.v_full.nrows();
        let y: Vec<Complex<f64>> = (0..n)
            .map(|i| (0..n).map(|j| basis.w_full[(i, j)] * u[j]).sum())
            .collect();
        let nch = self.a.nrows();
        let b = DMatrix::from_fn(nch, n, |r, i| self.a[(r, i)] * y[i]);
        let bd = &b * &self.d;
        let out = bd * b.adjoint();
        DMatrix::from_fn(nch, nch, |i, j| out[(i, j)].re)
    }
}
