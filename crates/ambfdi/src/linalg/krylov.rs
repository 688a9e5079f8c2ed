//! Krylov-basis helpers of the shift-invert Arnoldi driver (`arnoldi.rs`): classical
//! Gram-Schmidt with DGKS re-orthogonalisation (Daniel, Gragg, Kaufman & Stewart 1976) on
//! faer's matrix-vector products (sequential), and deterministic random start vectors.

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use nalgebra::DMatrix;

/// `y = V x` for a tall basis view (faer GEMV, sequential).
pub(super) fn gemv(v: MatRef<'_, f64>, x: &[f64], y: &mut [f64]) {
    let xm = MatRef::from_column_major_slice(x, v.ncols(), 1);
    let ym = MatMut::from_column_major_slice_mut(y, v.nrows(), 1);
    matmul(ym, Accum::Replace, v, xm, 1.0, Par::Seq);
}

/// One DGKS-corrected pass of classical Gram–Schmidt: `h += V^T w`, `w -= V V^T w`; returns `||w||`.
fn cgs_pass(v: MatRef<'_, f64>, w: &mut [f64], h: &mut [f64], tmp: &mut [f64]) -> f64 {
    let k = v.ncols();
    let wm = MatRef::from_column_major_slice(&*w, v.nrows(), 1);
    let tm = MatMut::from_column_major_slice_mut(&mut tmp[..k], k, 1);
    matmul(tm, Accum::Replace, v.transpose(), wm, 1.0, Par::Seq);
    let tr = MatRef::from_column_major_slice(&tmp[..k], k, 1);
    let wm = MatMut::from_column_major_slice_mut(w, v.nrows(), 1);
    matmul(wm, Accum::Add, v, tr, -1.0, Par::Seq);
    for (hi, ti) in h.iter_mut().zip(&tmp[..k]) {
        *hi += ti;
    }
    norm(w)
}

/// Orthogonalises `w` against `v` by CGS2 with a DGKS third pass; `None` if `w` is (numerically) in span(`v`) (Daniel, Gragg, Kaufman, Stewart 1976).
pub(super) fn orthogonalise(
    v: MatRef<'_, f64>,
    w: &mut [f64],
    h: &mut [f64],
    tmp: &mut [f64],
) -> Option<f64> {
    h.fill(0.0);
    let w0 = norm(w);
    if w0 == 0.0 {
        return None;
    }
    let mut prev = w0;
    for pass in 0..3 {
        let now = cgs_pass(v, w, h, tmp);
        if pass >= 1 && now >= std::f64::consts::FRAC_1_SQRT_2 * prev {
            return Some(now);
        }
        if now <= f64::EPSILON * w0 {
            return None;
        }
        prev = now;
    }
    None
}

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|a| a * a).sum::<f64>().sqrt()
}

/// Deterministic SplitMix64 start/restart vectors in `[-1, 1)` (Steele, Lea, Flood 2014).
pub(super) struct SplitMix(pub(super) u64);

impl SplitMix {
    pub(super) fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 * (2.0 / (1u64 << 53) as f64) - 1.0
    }
}

/// Fixed seed so that runs are reproducible.
pub(super) const SEED: u64 = 0x5EED_A4B0_F011_2024;

/// Writes into column `j` of `v` a random unit vector orthogonal to columns `0..j` (ARPACK `dgetv0`).
pub(super) fn random_orthogonal(
    v: &mut DMatrix<f64>,
    j: usize,
    rng: &mut SplitMix,
    w: &mut [f64],
    hcol: &mut [f64],
    tmp: &mut [f64],
) {
    let n = v.nrows();
    for _ in 0..5 {
        w.iter_mut().for_each(|x| *x = rng.next_f64());
        let basis = MatRef::from_column_major_slice(&v.as_slice()[..n * j], n, j);
        if let Some(b) = orthogonalise(basis, w, &mut hcol[..j], tmp) {
            let s = 1.0 / b;
            let dst = &mut v.as_mut_slice()[j * n..(j + 1) * n];
            for (d, &x) in dst.iter_mut().zip(w.iter()) {
                *d = x * s;
            }
            return;
        }
    }
    v.column_mut(j).fill(0.0);
}
