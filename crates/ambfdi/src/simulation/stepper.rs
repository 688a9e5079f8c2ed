//! The fast stepper: the discrete loop in real modal coordinates, stepped a block of samples at a
//! time. Per block of B samples: `U = G H` (noise input of B columns of standard normals), the
//! diagonal recurrence `z_{k+1} = mu z_k + u_k` per complex mode, and `Y^T = Z^T C^T`, both
//! products by `linalg::dense` (faer's matrix multiply, sequential, so results do not depend on
//! thread count).

use nalgebra::{Complex, DMatrix};

use crate::linalg::dense::{mul_into, tr_mul_into};

use super::modal::ModalBasis;

/// Block size (samples).
pub const BLOCK: usize = 512;

/// Real modal stepper: state `[Re z (k); Im z (k)]`.
#[derive(Debug, Clone)]
pub struct BlockStepper {
    k: usize,
    r: usize,
    nch: usize,
    mu_re: Vec<f64>,
    mu_im: Vec<f64>,
    /// Noise input (2k x r): rows Re then Im.
    g: DMatrix<f64>,
    /// Output transposed (2k x nch): `y = c_re . Re z - c_im . Im z` with weights folded in.
    ct: DMatrix<f64>,
    z_re: Vec<f64>,
    z_im: Vec<f64>,
    /// Work: noise input of a block (2k x B, column-major).
    u: Vec<f64>,
    /// Work: modal states of a block (2k x B, column-major).
    zb: Vec<f64>,
}

impl BlockStepper {
    /// From a modal basis, step h, noise factor `l_b` (n x r, balanced) and outputs `c_b` (nch x n).
    pub fn new(basis: &ModalBasis, h: f64, l_b: &DMatrix<f64>, c_b: &DMatrix<f64>) -> Self {
        let k = basis.len();
        let r = l_b.ncols();
        let nch = c_b.nrows();
        let mu: Vec<Complex<f64>> = basis.lambda.iter().map(|l| (l * h).exp()).collect();
        let gm = &basis.w * l_b.map(|v| Complex::new(v, 0.0)); // k x r
        let g = DMatrix::<f64>::from_fn(2 * k, r, |i, j| {
            if i < k {
                gm[(i, j)].re
            } else {
                gm[(i - k, j)].im
            }
        });
        let cm = c_b.map(|v| Complex::new(v, 0.0)) * &basis.v; // nch x k
        let ct = DMatrix::<f64>::from_fn(2 * k, nch, |i, ch| {
            if i < k {
                basis.weight[i] * cm[(ch, i)].re
            } else {
                -basis.weight[i - k] * cm[(ch, i - k)].im
            }
        });
        BlockStepper {
            k,
            r,
            nch,
            mu_re: mu.iter().map(|m| m.re).collect(),
            mu_im: mu.iter().map(|m| m.im).collect(),
            g,
            ct,
            z_re: vec![0.0; k],
            z_im: vec![0.0; k],
            u: vec![0.0; 2 * k * BLOCK],
            zb: vec![0.0; 2 * k * BLOCK],
        }
    }

    /// Standard normals consumed per step.
    pub fn noise_rank(&self) -> usize {
        self.r
    }

    /// Set the modal state from a balanced physical state.
    pub fn set_state(&mut self, basis: &ModalBasis, x_b: &[f64]) {
        for i in 0..self.k {
            let s: Complex<f64> = x_b
                .iter()
                .enumerate()
                .map(|(j, x)| basis.w[(i, j)] * *x)
                .sum();
            self.z_re[i] = s.re;
            self.z_im[i] = s.im;
        }
    }

    /// The balanced physical state of the modal state: `x_b = sum_i weight_i Re(v_i z_i)`.
    pub fn state(&self, basis: &ModalBasis) -> Vec<f64> {
        let n = basis.v.nrows();
        (0..n)
            .map(|r| {
                (0..self.k)
                    .map(|i| {
                        let v = basis.v[(r, i)];
                        basis.weight[i] * (v.re * self.z_re[i] - v.im * self.z_im[i])
                    })
                    .sum()
            })
            .collect()
    }

    /// Step `b <= BLOCK` samples. `eta` holds the normals column by column (r per sample, in
    /// sample order); `y` receives the outputs channel-major (`y[ch * b + s]`) of the states
    /// *before* each step, i.e. of samples 0..b of the block.
    pub fn block(&mut self, b: usize, eta: &[f64], y: &mut [f64]) {
        let mut u = std::mem::take(&mut self.u);
        self.input(b, eta, &mut u);
        self.advance(b, &u, y);
        self.u = u;
    }

    /// Values of the modal input `U = G H` of `b` samples (`2k x b`, column-major) from their
    /// normals: the part of [`BlockStepper::block`] that does not depend on the state, so that
    /// it can be computed ahead, on another thread.
    pub fn input(&self, b: usize, eta: &[f64], u: &mut [f64]) {
        let (k2, r) = (2 * self.k, self.r);
        debug_assert!(b <= BLOCK && eta.len() >= r * b && u.len() >= k2 * b);
        if r > 0 {
            mul_into(u, &self.g, eta, b);
        } else {
            u[..k2 * b].iter_mut().for_each(|v| *v = 0.0);
        }
    }

    /// Length of the modal input of a block of [`BLOCK`] samples.
    pub fn input_len(&self) -> usize {
        2 * self.k * BLOCK
    }

    /// Step `b` samples from their modal input `u` (from [`BlockStepper::input`]); `y` as in
    /// [`BlockStepper::block`].
    pub fn advance(&mut self, b: usize, u: &[f64], y: &mut [f64]) {
        let k = self.k;
        let k2 = 2 * k;
        debug_assert!(b <= BLOCK && u.len() >= k2 * b && y.len() >= self.nch * b);
        let (mr, mi) = (&self.mu_re[..], &self.mu_im[..]);
        let (zre, zim) = (&mut self.z_re[..], &mut self.z_im[..]);
        // Column s of zb holds the state of sample s; each column is computed from the one
        // before it (no copies), the state after the block goes back to z.
        if b > 0 {
            self.zb[..k].copy_from_slice(zre);
            self.zb[k..k2].copy_from_slice(zim);
        }
        for s in 0..b {
            let (done, next) = self.zb.split_at_mut((s + 1) * k2);
            let (zr, zi) = done[s * k2..].split_at(k);
            let (nr, ni) = if s + 1 < b {
                next[..k2].split_at_mut(k)
            } else {
                (&mut zre[..], &mut zim[..])
            };
            let (ur, ui) = u[s * k2..(s + 1) * k2].split_at(k);
            recurrence(mr, mi, zr, zi, ur, ui, nr, ni);
        }
        // Y^T (b x nch) = Z^T (b x 2k) * Ct (2k x nch), written channel-major into y.
        tr_mul_into(y, &self.zb, b, &self.ct);
    }
}

/// One step of the diagonal recurrence `z' = mu z + u` for every complex mode (real and imaginary
/// parts apart), in the same operations and order as a scalar loop.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn recurrence(
    mr: &[f64],
    mi: &[f64],
    zr: &[f64],
    zi: &[f64],
    ur: &[f64],
    ui: &[f64],
    nr: &mut [f64],
    ni: &mut [f64],
) {
    let k = mr.len();
    let (zr, zi, ur, ui) = (&zr[..k], &zi[..k], &ur[..k], &ui[..k]);
    let (nr, ni) = (&mut nr[..k], &mut ni[..k]);
    for i in 0..k {
        nr[i] = mr[i] * zr[i] - mi[i] * zi[i] + ur[i];
        ni[i] = mr[i] * zi[i] + mi[i] * zr[i] + ui[i];
    }
}
