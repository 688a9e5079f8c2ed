//! Sparse real matrices in compressed-column form and their LU factorisation, on faer's sparse
//! kernels: COLAMD column ordering (Davis, Gilbert, Larimore & Ng 2004) and left-looking LU with
//! partial pivoting (Gilbert & Peierls 1988), supernodal for large fill.
//!
//! Replaces a hand-written banded `dgbtrf` port: on the shift-invert solves of
//! `analysis::lowest_modes` faer's LU is as accurate (test `lowest_modes`, worst relative
//! frequency error against the dense solve: 9.0e-11 on the reference rig and 3.68e-9 on the 8x
//! refined mesh, against 2.5e-10 and 3.68e-9 with the banded LU), faster end to end (the 1632
//! states of bench "200 elements ... 12 lowest modes", build included, one-thread CPU time:
//! 36-43 ms against 50-54 ms, as it needs no dense bandwidth-reducing permutation); only its
//! factorisation is slower (40-900 us against 4-60 us), once per call.
//! Everything runs on one thread, so results do not depend on the thread count.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::sparse::linalg::LuError;
use faer::sparse::linalg::lu::{LuRef, NumericLu, SymbolicLu, factorize_symbolic_lu};
use faer::sparse::linalg::matmul::sparse_dense_matmul;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Accum, Conj, MatMut, MatRef, Par};
use nalgebra::DMatrix;
use thiserror::Error;

/// Errors from building, factoring or solving sparse systems.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum SparseError {
    /// A matrix must have at least one row.
    #[error("sparse matrix must have at least one row")]
    Empty,
    /// The matrix is not square.
    #[error("matrix is {rows}x{cols}, expected a square matrix")]
    NotSquare {
        /// Rows of the input.
        rows: usize,
        /// Columns of the input.
        cols: usize,
    },
    /// An index is outside `0..n`.
    #[error("index ({i}, {j}) out of range for a {n}x{n} matrix")]
    IndexOutOfRange {
        /// Row index.
        i: usize,
        /// Column index.
        j: usize,
        /// Matrix dimension.
        n: usize,
    },
    /// A NaN or infinite value was supplied.
    #[error("non-finite value at ({i}, {j})")]
    NonFinite {
        /// Row index.
        i: usize,
        /// Column index.
        j: usize,
    },
    /// No nonzero pivot at elimination step `step` (of the fill-reducing order): the nonzero
    /// pattern is singular.
    #[error("matrix is structurally singular: no pivot at elimination step {step}")]
    StructurallySingular {
        /// 0-based elimination step.
        step: usize,
    },
    /// An exactly zero pivot or an overflow: solving gives NaN or infinity.
    #[error("matrix is numerically singular: a solve gives non-finite values")]
    Singular,
    /// Vector length does not match the system size.
    #[error("dimension mismatch: expected {expected}, got {got}")]
    DimensionMismatch {
        /// The system size `n`.
        expected: usize,
        /// The length supplied.
        got: usize,
    },
    /// faer could not allocate its workspace.
    #[error("sparse factorisation failed: {0}")]
    Allocation(String),
}

/// Square sparse real matrix, compressed columns (duplicates summed, exact zeros dropped).
#[derive(Debug, Clone)]
pub struct SparseMatrix {
    a: SparseColMat<usize, f64>,
}

impl SparseMatrix {
    /// `n x n` matrix from `(row, col, value)` entries; duplicates are summed (finite-element assembly).
    pub fn from_triplets(n: usize, entries: &[(usize, usize, f64)]) -> Result<Self, SparseError> {
        if n == 0 {
            return Err(SparseError::Empty);
        }
        let mut t = Vec::with_capacity(entries.len());
        for &(i, j, v) in entries {
            if i >= n || j >= n {
                return Err(SparseError::IndexOutOfRange { i, j, n });
            }
            if !v.is_finite() {
                return Err(SparseError::NonFinite { i, j });
            }
            if v != 0.0 {
                t.push(Triplet::new(i, j, v));
            }
        }
        let a = SparseColMat::try_new_from_triplets(n, n, &t)
            .map_err(|e| SparseError::Allocation(format!("{e:?}")))?;
        Ok(SparseMatrix { a })
    }

    /// The nonzeros of a square dense matrix.
    pub fn from_dense(d: &DMatrix<f64>) -> Result<Self, SparseError> {
        if d.nrows() != d.ncols() {
            return Err(SparseError::NotSquare {
                rows: d.nrows(),
                cols: d.ncols(),
            });
        }
        Self::from_fn(d.nrows(), |i, j| d[(i, j)])
    }

    /// The nonzeros of the `n x n` matrix whose entry `(i, j)` is `f(i, j)`, taken column by
    /// column: a matrix given entry by entry (a sum of dense ones, say) without forming it.
    pub fn from_fn(n: usize, f: impl Fn(usize, usize) -> f64) -> Result<Self, SparseError> {
        let mut entries = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let v = f(i, j);
                if v != 0.0 {
                    entries.push((i, j, v));
                }
            }
        }
        Self::from_triplets(n, &entries)
    }

    /// Dimension `n`.
    pub fn n(&self) -> usize {
        self.a.nrows()
    }

    /// Number of stored nonzeros.
    pub fn nnz(&self) -> usize {
        self.a.compute_nnz()
    }

    /// Dense copy (for tests and small problems).
    pub fn to_dense(&self) -> DMatrix<f64> {
        let d = self.a.to_dense();
        DMatrix::from_fn(self.n(), self.n(), |i, j| d[(i, j)])
    }

    fn check_len(&self, got: usize) -> Result<(), SparseError> {
        if got == self.n() {
            Ok(())
        } else {
            Err(SparseError::DimensionMismatch {
                expected: self.n(),
                got,
            })
        }
    }

    /// `y = A x` (faer's sparse-dense product, sequential).
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) -> Result<(), SparseError> {
        self.check_len(x.len())?;
        self.check_len(y.len())?;
        let n = self.n();
        let dst = MatMut::from_column_major_slice_mut(y, n, 1);
        let rhs = MatRef::from_column_major_slice(x, n, 1);
        sparse_dense_matmul(dst, Accum::Replace, self.a.as_ref(), rhs, 1.0, Par::Seq);
        Ok(())
    }

    /// LU factorisation `P A Q = L U` (COLAMD order `Q`, partial pivoting `P`); errors when `A`
    /// is structurally or numerically singular.
    pub fn factor(&self) -> Result<SparseLu, SparseError> {
        let n = self.n();
        let alloc = |e: String| SparseError::Allocation(e);
        let symbolic = factorize_symbolic_lu(self.a.symbolic(), Default::default())
            .map_err(|e| alloc(format!("{e:?}")))?;
        let mut numeric = NumericLu::new();
        let par = Par::Seq;
        let req = symbolic.factorize_numeric_lu_scratch::<f64>(par, Default::default());
        let mut mem = MemBuffer::try_new(req).map_err(|e| alloc(format!("{e:?}")))?;
        symbolic
            .factorize_numeric_lu(
                &mut numeric,
                self.a.as_ref(),
                par,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .map_err(|e| match e {
                LuError::SymbolicSingular { index } => {
                    SparseError::StructurallySingular { step: index }
                }
                LuError::Generic(e) => alloc(format!("{e:?}")),
            })?;
        let solve_req = symbolic.solve_in_place_scratch::<f64>(1, par);
        let lu = SparseLu {
            n,
            symbolic,
            numeric,
            solve_req,
        };
        // faer does not report exactly zero pivots; they (and overflow) surface as non-finite
        // solutions, so one solve with a generic right-hand side checks the factors.
        let mut probe: Vec<f64> = (0..n).map(|i| 1.0 + i as f64 / n as f64).collect();
        lu.solve_in_place(&mut probe)?;
        Ok(lu)
    }
}

/// LU factors of a [`SparseMatrix`].
#[derive(Debug)]
pub struct SparseLu {
    n: usize,
    symbolic: SymbolicLu<usize>,
    numeric: NumericLu<usize, f64>,
    solve_req: StackReq,
}

impl SparseLu {
    /// Dimension `n`.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Solves `A x = b` in place; errors on a wrong length or a non-finite solution.
    pub fn solve_in_place(&self, b: &mut [f64]) -> Result<(), SparseError> {
        if b.len() != self.n {
            return Err(SparseError::DimensionMismatch {
                expected: self.n,
                got: b.len(),
            });
        }
        let mut mem = MemBuffer::try_new(self.solve_req)
            .map_err(|e| SparseError::Allocation(format!("{e:?}")))?;
        let lu = LuRef::new_unchecked(&self.symbolic, &self.numeric);
        let rhs = MatMut::from_column_major_slice_mut(b, self.n, 1);
        lu.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(&mut mem));
        if b.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(SparseError::Singular)
        }
    }

    /// Solves `A X = B` in place for every column of `B`.
    pub fn solve_many(&self, b: &mut DMatrix<f64>) -> Result<(), SparseError> {
        if b.nrows() != self.n {
            return Err(SparseError::DimensionMismatch {
                expected: self.n,
                got: b.nrows(),
            });
        }
        for col in b.as_mut_slice().chunks_exact_mut(self.n) {
            self.solve_in_place(col)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DVector;
    use rand::rngs::ChaCha8Rng;
    use rand::{RngExt, SeedableRng};

    /// Random matrix with band pattern `kl`, `ku` (every in-band entry drawn).
    fn random_banded(n: usize, kl: usize, ku: usize, rng: &mut ChaCha8Rng) -> SparseMatrix {
        let mut t = Vec::new();
        for j in 0..n {
            for i in j.saturating_sub(ku)..=(j + kl).min(n - 1) {
                t.push((i, j, rng.random_range(-1.0..1.0)));
            }
        }
        SparseMatrix::from_triplets(n, &t).expect("in range")
    }

    /// Relative residual ||A x - b|| / (||A||_inf ||x||_inf), computed densely.
    fn rel_residual(a: &DMatrix<f64>, x: &DVector<f64>, b: &DVector<f64>) -> f64 {
        let r = a * x - b;
        let na = (0..a.nrows())
            .map(|i| a.row(i).iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max);
        r.amax() / (na * x.amax())
    }

    fn check_against_dense(a: &SparseMatrix, b: &DVector<f64>) {
        let n = a.n();
        let dense = a.to_dense();
        let lu = a.factor().expect("nonsingular");
        let mut x = b.clone();
        lu.solve_in_place(x.as_mut_slice()).expect("solve");
        let res = rel_residual(&dense, &x, b);
        assert!(res < 1e3 * n as f64 * f64::EPSILON, "residual {res}");
        let xd = dense.clone().lu().solve(b).expect("dense solve");
        let err = (&x - &xd).norm() / xd.norm();
        assert!(err < 1e-8, "sparse vs dense difference {err}");
        // mul_vec agrees with the dense product.
        let mut y = vec![0.0; n];
        a.mul_vec(x.as_slice(), &mut y).expect("matvec");
        let d = (DVector::from_vec(y) - &dense * &x).norm();
        assert!(d <= 1e-12 * b.norm().max(1.0));
    }

    #[test]
    fn random_banded_matches_dense() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for &(n, kl, ku) in &[(1, 0, 0), (5, 1, 1), (50, 3, 2), (200, 10, 10), (120, 0, 7)] {
            let a = random_banded(n, kl, ku, &mut rng);
            let b = DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
            check_against_dense(&a, &b);
            let mut bm = DMatrix::from_fn(n, 3, |_, _| rng.random_range(-1.0..1.0));
            let orig = bm.clone();
            a.factor().expect("lu").solve_many(&mut bm).expect("solve");
            let r = a.to_dense() * &bm - orig;
            assert!(r.norm() < 1e-10 * bm.norm());
        }
    }

    #[test]
    fn zero_diagonal_needs_pivoting_and_duplicates_add() {
        // Tridiagonal with zero diagonal: impossible without row interchanges.
        let n = 40;
        let mut t = Vec::new();
        for i in 0..n - 1 {
            t.push((i + 1, i, 1.0 + i as f64 * 0.1));
            // the superdiagonal in two halves: duplicates are summed
            t.push((i, i + 1, -1.0 + i as f64 * 0.025));
            t.push((i, i + 1, -1.0 + i as f64 * 0.025));
        }
        let a = SparseMatrix::from_triplets(n, &t).expect("in range");
        assert_eq!(a.nnz(), 2 * (n - 1));
        assert_eq!(a.to_dense()[(0, 1)], -2.0);
        let b = DVector::from_fn(n, |i, _| (i as f64).sin());
        check_against_dense(&a, &b);
        let d = a.to_dense();
        assert_eq!(SparseMatrix::from_dense(&d).expect("square").to_dense(), d);
    }

    #[test]
    fn singular_detection() {
        // Column 3 identically zero: no pivot in the pattern.
        let t: Vec<_> = (0..6).filter(|&i| i != 3).map(|i| (i, i, 2.0)).collect();
        let a = SparseMatrix::from_triplets(6, &t).expect("in range");
        assert!(matches!(
            a.factor(),
            Err(SparseError::StructurallySingular { .. })
        ));
        // Two equal rows: an exact zero pivot after elimination.
        let d = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 0.0, 1.0, 2.0, 0.0, 0.0, 1.0, 1.0]);
        let m = SparseMatrix::from_dense(&d).expect("square");
        let e = m.factor().expect_err("singular");
        assert!(
            matches!(
                e,
                SparseError::Singular | SparseError::StructurallySingular { .. }
            ),
            "{e}"
        );
    }

    #[test]
    fn input_errors() {
        assert_eq!(
            SparseMatrix::from_triplets(0, &[]).err(),
            Some(SparseError::Empty)
        );
        assert!(matches!(
            SparseMatrix::from_triplets(5, &[(5, 0, 1.0)]),
            Err(SparseError::IndexOutOfRange { i: 5, j: 0, n: 5 })
        ));
        assert!(matches!(
            SparseMatrix::from_triplets(5, &[(1, 1, f64::NAN)]),
            Err(SparseError::NonFinite { i: 1, j: 1 })
        ));
        assert!(matches!(
            SparseMatrix::from_dense(&DMatrix::identity(3, 4)),
            Err(SparseError::NotSquare { rows: 3, cols: 4 })
        ));
        let a = SparseMatrix::from_dense(&DMatrix::identity(5, 5)).expect("square");
        let lu = a.factor().expect("lu");
        assert_eq!(lu.n(), 5);
        let mut short = vec![0.0; 4];
        assert!(matches!(
            lu.solve_in_place(&mut short),
            Err(SparseError::DimensionMismatch {
                expected: 5,
                got: 4
            })
        ));
        assert!(a.mul_vec(&short, &mut [0.0; 5]).is_err());
        let mut wide = DMatrix::zeros(4, 2);
        assert!(lu.solve_many(&mut wide).is_err());
    }
}
