//! Continuous Lyapunov equation `A P + P A^T + Q = 0`: Bartels & Stewart (1972) on the real
//! Schur form (default), and the matrix sign-function iteration with determinant scaling,
//! Roberts (1971) / Byers (1987), as an alternative route (faster for large random models,
//! but with backward errors up to ~1e-7 on lightly damped, strongly non-normal rotor models
//! where Bartels-Stewart stays at ~1e-16).

use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{BlockStructure, matmul as tri_matmul};
use faer::{Accum, Mat, Par};
use nalgebra::linalg::Schur;
use nalgebra::{Complex, DMatrix, DVector};

use super::faer_bridge::{mirror_upper, view, view_mut};
use super::sylvester::{diagonal_blocks, solve_quasi_triangular};
use super::{
    Balancing, LinalgError, Parallelism, balance, check_finite, check_shape, check_square,
    check_symmetric, fro, symmetrize,
};

/// Solution of `A P + P A^T + Q = 0` with its residuals, measured in the caller's coordinates.
#[derive(Debug, Clone)]
pub struct LyapunovSolution {
    /// Symmetric solution `P`.
    pub p: DMatrix<f64>,
    /// `||A P + P A^T + Q||_F / ||Q||_F` (the absolute residual when `Q = 0`).
    pub relative_residual: f64,
    /// `||A P + P A^T + Q||_F / (2 ||A||_F ||P||_F + ||Q||_F)` (normwise backward error).
    pub backward_error: f64,
}

/// Reusable Bartels & Stewart (1972) solver: one real Schur factorisation `A = U T U^T`,
/// then `O(n^3)` per right-hand side `Q`.
#[derive(Debug, Clone)]
pub struct LyapunovSolver {
    a: DMatrix<f64>,
    par: Parallelism,
    balancing: Option<Balancing>,
    u: DMatrix<f64>,
    t: DMatrix<f64>,
    /// Start indices of the 1x1/2x2 diagonal blocks of `T`, followed by `n`.
    atoms: Vec<usize>,
    eigenvalues: Vec<Complex<f64>>,
}

/// `X^T M X` for symmetric `M` (upper triangle computed by faer, then mirrored), times `alpha`.
fn congruence_t(x: &DMatrix<f64>, m: &DMatrix<f64>, alpha: f64, par: Parallelism) -> DMatrix<f64> {
    let n = x.ncols();
    let mut tmp = DMatrix::zeros(m.nrows(), n);
    matmul(
        view_mut(&mut tmp),
        Accum::Replace,
        view(m),
        view(x),
        1.0,
        par.faer(),
    );
    let mut out = DMatrix::zeros(n, n);
    tri_matmul(
        view_mut(&mut out),
        BlockStructure::TriangularUpper,
        Accum::Replace,
        view(x).transpose(),
        BlockStructure::Rectangular,
        view(&tmp),
        BlockStructure::Rectangular,
        alpha,
        par.faer(),
    );
    mirror_upper(&mut out);
    out
}

/// Validates `Q` against an `n x n` problem.
fn check_q(what: &'static str, q: &DMatrix<f64>, n: usize) -> Result<(), LinalgError> {
    check_shape(what, q, n, n)?;
    check_finite(what, q)?;
    check_symmetric(what, q)
}

/// Residual measures `(||R||_F/||Q||_F, ||R||_F/(2||A||_F||P||_F+||Q||_F))` of
/// `R = A P + P A^T + Q`; the first is absolute when `Q = 0` (products on the current rayon pool).
pub fn lyapunov_residual(
    a: &DMatrix<f64>,
    p: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Result<(f64, f64), LinalgError> {
    lyapunov_residual_with(a, p, q, Parallelism::CurrentPool)
}

/// [`lyapunov_residual`] with the products on the given parallelism.
pub fn lyapunov_residual_with(
    a: &DMatrix<f64>,
    p: &DMatrix<f64>,
    q: &DMatrix<f64>,
    par: Parallelism,
) -> Result<(f64, f64), LinalgError> {
    let n = check_square("lyapunov_residual: A", a)?;
    check_shape("lyapunov_residual: P", p, n, n)?;
    check_shape("lyapunov_residual: Q", q, n, n)?;
    let mut ap = DMatrix::zeros(n, n);
    matmul(
        view_mut(&mut ap),
        Accum::Replace,
        view(a),
        view(p),
        1.0,
        par.faer(),
    );
    let symmetric_p = (0..n).all(|j| (0..j).all(|i| p[(i, j)] == p[(j, i)]));
    let mut r = q.clone();
    if symmetric_p {
        for j in 0..n {
            for i in 0..n {
                r[(i, j)] += ap[(i, j)] + ap[(j, i)];
            }
        }
    } else {
        r += &ap;
        matmul(
            view_mut(&mut r),
            Accum::Add,
            view(p),
            view(a).transpose(),
            1.0,
            par.faer(),
        );
    }
    let (rn, qn) = (fro(&r), fro(q));
    let rel = if qn > 0.0 { rn / qn } else { rn };
    let denom = 2.0 * fro(a) * fro(p) + qn;
    let bwd = if denom > 0.0 { rn / denom } else { rn };
    Ok((rel, bwd))
}

/// Packs `P` with its residuals (in the original coordinates).
fn finish(
    a: &DMatrix<f64>,
    p: DMatrix<f64>,
    q: &DMatrix<f64>,
    par: Parallelism,
) -> Result<LyapunovSolution, LinalgError> {
    if let Err(LinalgError::NonFinite { .. }) = check_finite("lyapunov: P", &p) {
        return Err(LinalgError::NonFiniteResult {
            what: "lyapunov: solution P",
            norm: fro(a),
        });
    }
    let (relative_residual, backward_error) = lyapunov_residual_with(a, &p, q, par)?;
    Ok(LyapunovSolution {
        p,
        relative_residual,
        backward_error,
    })
}

/// Real Schur form `A = U T U^T`: the deferred-update `dlahqr` port of `schur.rs`; should it
/// stall, nalgebra's Francis QR, and last one restart of that on `H A H` with a fixed
/// Householder reflector `H`.
fn real_schur(
    a: &DMatrix<f64>,
    par: Parallelism,
) -> Result<(DMatrix<f64>, DMatrix<f64>), LinalgError> {
    if let Some(zt) = super::schur::real_schur(a, par) {
        return Ok(zt);
    }
    let n = a.nrows();
    let max_sweeps = 30 * n.max(10);
    if let Some(s) = Schur::try_new(a.clone(), f64::EPSILON, max_sweeps) {
        return Ok(s.unpack());
    }
    let mut v = DVector::from_fn(n, |i, _| {
        ((i as f64 + 1.0) * 0.618_033_988_749_895).fract() - 0.5
    });
    let vn = v.norm();
    if vn > 0.0 {
        v /= vn;
        let h = DMatrix::identity(n, n) - &v * v.transpose() * 2.0;
        if let Some(s) = Schur::try_new(&h * a * &h, f64::EPSILON, max_sweeps) {
            let (q, t) = s.unpack();
            return Ok((h * q, t));
        }
    }
    Err(LinalgError::SchurNoConvergence { n, max_sweeps })
}

/// Eigenvalues of the diagonal blocks of `T`.
fn block_eigenvalues(t: &DMatrix<f64>, atoms: &[usize]) -> Vec<Complex<f64>> {
    let mut ev = Vec::with_capacity(t.nrows());
    for w in atoms.windows(2) {
        let i = w[0];
        if w[1] - i == 1 {
            ev.push(Complex::new(t[(i, i)], 0.0));
        } else {
            let (a, b, c, d) = (t[(i, i)], t[(i, i + 1)], t[(i + 1, i)], t[(i + 1, i + 1)]);
            let half_tr = 0.5 * (a + d);
            let disc = 0.25 * (a - d) * (a - d) + b * c;
            if disc >= 0.0 {
                let s = disc.sqrt();
                ev.push(Complex::new(half_tr + s, 0.0));
                ev.push(Complex::new(half_tr - s, 0.0));
            } else {
                let s = (-disc).sqrt();
                ev.push(Complex::new(half_tr, s));
                ev.push(Complex::new(half_tr, -s));
            }
        }
    }
    ev
}

impl LyapunovSolver {
    /// Factorises `A = U T U^T` for repeated solves of `A P + P A^T + Q = 0` (on the current
    /// rayon pool, [`Parallelism::CurrentPool`]).
    pub fn new(a: &DMatrix<f64>) -> Result<Self, LinalgError> {
        Self::with_parallelism(a, false, Parallelism::CurrentPool)
    }

    /// As [`LyapunovSolver::new`], but balances `A` first (LAPACK `dgebal` scaling); each
    /// solve uses `A_b = D^{-1} A D`, `Q_b = D^{-1} Q D^{-1}` and returns `P = D P_b D`.
    pub fn new_balanced(a: &DMatrix<f64>) -> Result<Self, LinalgError> {
        Self::with_parallelism(a, true, Parallelism::CurrentPool)
    }

    /// [`LyapunovSolver::new`] (`balanced` false) or [`LyapunovSolver::new_balanced`] (true),
    /// factorising and later solving with the given parallelism.
    pub fn with_parallelism(
        a: &DMatrix<f64>,
        balanced: bool,
        par: Parallelism,
    ) -> Result<Self, LinalgError> {
        let n = check_square("lyapunov: A", a)?;
        check_finite("lyapunov: A", a)?;
        let (ab, balancing) = if balanced {
            let (ab, d) = balance(a)?;
            (ab, Some(d))
        } else {
            (a.clone(), None)
        };
        let (u, mut t) = if n == 0 {
            (DMatrix::zeros(0, 0), DMatrix::zeros(0, 0))
        } else {
            real_schur(&ab, par)?
        };
        let atoms = diagonal_blocks(&mut t)?;
        let eigenvalues = block_eigenvalues(&t, &atoms);
        // sep(A, -A^T) = 0 iff lambda_i + lambda_j = 0 for some pair; the tolerance is
        // relative to the spectral radius (||A|| would reject badly scaled but solvable A).
        let radius = eigenvalues.iter().fold(0.0_f64, |m, z| m.max(z.norm()));
        let tol = n as f64 * f64::EPSILON * radius;
        let mut worst: Option<(f64, usize, usize)> = None;
        for (i, li) in eigenvalues.iter().enumerate() {
            for (j, lj) in eigenvalues.iter().enumerate().skip(i) {
                let s2 = (li + lj).norm_sqr();
                if worst.is_none_or(|w| s2 < w.0) {
                    worst = Some((s2, i, j));
                }
            }
        }
        if let Some((s2, i, j)) = worst
            && s2.sqrt() <= tol
        {
            let sum = s2.sqrt();
            let (li, lj) = (eigenvalues[i], eigenvalues[j]);
            return Err(LinalgError::SingularLyapunov {
                li_re: li.re,
                li_im: li.im,
                lj_re: lj.re,
                lj_im: lj.im,
                sum,
                tol,
            });
        }
        Ok(LyapunovSolver {
            a: a.clone(),
            par,
            balancing,
            u,
            t,
            atoms,
            eigenvalues,
        })
    }

    /// State dimension `n`.
    pub fn dim(&self) -> usize {
        self.a.nrows()
    }

    /// Eigenvalues of `A` from the Schur form (in diagonal-block order).
    pub fn eigenvalues(&self) -> &[Complex<f64>] {
        &self.eigenvalues
    }

    /// The balancing used (`None` for [`LyapunovSolver::new`]).
    pub fn balancing(&self) -> Option<&Balancing> {
        self.balancing.as_ref()
    }

    /// Solves `A P + P A^T + Q = 0` for symmetric `Q` (asymmetry up to `sqrt(eps) max|Q|` is
    /// tolerated; the upper triangle is used): `C = -U^T Q U`, `T Y + Y T^T = C`, `P = U Y U^T`.
    pub fn solve(&self, q: &DMatrix<f64>) -> Result<LyapunovSolution, LinalgError> {
        let n = self.dim();
        check_q("lyapunov: Q", q, n)?;
        let qb = match &self.balancing {
            Some(d) => d.to_balanced_sym(q)?,
            None => q.clone(),
        };
        let mut qs = qb;
        mirror_upper(&mut qs);
        let mut y = congruence_t(&self.u, &qs, -1.0, self.par);
        solve_quasi_triangular(&self.t, &self.atoms, &mut y, self.par);
        let pb = congruence_t(&self.u.transpose(), &y, 1.0, self.par);
        let p = match &self.balancing {
            Some(d) => d.from_balanced_sym(&pb)?,
            None => pb,
        };
        finish(&self.a, p, q, self.par)
    }
}

/// Solves `A P + P A^T + Q = 0` by Bartels & Stewart (1972) (no balancing).
pub fn lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<LyapunovSolution, LinalgError> {
    let n = check_square("lyapunov: A", a)?;
    check_q("lyapunov: Q", q, n)?;
    LyapunovSolver::new(a)?.solve(q)
}

/// Solves `A P + P A^T + Q = 0` by Bartels & Stewart (1972) after `dgebal` balancing of `A`;
/// residuals are reported in the original coordinates.
pub fn lyapunov_balanced(
    a: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Result<LyapunovSolution, LinalgError> {
    let n = check_square("lyapunov: A", a)?;
    check_q("lyapunov: Q", q, n)?;
    LyapunovSolver::new_balanced(a)?.solve(q)
}

/// Maximum number of sign-function steps (quadratic convergence needs 7-20).
const SIGN_MAX_ITER: usize = 100;

/// Inverse and `ln|det|` of `A` by partial-pivoting LU (faer); errors when singular.
fn inverse_logdet(a: &Mat<f64>, par: Par) -> Result<(Mat<f64>, f64), LinalgError> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::lu::partial_pivoting::{factor, inverse};
    let n = a.nrows();
    let mut lu = a.clone();
    let (mut fwd, mut bwd) = (vec![0usize; n], vec![0usize; n]);
    let mut mem = MemBuffer::new(
        factor::lu_in_place_scratch::<usize, f64>(n, n, par, Default::default())
            .or(inverse::inverse_scratch::<usize, f64>(n, par)),
    );
    let stack = MemStack::new(&mut mem);
    let (_, perm) = factor::lu_in_place(
        lu.as_mut(),
        &mut fwd,
        &mut bwd,
        par,
        stack,
        Default::default(),
    );
    let mut logdet = 0.0;
    for i in 0..n {
        let d = lu[(i, i)].abs();
        if !(d > 0.0 && d.is_finite()) {
            return Err(LinalgError::Singular {
                what: "lyapunov_sign: A_k",
                step: i,
                pivot: d,
            });
        }
        logdet += d.ln();
    }
    let mut inv = Mat::zeros(n, n);
    inverse::inverse(inv.as_mut(), lu.as_ref(), lu.as_ref(), perm, par, stack);
    Ok((inv, logdet))
}

/// Newton iteration for the matrix sign function with determinant scaling on
/// `[[A, Q], [0, -A^T]]`, Roberts (1971) / Byers (1987): `A_k -> -I`, `Q_k -> 2 P`.
fn sign_solve(
    a: &DMatrix<f64>,
    q: &DMatrix<f64>,
    par: Parallelism,
) -> Result<DMatrix<f64>, LinalgError> {
    let n = a.nrows();
    let fpar = par.faer();
    if n == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    let mut ak = view(a).to_owned();
    let mut qk = view(q).to_owned();
    let rn = (n as f64).sqrt();
    let (mut scaling, mut finishing) = (true, false);
    let mut e_prev = f64::INFINITY;
    for it in 1..=SIGN_MAX_ITER {
        let (inv, logdet) = inverse_logdet(&ak, fpar)?;
        let c = if scaling {
            (-logdet / n as f64).exp()
        } else {
            1.0
        };
        // Q_{k+1} = (c Q_k + A_k^{-1} Q_k A_k^{-T} / c) / 2  (upper triangle, then mirrored)
        let mut w = Mat::zeros(n, n);
        matmul(
            w.as_mut(),
            Accum::Replace,
            inv.as_ref(),
            qk.as_ref(),
            1.0,
            fpar,
        );
        let mut qn = Mat::zeros(n, n);
        tri_matmul(
            qn.as_mut(),
            BlockStructure::TriangularUpper,
            Accum::Replace,
            w.as_ref(),
            BlockStructure::Rectangular,
            inv.as_ref().transpose(),
            BlockStructure::Rectangular,
            0.5 / c,
            fpar,
        );
        let (mut e, mut d) = (0.0, 0.0);
        for j in 0..n {
            for i in 0..=j {
                qn[(i, j)] += 0.5 * c * qk[(i, j)];
            }
            for i in 0..j {
                qn[(j, i)] = qn[(i, j)];
            }
            for i in 0..n {
                let v = 0.5 * (c * ak[(i, j)] + inv[(i, j)] / c);
                let delta = v - ak[(i, j)];
                let dist = v + if i == j { 1.0 } else { 0.0 };
                d += delta * delta;
                e += dist * dist;
                ak[(i, j)] = v;
            }
        }
        qk = qn;
        let (e, d) = (e.sqrt() / rn, d.sqrt() / rn);
        if !(e.is_finite() && d.is_finite()) {
            return Err(LinalgError::NonFiniteResult {
                what: "lyapunov_sign: iterate",
                norm: fro(a),
            });
        }
        if finishing {
            break;
        }
        if e <= 1e-7 {
            // quadratic convergence: one more step reaches rounding level
            finishing = true;
            scaling = false;
        } else if d <= 1e-10 * (1.0 + e) && e > 1e-3 {
            return Err(LinalgError::NotStable {
                what: "lyapunov_sign",
                distance: e * rn,
            });
        } else if it > 8 && e < 1e-4 && e >= 0.5 * e_prev {
            break; // stagnation at the rounding floor of an ill-conditioned A
        } else if it == SIGN_MAX_ITER {
            return Err(LinalgError::NoConvergence {
                what: "lyapunov_sign",
                iterations: it,
                change: d,
                tol: 1e-7,
            });
        }
        if e < 1e-2 {
            scaling = false;
        }
        e_prev = e;
    }
    let mut p = DMatrix::from_fn(n, n, |i, j| 0.5 * qk[(i, j)]);
    symmetrize(&mut p);
    Ok(p)
}

/// Solves `A P + P A^T + Q = 0` for stable `A` by the scaled sign-function iteration
/// (Roberts 1971, Byers 1987; LU inverses and matmuls on faer, no Schur form), on the current
/// rayon pool.
pub fn lyapunov_sign(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<LyapunovSolution, LinalgError> {
    lyapunov_sign_with(a, q, false, Parallelism::CurrentPool)
}

/// [`lyapunov_sign`] after `dgebal` balancing of `A` (`P = D P_b D`); residuals in original coordinates.
pub fn lyapunov_sign_balanced(
    a: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Result<LyapunovSolution, LinalgError> {
    lyapunov_sign_with(a, q, true, Parallelism::CurrentPool)
}

/// [`lyapunov_sign`] (`balanced` false) or [`lyapunov_sign_balanced`] (true) with the given
/// parallelism.
pub fn lyapunov_sign_with(
    a: &DMatrix<f64>,
    q: &DMatrix<f64>,
    balanced: bool,
    par: Parallelism,
) -> Result<LyapunovSolution, LinalgError> {
    let n = check_square("lyapunov_sign: A", a)?;
    check_finite("lyapunov_sign: A", a)?;
    check_q("lyapunov_sign: Q", q, n)?;
    if balanced {
        let (ab, d) = balance(a)?;
        let mut qb = d.to_balanced_sym(q)?;
        mirror_upper(&mut qb);
        let pb = sign_solve(&ab, &qb, par)?;
        finish(a, d.from_balanced_sym(&pb)?, q, par)
    } else {
        let mut qs = q.clone();
        mirror_upper(&mut qs);
        let p = sign_solve(a, &qs, par)?;
        finish(a, p, q, par)
    }
}

#[cfg(test)]
mod tests {
    use super::super::testutil::{low_rank_q, random_stable, rotor_like};
    use super::*;

    fn dm(r: usize, c: usize, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(r, c, v)
    }

    #[test]
    fn random_stable_all_routes() {
        for (k, &n) in [3usize, 10, 56, 200].iter().enumerate() {
            let a = random_stable(n, 10 + k as u64);
            let q = low_rank_q(n, 4, 20 + k as u64);
            let bs = lyapunov(&a, &q).unwrap();
            let bal = lyapunov_balanced(&a, &q).unwrap();
            let sg = lyapunov_sign(&a, &q).unwrap();
            for (name, s) in [("bs", &bs), ("balanced", &bal), ("sign", &sg)] {
                assert!(s.relative_residual < 1e-10, "n={n} {name}: {s:?}");
                assert!(
                    s.backward_error < 1e-13,
                    "n={n} {name}: {}",
                    s.backward_error
                );
                assert_eq!(s.p, s.p.transpose(), "P not symmetric");
            }
            let diff = (&bs.p - &sg.p).norm() / bs.p.norm();
            assert!(diff < 1e-10, "n={n}: BS vs sign differ by {diff:e}");
        }
    }

    #[test]
    fn scalar_and_two_by_two_closed_forms() {
        let s = lyapunov(&dm(1, 1, &[-3.0]), &dm(1, 1, &[2.0])).unwrap();
        assert!((s.p[(0, 0)] - 2.0 / 6.0).abs() < 1e-16);
        // triangular 2x2 by hand: p3 = 1/6, p2 = 1/12, p1 = 2/3
        let a = dm(2, 2, &[-1.0, 2.0, 0.0, -3.0]);
        let expected = dm(2, 2, &[2.0 / 3.0, 1.0 / 12.0, 1.0 / 12.0, 1.0 / 6.0]);
        for s in [
            lyapunov(&a, &DMatrix::identity(2, 2)).unwrap(),
            lyapunov_sign(&a, &DMatrix::identity(2, 2)).unwrap(),
        ] {
            assert!((&s.p - &expected).norm() < 1e-15, "{}", s.p);
        }
        // damped oscillator driven by unit white noise on the velocity:
        // var(x) = 1/(4 z w^3), var(v) = 1/(4 z w), cov = 0
        let (w, z) = (30.0, 0.02);
        let a = dm(2, 2, &[0.0, 1.0, -w * w, -2.0 * z * w]);
        let q = dm(2, 2, &[0.0, 0.0, 0.0, 1.0]);
        let expected = dm(
            2,
            2,
            &[1.0 / (4.0 * z * w.powi(3)), 0.0, 0.0, 1.0 / (4.0 * z * w)],
        );
        for s in [
            lyapunov(&a, &q).unwrap(),
            lyapunov_balanced(&a, &q).unwrap(),
        ] {
            let err = (&s.p - &expected).norm() / expected.norm();
            assert!(err < 1e-13, "{err:e}\n{}", s.p);
        }
        // unstable but non-singular (lambda = 1, -2): Bartels-Stewart works, sign refuses
        let a = dm(2, 2, &[1.0, 1.0, 0.0, -2.0]);
        let s = lyapunov(&a, &DMatrix::identity(2, 2)).unwrap();
        assert!(s.relative_residual < 1e-14);
        assert!(matches!(
            lyapunov_sign(&a, &DMatrix::identity(2, 2)),
            Err(LinalgError::NotStable { .. })
        ));
    }

    #[test]
    fn rotor_like_badly_scaled_needs_balancing() {
        for (n, seed) in [(56usize, 3u64), (120, 4)] {
            let (a, d) = rotor_like(n, seed);
            // noise entering in the unscaled coordinates: Q = D^{-1} B B^T D^{-1}
            let q0 = low_rank_q(n, 4, seed + 100);
            let q = DMatrix::from_fn(n, n, |i, j| q0[(i, j)] / (d[i] * d[j]));
            let plain = lyapunov(&a, &q).unwrap();
            let bal = lyapunov_balanced(&a, &q).unwrap();
            let sign = lyapunov_sign_balanced(&a, &q).unwrap();
            for (name, s) in [
                ("plain", &plain),
                ("balanced", &bal),
                ("sign-balanced", &sign),
            ] {
                eprintln!(
                    "rotor n={n} {name}: rho={:e} eta={:e}",
                    s.relative_residual, s.backward_error
                );
            }
            // honest bound: rho <= c n eps (2||A|| ||P|| + ||Q||) / ||Q||
            let (na, np, nq) = (a.norm(), bal.p.norm(), q.norm());
            let bound = 10.0 * n as f64 * f64::EPSILON * (2.0 * na * np + nq) / nq;
            assert!(
                bal.relative_residual < bound,
                "{:e} vs {bound:e}",
                bal.relative_residual
            );
            assert!(bal.backward_error < 1e-16, "{:e}", bal.backward_error);
            assert!(sign.backward_error < 1e-14, "{:e}", sign.backward_error);
            assert!(bal.backward_error < plain.backward_error);
        }
    }

    #[test]
    fn solver_reuse_matches_fresh_solves() {
        let a = random_stable(30, 5);
        let solver = LyapunovSolver::new_balanced(&a).unwrap();
        assert_eq!(solver.dim(), 30);
        assert_eq!(solver.eigenvalues().len(), 30);
        assert!(solver.balancing().is_some());
        assert!(solver.eigenvalues().iter().all(|z| z.re < 0.0));
        for seed in 0..3 {
            let q = low_rank_q(30, 2, seed);
            let a1 = solver.solve(&q).unwrap();
            let a2 = lyapunov_balanced(&a, &q).unwrap();
            assert_eq!(a1.p, a2.p);
        }
        let zero = solver.solve(&DMatrix::zeros(30, 30)).unwrap();
        assert_eq!(zero.p, DMatrix::zeros(30, 30));
        assert_eq!(zero.relative_residual, 0.0);
    }

    #[test]
    fn deterministic_across_thread_counts() {
        let a = random_stable(300, 6);
        let q = low_rank_q(300, 4, 7);
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                (
                    lyapunov(&a, &q).unwrap().p,
                    lyapunov_sign(&a, &q).unwrap().p,
                )
            })
        };
        let reference = run(1);
        let seq = Parallelism::Sequential;
        let bs_seq = LyapunovSolver::with_parallelism(&a, false, seq)
            .unwrap()
            .solve(&q)
            .unwrap();
        assert!(reference.0 == bs_seq.p, "BS differs when sequential");
        let sign_seq = lyapunov_sign_with(&a, &q, false, seq).unwrap();
        assert!(reference.1 == sign_seq.p, "sign differs when sequential");
        for threads in [2, 3] {
            let other = run(threads);
            assert!(reference.0 == other.0, "BS differs with {threads} threads");
            assert!(
                reference.1 == other.1,
                "sign differs with {threads} threads"
            );
        }
    }

    #[test]
    fn schur_restart_and_empty() {
        // cyclic permutation: a classic stall case for unshifted/standard double-shift QR
        let mut a = dm(3, 3, &[0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        a -= DMatrix::identity(3, 3) * 2.0;
        let s = lyapunov(&a, &DMatrix::identity(3, 3)).unwrap();
        assert!(s.relative_residual < 1e-14, "{s:?}");
        let e = lyapunov(&DMatrix::zeros(0, 0), &DMatrix::zeros(0, 0)).unwrap();
        assert_eq!(e.p.len(), 0);
    }

    #[test]
    fn error_cases() {
        let q2 = DMatrix::identity(2, 2);
        assert!(matches!(
            lyapunov(&DMatrix::zeros(2, 3), &q2),
            Err(LinalgError::NotSquare {
                rows: 2,
                cols: 3,
                ..
            })
        ));
        let a = dm(2, 2, &[-1.0, 0.0, 0.0, -2.0]);
        assert!(matches!(
            lyapunov(&a, &DMatrix::identity(3, 3)),
            Err(LinalgError::DimensionMismatch {
                rows: 3,
                cols: 3,
                expected_rows: 2,
                ..
            })
        ));
        let mut bad = a.clone();
        bad[(0, 1)] = f64::NAN;
        assert!(matches!(
            lyapunov(&bad, &q2),
            Err(LinalgError::NonFinite { row: 0, col: 1, .. })
        ));
        let mut badq = q2.clone();
        badq[(1, 1)] = f64::INFINITY;
        assert!(matches!(
            lyapunov_sign(&a, &badq),
            Err(LinalgError::NonFinite { .. })
        ));
        let asym = dm(2, 2, &[1.0, 0.5, 0.0, 1.0]);
        assert!(matches!(
            lyapunov(&a, &asym),
            Err(LinalgError::NotSymmetric { .. })
        ));
        // lambda = +1, -1: lambda_1 + lambda_2 = 0
        let sing = dm(2, 2, &[1.0, 3.0, 0.0, -1.0]);
        let err = lyapunov(&sing, &q2).unwrap_err();
        assert!(matches!(err, LinalgError::SingularLyapunov { .. }), "{err}");
        eprintln!("{err}");
        assert!(LyapunovSolver::new_balanced(&sing).is_err());
        // eigenvalue 0 (rigid-body mode) is singular too
        let rigid = dm(2, 2, &[0.0, 1.0, 0.0, -1.0]);
        assert!(matches!(
            lyapunov(&rigid, &q2),
            Err(LinalgError::SingularLyapunov { .. })
        ));
        assert!(lyapunov_sign(&rigid, &q2).is_err());
        assert!(lyapunov_sign(&sing, &q2).is_err());
        let e = lyapunov_residual(&a, &DMatrix::zeros(3, 3), &q2);
        assert!(matches!(e, Err(LinalgError::DimensionMismatch { .. })));
    }
}
