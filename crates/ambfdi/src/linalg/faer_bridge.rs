//! nalgebra matrices seen as faer views: the one place where the two linear-algebra crates meet
//! (faer is used only inside `linalg`; every public function takes and returns nalgebra types).
//!
//! faer's matrix-matrix products partition the output, never the inner dimension, so their
//! results do not depend on the thread count; its parallel matrix-vector product does split the
//! inner dimension, so single-column products run sequentially (`sylvester::gemm_add`). Checked
//! by `lyapunov::tests::deterministic_across_thread_counts`.

use faer::{MatMut, MatRef};
use nalgebra::DMatrix;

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
