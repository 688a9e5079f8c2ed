//! One-hidden-layer perceptron y = w2·σ(W1 x + b1) + b2 with logistic-sigmoid hidden units.
//!
//! Parameter layout of the flat vector (length `n_hidden·(n_inputs + 2) + 1`):
//! `[W1 (row-major, n_hidden × n_inputs), b1 (n_hidden), w2 (n_hidden), b2]`.

use nalgebra::DMatrix;
use rand::{Rng, RngExt, SeedableRng, rngs::ChaCha8Rng};
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use super::{NeuralError, check_rows, exact_f64};

/// Logistic sigmoid σ(a) = 1 / (1 + e^(−a)) (MATLAB `logsig`); saturates to 0/1 without NaN.
#[inline]
pub fn logistic(a: f64) -> f64 {
    1.0 / (1.0 + (-a).exp())
}

/// A multilayer perceptron with one logistic hidden layer and a linear output (Hagan & Menhaj 1994).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "MlpData")]
pub struct Mlp {
    n_inputs: usize,
    n_hidden: usize,
    #[serde(with = "exact_f64::vec")]
    params: Vec<f64>,
}

/// Unvalidated mirror of [`Mlp`] used for deserialisation.
#[derive(Deserialize)]
struct MlpData {
    n_inputs: usize,
    n_hidden: usize,
    #[serde(with = "exact_f64::vec")]
    params: Vec<f64>,
}

impl TryFrom<MlpData> for Mlp {
    type Error = NeuralError;
    fn try_from(d: MlpData) -> Result<Self, NeuralError> {
        Mlp::from_params(d.n_inputs, d.n_hidden, d.params)
    }
}

/// Number of parameters of a network with `n_inputs` inputs and `n_hidden` hidden neurons.
pub fn n_params(n_inputs: usize, n_hidden: usize) -> usize {
    n_hidden * (n_inputs + 2) + 1
}

fn check_shape(n_inputs: usize, n_hidden: usize) -> Result<(), NeuralError> {
    if n_inputs == 0 {
        return Err(NeuralError::InvalidSetting {
            name: "n_inputs",
            value: "0".into(),
            requirement: ">= 1",
        });
    }
    if n_hidden == 0 {
        return Err(NeuralError::InvalidSetting {
            name: "n_hidden",
            value: "0".into(),
            requirement: ">= 1",
        });
    }
    Ok(())
}

fn check_params(params: &[f64], expected: usize) -> Result<(), NeuralError> {
    if params.len() != expected {
        return Err(NeuralError::DimensionMismatch {
            what: "parameter vector",
            expected,
            found: params.len(),
        });
    }
    match params.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(NeuralError::NonFinite {
            what: "parameter vector",
            row: i,
            column: 0,
            value: params[i],
        }),
        None => Ok(()),
    }
}

impl Mlp {
    /// A network with all parameters zero.
    ///
    /// # Errors
    /// [`NeuralError::InvalidSetting`] if `n_inputs` or `n_hidden` is zero.
    pub fn new(n_inputs: usize, n_hidden: usize) -> Result<Self, NeuralError> {
        check_shape(n_inputs, n_hidden)?;
        Ok(Mlp {
            n_inputs,
            n_hidden,
            params: vec![0.0; n_params(n_inputs, n_hidden)],
        })
    }

    /// A network with the given flat parameter vector (layout in the module docs).
    ///
    /// # Errors
    /// [`NeuralError::InvalidSetting`] for a zero size, [`NeuralError::DimensionMismatch`] for a
    /// wrong-length vector, [`NeuralError::NonFinite`] for NaN/inf parameters.
    pub fn from_params(
        n_inputs: usize,
        n_hidden: usize,
        params: Vec<f64>,
    ) -> Result<Self, NeuralError> {
        check_shape(n_inputs, n_hidden)?;
        check_params(&params, n_params(n_inputs, n_hidden))?;
        Ok(Mlp {
            n_inputs,
            n_hidden,
            params,
        })
    }

    /// Nguyen–Widrow initialisation (Nguyen & Widrow 1990; as MATLAB `initnw`) for inputs in `input_ranges`.
    ///
    /// Hidden weights get random directions with magnitude 0.7·h^(1/n), biases spread evenly,
    /// scaled to the logistic active region [−4, 4] and mapped onto the input ranges; output
    /// weights and bias are uniform in [−1, 1]. Deterministic for a given `seed`.
    ///
    /// # Errors
    /// [`NeuralError::InvalidSetting`] for a zero size, [`NeuralError::DimensionMismatch`] if
    /// `input_ranges.len() != n_inputs`, [`NeuralError::NonFinite`] for a non-finite range.
    pub fn nguyen_widrow(
        n_inputs: usize,
        n_hidden: usize,
        input_ranges: &[(f64, f64)],
        seed: u64,
    ) -> Result<Self, NeuralError> {
        let mut m = Mlp::new(n_inputs, n_hidden)?;
        m.init_nguyen_widrow(input_ranges, &mut ChaCha8Rng::seed_from_u64(seed))?;
        Ok(m)
    }

    /// Re-initialises the parameters by Nguyen–Widrow from `rng` (see [`Mlp::nguyen_widrow`]).
    ///
    /// # Errors
    /// As [`Mlp::nguyen_widrow`].
    pub fn init_nguyen_widrow<R: Rng + ?Sized>(
        &mut self,
        input_ranges: &[(f64, f64)],
        rng: &mut R,
    ) -> Result<(), NeuralError> {
        let (n, h) = (self.n_inputs, self.n_hidden);
        if input_ranges.len() != n {
            return Err(NeuralError::DimensionMismatch {
                what: "input ranges",
                expected: n,
                found: input_ranges.len(),
            });
        }
        for (i, &(lo, hi)) in input_ranges.iter().enumerate() {
            for (column, value) in [(0, lo), (1, hi)] {
                if !value.is_finite() {
                    return Err(NeuralError::NonFinite {
                        what: "input ranges",
                        row: i,
                        column,
                        value,
                    });
                }
            }
        }
        // Map [lo, hi] -> [-1, 1]: u = a x + c (u = x - lo for a degenerate range).
        let (scale, shift): (Vec<f64>, Vec<f64>) = input_ranges
            .iter()
            .map(|&(lo, hi)| {
                if hi > lo {
                    let a = 2.0 / (hi - lo);
                    (a, 1.0 - hi * a)
                } else {
                    (1.0, -lo)
                }
            })
            .unzip();
        const ACTIVE: f64 = 4.0; // half-width of the logistic active input region
        let magnitude = 0.7 * (h as f64).powf(1.0 / n as f64);
        let (w1, rest) = self.params.split_at_mut(h * n);
        let (b1, rest) = rest.split_at_mut(h);
        let (w2, b2) = rest.split_at_mut(h);
        for j in 0..h {
            let row = &mut w1[j * n..(j + 1) * n];
            let norm = loop {
                for v in row.iter_mut() {
                    *v = rng.sample(StandardNormal);
                }
                let norm = row.iter().map(|v| v * v).sum::<f64>().sqrt();
                if norm > 1e-8 {
                    break norm;
                }
            };
            let spread = if h == 1 {
                0.0
            } else {
                -1.0 + 2.0 * j as f64 / (h - 1) as f64
            };
            let mut bias = ACTIVE * magnitude * spread * row[0].signum();
            for (i, v) in row.iter_mut().enumerate() {
                let w = ACTIVE * magnitude * *v / norm;
                bias += w * shift[i];
                *v = w * scale[i];
            }
            b1[j] = bias;
        }
        for v in w2.iter_mut() {
            *v = rng.random_range(-1.0..1.0);
        }
        b2[0] = rng.random_range(-1.0..1.0);
        Ok(())
    }

    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// Number of hidden neurons.
    pub fn n_hidden(&self) -> usize {
        self.n_hidden
    }

    /// Number of parameters, `n_hidden·(n_inputs + 2) + 1`.
    pub fn n_params(&self) -> usize {
        n_params(self.n_inputs, self.n_hidden)
    }

    /// The flat parameter vector (layout in the module docs).
    pub fn params(&self) -> &[f64] {
        &self.params
    }

    /// Mutable access for the trainer (length is fixed).
    pub(crate) fn params_mut(&mut self) -> &mut [f64] {
        &mut self.params
    }

    /// Replaces the flat parameter vector.
    ///
    /// # Errors
    /// [`NeuralError::DimensionMismatch`] for a wrong length, [`NeuralError::NonFinite`] for NaN/inf.
    pub fn set_params(&mut self, params: &[f64]) -> Result<(), NeuralError> {
        check_params(params, self.n_params())?;
        self.params.clear();
        self.params.extend_from_slice(params);
        Ok(())
    }

    /// Checks sizes and that the parameter vector has the right length and is finite.
    ///
    /// # Errors
    /// [`NeuralError::InvalidModel`] describing the problem.
    pub fn validate(&self) -> Result<(), NeuralError> {
        check_shape(self.n_inputs, self.n_hidden)
            .map_err(|e| NeuralError::InvalidModel(e.to_string()))?;
        if self.params.len() != self.n_params() {
            return Err(NeuralError::InvalidModel(format!(
                "network {}-{}-1 needs {} parameters, has {}",
                self.n_inputs,
                self.n_hidden,
                self.n_params(),
                self.params.len()
            )));
        }
        if let Some(v) = self.params.iter().find(|v| !v.is_finite()) {
            return Err(NeuralError::InvalidModel(format!(
                "non-finite parameter {v}"
            )));
        }
        Ok(())
    }

    fn check_input(&self, x: &[f64]) -> Result<(), NeuralError> {
        if x.len() != self.n_inputs {
            return Err(NeuralError::DimensionMismatch {
                what: "network input",
                expected: self.n_inputs,
                found: x.len(),
            });
        }
        Ok(())
    }

    /// Output for one sample (NaN inputs propagate to a NaN output).
    ///
    /// # Errors
    /// [`NeuralError::DimensionMismatch`] if `x.len() != n_inputs`.
    pub fn forward(&self, x: &[f64]) -> Result<f64, NeuralError> {
        self.check_input(x)?;
        Ok(self.forward_unchecked(x))
    }

    /// Outputs for every row of `xs`.
    ///
    /// # Errors
    /// [`NeuralError::DimensionMismatch`] for the first wrong-length row.
    pub fn forward_batch(&self, xs: &[Vec<f64>]) -> Result<Vec<f64>, NeuralError> {
        xs.iter().map(|x| self.forward(x)).collect()
    }

    /// Output for `x` of length `n_inputs` (checked by the caller).
    #[inline]
    pub(crate) fn forward_unchecked(&self, x: &[f64]) -> f64 {
        let (n, h) = (self.n_inputs, self.n_hidden);
        let (w1, rest) = self.params.split_at(h * n);
        let (b1, rest) = rest.split_at(h);
        let (w2, b2) = rest.split_at(h);
        let mut y = b2[0];
        for j in 0..h {
            let a = b1[j] + dot(&w1[j * n..(j + 1) * n], x);
            y += w2[j] * logistic(a);
        }
        y
    }

    /// As [`Mlp::forward_unchecked`], storing the hidden activations σ(a_j) in `act` (length `n_hidden`).
    #[inline]
    pub(crate) fn forward_store(&self, x: &[f64], act: &mut [f64]) -> f64 {
        let (n, h) = (self.n_inputs, self.n_hidden);
        let (w1, rest) = self.params.split_at(h * n);
        let (b1, rest) = rest.split_at(h);
        let (w2, b2) = rest.split_at(h);
        let mut y = b2[0];
        for (j, a) in act.iter_mut().enumerate().take(h) {
            *a = logistic(b1[j] + dot(&w1[j * n..(j + 1) * n], x));
            y += w2[j] * *a;
        }
        y
    }

    /// Jacobian row for `x` from activations `act` stored by [`Mlp::forward_store`] (same values
    /// as [`Mlp::forward_jacobian_unchecked`]).
    #[inline]
    pub(crate) fn jacobian_from_activations(&self, x: &[f64], act: &[f64], row: &mut [f64]) {
        let (n, h) = (self.n_inputs, self.n_hidden);
        let w2 = &self.params[h * n + h..h * n + 2 * h];
        let (jw1, jrest) = row.split_at_mut(h * n);
        let (jb1, jrest) = jrest.split_at_mut(h);
        let (jw2, jb2) = jrest.split_at_mut(h);
        for j in 0..h {
            let s = act[j];
            let d = w2[j] * s * (1.0 - s);
            for (o, &xi) in jw1[j * n..(j + 1) * n].iter_mut().zip(x) {
                *o = d * xi;
            }
            jb1[j] = d;
            jw2[j] = s;
        }
        jb2[0] = 1.0;
    }

    /// Output for `x` and its gradient w.r.t. all parameters written into `row` (length `n_params`).
    ///
    /// ∂y/∂W1_ji = w2_j σ'(a_j) x_i, ∂y/∂b1_j = w2_j σ'(a_j), ∂y/∂w2_j = σ(a_j), ∂y/∂b2 = 1,
    /// with σ' = σ(1 − σ) (Hagan & Menhaj 1994).
    #[inline]
    pub(crate) fn forward_jacobian_unchecked(&self, x: &[f64], row: &mut [f64]) -> f64 {
        let (n, h) = (self.n_inputs, self.n_hidden);
        let (w1, rest) = self.params.split_at(h * n);
        let (b1, rest) = rest.split_at(h);
        let (w2, b2) = rest.split_at(h);
        let (jw1, jrest) = row.split_at_mut(h * n);
        let (jb1, jrest) = jrest.split_at_mut(h);
        let (jw2, jb2) = jrest.split_at_mut(h);
        let mut y = b2[0];
        for j in 0..h {
            let s = logistic(b1[j] + dot(&w1[j * n..(j + 1) * n], x));
            y += w2[j] * s;
            let d = w2[j] * s * (1.0 - s);
            for (o, &xi) in jw1[j * n..(j + 1) * n].iter_mut().zip(x) {
                *o = d * xi;
            }
            jb1[j] = d;
            jw2[j] = s;
        }
        jb2[0] = 1.0;
        y
    }

    /// Gradient of the output w.r.t. all parameters for one sample (length `n_params`).
    ///
    /// # Errors
    /// [`NeuralError::DimensionMismatch`] if `x.len() != n_inputs`.
    pub fn jacobian(&self, x: &[f64]) -> Result<Vec<f64>, NeuralError> {
        self.check_input(x)?;
        let mut row = vec![0.0; self.n_params()];
        self.forward_jacobian_unchecked(x, &mut row);
        Ok(row)
    }

    /// Jacobian of the outputs for a batch: one row per sample, one column per parameter.
    ///
    /// # Errors
    /// [`NeuralError::EmptyData`], [`NeuralError::RaggedRows`], [`NeuralError::NonFinite`] or
    /// [`NeuralError::DimensionMismatch`] if the rows are not of length `n_inputs`.
    pub fn jacobian_batch(&self, xs: &[Vec<f64>]) -> Result<DMatrix<f64>, NeuralError> {
        let n_cols = check_rows(xs, "jacobian inputs")?;
        self.check_input(&xs[0][..n_cols])?;
        let p = self.n_params();
        let mut j = DMatrix::zeros(xs.len(), p);
        let mut row = vec![0.0; p];
        for (s, x) in xs.iter().enumerate() {
            self.forward_jacobian_unchecked(x, &mut row);
            for (k, &v) in row.iter().enumerate() {
                j[(s, k)] = v;
            }
        }
        Ok(j)
    }
}

/// Dot product with four interleaved partial sums (fixed summation order: reproducible).
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let mut tail = 0.0;
    for (x, y) in ra.iter().zip(rb) {
        tail += x * y;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    fn random_mlp(n: usize, h: usize, rng: &mut ChaCha8Rng) -> Mlp {
        let p: Vec<f64> = (0..n_params(n, h))
            .map(|_| rng.random_range(-1.5..1.5))
            .collect();
        Mlp::from_params(n, h, p).unwrap()
    }

    #[test]
    fn jacobian_matches_central_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(42);
        for &(n, h) in &[(1, 1), (1, 10), (3, 5), (6, 10), (7, 4), (12, 3)] {
            for _ in 0..5 {
                let m = random_mlp(n, h, &mut rng);
                let x: Vec<f64> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
                let jac = m.jacobian(&x).unwrap();
                let scale = jac.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                for k in 0..m.n_params() {
                    let step = 1e-5 * (1.0 + m.params()[k].abs());
                    let mut p = m.params().to_vec();
                    p[k] += step;
                    let yp = Mlp::from_params(n, h, p.clone())
                        .unwrap()
                        .forward(&x)
                        .unwrap();
                    p[k] -= 2.0 * step;
                    let ym = Mlp::from_params(n, h, p).unwrap().forward(&x).unwrap();
                    let fd = (yp - ym) / (2.0 * step);
                    let err = (fd - jac[k]).abs() / jac[k].abs().max(scale);
                    assert!(
                        err < 1e-6,
                        "n={n} h={h} k={k}: fd {fd} vs {} ({err})",
                        jac[k]
                    );
                }
            }
        }
    }

    #[test]
    fn batch_jacobian_and_forward_agree_with_single() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let m = random_mlp(4, 6, &mut rng);
        let xs: Vec<Vec<f64>> = (0..9)
            .map(|_| (0..4).map(|_| rng.random_range(-1.0..1.0)).collect())
            .collect();
        let jb = m.jacobian_batch(&xs).unwrap();
        let yb = m.forward_batch(&xs).unwrap();
        assert_eq!(jb.shape(), (9, m.n_params()));
        for (s, x) in xs.iter().enumerate() {
            let j = m.jacobian(x).unwrap();
            for k in 0..m.n_params() {
                assert_eq!(jb[(s, k)], j[k]);
            }
            assert_eq!(yb[s], m.forward(x).unwrap());
            // The trainer's activation-reuse path is bit-identical to the direct one.
            let mut act = vec![0.0; 6];
            let y = m.forward_store(x, &mut act);
            let mut row = vec![0.0; m.n_params()];
            m.jacobian_from_activations(x, &act, &mut row);
            assert_eq!(y.to_bits(), yb[s].to_bits());
            assert_eq!(row, j);
        }
    }

    #[test]
    fn forward_formula() {
        // 2 inputs, 1 hidden: y = w2 σ(w·x + b1) + b2.
        let m = Mlp::from_params(2, 1, vec![0.5, -1.0, 0.25, 2.0, -0.5]).unwrap();
        let y = m.forward(&[1.0, 2.0]).unwrap();
        let expect = 2.0 * logistic(0.5 - 2.0 + 0.25) - 0.5;
        assert_eq!(y, expect);
        assert!(logistic(-1000.0) == 0.0 && logistic(1000.0) == 1.0);
    }

    #[test]
    fn nguyen_widrow_is_seeded_and_active() {
        let ranges = vec![(-2.0, 2.0), (0.0, 1.0), (3.0, 3.0)];
        let a = Mlp::nguyen_widrow(3, 10, &ranges, 5).unwrap();
        let b = Mlp::nguyen_widrow(3, 10, &ranges, 5).unwrap();
        let c = Mlp::nguyen_widrow(3, 10, &ranges, 6).unwrap();
        assert_eq!(a.params(), b.params());
        assert_ne!(a.params(), c.params());
        assert!(a.params().iter().all(|v| v.is_finite()));
        // Pre-activations at range corners stay within a few active widths.
        let (n, h) = (3, 10);
        for x in [[-2.0, 0.0, 3.0], [2.0, 1.0, 3.0], [0.0, 0.5, 3.0]] {
            for j in 0..h {
                let a_j = a.params()[h * n + j] + dot(&a.params()[j * n..(j + 1) * n], &x);
                assert!(a_j.abs() < 20.0, "{a_j}");
            }
        }
    }

    #[test]
    fn bad_input_errors() {
        assert!(matches!(
            Mlp::new(3, 0),
            Err(NeuralError::InvalidSetting {
                name: "n_hidden",
                ..
            })
        ));
        assert!(Mlp::new(0, 3).is_err());
        let mut m = Mlp::new(2, 3).unwrap();
        assert_eq!(m.n_params(), 13);
        assert!(matches!(
            m.set_params(&[0.0; 12]),
            Err(NeuralError::DimensionMismatch {
                expected: 13,
                found: 12,
                ..
            })
        ));
        let mut p = vec![0.0; 13];
        p[4] = f64::NAN;
        assert!(matches!(
            m.set_params(&p),
            Err(NeuralError::NonFinite { row: 4, .. })
        ));
        assert!(m.forward(&[1.0]).is_err());
        assert!(m.jacobian(&[1.0, 2.0, 3.0]).is_err());
        assert!(m.jacobian_batch(&[vec![1.0], vec![2.0]]).is_err());
        assert!(m.jacobian_batch(&[]).is_err());
        assert!(Mlp::nguyen_widrow(2, 3, &[(0.0, 1.0)], 1).is_err());
        assert!(Mlp::nguyen_widrow(1, 3, &[(0.0, f64::NAN)], 1).is_err());
        let json = "{\"n_inputs\":2,\"n_hidden\":3,\"params\":[1,2]}";
        assert!(serde_json::from_str::<Mlp>(json).is_err());
    }
}
