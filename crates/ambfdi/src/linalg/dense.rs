//! Dense kernels of faer behind nalgebra types for the rest of the library: complex linear
//! systems by LU with partial pivoting (Golub & Van Loan, *Matrix Computations*, 4th ed.,
//! Alg. 3.4.1), minimum-norm least squares by the SVD (ibid., sec. 5.5.4, LAPACK `gelss`) and
//! the block products of the modal simulation stepper. All sequential, so the results do not
//! depend on the thread count (the callers parallelise over independent jobs).

use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::lu::partial_pivoting::{factor, inverse, solve};
use faer::linalg::matmul::matmul;
use faer::linalg::svd::{ComputeSvdVectors, svd, svd_scratch};
use faer::{Accum, Conj, Mat, MatMut, MatRef, Par};
use nalgebra::{Complex, DMatrix, DVector};

use super::LinalgError;
use super::faer_bridge::view;

type C64 = Complex<f64>;

/// `m` factorised in place as `P m = L U` (faer's partial-pivoting LU, sequential); the row
/// permutation as forward and inverse index arrays.
fn lu_factor(m: &DMatrix<C64>) -> (Mat<C64>, Vec<usize>, Vec<usize>) {
    let n = m.nrows();
    let mut lu = Mat::<C64>::from_fn(n, n, |i, j| m[(i, j)]);
    let (mut fwd, mut bwd) = (vec![0usize; n], vec![0usize; n]);
    let par = Par::Seq;
    let mut mem = MemBuffer::new(factor::lu_in_place_scratch::<usize, C64>(
        n,
        n,
        par,
        Default::default(),
    ));
    factor::lu_in_place(
        lu.as_mut(),
        &mut fwd,
        &mut bwd,
        par,
        MemStack::new(&mut mem),
        Default::default(),
    );
    (lu, fwd, bwd)
}

/// `x = m^{-1} rhs` for a square complex `m` (LU with partial pivoting); NaN or infinite
/// entries when `m` is singular.
///
/// # Panics
/// When `m` is not square or `rhs` does not have `m.nrows()` entries.
pub fn solve_complex(m: &DMatrix<C64>, rhs: &DVector<C64>) -> DVector<C64> {
    let n = m.nrows();
    assert!(m.ncols() == n && rhs.len() == n, "solve_complex: shapes");
    let (lu, fwd, bwd) = lu_factor(m);
    let perm = faer::perm::PermRef::new_checked(&fwd, &bwd, n);
    let mut x = Mat::<C64>::from_fn(n, 1, |i, _| rhs[i]);
    let par = Par::Seq;
    let mut mem = MemBuffer::new(solve::solve_in_place_scratch::<usize, C64>(n, 1, par));
    solve::solve_in_place_with_conj(
        lu.as_ref(),
        lu.as_ref(),
        perm,
        Conj::No,
        x.as_mut(),
        par,
        MemStack::new(&mut mem),
    );
    DVector::from_fn(n, |i, _| x[(i, 0)])
}

/// `x = m^{-1} rhs` for a square complex `m` and several right-hand sides (one LU with partial
/// pivoting); NaN or infinite entries when `m` is singular.
///
/// # Panics
/// When `m` is not square or `rhs` does not have `m.nrows()` rows.
pub fn solve_complex_many(m: &DMatrix<C64>, rhs: &DMatrix<C64>) -> DMatrix<C64> {
    let n = m.nrows();
    let k = rhs.ncols();
    assert!(
        m.ncols() == n && rhs.nrows() == n,
        "solve_complex_many: shapes"
    );
    let (lu, fwd, bwd) = lu_factor(m);
    let perm = faer::perm::PermRef::new_checked(&fwd, &bwd, n);
    let mut x = Mat::<C64>::from_fn(n, k, |i, j| rhs[(i, j)]);
    let par = Par::Seq;
    let mut mem = MemBuffer::new(solve::solve_in_place_scratch::<usize, C64>(n, k, par));
    solve::solve_in_place_with_conj(
        lu.as_ref(),
        lu.as_ref(),
        perm,
        Conj::No,
        x.as_mut(),
        par,
        MemStack::new(&mut mem),
    );
    DMatrix::from_fn(n, k, |i, j| x[(i, j)])
}

/// `m^{-1}` for a square complex `m` (LU with partial pivoting); NaN or infinite entries when
/// `m` is singular.
///
/// # Panics
/// When `m` is not square.
pub fn inverse_complex(m: &DMatrix<C64>) -> DMatrix<C64> {
    let n = m.nrows();
    assert!(m.ncols() == n, "inverse_complex: not square");
    let (lu, fwd, bwd) = lu_factor(m);
    let perm = faer::perm::PermRef::new_checked(&fwd, &bwd, n);
    let mut inv = Mat::<C64>::zeros(n, n);
    let par = Par::Seq;
    let req: StackReq = inverse::inverse_scratch::<usize, C64>(n, par);
    inverse::inverse(
        inv.as_mut(),
        lu.as_ref(),
        lu.as_ref(),
        perm,
        par,
        MemStack::new(&mut MemBuffer::new(req)),
    );
    DMatrix::from_fn(n, n, |i, j| inv[(i, j)])
}

/// `dst = a b` with `b` (`a.ncols() x k`) and `dst` (`a.nrows() x k`) column-major slices
/// (faer's matrix multiply, sequential).
///
/// # Panics
/// When `b` holds fewer than `a.ncols() k` or `dst` fewer than `a.nrows() k` entries.
pub fn mul_into(dst: &mut [f64], a: &DMatrix<f64>, b: &[f64], k: usize) {
    let (r, c) = a.shape();
    let b = &b[..c * k];
    let out = MatMut::from_column_major_slice_mut(&mut dst[..r * k], r, k);
    let rhs = MatRef::from_column_major_slice(b, c, k);
    matmul(out, Accum::Replace, view(a), rhs, 1.0, Par::Seq);
}

/// `dst = b^T a` with `b` (`a.nrows() x k`) and `dst` (`k x a.ncols()`) column-major slices
/// (faer's matrix multiply, sequential).
///
/// # Panics
/// When `b` holds fewer than `a.nrows() k` or `dst` fewer than `k a.ncols()` entries.
pub fn tr_mul_into(dst: &mut [f64], b: &[f64], k: usize, a: &DMatrix<f64>) {
    let (r, c) = a.shape();
    let b = &b[..r * k];
    let out = MatMut::from_column_major_slice_mut(&mut dst[..k * c], k, c);
    let lhs = MatRef::from_column_major_slice(b, r, k);
    matmul(out, Accum::Replace, lhs.transpose(), view(a), 1.0, Par::Seq);
}

/// Minimum-norm least-squares solution of `a x ~ b` with its singular values.
#[derive(Debug, Clone, PartialEq)]
pub struct LeastSquares {
    /// The solution (`a.ncols()` entries).
    pub x: DVector<f64>,
    /// Singular values of `a`, descending (`min(a.nrows(), a.ncols())` of them).
    pub singular_values: Vec<f64>,
    /// Absolute cutoff `rcond * sigma_max`: smaller or equal singular values count as zero.
    pub cutoff: f64,
    /// Numerical rank: singular values above the cutoff.
    pub rank: usize,
}

/// Minimum-norm solution of `min ||a x - b||` discarding singular values `<= rcond sigma_max`
/// (LAPACK `gelss`), on faer's thin SVD. Exactly zero columns of `a` get exactly zero
/// coefficients (as the minimum-norm solution has).
///
/// nalgebra 0.35's SVD (`nalgebra::linalg::SVD`) was tried here and fails on rank-deficient
/// designs: test `least_squares_on_rank_deficient_designs` (400 z-scored designs with scaled
/// duplicate columns): `SVD::new` reconstructs 22 of them with relative errors up to 0.24,
/// `SVD::try_new(.., f64::EPSILON, ..)` 50 (up to 1.16), faer none (worst 3.4e-15); and
/// `neural::linear::tests::rank_deficiency_is_reported` predicts 2.73 for a target of 1.
///
/// # Errors
/// [`LinalgError::DimensionMismatch`] when `b` does not have `a.nrows()` entries,
/// [`LinalgError::NonFinite`] for NaN/inf in `a`, [`LinalgError::NoConvergence`] when the SVD
/// does not converge.
pub fn least_squares(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    rcond: f64,
) -> Result<LeastSquares, LinalgError> {
    let (m, n) = a.shape();
    if b.len() != m {
        return Err(LinalgError::DimensionMismatch {
            what: "least_squares: b",
            expected_rows: m,
            expected_cols: 1,
            rows: b.len(),
            cols: 1,
        });
    }
    super::check_finite("least_squares: A", a)?;
    let live: Vec<usize> = (0..n)
        .filter(|&j| a.column(j).iter().any(|&v| v != 0.0))
        .collect();
    let k = m.min(live.len());
    let mut singular_values = vec![0.0; m.min(n)];
    let mut x = DVector::zeros(n);
    if k == 0 {
        return Ok(LeastSquares {
            x,
            singular_values,
            cutoff: 0.0,
            rank: 0,
        });
    }
    let al = Mat::<f64>::from_fn(m, live.len(), |i, j| a[(i, live[j])]);
    let (mut s, mut u, mut v) = (
        Diag::<f64>::zeros(k),
        Mat::<f64>::zeros(m, k),
        Mat::<f64>::zeros(live.len(), k),
    );
    let (par, thin) = (Par::Seq, ComputeSvdVectors::Thin);
    let req = svd_scratch::<f64>(m, live.len(), thin, thin, par, Default::default());
    svd(
        al.as_ref(),
        s.as_mut(),
        Some(u.as_mut()),
        Some(v.as_mut()),
        par,
        MemStack::new(&mut MemBuffer::new(req)),
        Default::default(),
    )
    .map_err(|_| LinalgError::NoConvergence {
        what: "least_squares: SVD",
        iterations: 0,
        change: f64::NAN,
        tol: f64::NAN,
    })?;
    let s = s.column_vector();
    let smax = (0..k).fold(0.0f64, |mx, i| mx.max(s[i]));
    let cutoff = rcond * smax;
    let mut rank = 0;
    for i in 0..k {
        singular_values[i] = s[i];
        if s[i] > cutoff && s[i] > 0.0 {
            rank += 1;
            // x += v_i (u_i^T b) / sigma_i
            let f = (0..m).map(|r| u[(r, i)] * b[r]).sum::<f64>() / s[i];
            for (c, &j) in live.iter().enumerate() {
                x[j] += f * v[(c, i)];
            }
        }
    }
    singular_values.sort_by(|p, q| q.total_cmp(p));
    Ok(LeastSquares {
        x,
        singular_values,
        cutoff,
        rank,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Designs as the linear baseline sees them: z-scored columns, some scaled duplicates of
    /// others (identical after z-scoring up to rounding), sometimes a zero column, and ones.
    fn rank_deficient_designs() -> Vec<DMatrix<f64>> {
        use rand::rngs::ChaCha8Rng;
        use rand::{RngExt, SeedableRng};
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut out = Vec::new();
        for trial in 0..400 {
            let n = [20usize, 50, 400][trial % 3];
            let q = 3 + trial % 12;
            let base = q - 1 - (trial % 3).min(q - 2);
            let mut cols: Vec<Vec<f64>> = (0..base)
                .map(|_| (0..n).map(|_| rng.random_range(-1.0..1.0)).collect())
                .collect();
            while cols.len() < q - 1 {
                let s = rng.random_range(0.5..3.0);
                let c = cols[cols.len() % base].iter().map(|v| v * s).collect();
                cols.push(c);
            }
            for c in cols.iter_mut() {
                let m = c.iter().sum::<f64>() / n as f64;
                let ss = c.iter().map(|x| (x - m) * (x - m)).sum::<f64>();
                let sd = (ss / (n as f64 - 1.0)).sqrt();
                c.iter_mut().for_each(|v| *v = (*v - m) / sd);
            }
            if trial % 5 == 0 {
                cols[0].iter_mut().for_each(|v| *v = 0.0);
            }
            out.push(DMatrix::from_fn(n, q, |s, c| {
                if c < q - 1 { cols[c][s] } else { 1.0 }
            }));
        }
        out
    }

    #[test]
    fn least_squares_on_rank_deficient_designs() {
        for (k, a) in rank_deficient_designs().iter().enumerate() {
            let (n, q) = a.shape();
            // a consistent right-hand side: its min-norm solution is the projection of x0
            let x0 = DVector::from_fn(q, |i, _| (i as f64 * 0.7).sin() + 0.5);
            let b = a * &x0;
            let ls = least_squares(a, &b, 1e-10).unwrap();
            let r = (a * &ls.x - &b).norm() / b.norm();
            assert!(r < 1e-12, "design {k} ({n}x{q}): residual {r:e}");
            // minimum norm: x lies in the row space, so x0 - x is orthogonal to x
            let d = (&x0 - &ls.x).dot(&ls.x).abs() / (x0.norm() * ls.x.norm());
            assert!(d < 1e-10, "design {k}: not minimum-norm ({d:e})");
            // designs k % 3 != 0 hold duplicate columns
            assert!(ls.rank <= q && (k % 3 == 0 || ls.rank < q), "design {k}");
            assert_eq!(ls.singular_values.len(), q.min(n));
            assert!(ls.singular_values.windows(2).all(|w| w[0] >= w[1]));
            if k % 5 == 0 {
                assert_eq!(ls.x[0], 0.0, "design {k}: zero column");
            }
        }
        let a = DMatrix::<f64>::zeros(4, 2);
        let ls = least_squares(&a, &DVector::from_element(4, 1.0), 1e-10).unwrap();
        assert_eq!((ls.rank, ls.x.as_slice()), (0, &[0.0, 0.0][..]));
        assert!(least_squares(&a, &DVector::zeros(3), 1e-10).is_err());
    }

    #[test]
    fn complex_solve_inverse_and_products() {
        let n = 7;
        let m = DMatrix::from_fn(n, n, |i, j| {
            C64::new(
                ((i * 3 + j) % 5) as f64 - 2.0,
                if i == j { 4.0 } else { 0.3 },
            )
        });
        let rhs = DVector::from_fn(n, |i, _| C64::new(i as f64, 1.0));
        let x = solve_complex(&m, &rhs);
        assert!((&m * &x - &rhs).norm() < 1e-13 * rhs.norm());
        let inv = inverse_complex(&m);
        assert!((&m * &inv - DMatrix::identity(n, n)).norm() < 1e-13);
        let singular = DMatrix::from_element(3, 3, C64::new(1.0, 0.0));
        let bad = solve_complex(&singular, &DVector::from_element(3, C64::new(1.0, 0.0)));
        assert!(bad.iter().any(|v| !v.re.is_finite() || !v.im.is_finite()));

        let a = DMatrix::from_fn(4, 3, |i, j| (i + 2 * j) as f64 - 1.5);
        let b: Vec<f64> = (0..6).map(|v| v as f64 * 0.5 - 1.0).collect(); // 3 x 2
        let mut ab = vec![0.0; 8];
        mul_into(&mut ab, &a, &b, 2);
        let want = &a * DMatrix::from_column_slice(3, 2, &b);
        assert_eq!(ab.as_slice(), want.as_slice());
        let b: Vec<f64> = (0..8).map(|v| v as f64 * 0.25 - 1.0).collect(); // 4 x 2
        let mut bta = vec![0.0; 6];
        tr_mul_into(&mut bta, &b, 2, &a);
        let want = DMatrix::from_column_slice(4, 2, &b).transpose() * &a;
        assert_eq!(bta.as_slice(), want.as_slice());
    }
}
