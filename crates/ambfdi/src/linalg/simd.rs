//! The 2- and 3-element Householder reflectors of the Francis double-shift QR sweep
//! (`schur.rs`, LAPACK `dlahqr`) and their column kernels, compiled for AVX-512F and AVX2 with
//! run-time dispatch. This is the only module of `linalg` allowed `unsafe` code.
//!
//! # Safety argument
//!
//! The only `unsafe` operations are the two calls in [`vertical_chunk`] of functions compiled with
//! `#[target_feature(enable = "avx512f")]` and `#[target_feature(enable = "avx2")]`. Calling such
//! a function is undefined behaviour only on a CPU without that feature, and each call is guarded
//! by `is_x86_feature_detected!` for exactly that feature immediately before it (on other
//! architectures the calls are not compiled). No raw pointer is dereferenced anywhere: the
//! kernels index ordinary slices (split with `split_at_mut`), so every access is bounds-checked
//! by Rust; the parallel caller hands each task its own disjoint row ranges as separate `&mut`
//! slices ([`ChunkColumns::Pieces`]), so no two tasks can alias. The kernels perform elementwise multiplications and additions only (no reductions, and
//! Rust does not contract them into FMAs), so every path gives the same bits.

/// One reflector `I - t1 [1 v2 v3]^T [1 v2 v3]` acting on rows (or columns) `k..k+nr`, `nr` 2 or 3.
#[derive(Clone, Copy)]
pub(super) struct Reflector {
    pub k: usize,
    pub nr: usize,
    pub v2: f64,
    pub v3: f64,
    pub t1: f64,
}

impl Reflector {
    /// Applies the reflector to entries `k..k+nr` of one contiguous vector.
    #[inline(always)]
    pub fn apply(&self, x: &mut [f64]) {
        let (t1, v2, v3) = (self.t1, self.v2, self.v3);
        let k = self.k;
        if self.nr == 3 {
            let sum = x[k] + v2 * x[k + 1] + v3 * x[k + 2];
            x[k] -= sum * t1;
            x[k + 1] -= sum * (t1 * v2);
            x[k + 2] -= sum * (t1 * v3);
        } else {
            let sum = x[k] + v2 * x[k + 1];
            x[k] -= sum * t1;
            x[k + 1] -= sum * (t1 * v2);
        }
    }
}

/// The reflector from the right on three column segments of equal length.
#[inline(always)]
pub(super) fn cols3(c0: &mut [f64], c1: &mut [f64], c2: &mut [f64], r: &Reflector) {
    let (t1, v2, v3) = (r.t1, r.v2, r.v3);
    let (t2, t3) = (t1 * v2, t1 * v3);
    for ((x0, x1), x2) in c0.iter_mut().zip(c1.iter_mut()).zip(c2.iter_mut()) {
        let sum = *x0 + v2 * *x1 + v3 * *x2;
        *x0 -= sum * t1;
        *x1 -= sum * t2;
        *x2 -= sum * t3;
    }
}

/// The reflector from the right on two column segments of equal length.
#[inline(always)]
pub(super) fn cols2(c0: &mut [f64], c1: &mut [f64], r: &Reflector) {
    let (t1, v2) = (r.t1, r.v2);
    let t2 = t1 * v2;
    for (x0, x1) in c0.iter_mut().zip(c1.iter_mut()) {
        let sum = *x0 + v2 * *x1;
        *x0 -= sum * t1;
        *x1 -= sum * t2;
    }
}

/// Rows `r0..r1` of the columns a chunk of reflector updates touches, in one of two layouts.
pub(super) enum ChunkColumns<'a, 'b> {
    /// `cols[c]` holds rows `r0..r1` of column `c0 + c` (one task of a parallel update).
    Pieces(&'a mut [&'b mut [f64]]),
    /// The whole column-major storage (columns of length `n`; one thread).
    Block(&'a mut [f64], usize),
}

impl ChunkColumns<'_, '_> {
    /// Rows `r0..r0 + len` of columns `c` and `c + 1` (`c >= c0`), disjoint slices.
    #[inline(always)]
    fn two(&mut self, c0: usize, r0: usize, c: usize, len: usize) -> (&mut [f64], &mut [f64]) {
        match self {
            ChunkColumns::Pieces(p) => {
                let (a, rest) = p[c - c0..].split_at_mut(1);
                (&mut a[0][..len], &mut rest[0][..len])
            }
            ChunkColumns::Block(d, n) => {
                let (a, rest) = d[c * *n..].split_at_mut(*n);
                (&mut a[r0..r0 + len], &mut rest[r0..r0 + len])
            }
        }
    }

    /// Rows `r0..r0 + len` of columns `c`, `c + 1` and `c + 2` (`c >= c0`), disjoint slices.
    #[inline(always)]
    fn three(
        &mut self,
        c0: usize,
        r0: usize,
        c: usize,
        len: usize,
    ) -> (&mut [f64], &mut [f64], &mut [f64]) {
        match self {
            ChunkColumns::Pieces(p) => {
                let (a, rest) = p[c - c0..].split_at_mut(1);
                let (b, rest) = rest.split_at_mut(1);
                (&mut a[0][..len], &mut b[0][..len], &mut rest[0][..len])
            }
            ChunkColumns::Block(d, n) => {
                let (a, rest) = d[c * *n..].split_at_mut(*n);
                let (b, rest) = rest.split_at_mut(*n);
                let rows = r0..r0 + len;
                (&mut a[rows.clone()], &mut b[rows.clone()], &mut rest[rows])
            }
        }
    }
}

/// Applies `refl` in order from the right to rows `r0..r1` (`full`) or `r0..min(r1, r.k + 1)`
/// of columns `r.k..r.k + r.nr` (all `>= c0`). Dispatched to AVX-512F or AVX2 code where the
/// CPU has it.
pub(super) fn vertical_chunk(
    cols: &mut ChunkColumns<'_, '_>,
    c0: usize,
    refl: &[Reflector],
    r0: usize,
    r1: usize,
    full: bool,
) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports AVX-512F (checked on the line above).
            return unsafe { vertical_chunk_avx512(cols, c0, refl, r0, r1, full) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked on the line above).
            return unsafe { vertical_chunk_avx2(cols, c0, refl, r0, r1, full) };
        }
    }
    vertical_chunk_impl(cols, c0, refl, r0, r1, full)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn vertical_chunk_avx512(
    cols: &mut ChunkColumns<'_, '_>,
    c0: usize,
    refl: &[Reflector],
    r0: usize,
    r1: usize,
    full: bool,
) {
    vertical_chunk_impl(cols, c0, refl, r0, r1, full)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn vertical_chunk_avx2(
    cols: &mut ChunkColumns<'_, '_>,
    c0: usize,
    refl: &[Reflector],
    r0: usize,
    r1: usize,
    full: bool,
) {
    vertical_chunk_impl(cols, c0, refl, r0, r1, full)
}

#[inline(always)]
fn vertical_chunk_impl(
    cols: &mut ChunkColumns<'_, '_>,
    c0: usize,
    refl: &[Reflector],
    r0: usize,
    r1: usize,
    full: bool,
) {
    for r in refl {
        let hi = if full { r1 } else { r1.min(r.k + 1) };
        if hi <= r0 {
            continue;
        }
        let len = hi - r0;
        if r.nr == 3 {
            let (a, b, c) = cols.three(c0, r0, r.k, len);
            cols3(a, b, c, r);
        } else {
            let (a, b) = cols.two(c0, r0, r.k, len);
            cols2(a, b, r);
        }
    }
}
