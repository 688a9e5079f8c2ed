//! Quasi-triangular stage of Bartels & Stewart (1972): `T Y + Y T^T = C` for the real Schur
//! factor `T` (1x1/2x2 diagonal blocks), blocked by column panels with faer matmul updates.

use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{BlockStructure, matmul as tri_matmul};
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, MatMut, MatRef};
use nalgebra::DMatrix;

use super::Parallelism;
use super::faer_bridge::{mirror_upper, view};

/// `dst += alpha * lhs * rhs`; sequential when `dst` is a single row or column, since faer's
/// parallel matrix-vector product splits the inner dimension (thread-count dependent sums).
fn gemm_add(
    dst: MatMut<'_, f64>,
    lhs: MatRef<'_, f64>,
    rhs: MatRef<'_, f64>,
    alpha: f64,
    par: Parallelism,
) {
    let p = if dst.nrows() <= 1 || dst.ncols() <= 1 {
        faer::Par::Seq
    } else {
        par.faer()
    };
    matmul(dst, Accum::Add, lhs, rhs, alpha, p);
}

/// Column-panel width of the blocked triangular solve (also the row-block height).
const NB: usize = 64;

/// Solves the quasi-triangular Lyapunov equation `T Y + Y T^T = C` in place (`C` symmetric);
/// blocked column sweep from the last panel, Bartels & Stewart (1972), with faer matmul updates.
pub(crate) fn solve_quasi_triangular(
    t: &DMatrix<f64>,
    atoms: &[usize],
    w: &mut DMatrix<f64>,
    par: Parallelism,
) {
    let n = t.nrows();
    if n == 0 {
        return;
    }
    // panel boundaries (indices into `atoms`) of about equal width <= NB + 1, so that no
    // panel is narrow (a one-column panel would turn the updates into matrix-vector products)
    let width = n.div_ceil(n.div_ceil(NB));
    let mut panels = vec![0usize];
    for (k, &s) in atoms.iter().enumerate().skip(1) {
        let last = atoms[*panels.last().unwrap_or(&0)];
        if s - last >= width || k == atoms.len() - 1 {
            panels.push(k);
        }
    }
    let ts = t.as_slice();
    let tv = view(t);
    let mut buf = vec![0.0; (NB + 2) * (NB + 2)];
    let mut diag = vec![0.0; (NB + 2) * (NB + 2)];
    for pk in (0..panels.len() - 1).rev() {
        let (ka, kb) = (panels[pk], panels[pk + 1]);
        let (k0, k1) = (atoms[ka], atoms[kb]);
        let kw = k1 - k0;
        let katoms = &atoms[ka..=kb];
        // diagonal block: T_KK Y + Y T_KK^T = W_KK (symmetric; the upper triangle is current)
        let s = &mut diag[..kw * kw];
        for j in 0..kw {
            for i in 0..kw {
                let (r, c) = if i <= j { (i, j) } else { (j, i) };
                s[i + j * kw] = w[(k0 + r, k0 + c)];
            }
        }
        lyapunov_small(ts, n, katoms, s);
        for j in 0..kw {
            for i in 0..kw {
                w[(k0 + i, k0 + j)] = s[i + j * kw];
            }
        }
        if k0 == 0 {
            continue;
        }
        let (left, right) = w.as_mut_slice().split_at_mut(k0 * n);
        let mut x = MatMut::from_column_major_slice_with_stride_mut(right, k0, kw, n);
        // W[0:k0, K] -= T[0:k0, K] Y_KK
        let skk = MatRef::from_column_major_slice(&diag[..kw * kw], kw, kw);
        let t1k = tv.submatrix(0, k0, k0, kw);
        gemm_add(x.rb_mut(), t1k, skk, -1.0, par);
        // T11 X + X T_KK^T = W[0:k0, K], row blocks from the bottom
        for pi in (0..pk).rev() {
            let (ia, ib) = (panels[pi], panels[pi + 1]);
            let (i0, i1) = (atoms[ia], atoms[ib]);
            let iw = i1 - i0;
            let b = &mut buf[..iw * kw];
            for j in 0..kw {
                for i in 0..iw {
                    b[i + j * iw] = x[(i0 + i, j)];
                }
            }
            sylvester_small(ts, n, &atoms[ia..=ib], katoms, b);
            for j in 0..kw {
                for i in 0..iw {
                    x[(i0 + i, j)] = b[i + j * iw];
                }
            }
            if i0 > 0 {
                let xb = MatRef::from_column_major_slice(&buf[..iw * kw], iw, kw);
                let ti = tv.submatrix(0, i0, i0, iw);
                gemm_add(x.rb_mut().subrows_mut(0, i0), ti, xb, -1.0, par);
            }
        }
        // deferred symmetric rank-2kw update of the leading block (upper triangle only)
        let x = x.rb();
        let mut w11 = MatMut::from_column_major_slice_with_stride_mut(left, k0, k0, n);
        for (l, r) in [(t1k, x), (x, t1k)] {
            tri_matmul(
                w11.rb_mut(),
                BlockStructure::TriangularUpper,
                Accum::Add,
                l,
                BlockStructure::Rectangular,
                r.transpose(),
                BlockStructure::Rectangular,
                -1.0,
                par.faer(),
            );
        }
    }
    mirror_upper(w);
}

/// Solves `T_II X + X T_JJ^T = R` in place for diagonal sub-blocks `T_II`, `T_JJ` of `T`
/// (given by their 1x1/2x2 block boundaries `ia`, `ja`); `x` is column-major `|I| x |J|`.
fn sylvester_small(t: &[f64], n: usize, ia: &[usize], ja: &[usize], x: &mut [f64]) {
    let (r0, c0) = (ia[0], ja[0]);
    let m = ia[ia.len() - 1] - r0;
    for jb in (0..ja.len() - 1).rev() {
        let (j0, j1) = (ja[jb], ja[jb + 1]);
        let (q, lj) = (j1 - j0, j0 - c0);
        for ib in (0..ia.len() - 1).rev() {
            let (i0, i1) = (ia[ib], ia[ib + 1]);
            let (s, li) = (i1 - i0, i0 - r0);
            let (ta, tb) = (block(t, n, i0, s), block(t, n, j0, q));
            let mut rhs = [0.0; 4];
            for c in 0..q {
                for r in 0..s {
                    rhs[r + c * s] = x[(li + r) + (lj + c) * m];
                }
            }
            let sol = tiny_sylvester(&ta, s, &tb, q, &rhs);
            for c in 0..q {
                for r in 0..s {
                    x[(li + r) + (lj + c) * m] = sol[r + c * s];
                }
            }
            // R[0:li, J] -= T[r0..i0, I] X_IJ
            if li > 0 {
                for c in 0..q {
                    let col = (lj + c) * m;
                    for l in 0..s {
                        let xv = sol[l + c * s];
                        if xv == 0.0 {
                            continue;
                        }
                        let tc = &t[(i0 + l) * n + r0..(i0 + l) * n + i0];
                        for (xr, tv) in x[col..col + li].iter_mut().zip(tc) {
                            *xr -= xv * tv;
                        }
                    }
                }
            }
        }
        // R[:, 0:lj] -= X[:, J] T[c0..j0, J]^T
        let (head, tail) = x.split_at_mut(lj * m);
        for cc in 0..lj {
            let dst = &mut head[cc * m..(cc + 1) * m];
            for l in 0..q {
                let tv = t[(c0 + cc) + (j0 + l) * n];
                if tv == 0.0 {
                    continue;
                }
                for (d, v) in dst.iter_mut().zip(&tail[l * m..(l + 1) * m]) {
                    *d -= tv * v;
                }
            }
        }
    }
}

/// Symmetric-exploiting solve of `T_KK Y + Y T_KK^T = R` in place (`R` symmetric, upper
/// triangle read, full `Y` written): each entry of the upper triangle comes from its own
/// equation and the lower one is its mirror, which keeps the residual at rounding level
/// for ill-conditioned (strongly non-normal) blocks; cf. SLICOT `SB03MY`.
fn lyapunov_small(t: &[f64], n: usize, ja: &[usize], x: &mut [f64]) {
    let c0 = ja[0];
    let m = ja[ja.len() - 1] - c0;
    let tt = |i: usize, j: usize| t[i + j * n];
    for jb in (0..ja.len() - 1).rev() {
        let (j0, j1) = (ja[jb], ja[jb + 1]);
        let (q, lj) = (j1 - j0, j0 - c0);
        for ib in (0..=jb).rev() {
            let (i0, i1) = (ja[ib], ja[ib + 1]);
            let (s, li) = (i1 - i0, i0 - c0);
            let sol = if ib == jb && q == 1 {
                let mut mm = [[0.0; 4]; 4];
                mm[0][0] = 2.0 * tt(j0, j0);
                let sol = solve_small(&mm, 1, &[x[lj + lj * m], 0.0, 0.0, 0.0]);
                x[lj + lj * m] = sol[0];
                sol
            } else if ib == jb {
                // unknowns (y11, y12, y22) of the symmetric 2x2 block
                let (a, b, c, d) = (
                    tt(j0, j0),
                    tt(j0, j0 + 1),
                    tt(j0 + 1, j0),
                    tt(j0 + 1, j0 + 1),
                );
                let mm = [
                    [2.0 * a, 2.0 * b, 0.0, 0.0],
                    [c, a + d, b, 0.0],
                    [0.0, 2.0 * c, 2.0 * d, 0.0],
                    [0.0; 4],
                ];
                let r = [
                    x[lj + lj * m],
                    x[lj + (lj + 1) * m],
                    x[lj + 1 + (lj + 1) * m],
                    0.0,
                ];
                let y = solve_small(&mm, 3, &r);
                let sol = [y[0], y[1], y[1], y[2]];
                for cc in 0..2 {
                    for rr in 0..2 {
                        x[(lj + rr) + (lj + cc) * m] = sol[rr + 2 * cc];
                    }
                }
                sol
            } else {
                let (ta, tb) = (block(t, n, i0, s), block(t, n, j0, q));
                let mut rhs = [0.0; 4];
                for cc in 0..q {
                    for rr in 0..s {
                        rhs[rr + cc * s] = x[(li + rr) + (lj + cc) * m];
                    }
                }
                let sol = tiny_sylvester(&ta, s, &tb, q, &rhs);
                for cc in 0..q {
                    for rr in 0..s {
                        x[(li + rr) + (lj + cc) * m] = sol[rr + cc * s];
                    }
                }
                sol
            };
            // R[0:li, J] -= T[c0..i0, I] Y_IJ
            for cc in 0..q {
                let col = (lj + cc) * m;
                for l in 0..s {
                    let yv = sol[l + cc * s];
                    let tc = &t[(i0 + l) * n + c0..(i0 + l) * n + i0];
                    for (xr, tv) in x[col..col + li].iter_mut().zip(tc) {
                        *xr -= yv * tv;
                    }
                }
            }
        }
        // R[0:lj, 0:lj] (upper) -= T[.., J] Y[.., J]^T + Y[.., J] T[.., J]^T
        let (head, tail) = x.split_at_mut(lj * m);
        for cc in 0..lj {
            let dst = &mut head[cc * m..cc * m + cc + 1];
            for l in 0..q {
                let ycol = &tail[l * m..l * m + cc + 1];
                let (tcv, ycv) = (tt(c0 + cc, j0 + l), ycol[cc]);
                let tcol = &t[(j0 + l) * n + c0..(j0 + l) * n + c0 + cc + 1];
                for ((d, tv), yv) in dst.iter_mut().zip(tcol).zip(ycol) {
                    *d -= tv * ycv + yv * tcv;
                }
            }
        }
    }
    for j in 0..m {
        for i in 0..j {
            x[j + i * m] = x[i + j * m];
        }
    }
}

/// The `s x s` diagonal block of `T` starting at `i0` (`s <= 2`).
fn block(t: &[f64], n: usize, i0: usize, s: usize) -> [[f64; 2]; 2] {
    let mut b = [[0.0; 2]; 2];
    for (k, row) in b.iter_mut().enumerate().take(s) {
        for (l, v) in row.iter_mut().enumerate().take(s) {
            *v = t[(i0 + k) + (i0 + l) * n];
        }
    }
    b
}

/// Solves `A X + X B^T = R` for `s x s` `A` and `q x q` `B` (`s, q <= 2`) via the
/// `(I_q (x) A + B (x) I_s)` Kronecker system.
fn tiny_sylvester(
    a: &[[f64; 2]; 2],
    s: usize,
    b: &[[f64; 2]; 2],
    q: usize,
    r: &[f64; 4],
) -> [f64; 4] {
    let mut m = [[0.0; 4]; 4];
    for j in 0..q {
        for i in 0..s {
            for l in 0..q {
                for kk in 0..s {
                    let mut v = 0.0;
                    if j == l {
                        v += a[i][kk];
                    }
                    if i == kk {
                        v += b[j][l];
                    }
                    m[i + j * s][kk + l * s] = v;
                }
            }
        }
    }
    solve_small(&m, s * q, r)
}

/// Gaussian elimination with complete pivoting on a `k x k` system (`k <= 4`), LAPACK
/// `dlasy2`: a pivot below `eps * max|entry|` is replaced by that bound (singular problems
/// are rejected earlier from the eigenvalues; ill-conditioned blocks of badly scaled `A`
/// show up in the residual).
fn solve_small(m0: &[[f64; 4]; 4], k: usize, r: &[f64; 4]) -> [f64; 4] {
    let mut m = *m0;
    let big = m.iter().flatten().fold(0.0_f64, |b, v| b.max(v.abs()));
    let tol = (f64::EPSILON * big).max(f64::MIN_POSITIVE);
    let mut rhs = *r;
    let mut perm = [0usize, 1, 2, 3];
    for p in 0..k {
        let (mut pi, mut pj, mut pv) = (p, p, -1.0);
        for (i, row) in m.iter().enumerate().take(k).skip(p) {
            for (j, v) in row.iter().enumerate().take(k).skip(p) {
                if v.abs() > pv {
                    (pi, pj, pv) = (i, j, v.abs());
                }
            }
        }
        m.swap(p, pi);
        rhs.swap(p, pi);
        for row in m.iter_mut().take(k) {
            row.swap(p, pj);
        }
        perm.swap(p, pj);
        if pv <= tol {
            m[p][p] = if m[p][p] < 0.0 { -tol } else { tol };
        }
        let pivot_row = m[p];
        for i in p + 1..k {
            let f = m[i][p] / pivot_row[p];
            if f != 0.0 {
                for (v, pv) in m[i][p..k].iter_mut().zip(&pivot_row[p..k]) {
                    *v -= f * pv;
                }
                rhs[i] -= f * rhs[p];
            }
        }
    }
    let mut y = [0.0; 4];
    for i in (0..k).rev() {
        let mut acc = rhs[i];
        for j in i + 1..k {
            acc -= m[i][j] * y[j];
        }
        y[i] = acc / m[i][i];
    }
    let mut out = [0.0; 4];
    for i in 0..k {
        out[perm[i]] = y[i];
    }
    out
}

/// Diagonal-block boundaries of a quasi-triangular `T` (entries below the sub-diagonal zeroed).
pub(crate) fn diagonal_blocks(t: &mut DMatrix<f64>) -> Result<Vec<usize>, super::LinalgError> {
    let n = t.nrows();
    for j in 0..n {
        for i in j + 2..n {
            t[(i, j)] = 0.0;
        }
    }
    let mut atoms = Vec::with_capacity(n + 1);
    let mut i = 0;
    while i < n {
        atoms.push(i);
        if i + 1 < n && t[(i + 1, i)] != 0.0 {
            if i + 2 < n && t[(i + 2, i + 1)] != 0.0 {
                return Err(super::LinalgError::SchurStructure { n, row: i + 2 });
            }
            i += 2;
        } else {
            i += 1;
        }
    }
    atoms.push(n);
    Ok(atoms)
}

#[cfg(test)]
mod tests {
    use super::super::testutil::{low_rank_q, random_stable, rotor_like};
    use super::*;
    use nalgebra::DVector;
    use nalgebra::linalg::Schur;

    /// Dense Kronecker solve of `T Y + Y T^T = C` (reference for small n).
    fn kronecker(t: &DMatrix<f64>, c: &DMatrix<f64>) -> DMatrix<f64> {
        let n = t.nrows();
        let mut k = DMatrix::zeros(n * n, n * n);
        for j in 0..n {
            for i in 0..n {
                for l in 0..n {
                    k[(i + j * n, l + j * n)] += t[(i, l)];
                    k[(i + j * n, i + l * n)] += t[(j, l)];
                }
            }
        }
        let y = k
            .lu()
            .solve(&DVector::from_column_slice(c.as_slice()))
            .unwrap();
        DMatrix::from_column_slice(n, n, y.as_slice())
    }

    #[test]
    fn matches_kronecker_and_is_backward_stable() {
        // n > NB exercises the panel updates; rotor-like T has strongly non-normal 2x2 blocks
        let cases = [
            (random_stable(30, 51), true),
            (rotor_like(30, 52).0, true),
            (random_stable(150, 54), false),
            (rotor_like(130, 55).0, false),
        ];
        for (a, kron) in cases {
            let n = a.nrows();
            let (_, mut t) = Schur::new(a).unpack();
            let atoms = diagonal_blocks(&mut t).unwrap();
            let c = low_rank_q(n, 3, 53);
            let mut y = c.clone();
            solve_quasi_triangular(&t, &atoms, &mut y, Parallelism::CurrentPool);
            assert_eq!(y, y.transpose());
            let mut y1 = c.clone();
            solve_quasi_triangular(&t, &atoms, &mut y1, Parallelism::Sequential);
            assert_eq!(y, y1, "n={n}: sequential and parallel differ");
            let r = &t * &y + &y * t.transpose() - &c;
            let scale = 2.0 * t.norm() * y.norm() + c.norm();
            assert!(r.norm() / scale < 10.0 * n as f64 * f64::EPSILON, "n={n}");
            if kron {
                let yk = kronecker(&t, &c);
                let rk = &t * &yk + &yk * t.transpose() - &c;
                // at least as backward stable as the dense Kronecker solve
                assert!(
                    r.norm() <= 10.0 * rk.norm().max(f64::EPSILON * scale),
                    "n={n}"
                );
                let cond_scale = yk.norm() * 1e-12 * t.norm();
                assert!((&y - &yk).norm() < cond_scale, "n={n}");
            }
        }
    }
}
