//! Banded matrices and their LU factorisation with partial pivoting (LAPACK `dgbtrf`/`dgbtrs`).
//!
//! Storage follows LAPACK's factored band layout: column-major with leading dimension
//! `2 kl + ku + 1`; entry `(i, j)` lives at row `kl + ku + i - j` of column `j`. The top `kl`
//! rows of every column are workspace for the fill-in produced by row interchanges.

use nalgebra::{Complex, ComplexField, DMatrix};
use thiserror::Error;

/// Errors from building, factoring or solving banded systems.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum BandedError {
    /// A matrix must have at least one row.
    #[error("banded matrix must have at least one row")]
    Empty,
    /// The dense input is not square.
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
    /// An entry lies outside the declared band.
    #[error("entry ({i}, {j}) lies outside the band (kl = {kl}, ku = {ku})")]
    OutsideBand {
        /// Row index.
        i: usize,
        /// Column index.
        j: usize,
        /// Lower bandwidth.
        kl: usize,
        /// Upper bandwidth.
        ku: usize,
    },
    /// A NaN or infinite value was supplied.
    #[error("non-finite value at ({i}, {j})")]
    NonFinite {
        /// Row index.
        i: usize,
        /// Column index.
        j: usize,
    },
    /// Exactly zero pivot: the matrix is singular.
    #[error("matrix is singular: zero pivot in column {index}")]
    Singular {
        /// 0-based column of the first zero pivot (LAPACK `info - 1`).
        index: usize,
    },
    /// The elimination produced a NaN or infinite pivot (overflow).
    #[error("non-finite pivot in column {index} (overflow during elimination)")]
    NonFinitePivot {
        /// 0-based column of the pivot.
        index: usize,
    },
    /// Vector or matrix dimension does not match the system size.
    #[error("dimension mismatch: expected {expected}, got {got}")]
    DimensionMismatch {
        /// The system size `n`.
        expected: usize,
        /// The length supplied.
        got: usize,
    },
}

/// Scalars usable in banded matrices: `f64` and `Complex<f64>`.
pub trait BandScalar: ComplexField<RealField = f64> + Copy {
    /// Additive identity.
    const ZERO: Self;
    /// Multiplicative identity.
    const ONE: Self;
    /// `|re| + |im|`, the cheap pivoting magnitude of LAPACK `izamax` (`cabs1`).
    fn abs1(self) -> f64;
}

impl BandScalar for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    #[inline]
    fn abs1(self) -> f64 {
        self.abs()
    }
}

impl BandScalar for Complex<f64> {
    const ZERO: Self = Complex::new(0.0, 0.0);
    const ONE: Self = Complex::new(1.0, 0.0);
    #[inline]
    fn abs1(self) -> f64 {
        self.re.abs() + self.im.abs()
    }
}

/// Lower and upper bandwidths `(kl, ku)` of a set of `(row, col)` positions (simple detection, no reordering).
pub fn entry_bandwidths<I: IntoIterator<Item = (usize, usize)>>(entries: I) -> (usize, usize) {
    entries.into_iter().fold((0, 0), |(kl, ku), (i, j)| {
        if i >= j {
            (kl.max(i - j), ku)
        } else {
            (kl, ku.max(j - i))
        }
    })
}

/// Lower and upper bandwidths `(kl, ku)` of the exactly-nonzero pattern of a square dense matrix.
pub fn dense_bandwidths<T: BandScalar>(a: &DMatrix<T>) -> Result<(usize, usize), BandedError> {
    if a.nrows() != a.ncols() {
        return Err(BandedError::NotSquare {
            rows: a.nrows(),
            cols: a.ncols(),
        });
    }
    let n = a.nrows();
    let nz = (0..n).flat_map(|j| (0..n).map(move |i| (i, j)));
    Ok(entry_bandwidths(nz.filter(|&(i, j)| a[(i, j)] != T::ZERO)))
}

/// Square banded matrix in LAPACK `dgbtrf` storage (kl extra rows for pivoting fill-in).
#[derive(Debug, Clone, PartialEq)]
pub struct BandedMatrix<T: BandScalar> {
    n: usize,
    kl: usize,
    ku: usize,
    ldab: usize,
    ab: Vec<T>,
}

impl<T: BandScalar> BandedMatrix<T> {
    /// Zero `n x n` matrix with bandwidths `kl`, `ku` (clamped to `n - 1`), LAPACK band layout.
    pub fn zeros(n: usize, kl: usize, ku: usize) -> Result<Self, BandedError> {
        if n == 0 {
            return Err(BandedError::Empty);
        }
        let kl = kl.min(n - 1);
        let ku = ku.min(n - 1);
        let ldab = 2 * kl + ku + 1;
        Ok(Self {
            n,
            kl,
            ku,
            ldab,
            ab: vec![T::ZERO; ldab * n],
        })
    }

    /// Copy of a dense matrix with the given bandwidths; nonzeros outside the band are an error.
    pub fn from_dense(a: &DMatrix<T>, kl: usize, ku: usize) -> Result<Self, BandedError> {
        if a.nrows() != a.ncols() {
            return Err(BandedError::NotSquare {
                rows: a.nrows(),
                cols: a.ncols(),
            });
        }
        let mut m = Self::zeros(a.nrows(), kl, ku)?;
        for j in 0..m.n {
            for i in 0..m.n {
                let v = a[(i, j)];
                if v != T::ZERO {
                    m.set(i, j, v)?;
                }
            }
        }
        Ok(m)
    }

    /// Dimension `n`.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Lower bandwidth.
    pub fn kl(&self) -> usize {
        self.kl
    }

    /// Upper bandwidth.
    pub fn ku(&self) -> usize {
        self.ku
    }

    /// Resets every entry to zero, keeping the shape (reuse between shifts).
    pub fn clear(&mut self) {
        self.ab.fill(T::ZERO);
    }

    #[inline]
    fn in_band(&self, i: usize, j: usize) -> bool {
        i <= j + self.kl && j <= i + self.ku
    }

    #[inline]
    fn idx(&self, i: usize, j: usize) -> usize {
        j * self.ldab + self.kl + self.ku + i - j
    }

    fn check(&self, i: usize, j: usize) -> Result<usize, BandedError> {
        if i >= self.n || j >= self.n {
            return Err(BandedError::IndexOutOfRange { i, j, n: self.n });
        }
        if !self.in_band(i, j) {
            return Err(BandedError::OutsideBand {
                i,
                j,
                kl: self.kl,
                ku: self.ku,
            });
        }
        Ok(self.idx(i, j))
    }

    /// Entry `(i, j)`: zero outside the band, `None` outside the matrix.
    pub fn get(&self, i: usize, j: usize) -> Option<T> {
        if i >= self.n || j >= self.n {
            None
        } else if self.in_band(i, j) {
            Some(self.ab[self.idx(i, j)])
        } else {
            Some(T::ZERO)
        }
    }

    /// Sets entry `(i, j)`; errors outside the band or for non-finite values.
    pub fn set(&mut self, i: usize, j: usize, v: T) -> Result<(), BandedError> {
        let k = self.check(i, j)?;
        if !v.is_finite() {
            return Err(BandedError::NonFinite { i, j });
        }
        self.ab[k] = v;
        Ok(())
    }

    /// Adds `v` to entry `(i, j)` (finite-element assembly); errors outside the band.
    pub fn add(&mut self, i: usize, j: usize, v: T) -> Result<(), BandedError> {
        let k = self.check(i, j)?;
        if !v.is_finite() {
            return Err(BandedError::NonFinite { i, j });
        }
        self.ab[k] += v;
        Ok(())
    }

    /// Dense copy (for tests and small problems).
    pub fn to_dense(&self) -> DMatrix<T> {
        DMatrix::from_fn(self.n, self.n, |i, j| self.get(i, j).unwrap_or(T::ZERO))
    }

    /// `y = A x`, O(n (kl + ku)).
    pub fn mul_vec(&self, x: &[T], y: &mut [T]) -> Result<(), BandedError> {
        self.check_len(x.len())?;
        self.check_len(y.len())?;
        y.fill(T::ZERO);
        for (j, &xj) in x.iter().enumerate() {
            let i0 = j.saturating_sub(self.ku);
            let i1 = (j + self.kl).min(self.n - 1);
            let base = self.idx(i0, j);
            let col = &self.ab[base..base + (i1 - i0 + 1)];
            for (yi, &a) in y[i0..=i1].iter_mut().zip(col) {
                *yi += a * xj;
            }
        }
        Ok(())
    }

    /// Matrix 1-norm (maximum absolute column sum).
    pub fn norm_one(&self) -> f64 {
        (0..self.n)
            .map(|j| {
                let i0 = j.saturating_sub(self.ku);
                let i1 = (j + self.kl).min(self.n - 1);
                (i0..=i1).map(|i| self.ab[self.idx(i, j)].modulus()).sum()
            })
            .fold(0.0, f64::max)
    }

    /// Matrix infinity-norm (maximum absolute row sum).
    pub fn norm_inf(&self) -> f64 {
        let mut rows = vec![0.0; self.n];
        for j in 0..self.n {
            let i0 = j.saturating_sub(self.ku);
            let i1 = (j + self.kl).min(self.n - 1);
            for (i, r) in rows.iter_mut().enumerate().take(i1 + 1).skip(i0) {
                *r += self.ab[self.idx(i, j)].modulus();
            }
        }
        rows.into_iter().fold(0.0, f64::max)
    }

    fn check_len(&self, got: usize) -> Result<(), BandedError> {
        if got == self.n {
            Ok(())
        } else {
            Err(BandedError::DimensionMismatch {
                expected: self.n,
                got,
            })
        }
    }

    /// LU factorisation with partial pivoting, O(n kl (kl + ku)) (LAPACK `dgbtf2`).
    pub fn factor(&self) -> Result<BandedLu<T>, BandedError> {
        self.clone().into_factor()
    }

    /// As [`factor`](Self::factor), reusing this matrix's storage (LAPACK `dgbtf2`).
    pub fn into_factor(self) -> Result<BandedLu<T>, BandedError> {
        let Self {
            n,
            kl,
            ku,
            ldab,
            mut ab,
        } = self;
        let kv = kl + ku;
        let mut ipiv = Vec::with_capacity(n);
        // The fill-in rows (0..kl of each column) start at zero because `set`/`add` only touch
        // rows kl..ldab, so LAPACK's explicit zeroing of fill-in is unnecessary here.
        let mut ju = 0usize;
        for j in 0..n {
            let km = kl.min(n - 1 - j);
            let cj = j * ldab + kv; // storage index of (j, j)
            // Pivot search in column j, rows j..=j+km (first maximum of |re|+|im|, as izamax).
            let mut p = 0usize;
            let mut best = ab[cj].abs1();
            for r in 1..=km {
                let v = ab[cj + r].abs1();
                if v > best {
                    best = v;
                    p = r;
                }
            }
            let piv = ab[cj + p];
            if piv == T::ZERO {
                return Err(BandedError::Singular { index: j });
            }
            ipiv.push(j + p);
            if !piv.is_finite() {
                return Err(BandedError::NonFinitePivot { index: j });
            }
            ju = ju.max((j + ku + p).min(n - 1));
            if p != 0 {
                // Swap rows j and j+p over columns j..=ju.
                for c in j..=ju {
                    let a = c * ldab + kv + j - c;
                    ab.swap(a, a + p);
                }
            }
            if km > 0 {
                let inv = T::ONE / ab[cj];
                for v in &mut ab[cj + 1..=cj + km] {
                    *v *= inv;
                }
                // Rank-1 update of the trailing block rows j+1..=j+km, columns j+1..=ju.
                for c in j + 1..=ju {
                    let top = c * ldab + kv + j - c; // index of (j, c)
                    let u = ab[top];
                    if u != T::ZERO {
                        let (left, right) = ab.split_at_mut(top + 1);
                        let l = &left[cj + 1..=cj + km];
                        for (dst, &lv) in right[..km].iter_mut().zip(l) {
                            *dst -= lv * u;
                        }
                    }
                }
            }
        }
        Ok(BandedLu {
            n,
            kl,
            ku,
            ldab,
            ab,
            ipiv,
        })
    }
}

/// LU factors of a banded matrix, `P A = L U` in LAPACK `dgbtrf` layout.
#[derive(Debug, Clone)]
pub struct BandedLu<T: BandScalar> {
    n: usize,
    kl: usize,
    ku: usize,
    ldab: usize,
    ab: Vec<T>,
    ipiv: Vec<usize>,
}

impl<T: BandScalar> BandedLu<T> {
    /// Dimension `n`.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Pivot rows (0-based): row `j` was interchanged with row `pivots()[j]` (LAPACK `ipiv`).
    pub fn pivots(&self) -> &[usize] {
        &self.ipiv
    }

    /// Smallest and largest `|u_jj|`; their ratio is a cheap (lower-bound) conditioning hint.
    pub fn pivot_range(&self) -> (f64, f64) {
        let kv = self.kl + self.ku;
        (0..self.n)
            .map(|j| self.ab[j * self.ldab + kv].modulus())
            .fold((f64::INFINITY, 0.0), |(lo, hi), v| (lo.min(v), hi.max(v)))
    }

    /// Solves `A x = b` in place, O(n (2 kl + ku)) (LAPACK `dgbtrs`, no transpose).
    pub fn solve_in_place(&self, b: &mut [T]) -> Result<(), BandedError> {
        if b.len() != self.n {
            return Err(BandedError::DimensionMismatch {
                expected: self.n,
                got: b.len(),
            });
        }
        let (n, kl, ldab) = (self.n, self.kl, self.ldab);
        let kv = self.kl + self.ku;
        // Forward: apply interchanges and L (unit lower, bandwidth kl) column by column.
        if kl > 0 {
            for j in 0..n.saturating_sub(1) {
                let lm = kl.min(n - 1 - j);
                let l = self.ipiv[j];
                if l != j {
                    b.swap(l, j);
                }
                let bj = b[j];
                if bj != T::ZERO {
                    let cj = j * ldab + kv;
                    let col = &self.ab[cj + 1..=cj + lm];
                    for (bi, &m) in b[j + 1..=j + lm].iter_mut().zip(col) {
                        *bi -= m * bj;
                    }
                }
            }
        }
        // Backward: U is upper triangular with bandwidth kl + ku (column-oriented dtbsv).
        for j in (0..n).rev() {
            let cj = j * ldab + kv;
            let xj = b[j] / self.ab[cj];
            b[j] = xj;
            if xj != T::ZERO {
                let i0 = j.saturating_sub(kv);
                let col = &self.ab[cj - (j - i0)..cj];
                for (bi, &u) in b[i0..j].iter_mut().zip(col) {
                    *bi -= u * xj;
                }
            }
        }
        Ok(())
    }

    /// Solves `A X = B` in place for every column of `B` (LAPACK `dgbtrs`).
    pub fn solve_many(&self, b: &mut DMatrix<T>) -> Result<(), BandedError> {
        if b.nrows() != self.n {
            return Err(BandedError::DimensionMismatch {
                expected: self.n,
                got: b.nrows(),
            });
        }
        if b.ncols() == 0 {
            return Ok(());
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

    fn random_banded<T: BandScalar>(
        n: usize,
        kl: usize,
        ku: usize,
        rng: &mut ChaCha8Rng,
        mut draw: impl FnMut(&mut ChaCha8Rng) -> T,
    ) -> BandedMatrix<T> {
        let mut a = BandedMatrix::zeros(n, kl, ku).expect("shape");
        for j in 0..n {
            for i in j.saturating_sub(ku)..=(j + kl).min(n - 1) {
                a.set(i, j, draw(rng)).expect("in band");
            }
        }
        a
    }

    /// Relative residual ||A x - b|| / (||A||_inf ||x||_inf), computed densely.
    fn rel_residual<T: BandScalar>(a: &DMatrix<T>, x: &DVector<T>, b: &DVector<T>) -> f64 {
        let r = a * x - b;
        let na = (0..a.nrows())
            .map(|i| a.row(i).iter().map(|v| v.modulus()).sum::<f64>())
            .fold(0.0, f64::max);
        let nx = x.iter().map(|v| v.modulus()).fold(0.0, f64::max);
        let nr = r.iter().map(|v| v.modulus()).fold(0.0, f64::max);
        nr / (na * nx)
    }

    fn check_against_dense<T: BandScalar>(a: &BandedMatrix<T>, b: &DVector<T>) {
        let n = a.n();
        let dense = a.to_dense();
        let lu = a.factor().expect("nonsingular");
        let mut x = b.clone();
        lu.solve_in_place(x.as_mut_slice()).expect("solve");
        let res = rel_residual(&dense, &x, b);
        assert!(res < 1e3 * n as f64 * f64::EPSILON, "residual {res}");
        let xd = dense.clone().lu().solve(b).expect("dense solve");
        let err = (&x - &xd).norm() / xd.norm();
        assert!(err < 1e-8, "banded vs dense difference {err}");
        // mul_vec agrees with the dense product.
        let mut y = vec![T::ZERO; n];
        a.mul_vec(x.as_slice(), &mut y).expect("matvec");
        let yd = &dense * &x;
        let d = (DVector::from_vec(y) - yd).norm();
        assert!(d <= 1e-12 * b.norm().max(1.0));
    }

    #[test]
    fn real_random_banded_matches_dense() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for &(n, kl, ku) in &[(1, 0, 0), (5, 1, 1), (50, 3, 2), (200, 10, 10), (120, 0, 7)] {
            let a = random_banded(n, kl, ku, &mut rng, |r| r.random_range(-1.0..1.0));
            let b = DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
            check_against_dense(&a, &b);
        }
    }

    #[test]
    fn complex_random_banded_matches_dense() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for &(n, kl, ku) in &[(3, 2, 2), (64, 5, 3), (300, 12, 12)] {
            let draw = |r: &mut ChaCha8Rng| {
                Complex::new(r.random_range(-1.0..1.0), r.random_range(-1.0..1.0))
            };
            let a = random_banded(n, kl, ku, &mut rng, draw);
            let b = DVector::from_fn(n, |_, _| draw(&mut rng));
            check_against_dense(&a, &b);
            let mut bm = DMatrix::from_fn(n, 3, |_, _| draw(&mut rng));
            let orig = bm.clone();
            a.factor().expect("lu").solve_many(&mut bm).expect("solve");
            let r = a.to_dense() * &bm - orig;
            assert!(r.norm() < 1e-10 * bm.norm());
        }
    }

    #[test]
    fn zero_diagonal_needs_pivoting() {
        // Tridiagonal with zero diagonal: impossible without row interchanges.
        let n = 40;
        let mut a = BandedMatrix::<f64>::zeros(n, 1, 1).expect("shape");
        for i in 0..n - 1 {
            a.set(i + 1, i, 1.0 + i as f64 * 0.1).expect("sub");
            a.set(i, i + 1, -2.0 + i as f64 * 0.05).expect("super");
        }
        let b = DVector::from_fn(n, |i, _| (i as f64).sin());
        check_against_dense(&a, &b);
        let lu = a.factor().expect("lu");
        assert!(lu.pivots().iter().enumerate().any(|(j, &p)| p != j));
    }

    #[test]
    fn singular_detection() {
        let mut a = BandedMatrix::<f64>::zeros(6, 1, 1).expect("shape");
        for i in 0..6 {
            a.set(i, i, 2.0).expect("diag");
        }
        // Column 3 identically zero.
        a.set(3, 3, 0.0).expect("diag");
        assert_eq!(a.factor().err(), Some(BandedError::Singular { index: 3 }));
        // Two equal rows produce an exact zero pivot after elimination.
        let d = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 0.0, 1.0, 2.0, 0.0, 0.0, 1.0, 1.0]);
        let (kl, ku) = dense_bandwidths(&d).expect("square");
        assert_eq!((kl, ku), (1, 1));
        let m = BandedMatrix::from_dense(&d, kl, ku).expect("band");
        assert!(matches!(m.factor(), Err(BandedError::Singular { .. })));
    }

    #[test]
    fn band_and_input_errors() {
        let mut a = BandedMatrix::<f64>::zeros(5, 1, 2).expect("shape");
        assert!(matches!(
            a.set(3, 0, 1.0),
            Err(BandedError::OutsideBand { .. })
        ));
        assert!(matches!(
            a.add(0, 4, 1.0),
            Err(BandedError::OutsideBand { .. })
        ));
        assert!(a.add(0, 2, 1.0).is_ok());
        assert!(matches!(
            a.set(5, 0, 1.0),
            Err(BandedError::IndexOutOfRange { .. })
        ));
        assert!(matches!(
            a.set(1, 1, f64::NAN),
            Err(BandedError::NonFinite { .. })
        ));
        assert_eq!(
            BandedMatrix::<f64>::zeros(0, 0, 0).err(),
            Some(BandedError::Empty)
        );
        let d = DMatrix::<f64>::identity(3, 4);
        assert!(matches!(
            dense_bandwidths(&d),
            Err(BandedError::NotSquare { .. })
        ));
        let mut t = DMatrix::<f64>::identity(4, 4);
        t[(3, 0)] = 1.0;
        assert!(matches!(
            BandedMatrix::from_dense(&t, 1, 1),
            Err(BandedError::OutsideBand { .. })
        ));
        assert_eq!(entry_bandwidths([(0, 0), (3, 1), (1, 4)]), (2, 3));
        for i in 0..5 {
            a.set(i, i, 1.0).expect("diag");
        }
        let lu = a.factor().expect("lu");
        let mut short = vec![0.0; 4];
        assert!(matches!(
            lu.solve_in_place(&mut short),
            Err(BandedError::DimensionMismatch { .. })
        ));
        assert_eq!(a.norm_one(), 2.0);
        assert_eq!(a.norm_inf(), 2.0);
    }
}
