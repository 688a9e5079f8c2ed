//! Diagonal similarity scaling ("balancing") of a square matrix,
//! Parlett & Reinsch (1969) / LAPACK `dgebal` (job = 'S': radix 2, no permutation).

use nalgebra::{DMatrix, DVector};

use super::{LinalgError, check_finite, check_shape, check_square};

/// Diagonal scaling `D = diag(scale)` with `A_b = D^{-1} A D`; the entries of `scale` are exact
/// powers of two, so every transformation below is exact (barring over/underflow).
///
/// State coordinates: `x = D x_b`. A system `x' = A x + B u, y = C x` becomes
/// `x_b' = A_b x_b + (D^{-1} B) u, y = (C D) x_b`; a covariance `P` becomes `D^{-1} P D^{-1}`.
#[derive(Debug, Clone, PartialEq)]
pub struct Balancing {
    /// Diagonal of `D` (powers of two).
    pub scale: DVector<f64>,
}

/// Maximum number of dgebal sweeps (the iteration provably terminates much earlier).
const MAX_SWEEPS: usize = 200;

/// Balances `a` (LAPACK 3.12 `dgebal`, job 'S', radix 2): returns `(D^{-1} A D, D)`.
pub fn balance(a: &DMatrix<f64>) -> Result<(DMatrix<f64>, Balancing), LinalgError> {
    let n = check_square("balance", a)?;
    check_finite("balance", a)?;
    let mut ab = a.clone();
    let mut scale = DVector::from_element(n, 1.0);
    const RADIX: f64 = 2.0;
    const FACTOR: f64 = 0.95;
    let sfmin1 = f64::MIN_POSITIVE / f64::EPSILON;
    let sfmax1 = 1.0 / sfmin1;
    let sfmin2 = sfmin1 * RADIX;
    let sfmax2 = 1.0 / sfmin2;
    for _ in 0..MAX_SWEEPS {
        let mut noconv = false;
        for i in 0..n {
            let col = ab.column(i);
            let mut c = col.norm();
            let mut ca = col.amax();
            let mut r = 0.0_f64;
            let mut ra = 0.0_f64;
            {
                let mut ssq = 0.0_f64;
                for j in 0..n {
                    let v = ab[(i, j)];
                    ssq += v * v;
                    ra = ra.max(v.abs());
                }
                if ssq.is_finite() && ssq > f64::MIN_POSITIVE {
                    r = ssq.sqrt();
                } else if ra > 0.0 {
                    r = ab.row(i).norm();
                }
            }
            if c == 0.0 || r == 0.0 || !(c + ca + r + ra).is_finite() {
                continue;
            }
            let mut g = r / RADIX;
            let mut f = 1.0_f64;
            let s = c + r;
            while c < g && f.max(c).max(ca) < sfmax2 && r.min(g).min(ra) > sfmin2 {
                f *= RADIX;
                c *= RADIX;
                ca *= RADIX;
                r /= RADIX;
                g /= RADIX;
                ra /= RADIX;
            }
            g = c / RADIX;
            while g >= r && r.max(ra) < sfmax2 && f.min(c).min(g).min(ca) > sfmin2 {
                f /= RADIX;
                c /= RADIX;
                g /= RADIX;
                ca /= RADIX;
                r *= RADIX;
                ra *= RADIX;
            }
            if c + r >= FACTOR * s {
                continue;
            }
            if f < 1.0 && scale[i] < 1.0 && f * scale[i] <= sfmin1 {
                continue;
            }
            if f > 1.0 && scale[i] > 1.0 && scale[i] >= sfmax1 / f {
                continue;
            }
            scale[i] *= f;
            noconv = true;
            let g = 1.0 / f;
            for j in 0..n {
                ab[(i, j)] *= g;
            }
            for v in ab.column_mut(i).iter_mut() {
                *v *= f;
            }
        }
        if !noconv {
            break;
        }
    }
    Ok((ab, Balancing { scale }))
}

impl Balancing {
    /// The identity scaling of dimension `n`.
    pub fn identity(n: usize) -> Self {
        Balancing {
            scale: DVector::from_element(n, 1.0),
        }
    }

    /// State dimension `n`.
    pub fn dim(&self) -> usize {
        self.scale.len()
    }

    /// `D^{-1} A D` (a square state matrix into balanced coordinates).
    pub fn to_balanced_square(&self, a: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
        let n = self.dim();
        check_shape("Balancing::to_balanced_square", a, n, n)?;
        Ok(DMatrix::from_fn(n, n, |i, j| {
            a[(i, j)] * self.scale[j] / self.scale[i]
        }))
    }

    /// `D A_b D^{-1}` (a balanced square matrix, e.g. a transition matrix, back to original coordinates).
    pub fn from_balanced_square(&self, ab: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
        let n = self.dim();
        check_shape("Balancing::from_balanced_square", ab, n, n)?;
        Ok(DMatrix::from_fn(n, n, |i, j| {
            ab[(i, j)] * self.scale[i] / self.scale[j]
        }))
    }

    /// `x_b = D^{-1} x` (a state vector into balanced coordinates).
    pub fn to_balanced_vector(&self, x: &DVector<f64>) -> Result<DVector<f64>, LinalgError> {
        self.check_len("Balancing::to_balanced_vector", x)?;
        Ok(x.component_div(&self.scale))
    }

    /// `x = D x_b` (a balanced state vector back to original coordinates).
    pub fn from_balanced_vector(&self, xb: &DVector<f64>) -> Result<DVector<f64>, LinalgError> {
        self.check_len("Balancing::from_balanced_vector", xb)?;
        Ok(xb.component_mul(&self.scale))
    }

    /// `D^{-1} B` (input/noise matrix `B` with `n` rows into balanced coordinates).
    pub fn to_balanced_columns(&self, b: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
        let n = self.dim();
        check_shape("Balancing::to_balanced_columns", b, n, b.ncols())?;
        Ok(DMatrix::from_fn(n, b.ncols(), |i, j| {
            b[(i, j)] / self.scale[i]
        }))
    }

    /// `D B_b` (a balanced matrix with `n` rows, e.g. `Gamma_b` or a state trajectory, back).
    pub fn from_balanced_columns(&self, bb: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
        let n = self.dim();
        check_shape("Balancing::from_balanced_columns", bb, n, bb.ncols())?;
        Ok(DMatrix::from_fn(n, bb.ncols(), |i, j| {
            bb[(i, j)] * self.scale[i]
        }))
    }

    /// `C D` (output matrix `C` with `n` columns into balanced coordinates).
    pub fn to_balanced_rows(&self, c: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
        let n = self.dim();
        check_shape("Balancing::to_balanced_rows", c, c.nrows(), n)?;
        Ok(DMatrix::from_fn(c.nrows(), n, |i, j| {
            c[(i, j)] * self.scale[j]
        }))
    }

    /// `C_b D^{-1}` (a balanced matrix with `n` columns, e.g. a gain `K_b^T`, back).
    pub fn from_balanced_rows(&self, cb: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
        let n = self.dim();
        check_shape("Balancing::from_balanced_rows", cb, cb.nrows(), n)?;
        Ok(DMatrix::from_fn(cb.nrows(), n, |i, j| {
            cb[(i, j)] / self.scale[j]
        }))
    }

    /// `D^{-1} Q D^{-1}` (a symmetric weight/covariance into balanced coordinates).
    pub fn to_balanced_sym(&self, q: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
        let n = self.dim();
        check_shape("Balancing::to_balanced_sym", q, n, n)?;
        Ok(DMatrix::from_fn(n, n, |i, j| {
            q[(i, j)] / (self.scale[i] * self.scale[j])
        }))
    }

    /// `D P_b D` (a balanced symmetric matrix, e.g. a Gramian/covariance, back).
    pub fn from_balanced_sym(&self, pb: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
        let n = self.dim();
        check_shape("Balancing::from_balanced_sym", pb, n, n)?;
        Ok(DMatrix::from_fn(n, n, |i, j| {
            pb[(i, j)] * (self.scale[i] * self.scale[j])
        }))
    }

    fn check_len(&self, what: &'static str, x: &DVector<f64>) -> Result<(), LinalgError> {
        if x.len() != self.dim() {
            return Err(LinalgError::DimensionMismatch {
                what,
                expected_rows: self.dim(),
                expected_cols: 1,
                rows: x.len(),
                cols: 1,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    fn randn(n: usize, m: usize, rng: &mut ChaCha8Rng) -> DMatrix<f64> {
        DMatrix::from_fn(n, m, |_, _| StandardNormal.sample(rng))
    }

    /// A random matrix with rows/columns scaled by 10^(-5..5).
    fn badly_scaled(n: usize, seed: u64) -> (DMatrix<f64>, DMatrix<f64>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let g = randn(n, n, &mut rng);
        let s: Vec<f64> = (0..n)
            .map(|i| 10f64.powf(-5.0 + 10.0 * i as f64 / (n - 1) as f64))
            .collect();
        let a = DMatrix::from_fn(n, n, |i, j| g[(i, j)] * s[j] / s[i]);
        (g, a)
    }

    #[test]
    fn reproduces_similarity_exactly_with_powers_of_two() {
        let (_, a) = badly_scaled(12, 1);
        let (ab, bal) = balance(&a).unwrap();
        for &d in bal.scale.iter() {
            assert!(d > 0.0);
            assert_eq!(d.log2().fract(), 0.0, "scale {d} is not a power of two");
        }
        // exact: scaling by powers of two commutes with rounding
        assert_eq!(bal.to_balanced_square(&a).unwrap(), ab);
        assert_eq!(bal.from_balanced_square(&ab).unwrap(), a);
    }

    #[test]
    fn reduces_norm_and_keeps_eigenvalues() {
        // A = S^{-1} G S has the spectrum of the well-scaled G
        let (g, a) = badly_scaled(8, 2);
        let (ab, _) = balance(&a).unwrap();
        let (na, nb, ng) = (a.norm(), ab.norm(), g.norm());
        assert!(nb < 1e-3 * na, "||A_b|| = {nb}, ||A|| = {na}");
        assert!(nb < 2.0 * ng, "||A_b|| = {nb}, ||G|| = {ng}");
        // traces of powers (characteristic polynomial) agree with those of G
        let (mut pg, mut pb) = (g.clone(), ab.clone());
        for k in 1..=8 {
            let (tg, tb) = (pg.trace(), pb.trace());
            let tol = 1e3 * f64::EPSILON * ng.powi(k);
            assert!((tg - tb).abs() <= tol, "tr(A^{k}) {tg} vs {tb}");
            pg = &pg * &g;
            pb = &pb * &ab;
        }
        let sorted = |m: &DMatrix<f64>| {
            let mut e: Vec<(f64, f64)> = m
                .complex_eigenvalues()
                .iter()
                .map(|z| (z.re, z.im.abs()))
                .collect();
            e.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
            e
        };
        for (x, y) in sorted(&g).iter().zip(&sorted(&ab)) {
            let d = (x.0 - y.0).hypot(x.1 - y.1);
            assert!(d <= 1e-10 * ng, "eigenvalue {x:?} vs {y:?}");
        }
    }

    #[test]
    fn small_closed_form_and_helpers() {
        // [[1, 1e4], [1e-4, 1]] -> balanced to [[1, 1*2^k...]]: row/col norms equalised
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 1.0e4, 1.0e-4, 1.0]);
        let (ab, bal) = balance(&a).unwrap();
        assert!(ab[(0, 1)].abs() < 4.0 && ab[(1, 0)].abs() < 4.0, "{ab}");
        assert!((ab.trace() - 2.0).abs() < 1e-15);
        assert!((ab.determinant() - a.determinant()).abs() < 1e-15);
        let x = DVector::from_vec(vec![3.0, -2.0]);
        let xb = bal.to_balanced_vector(&x).unwrap();
        assert_eq!(bal.from_balanced_vector(&xb).unwrap(), x);
        // A x = D A_b x_b
        let lhs = &a * &x;
        let rhs = bal.from_balanced_vector(&(&ab * &xb)).unwrap();
        assert!((lhs - rhs).norm() < 1e-12);
        let b = DMatrix::from_row_slice(2, 1, &[1.0, 2.0]);
        let c = DMatrix::from_row_slice(1, 2, &[5.0, 7.0]);
        let bb = bal.to_balanced_columns(&b).unwrap();
        let cb = bal.to_balanced_rows(&c).unwrap();
        assert_eq!(bal.from_balanced_columns(&bb).unwrap(), b);
        assert_eq!(bal.from_balanced_rows(&cb).unwrap(), c);
        assert!((&cb * &bb - &c * &b).norm() < 1e-12);
        let q = DMatrix::from_row_slice(2, 2, &[2.0, 1.0, 1.0, 3.0]);
        assert_eq!(
            bal.from_balanced_sym(&bal.to_balanced_sym(&q).unwrap())
                .unwrap(),
            q
        );
    }

    #[test]
    fn errors_and_degenerate_inputs() {
        assert!(matches!(
            balance(&DMatrix::zeros(2, 3)),
            Err(LinalgError::NotSquare {
                rows: 2,
                cols: 3,
                ..
            })
        ));
        let mut a = DMatrix::identity(3, 3);
        a[(1, 2)] = f64::NAN;
        assert!(matches!(
            balance(&a),
            Err(LinalgError::NonFinite { row: 1, col: 2, .. })
        ));
        let (z, bal) = balance(&DMatrix::zeros(3, 3)).unwrap();
        assert_eq!(z, DMatrix::zeros(3, 3));
        assert_eq!(bal, Balancing::identity(3));
        let (e, _) = balance(&DMatrix::zeros(0, 0)).unwrap();
        assert_eq!(e.len(), 0);
        assert!(matches!(
            bal.to_balanced_vector(&DVector::zeros(2)),
            Err(LinalgError::DimensionMismatch { rows: 2, .. })
        ));
        assert!(bal.to_balanced_rows(&DMatrix::zeros(1, 4)).is_err());
        assert!(bal.to_balanced_sym(&DMatrix::zeros(3, 2)).is_err());
    }
}
