//! Real Schur decomposition `A = Z T Z^T`: blocked Householder Hessenberg reduction (faer), then
//! the Francis double-shift QR iteration of LAPACK `dlahqr` (Francis 1961; deflation test of
//! Ahues & Tisseur 1997), with the off-window updates of each sweep deferred and applied to
//! whole columns at once (same operations in the same order, better memory access).

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::evd::hessenberg::{hessenberg_in_place, hessenberg_in_place_scratch};
use faer::linalg::householder::{
    apply_block_householder_sequence_on_the_right_in_place_scratch,
    apply_block_householder_sequence_on_the_right_in_place_with_conj,
};
use faer::linalg::qr::no_pivoting::factor::recommended_block_size;
use faer::{Conj, Mat, MatMut, MatRef, Par};
use nalgebra::DMatrix;
use rayon::prelude::*;

use super::Parallelism;
use super::simd::{self, ChunkColumns, Reflector, cols2, cols3};

/// `dlahqr` exceptional-shift constants.
const KEXSH: usize = 10;
const DAT1: f64 = 0.75;
const DAT2: f64 = -0.4375;

/// Columns brought up to date at once by the lazy row operations of a sweep.
const LAZY_BLOCK: usize = 32;

/// Below this many deferred flops per sweep the updates run on one thread (tiny in tests,
/// so that the parallel paths are exercised).
const PAR_MIN_WORK: usize = if cfg!(test) { 1 << 10 } else { 1 << 22 };

/// Real Schur form `(Z, T)` with `A = Z T Z^T`; `None` when the QR iteration stalls. The
/// deferred updates of the QR sweeps run on `par`; the result does not depend on it.
pub(crate) fn real_schur(
    a: &DMatrix<f64>,
    par: Parallelism,
) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
    let n = a.nrows();
    let (mut h, mut z) = hessenberg(a);
    if !francis_qr(h.as_mut_slice(), z.as_mut_slice(), n, par) {
        return None;
    }
    Some((z, h))
}

/// `A = Q H Q^T` with `H` upper Hessenberg (faer's blocked reduction, sequential so the
/// result does not depend on the thread count).
fn hessenberg(a: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    let mut h = a.clone();
    let mut q = DMatrix::identity(n, n);
    if n < 3 {
        return (h, q);
    }
    let par = Par::Seq;
    let bs = recommended_block_size::<f64>(n - 1, n - 1);
    let mut factors = Mat::<f64>::zeros(bs, n - 1);
    let mut mem = MemBuffer::new(StackReq::any_of(&[
        hessenberg_in_place_scratch::<f64>(n, bs, par, Default::default()),
        apply_block_householder_sequence_on_the_right_in_place_scratch::<f64>(n - 1, bs, n - 1),
    ]));
    let stack = MemStack::new(&mut mem);
    hessenberg_in_place(
        MatMut::from_column_major_slice_mut(h.as_mut_slice(), n, n),
        factors.as_mut(),
        par,
        stack,
        Default::default(),
    );
    apply_block_householder_sequence_on_the_right_in_place_with_conj(
        MatRef::from_column_major_slice(h.as_slice(), n, n).submatrix(1, 0, n - 1, n - 1),
        factors.as_ref(),
        Conj::No,
        MatMut::from_column_major_slice_mut(q.as_mut_slice(), n, n).submatrix_mut(
            1,
            1,
            n - 1,
            n - 1,
        ),
        par,
        stack,
    );
    for j in 0..n {
        for i in j + 2..n {
            h[(i, j)] = 0.0;
        }
    }
    (h, q)
}

/// LAPACK `dlarfg` for `n <= 3`: returns `(beta, tau)` and overwrites `x` with `v[1..]`.
fn dlarfg(alpha: f64, x: &mut [f64]) -> (f64, f64) {
    let xnorm = x.iter().fold(0.0_f64, |s, v| s.hypot(*v));
    if xnorm == 0.0 {
        return (alpha, 0.0);
    }
    let mut alpha = alpha;
    let mut xnorm = xnorm;
    let mut beta = -alpha.hypot(xnorm).copysign(alpha);
    let safmin = f64::MIN_POSITIVE / f64::EPSILON;
    let mut knt = 0;
    while beta.abs() < safmin && knt < 20 {
        knt += 1;
        for v in x.iter_mut() {
            *v /= safmin;
        }
        alpha /= safmin;
        xnorm = x.iter().fold(0.0_f64, |s, v| s.hypot(*v));
        beta = -alpha.hypot(xnorm).copysign(alpha);
    }
    let tau = (beta - alpha) / beta;
    let scal = 1.0 / (alpha - beta);
    for v in x.iter_mut() {
        *v *= scal;
    }
    for _ in 0..knt {
        beta *= safmin;
    }
    (beta, tau)
}

/// Applies a sweep's reflectors from the left, in order, to whole columns (`data` holds
/// contiguous columns of length `n`): the deferred/lazy row operations. The reflectors chain
/// through each column, so `GROUP` independent columns are interleaved to hide that latency;
/// parallel over column chunks when the work is large (disjoint columns: deterministic).
fn apply_to_vectors(data: &mut [f64], n: usize, refl: &[Reflector], par: Parallelism) {
    if data.is_empty() || refl.is_empty() {
        return;
    }
    const GROUP: usize = 8;
    let run = |chunk: &mut [f64]| {
        for group in chunk.chunks_mut(GROUP * n) {
            for r in refl {
                for x in group.chunks_exact_mut(n) {
                    r.apply(x);
                }
            }
        }
    };
    let cols = data.len() / n;
    let work = cols * refl.len() * 6;
    if work < PAR_MIN_WORK || par.threads() == 1 {
        run(data);
    } else {
        let per = cols.div_ceil(2 * par.threads()).next_multiple_of(GROUP);
        data.par_chunks_mut(per * n).for_each(run);
    }
}

/// Applies a reflector from the right to columns `r.k..r.k+r.nr`, rows `lo..hi` (contiguous
/// column segments: vectorises over rows).
#[inline(always)]
fn apply_to_columns(a: &mut [f64], n: usize, r: &Reflector, lo: usize, hi: usize) {
    if lo >= hi {
        return;
    }
    let (c0, rest) = a[r.k * n..].split_at_mut(n);
    if r.nr == 3 {
        let (c1, rest) = rest.split_at_mut(n);
        cols3(&mut c0[lo..hi], &mut c1[lo..hi], &mut rest[lo..hi], r);
    } else {
        cols2(&mut c0[lo..hi], &mut rest[lo..hi], r);
    }
}

/// Rows per task of the deferred right-side (vertical) updates.
const ROW_CHUNK: usize = 64;

/// Applies a sweep's reflectors from the right, in order, to rows `0..n` (`full`, for `Z`)
/// or rows `0..=k` (for `H`: the part above each bulge) of columns `k..k+nr`; row chunks
/// keep the touched columns in cache and run in parallel (disjoint rows: deterministic).
fn apply_vertical(a: &mut [f64], n: usize, refl: &[Reflector], full: bool, par: Parallelism) {
    let (Some(c0), Some(kmax), Some(c1)) = (
        refl.iter().map(|r| r.k).min(),
        refl.iter().map(|r| r.k).max(),
        refl.iter().map(|r| r.k + r.nr).max(),
    ) else {
        return;
    };
    let rows = if full { n } else { kmax + 1 };
    let chunks = rows.div_ceil(ROW_CHUNK);
    let bounds = |chunk: usize| (chunk * ROW_CHUNK, ((chunk + 1) * ROW_CHUNK).min(rows));
    let work = rows * refl.len() * 6;
    if work < PAR_MIN_WORK || chunks < 2 || par.threads() == 1 {
        let mut block = ChunkColumns::Block(a, n);
        for chunk in 0..chunks {
            let (r0, r1) = bounds(chunk);
            simd::vertical_chunk(&mut block, c0, refl, r0, r1, full);
        }
        return;
    }
    // chunk c owns rows c*ROW_CHUNK.. of the columns c0..c1 the reflectors touch
    let mut pieces: Vec<Vec<&mut [f64]>> =
        (0..chunks).map(|_| Vec::with_capacity(c1 - c0)).collect();
    for col in a[c0 * n..c1 * n].chunks_exact_mut(n) {
        for (piece, rows_of_chunk) in pieces.iter_mut().zip(col[..rows].chunks_mut(ROW_CHUNK)) {
            piece.push(rows_of_chunk);
        }
    }
    pieces.par_iter_mut().enumerate().for_each(|(chunk, cols)| {
        let (r0, r1) = bounds(chunk);
        simd::vertical_chunk(&mut ChunkColumns::Pieces(cols), c0, refl, r0, r1, full);
    });
}

/// The active block's lower end: the largest `k` in `l+1..=i` whose sub-diagonal `h[k, k-1]`
/// is negligible (`l` if none), by the test of Ahues & Tisseur (1997) as in `dlahqr`.
fn deflation_point(h: &[f64], n: usize, l: usize, i: usize) -> usize {
    let ulp = f64::EPSILON;
    let smlnum = f64::MIN_POSITIVE * (n as f64 / ulp);
    let at = |i: usize, j: usize| i + j * n;
    let mut k = i;
    while k > l {
        let hk = h[at(k, k - 1)].abs();
        if hk <= smlnum {
            break;
        }
        let mut tst = h[at(k - 1, k - 1)].abs() + h[at(k, k)].abs();
        if tst == 0.0 {
            if k >= 2 {
                tst += h[at(k - 1, k - 2)].abs();
            }
            if k + 1 < n {
                tst += h[at(k + 1, k)].abs();
            }
        }
        if hk <= ulp * tst {
            let hu = h[at(k - 1, k)].abs();
            let (ab, ba) = (hk.max(hu), hk.min(hu));
            let hkk = h[at(k, k)].abs();
            let dd = (h[at(k - 1, k - 1)] - h[at(k, k)]).abs();
            let (aa, bb) = (hkk.max(dd), hkk.min(dd));
            let s = aa + ab;
            if ba * (ab / s) <= smlnum.max(ulp * (bb * (aa / s))) {
                break;
            }
        }
        k -= 1;
    }
    k
}

/// The two shifts `(rt1r, rt1i, rt2r, rt2i)` of a sweep on rows `l..=i`: the eigenvalues of the
/// trailing 2x2 block, or `dlahqr`'s exceptional shifts every `KEXSH` sweeps without deflation.
fn shifts(h: &[f64], n: usize, l: usize, i: usize, kdefl: usize) -> (f64, f64, f64, f64) {
    let at = |i: usize, j: usize| i + j * n;
    let (h11, h12, h21, h22) = if kdefl.is_multiple_of(2 * KEXSH) {
        let s = h[at(i, i - 1)].abs() + h[at(i - 1, i - 2)].abs();
        let h11 = DAT1 * s + h[at(i, i)];
        (h11, DAT2 * s, s, h11)
    } else if kdefl.is_multiple_of(KEXSH) {
        let s = h[at(l + 1, l)].abs() + h[at(l + 2, l + 1)].abs();
        let h11 = DAT1 * s + h[at(l, l)];
        (h11, DAT2 * s, s, h11)
    } else {
        (
            h[at(i - 1, i - 1)],
            h[at(i - 1, i)],
            h[at(i, i - 1)],
            h[at(i, i)],
        )
    };
    let s = h11.abs() + h12.abs() + h21.abs() + h22.abs();
    if s == 0.0 {
        return (0.0, 0.0, 0.0, 0.0);
    }
    let (h11, h12, h21, h22) = (h11 / s, h12 / s, h21 / s, h22 / s);
    let tr = (h11 + h22) / 2.0;
    let det = (h11 - tr) * (h22 - tr) - h12 * h21;
    let rtdisc = det.abs().sqrt();
    if det >= 0.0 {
        (tr * s, rtdisc * s, tr * s, -rtdisc * s)
    } else {
        let (a1, a2) = (tr + rtdisc, tr - rtdisc);
        let r = if (a1 - h22).abs() <= (a2 - h22).abs() {
            a1 * s
        } else {
            a2 * s
        };
        (r, 0.0, r, 0.0)
    }
}

/// Where the sweep starts: the largest `m` in `l..=i-2` after two consecutive small
/// sub-diagonal elements, and the first column `v` of `(H - s1 I)(H - s2 I)` there (`dlahqr`).
fn sweep_start(
    h: &[f64],
    n: usize,
    l: usize,
    i: usize,
    (rt1r, rt1i, rt2r, rt2i): (f64, f64, f64, f64),
) -> (usize, [f64; 3]) {
    let at = |i: usize, j: usize| i + j * n;
    let mut m = i - 2;
    let mut v = [0.0; 3];
    loop {
        let hmm = h[at(m, m)];
        let h21s = h[at(m + 1, m)];
        let s = (hmm - rt2r).abs() + rt2i.abs() + h21s.abs();
        let h21s = h21s / s;
        v[0] = h21s * h[at(m, m + 1)] + (hmm - rt1r) * ((hmm - rt2r) / s) - rt1i * (rt2i / s);
        v[1] = h21s * (hmm + h[at(m + 1, m + 1)] - rt1r - rt2r);
        v[2] = h21s * h[at(m + 2, m + 1)];
        let s = v[0].abs() + v[1].abs() + v[2].abs();
        for x in v.iter_mut() {
            *x /= s;
        }
        if m == l {
            return (m, v);
        }
        let h00 = h[at(m, m - 1)].abs() * (v[1].abs() + v[2].abs());
        let h01 = v[0].abs() * (h[at(m - 1, m - 1)].abs() + hmm.abs() + h[at(m + 1, m + 1)].abs());
        if h00 <= f64::EPSILON * h01 {
            return (m, v);
        }
        m -= 1;
    }
}

/// One double-shift sweep chasing the bulge on rows/columns `m..=i` of the active block `l..=i`
/// (Francis 1961, `dlahqr`); the off-window updates and `Z` are deferred to whole columns.
fn sweep(
    h: &mut [f64],
    z: &mut [f64],
    n: usize,
    (l, m, i): (usize, usize, usize),
    mut v: [f64; 3],
    refl: &mut Vec<Reflector>,
    par: Parallelism,
) {
    let at = |i: usize, j: usize| i + j * n;
    refl.clear();
    // lazy row operations: columns < cur_end have all reflectors of this sweep applied,
    // columns >= cur_end none; a block is brought up to date just before the bulge
    // (and the column operations) reach it
    let mut cur_end = m;
    for k in m..i {
        let nr = 3.min(i - k + 1);
        if cur_end < (k + 3).min(i + 1) {
            let new_end = (cur_end + LAZY_BLOCK).max(k + 3).min(i + 1);
            apply_to_vectors(&mut h[cur_end * n..new_end * n], n, refl, par);
            cur_end = new_end;
        }
        if k > m {
            for (t, x) in v.iter_mut().enumerate().take(nr) {
                *x = h[at(k + t, k - 1)];
            }
        }
        let (beta, t1) = dlarfg(v[0], &mut v[1..nr]);
        v[0] = beta;
        if k > m {
            h[at(k, k - 1)] = beta;
            h[at(k + 1, k - 1)] = 0.0;
            if k + 1 < i {
                h[at(k + 2, k - 1)] = 0.0;
            }
        } else if m > l {
            h[at(k, k - 1)] *= 1.0 - t1;
        }
        let r = Reflector {
            k,
            nr,
            v2: v[1],
            v3: if nr == 3 { v[2] } else { 0.0 },
            t1,
        };
        // rows k..k+nr, current columns k..cur_end (the rest later, in blocks)
        for j in k..cur_end {
            r.apply(&mut h[j * n..(j + 1) * n]);
        }
        // columns k..k+nr: rows k+1..=min(k+3, i) now (read by the next row
        // operations); rows 0..=k are deferred (see `apply_vertical`)
        let rmax = if nr == 3 { (k + 3).min(i) } else { i };
        apply_to_columns(h, n, &r, k + 1, rmax + 1);
        refl.push(r);
    }
    // deferred: columns not yet current (incl. right of the window), the rows 0..=k
    // above each bulge, and Z
    apply_to_vectors(&mut h[cur_end * n..], n, refl, par);
    apply_vertical(h, n, refl, false, par);
    apply_vertical(z, n, refl, true, par);
}

/// Francis double-shift QR on the Hessenberg `h` (`n x n`, column-major), accumulating into
/// `z` (column-major), LAPACK `dlahqr` with `wantt = wantz = true`. Returns `false` on stagnation.
fn francis_qr(h: &mut [f64], z: &mut [f64], n: usize, par: Parallelism) -> bool {
    if n <= 1 {
        return true;
    }
    let itmax = 30 * n.max(10);
    let mut kdefl = 0usize;
    let mut i = n - 1;
    let mut refl: Vec<Reflector> = Vec::with_capacity(n);
    loop {
        let mut l = 0usize;
        let mut converged = false;
        for _ in 0..=itmax {
            l = deflation_point(h, n, l, i);
            if l > 0 {
                h[l + (l - 1) * n] = 0.0;
            }
            if l + 1 >= i {
                converged = true;
                break;
            }
            kdefl += 1;
            let (m, v) = sweep_start(h, n, l, i, shifts(h, n, l, i, kdefl));
            sweep(h, z, n, (l, m, i), v, &mut refl, par);
        }
        if !converged {
            return false;
        }
        kdefl = 0;
        if l <= 1 {
            return true;
        }
        i = l - 1;
    }
}

#[cfg(test)]
mod tests {
    use super::super::testutil::{random_stable, rotor_like};
    use super::*;

    fn check(a: &DMatrix<f64>) {
        let n = a.nrows();
        let (z, t) = real_schur(a, Parallelism::CurrentPool).expect("converges");
        let rec = (&z * &t * z.transpose() - a).norm() / a.norm().max(f64::MIN_POSITIVE);
        let orth = (z.transpose() * &z - DMatrix::identity(n, n)).norm();
        assert!(
            rec < 100.0 * n as f64 * f64::EPSILON,
            "n={n}: ||A - Z T Z^T|| = {rec:e}"
        );
        assert!(
            orth < 100.0 * n as f64 * f64::EPSILON,
            "n={n}: orthogonality {orth:e}"
        );
        for j in 0..n {
            for i in j + 2..n {
                assert_eq!(t[(i, j)], 0.0);
            }
            if j + 2 < n {
                assert!(
                    t[(j + 1, j)] == 0.0 || t[(j + 2, j + 1)] == 0.0,
                    "not quasi-triangular"
                );
            }
        }
    }

    #[test]
    fn decomposes_random_rotor_and_special_matrices() {
        for n in [1usize, 2, 3, 5, 17, 80] {
            check(&random_stable(n, 60 + n as u64));
        }
        check(&rotor_like(60, 61).0);
        let mut cyc = DMatrix::zeros(6, 6);
        for i in 0..6 {
            cyc[((i + 1) % 6, i)] = 1.0;
        }
        check(&cyc);
        check(&DMatrix::zeros(4, 4));
        check(&DMatrix::from_fn(
            5,
            5,
            |i, j| if j >= i { 1.0 } else { 0.0 },
        ));
        check(&DMatrix::from_fn(7, 7, |i, j| {
            ((i + 2 * j) % 5) as f64 - 2.0
        }));
    }

    #[test]
    fn bitwise_identical_across_thread_counts() {
        let a = random_stable(150, 77);
        let run = |t: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .unwrap()
                .install(|| real_schur(&a, Parallelism::CurrentPool).unwrap())
        };
        let r1 = run(1);
        let seq = real_schur(&a, Parallelism::Sequential).unwrap();
        assert!(
            r1.0 == seq.0 && r1.1 == seq.1,
            "Schur differs when sequential"
        );
        for t in [2, 3] {
            let rt = run(t);
            assert!(
                r1.0 == rt.0 && r1.1 == rt.1,
                "Schur differs with {t} threads"
            );
        }
    }
}
