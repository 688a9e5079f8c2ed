//! Dense kernels of faer behind nalgebra types for the rest of the library: complex linear
//! systems by LU with partial pivoting (Golub & Van Loan, *Matrix Computations*, 4th ed.,
//! Alg. 3.4.1) and the block products of the modal simulation stepper. All sequential, so the
//! results do not depend on the thread count (the callers parallelise over independent jobs).

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::lu::partial_pivoting::{factor, inverse, solve};
use faer::linalg::matmul::matmul;
use faer::{Accum, Conj, Mat, MatMut, MatRef, Par};
use nalgebra::{Complex, DMatrix, DVector};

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

#[cfg(test)]
mod tests {
    use super::*;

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
