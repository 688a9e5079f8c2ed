//! nalgebra matrices seen as faer views, and the parallelism faer's kernels run with: the one
//! place where the two linear-algebra crates meet.

use faer::{MatMut, MatRef, Par};
use nalgebra::DMatrix;

/// Parallelism for faer kernels. faer's matrix-matrix products partition the output, never
/// the inner dimension, so their results do not depend on the thread count; its parallel
/// matrix-vector product does split the inner dimension, so single-column products run
/// sequentially (`sylvester::gemm_add`). Checked by `deterministic_across_thread_counts`.
pub(crate) fn par() -> Par {
    Par::rayon(0)
}

pub(crate) fn view(a: &DMatrix<f64>) -> MatRef<'_, f64> {
    MatRef::from_column_major_slice(a.as_slice(), a.nrows(), a.ncols())
}

pub(crate) fn view_mut(a: &mut DMatrix<f64>) -> MatMut<'_, f64> {
    let (r, c) = a.shape();
    MatMut::from_column_major_slice_mut(a.as_mut_slice(), r, c)
}

/// Copies the upper triangle of a square matrix into its lower triangle.
pub(crate) fn mirror_upper(a: &mut DMatrix<f64>) {
    let n = a.nrows();
    for j in 0..n {
        for i in 0..j {
            a[(j, i)] = a[(i, j)];
        }
    }
}
