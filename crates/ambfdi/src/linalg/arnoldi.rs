//! Shift-invert Arnoldi with thick (Krylov–Schur style) restarts for a real operator.
//!
//! Finds the eigenvalues of `A` nearest a real shift `sigma` from products with
//! `(A - sigma I)^{-1}` (Saad, *Numerical Methods for Large Eigenvalue Problems*, 2nd ed., ch. 6;
//! restart after Stewart, *A Krylov–Schur algorithm for large eigenproblems*, SIMAX 23, 2001).
//! The Krylov basis is real and orthonormalised by classical Gram–Schmidt twice (DGKS); the
//! projected matrix is diagonalised with faer's dense real eigen-solver. True residuals
//! `||A x - lambda x|| / |lambda|` have a rounding floor near `eps ||A|| / |lambda|`, which for
//! stiff models (large `||A||`) lies far above `tol` even when `lambda` is accurate to `tol`.
//!
//! Why not `faer::matrix_free::eigen::partial_eigen` (faer 0.24, tried behind this API with the
//! same Krylov dimension, start vector and `Par::Seq`): it is as accurate (test
//! `lowest_modes::arnoldi_matches_dense_on_a_refined_mesh`: worst relative frequency error 3.69e-9
//! against our 3.68e-9; operator residuals 1.9e-10 against 3.3e-10) but 5-10x slower: 16-33 ms
//! against 3-7 ms there, and 108-162 ms against 11-23 ms on the 1632 states of the bench
//! "200 elements ... 12 lowest modes" (its re-orthogonalisation recomputes `||w||` for every basis
//! vector, O(n m^3) per restart cycle). It also takes only an absolute Ritz tolerance (a relative
//! one needs `|mu|` of the wanted values in advance) and no Krylov dimension below 64, so
//! `many_thick_restarts_with_small_krylov_space` (`krylov_dim` 10) cannot be expressed with it.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{ComputeEigenvectors, EvdParams, evd_real, evd_scratch};
use faer::{MatMut, MatRef, Par, Spec, diag::Diag};
use nalgebra::{Complex, DMatrix, DVector};
use thiserror::Error;

use super::krylov::{SEED, SplitMix, gemv, orthogonalise, random_orthogonal};

/// Boxed error returned by a user operator (anything convertible, e.g. `SparseError`, `anyhow::Error`).
pub type OperatorError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// Errors from the shift-invert Arnoldi driver.
#[derive(Debug, Error)]
pub enum EigsError {
    /// `nev` must be at least one.
    #[error("nev must be at least 1")]
    ZeroNev,
    /// `nev` (first) must be smaller than the dimension `n` (second).
    #[error("nev = {0} must be smaller than the dimension n = {1}")]
    NevTooLarge(usize, usize),
    /// The Krylov dimension must satisfy `nev + 2 <= m <= n`, or `m = n > nev`.
    #[error("krylov_dim = {0} invalid: need nev + 2 <= m <= n, or m = n > nev")]
    InvalidKrylovDim(usize),
    /// The tolerance must be finite and positive.
    #[error("tolerance must be finite and positive, got {0}")]
    InvalidTolerance(f64),
    /// The shift must be finite.
    #[error("shift must be finite, got {0}")]
    InvalidShift(f64),
    /// The shift-invert operator failed (its error is the source).
    #[error("shift-invert operator failed: {0}")]
    Operator(#[source] OperatorError),
    /// The operator `A` used for true residuals failed.
    #[error("operator A failed: {0}")]
    ApplyA(#[source] OperatorError),
    /// An operator returned NaN or infinity.
    #[error("operator output contains non-finite values")]
    NonFinite,
    /// The dense eigen-solve of the projected `m x m` matrix did not converge.
    #[error("dense eigen-solve of the projected {0}x{0} matrix did not converge")]
    ProjectedEigen(usize),
}

/// Settings for [`eigs_shift_invert`] (ARPACK-like defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArnoldiSettings {
    /// Number of eigenvalues wanted (nearest the shift).
    pub nev: usize,
    /// Krylov subspace dimension `m`; default `max(2 nev + 20, 40)` capped at `n`.
    pub krylov_dim: Option<usize>,
    /// Relative Ritz-estimate tolerance `|h_{m+1,m} y_m| <= tol |mu|`.
    pub tol: f64,
    /// Maximum number of thick restarts.
    pub max_restarts: usize,
}

impl Default for ArnoldiSettings {
    fn default() -> Self {
        Self {
            nev: 12,
            krylov_dim: None,
            tol: 1e-10,
            max_restarts: 20,
        }
    }
}

impl ArnoldiSettings {
    /// Default settings asking for `nev` eigenvalues.
    pub fn new(nev: usize) -> Self {
        Self {
            nev,
            ..Self::default()
        }
    }

    /// Validates the settings for dimension `n` and returns the Krylov dimension to use.
    pub fn krylov_dim_for(&self, n: usize) -> Result<usize, EigsError> {
        let nev = self.nev;
        if nev == 0 {
            return Err(EigsError::ZeroNev);
        }
        if nev >= n {
            return Err(EigsError::NevTooLarge(nev, n));
        }
        if !(self.tol.is_finite() && self.tol > 0.0) {
            return Err(EigsError::InvalidTolerance(self.tol));
        }
        let m = self
            .krylov_dim
            .unwrap_or_else(|| (2 * nev + 20).max(40).min(n));
        let ok = m <= n && (m >= nev + 2 || (m == n && m > nev));
        if ok {
            Ok(m)
        } else {
            Err(EigsError::InvalidKrylovDim(m))
        }
    }
}

/// Eigenpairs nearest the shift, ordered by distance `|lambda - sigma|` (conjugate pairs adjacent, `Im > 0` first).
#[derive(Debug, Clone)]
pub struct ArnoldiResult {
    /// Eigenvalues `lambda = sigma + 1/mu`; `nev` of them, or `nev + 1` if the cut split a conjugate pair.
    pub eigenvalues: Vec<Complex<f64>>,
    /// Eigenvectors as columns (`n x k`), unit 2-norm, largest component real and positive.
    pub eigenvectors: DMatrix<Complex<f64>>,
    /// `||A x - lambda x|| / |lambda|` if `A` was supplied, otherwise equal to `ritz_estimates`.
    pub residuals: Vec<f64>,
    /// Whether `residuals` are true residuals computed with `A`.
    pub residuals_exact: bool,
    /// Relative Ritz estimates `||Op x - mu x|| / |mu|` of the shift-inverted operator.
    pub ritz_estimates: Vec<f64>,
    /// How many of the returned pairs meet `tol` (all of them when the run converged).
    pub converged: usize,
    /// Thick restarts performed.
    pub restarts: usize,
    /// Calls of the shift-invert operator.
    pub operator_applications: usize,
}

impl ArnoldiResult {
    /// True when every returned pair met the tolerance.
    pub fn all_converged(&self) -> bool {
        self.converged == self.eigenvalues.len()
    }
}

/// As [`eigs_shift_invert`], also computing true residuals `||A x - lambda x|| / |lambda|` with `apply_a(x, y)`: `y = A x`.
pub fn eigs_shift_invert_with_residuals<E, F, E2, G>(
    n: usize,
    sigma: f64,
    apply_inv: F,
    mut apply_a: G,
    settings: &ArnoldiSettings,
) -> Result<ArnoldiResult, EigsError>
where
    F: FnMut(&[f64], &mut [f64]) -> Result<(), E>,
    E: Into<OperatorError>,
    G: FnMut(&[f64], &mut [f64]) -> Result<(), E2>,
    E2: Into<OperatorError>,
{
    let mut res = eigs_shift_invert(n, sigma, apply_inv, settings)?;
    let (mut xr, mut xi, mut ar, mut ai) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut residuals = Vec::with_capacity(res.eigenvalues.len());
    for (c, lam) in res.eigenvalues.iter().enumerate() {
        let x = res.eigenvectors.column(c);
        for (i, z) in x.iter().enumerate() {
            (xr[i], xi[i]) = (z.re, z.im);
        }
        apply_a(&xr, &mut ar).map_err(|e| EigsError::ApplyA(e.into()))?;
        if lam.im != 0.0 {
            apply_a(&xi, &mut ai).map_err(|e| EigsError::ApplyA(e.into()))?;
        } else {
            ai.fill(0.0);
        }
        let r2: f64 = (0..n)
            .map(|i| (Complex::new(ar[i], ai[i]) - lam * x[i]).norm_sqr())
            .sum();
        if !r2.is_finite() {
            return Err(EigsError::NonFinite);
        }
        residuals.push(r2.sqrt() / (lam.norm().max(f64::MIN_POSITIVE) * x.norm()));
    }
    res.residuals = residuals;
    res.residuals_exact = true;
    Ok(res)
}

/// A real Ritz value (`len` 1: column `col` of `u`) or a conjugate pair (`len` 2: real, imaginary part).
#[derive(Debug, Clone, Copy)]
struct Unit {
    col: usize,
    len: usize,
    abs_mu: f64,
}

/// Eigenvalues, eigenvectors and Ritz estimates of the returned pairs.
type Pairs = (Vec<Complex<f64>>, DMatrix<Complex<f64>>, Vec<f64>);

/// Ritz vectors, eigenvalues of A and relative Ritz estimates of the wanted units.
fn ritz_pairs(v: &DMatrix<f64>, eig: &RealEigen, beta: f64, wanted: &[Unit], sigma: f64) -> Pairs {
    let (s_re, s_im, u) = eig;
    let (n, m) = (v.nrows(), u.nrows());
    let k: usize = wanted.iter().map(|u| u.len).sum();
    let mut values = Vec::with_capacity(k);
    let mut est = Vec::with_capacity(k);
    let mut vecs = DMatrix::<Complex<f64>>::zeros(n, k);
    let basis = MatRef::from_column_major_slice(&v.as_slice()[..n * m], n, m);
    let (mut xr, mut xi, mut out) = (vec![0.0; n], vec![0.0; n], 0);
    for unit in wanted {
        let (c, pair) = (unit.col, unit.len == 2);
        gemv(basis, &u.as_slice()[c * m..(c + 1) * m], &mut xr);
        xi.fill(0.0);
        if pair {
            gemv(basis, &u.as_slice()[(c + 1) * m..(c + 2) * m], &mut xi);
        }
        // mu has eigenvector xr + i xi; represent the pair by lambda with Im > 0 (Im mu < 0).
        let im = if pair { s_im[c] } else { 0.0 };
        let sign = if im > 0.0 { -1.0 } else { 1.0 };
        let lam = sigma + 1.0 / Complex::new(s_re[c], sign * im);
        let e = ritz_estimate(u, unit, beta) / unit.abs_mu;
        // Normalise: unit 2-norm, largest-modulus component real and positive.
        let mut x = DVector::from_fn(n, |i, _| Complex::new(xr[i], sign * xi[i]));
        let big = x
            .iter()
            .copied()
            .max_by(|a, b| a.norm().total_cmp(&b.norm()));
        let nrm = x.norm();
        if let Some(p) = big.filter(|p| p.norm() > 0.0 && nrm > 0.0) {
            x *= p.conj() / (p.norm() * nrm);
        }
        for conj in [false, true].into_iter().take(unit.len) {
            vecs.set_column(out, &if conj { x.conjugate() } else { x.clone() });
            values.push(if conj { lam.conj() } else { lam });
            est.push(e);
            out += 1;
        }
    }
    (values, vecs, est)
}

/// `|beta * z_m| / ||z||` for the Ritz vector of a unit (Saad 2011, eq. 6.9).
fn ritz_estimate(u: &DMatrix<f64>, un: &Unit, beta: f64) -> f64 {
    let z = u.columns(un.col, un.len);
    beta.abs() * z.row(z.nrows() - 1).norm() / z.norm()
}

/// Eigenvalues (real, imaginary parts) and real-format eigenvectors (LAPACK `dgeev` layout).
type RealEigen = (Vec<f64>, Vec<f64>, DMatrix<f64>);

/// Dense real eigen-decomposition of the projected matrix (faer `evd_real`, sequential).
fn projected_eigen(g: &DMatrix<f64>) -> Result<RealEigen, EigsError> {
    let m = g.nrows();
    let (mut s_re, mut s_im) = (Diag::<f64>::zeros(m), Diag::<f64>::zeros(m));
    let mut u = DMatrix::<f64>::zeros(m, m);
    let params: Spec<EvdParams, f64> = Spec::default();
    let req = evd_scratch::<f64>(
        m,
        ComputeEigenvectors::No,
        ComputeEigenvectors::Yes,
        Par::Seq,
        params,
    );
    let mut buf = MemBuffer::new(req);
    let gm = MatRef::from_column_major_slice(g.as_slice(), m, m);
    let um = MatMut::from_column_major_slice_mut(u.as_mut_slice(), m, m);
    evd_real(
        gm,
        s_re.as_mut(),
        s_im.as_mut(),
        None,
        Some(um),
        Par::Seq,
        MemStack::new(&mut buf),
        params,
    )
    .map_err(|_| EigsError::ProjectedEigen(m))?;
    let re: Vec<f64> = s_re.column_vector().iter().copied().collect();
    let im: Vec<f64> = s_im.column_vector().iter().copied().collect();
    Ok((re, im, u))
}

/// Ritz units sorted by decreasing `|mu|` (ties: larger real part first), deterministic.
fn sorted_units(s_re: &[f64], s_im: &[f64]) -> Vec<Unit> {
    let m = s_re.len();
    let mut units = Vec::with_capacity(m);
    let mut c = 0;
    while c < m {
        let len = if s_im[c] != 0.0 && c + 1 < m { 2 } else { 1 };
        let abs_mu = s_re[c].hypot(s_im[c]);
        units.push(Unit {
            col: c,
            len,
            abs_mu,
        });
        c += len;
    }
    units.sort_by(|a, b| {
        b.abs_mu
            .total_cmp(&a.abs_mu)
            .then(s_re[b.col].total_cmp(&s_re[a.col]))
            .then(a.col.cmp(&b.col))
    });
    units
}

/// Eigenvalues of `A` nearest `sigma` from `apply_inv(x, y)`: `y = (A - sigma I)^{-1} x` (Saad 2011, ch. 6; Stewart 2001).
pub fn eigs_shift_invert<E, F>(
    n: usize,
    sigma: f64,
    mut apply_inv: F,
    settings: &ArnoldiSettings,
) -> Result<ArnoldiResult, EigsError>
where
    F: FnMut(&[f64], &mut [f64]) -> Result<(), E>,
    E: Into<OperatorError>,
{
    let m = settings.krylov_dim_for(n)?;
    if !sigma.is_finite() {
        return Err(EigsError::InvalidShift(sigma));
    }
    let nev = settings.nev;
    let mut rng = SplitMix(SEED);
    let mut v = DMatrix::<f64>::zeros(n, m + 1);
    let mut h = DMatrix::<f64>::zeros(m + 1, m);
    let mut w = vec![0.0; n];
    let mut hcol = vec![0.0; m + 1];
    let mut tmp = vec![0.0; m + 1];
    let mut ops = 0usize;
    let mut restarts = 0usize;

    // Start vector: deterministic pseudo-random, normalised.
    random_orthogonal(&mut v, 0, &mut rng, &mut w, &mut hcol, &mut tmp);
    let mut k = 0usize;
    loop {
        // Extend the Arnoldi (Krylov–Schur) decomposition from k to m columns.
        for j in k..m {
            let x = &v.as_slice()[j * n..(j + 1) * n];
            apply_inv(x, &mut w).map_err(|e| EigsError::Operator(e.into()))?;
            ops += 1;
            if !w.iter().all(|x| x.is_finite()) {
                return Err(EigsError::NonFinite);
            }
            let basis = MatRef::from_column_major_slice(&v.as_slice()[..n * (j + 1)], n, j + 1);
            let beta = orthogonalise(basis, &mut w, &mut hcol[..=j], &mut tmp);
            h.view_mut((0, j), (j + 1, 1)).copy_from_slice(&hcol[..=j]);
            h[(j + 1, j)] = beta.unwrap_or(0.0);
            if let Some(b) = beta {
                let mut col = v.column_mut(j + 1);
                col.copy_from_slice(&w);
                col /= b;
            } else if j + 1 < n {
                // Invariant subspace: continue with a fresh random direction (h_{j+1,j} = 0).
                random_orthogonal(&mut v, j + 1, &mut rng, &mut w, &mut hcol, &mut tmp);
            }
        }
        let beta = h[(m, m - 1)];
        let g = h.view((0, 0), (m, m)).into_owned();
        let eig = projected_eigen(&g)?;
        let (s_re, s_im, u) = (&eig.0, &eig.1, &eig.2);
        let units = sorted_units(s_re, s_im);
        // Wanted set: the first units covering nev values (a split conjugate pair is kept whole).
        let (mut wanted_count, mut nwanted) = (0, 0);
        while wanted_count < nev && nwanted < units.len() {
            wanted_count += units[nwanted].len;
            nwanted += 1;
        }
        let done = units[..nwanted]
            .iter()
            .all(|un| ritz_estimate(u, un, beta) <= settings.tol * un.abs_mu);
        if done || restarts >= settings.max_restarts || m == n {
            let (eigenvalues, eigenvectors, est) =
                ritz_pairs(&v, &eig, beta, &units[..nwanted], sigma);
            let converged = est.iter().filter(|&&e| e <= settings.tol).count();
            return Ok(ArnoldiResult {
                eigenvalues,
                eigenvectors,
                residuals: est.clone(),
                residuals_exact: false,
                ritz_estimates: est,
                converged,
                restarts,
                operator_applications: ops,
            });
        }
        // Thick restart: keep about nev + (m - nev)/2 leading Ritz directions (Stewart 2001, sec. 3).
        let target = wanted_count.max(nev + (m - nev) / 2);
        let (mut keep, mut cnt) = (Vec::new(), 0);
        for un in &units {
            if cnt >= target || cnt + un.len > m - 1 {
                break;
            }
            keep.push(*un);
            cnt += un.len;
        }
        let y = orthonormal_ritz_basis(u, &keep);
        let kk = y.ncols();
        if kk == 0 {
            return Err(EigsError::ProjectedEigen(m));
        }
        let t = y.transpose() * &g * &y;
        let b = y.row(m - 1) * beta;
        // V_k <- V_m Y, v_{k+1} <- v_{m+1}.
        let newv = v.columns(0, m) * &y;
        v.columns_mut(0, kk).copy_from(&newv);
        v.as_mut_slice().copy_within(n * m..n * (m + 1), n * kk);
        h.fill(0.0);
        h.view_mut((0, 0), (kk, kk)).copy_from(&t);
        h.view_mut((kk, 0), (1, kk)).copy_from(&b);
        k = kk;
        restarts += 1;
    }
}

/// Orthonormal basis (MGS twice, dropping dependent columns) of the real Ritz directions in `keep`.
fn orthonormal_ritz_basis(u: &DMatrix<f64>, keep: &[Unit]) -> DMatrix<f64> {
    let m = u.nrows();
    let mut cols: Vec<DVector<f64>> = Vec::new();
    for un in keep {
        for c in un.col..un.col + un.len {
            let mut y = u.column(c).into_owned();
            let y0 = y.norm();
            for _ in 0..2 {
                for q in &cols {
                    let d = q.dot(&y);
                    y.axpy(-d, q, 1.0);
                }
            }
            let yn = y.norm();
            if yn > 1e-10 * y0 && yn > 0.0 {
                cols.push(y / yn);
            }
        }
    }
    if cols.is_empty() {
        DMatrix::zeros(m, 0)
    } else {
        DMatrix::from_columns(&cols)
    }
}

#[cfg(test)]
mod tests {
    use super::super::sparse::SparseMatrix;
    use super::*;
    use rand::rngs::ChaCha8Rng;
    use rand::{RngExt, SeedableRng};
    use rand_distr::{Distribution, StandardNormal};

    type Op = Box<dyn FnMut(&[f64], &mut [f64]) -> Result<(), String>>;
    type C = Complex<f64>;

    /// Real `A = V D V^{-1}`: lightly damped pairs (w log-spaced 10..1e5) and 8 real poles.
    fn synthetic(n: usize, seed: u64) -> (DMatrix<f64>, Vec<C>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (np, mut d, mut known) = ((n - 8) / 2, DMatrix::zeros(n, n), Vec::new());
        for p in 0..np {
            let w = 10.0 * 1e4f64.powf(p as f64 / (np - 1) as f64);
            let z = rng.random_range(0.005..0.05);
            let (a, b, k) = (-z * w, w * (1.0 - z * z).sqrt(), 2 * p);
            (d[(k, k)], d[(k + 1, k + 1)], d[(k, k + 1)], d[(k + 1, k)]) = (a, a, b, -b);
            known.extend([C::new(a, b), C::new(a, -b)]);
        }
        for r in 2 * np..n {
            d[(r, r)] = -15.0 * 4f64.powi((r - 2 * np) as i32);
            known.push(d[(r, r)].into());
        }
        let v = DMatrix::<f64>::from_fn(n, n, |_, _| StandardNormal.sample(&mut rng));
        let vinv = v.clone().try_inverse().expect("random V is invertible");
        (&v * d * vinv, known)
    }

    fn nearest(known: &[C], sigma: f64, k: usize) -> Vec<C> {
        let mut s = known.to_vec();
        s.sort_by(|a, b| (a - sigma).norm().total_cmp(&(b - sigma).norm()));
        s.truncate(k);
        s
    }

    /// Largest relative distance from a computed eigenvalue to the nearest wanted one.
    fn worst_error(got: &[C], want: &[C]) -> f64 {
        let rel = |l: C| move |w: &C| (l - w).norm() / w.norm();
        let dist = |&l: &C| want.iter().map(rel(l)).fold(f64::INFINITY, f64::min);
        got.iter().map(dist).fold(0.0, f64::max)
    }

    fn dense_shift_invert(a: &DMatrix<f64>, sigma: f64) -> Op {
        let lu = (a - DMatrix::<f64>::identity(a.nrows(), a.nrows()) * sigma).lu();
        Box::new(move |x, y| {
            let sol = lu.solve(&DVector::from_column_slice(x)).ok_or("singular")?;
            y.copy_from_slice(sol.as_slice());
            Ok(())
        })
    }

    fn dense_eigenvalues(a: &DMatrix<f64>) -> Vec<C> {
        super::super::eigenpairs(a).expect("dense evd").0
    }

    #[test]
    fn synthetic_400_nearest_twelve() {
        let (a, known) = synthetic(400, 7);
        for sigma in [0.0, -40.0, 5.0] {
            let apply_a = |x: &[f64], y: &mut [f64]| -> Result<(), String> {
                y.copy_from_slice((&a * DVector::from_column_slice(x)).as_slice());
                Ok(())
            };
            let (inv, s) = (dense_shift_invert(&a, sigma), ArnoldiSettings::new(12));
            let res = eigs_shift_invert_with_residuals(400, sigma, inv, apply_a, &s).expect("eigs");
            let k = res.eigenvalues.len();
            assert!(res.all_converged() && k >= 12 && res.residuals_exact);
            let err = worst_error(&res.eigenvalues, &nearest(&known, sigma, k));
            let maxres = res.residuals.iter().cloned().fold(0.0, f64::max);
            assert!(
                err < 1e-9 && maxres < 1e-8,
                "error {err}, residual {maxres}"
            );
            let unit = |c| (res.eigenvectors.column(c).norm() - 1.0).abs() < 1e-12;
            assert!((0..k).all(unit));
        }
    }

    /// Random tridiagonal entries `(row, col, value)`.
    fn tridiagonal(n: usize, seed: u64) -> Vec<(usize, usize, f64)> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut t = Vec::new();
        for i in 0..n {
            let d = -1.0 - (i as f64) * 0.05 + rng.random_range(-0.5..0.5);
            t.push((i, i, d));
            if i + 1 < n {
                t.push((i, i + 1, rng.random_range(-1.0..1.0)));
                t.push((i + 1, i, rng.random_range(-1.0..1.0)));
            }
        }
        t
    }

    fn sparse(n: usize, t: &[(usize, usize, f64)]) -> SparseMatrix {
        SparseMatrix::from_triplets(n, t).expect("in range")
    }

    fn sparse_run(
        n: usize,
        t: &[(usize, usize, f64)],
        sigma: f64,
        settings: &ArnoldiSettings,
    ) -> ArnoldiResult {
        let mut shifted = t.to_vec();
        shifted.extend((0..n).map(|i| (i, i, -sigma)));
        let lu = sparse(n, &shifted).factor().expect("nonsingular");
        let apply_inv = |x: &[f64], y: &mut [f64]| {
            y.copy_from_slice(x);
            lu.solve_in_place(y)
        };
        let a = sparse(n, t);
        let apply_a = |x: &[f64], y: &mut [f64]| a.mul_vec(x, y);
        eigs_shift_invert_with_residuals(n, sigma, apply_inv, apply_a, settings).expect("eigs")
    }

    #[test]
    fn tridiagonal_matches_dense_faer_and_is_deterministic() {
        let (t, sigma) = (tridiagonal(300, 11), -3.0);
        let res = sparse_run(300, &t, sigma, &ArnoldiSettings::new(10));
        let (vals, vecs) = (&res.eigenvalues, &res.eigenvectors);
        let want = nearest(
            &dense_eigenvalues(&sparse(300, &t).to_dense()),
            sigma,
            vals.len(),
        );
        assert!(res.all_converged() && worst_error(vals, &want) < 1e-10);
        assert!(vals.iter().any(|l| l.im != 0.0), "want complex pairs");
        assert!(res.residuals.iter().all(|&r| r < 1e-9));
        // Conjugate partners are adjacent, `Im > 0` first, with conjugate vectors.
        for c in (0..vals.len() - 1).filter(|&c| vals[c].im > 0.0) {
            assert_eq!(vals[c + 1], vals[c].conj());
            assert_eq!(vecs.column(c + 1), vecs.column(c).map(|z| z.conj()));
        }
        // Two runs are bit-identical.
        let again = sparse_run(300, &t, sigma, &ArnoldiSettings::new(10));
        assert_eq!((vals, vecs), (&again.eigenvalues, &again.eigenvectors));
        assert_eq!(res.ritz_estimates, again.ritz_estimates);
        assert_eq!(res.operator_applications, again.operator_applications);
    }

    #[test]
    fn many_thick_restarts_with_small_krylov_space() {
        let t = tridiagonal(300, 5);
        let s = ArnoldiSettings {
            nev: 6,
            krylov_dim: Some(10),
            tol: 1e-10,
            max_restarts: 300,
        };
        let res = sparse_run(300, &t, 0.0, &s);
        let want = nearest(
            &dense_eigenvalues(&sparse(300, &t).to_dense()),
            0.0,
            res.eigenvalues.len(),
        );
        assert!(res.all_converged() && res.restarts > 3);
        assert!(worst_error(&res.eigenvalues, &want) < 1e-9);
        // Too few restarts: a partial result, not an error.
        let part = sparse_run(
            300,
            &t,
            0.0,
            &ArnoldiSettings {
                max_restarts: 0,
                ..s
            },
        );
        assert!(part.restarts == 0 && part.converged <= part.eigenvalues.len());
    }

    #[test]
    fn double_eigenvalues_of_symmetric_copies() {
        // blockdiag(B, B) has only double eigenvalues (an isotropic rotor at standstill). A
        // single-vector Krylov space sees the second copy only through rounding; the fixed
        // start vector makes this reproducible, and the test guards against regressions.
        let nb = 200;
        let b = DMatrix::<f64>::from_fn(nb, nb, |i, j| match j as isize - i as isize {
            0 => -0.01 * (i as f64 + 1.0),
            1 => 0.5 * (i as f64 + 1.0),
            -1 => -0.5 * j as f64 - 0.5,
            _ => 0.0,
        });
        let mut a = DMatrix::<f64>::zeros(2 * nb, 2 * nb);
        a.view_mut((0, 0), (nb, nb)).copy_from(&b);
        a.view_mut((nb, nb), (nb, nb)).copy_from(&b);
        let inv = dense_shift_invert(&a, 0.0);
        let res = eigs_shift_invert(2 * nb, 0.0, inv, &ArnoldiSettings::new(8)).expect("eigs");
        let want = nearest(&dense_eigenvalues(&b), 0.0, 4);
        assert!(res.all_converged());
        for (k, lam) in res.eigenvalues.iter().enumerate() {
            let w = want[2 * (k / 4) + (k % 2)]; // pair 1, its copy, pair 2, its copy
            assert!((lam - w).norm() < 1e-10 * w.norm(), "{k}: {lam} vs {w}");
        }
    }

    #[test]
    fn repeated_eigenvalues_and_full_space() {
        // Five distinct values of multiplicity 10: the Krylov space becomes invariant early.
        let diag: Vec<f64> = (0..50).map(|i| -1.0 - (i % 5) as f64).collect();
        let inv = |x: &[f64], y: &mut [f64]| -> Result<(), String> {
            (0..50).for_each(|i| y[i] = x[i] / (diag[i] + 0.5));
            Ok(())
        };
        let s = ArnoldiSettings {
            nev: 4,
            krylov_dim: Some(20),
            ..Default::default()
        };
        let res = eigs_shift_invert(50, -0.5, inv, &s).expect("eigs");
        assert!(res.all_converged() && res.eigenvalues.iter().all(|l| (l + 1.0).norm() < 1e-10));
        // Full space (m = n): exact after one pass.
        let inv = |x: &[f64], y: &mut [f64]| -> Result<(), String> {
            (0..10).for_each(|i| y[i] = -x[i] / (i as f64 + 1.0));
            Ok(())
        };
        let res = eigs_shift_invert(10, 0.0, inv, &ArnoldiSettings::new(3)).expect("eigs");
        let want = [C::from(-1.0), C::from(-2.0), C::from(-3.0)];
        assert!(worst_error(&res.eigenvalues, &want) < 1e-12);
    }

    #[test]
    fn invalid_input_and_operator_failure() {
        let run = |n, sigma, s: ArnoldiSettings, mut op: Op| {
            eigs_shift_invert(n, sigma, |x: &[f64], y: &mut [f64]| op(x, y), &s).err()
        };
        let id = || -> Op {
            Box::new(|x, y| {
                y.copy_from_slice(x);
                Ok(())
            })
        };
        let s = |nev, krylov_dim| ArnoldiSettings {
            nev,
            krylov_dim,
            ..Default::default()
        };
        assert!(matches!(
            run(10, 0.0, s(0, None), id()),
            Some(EigsError::ZeroNev)
        ));
        assert!(matches!(
            run(10, 0.0, s(10, None), id()),
            Some(EigsError::NevTooLarge(..))
        ));
        for m in [11, 101] {
            let e = run(100, 0.0, s(10, Some(m)), id());
            assert!(matches!(e, Some(EigsError::InvalidKrylovDim(_))));
        }
        let e = run(
            100,
            0.0,
            ArnoldiSettings {
                tol: f64::NAN,
                ..s(2, None)
            },
            id(),
        );
        assert!(matches!(e, Some(EigsError::InvalidTolerance(_))));
        let e = run(100, f64::INFINITY, s(2, None), id());
        assert!(matches!(e, Some(EigsError::InvalidShift(_))));
        let mut calls = 0;
        let failing: Op = Box::new(move |x, y| {
            calls += 1;
            y.copy_from_slice(x);
            if calls > 3 {
                Err("factorisation lost".into())
            } else {
                Ok(())
            }
        });
        match run(100, 0.0, s(2, None), failing) {
            Some(EigsError::Operator(e)) => assert_eq!(e.to_string(), "factorisation lost"),
            other => panic!("unexpected {other:?}"),
        }
        let nan: Op = Box::new(|_, y| {
            y.fill(f64::NAN);
            Ok(())
        });
        assert!(matches!(
            run(100, 0.0, s(2, None), nan),
            Some(EigsError::NonFinite)
        ));
    }
}
