//! Levenberg–Marquardt training of an [`Mlp`] on the mean squared error (as MATLAB's `trainlm`).
//!
//! Levenberg (1944), Marquardt (1963); Hagan & Menhaj (1994) for the MLP Jacobian. Each
//! iteration solves (JᵀJ + μI) Δp = −Jᵀe by nalgebra's Cholesky factorisation (Golub & Van Loan,
//! *Matrix Computations*, 4th ed., Alg. 4.2.1); a step is accepted if the error drops
//! (then μ ← μ·`mu_decrease`), otherwise μ ← μ·`mu_increase` and the step is recomputed
//! (a numerically indefinite JᵀJ + μI also counts as a rejected step).
//! Independent restarts from seeded Nguyen–Widrow initialisations may run in parallel; each run
//! is sequential and the best is chosen by (MSE, restart index), so the result is bit-identical
//! for any number of rayon threads.

use std::fmt;

use nalgebra::{Cholesky, DMatrix, DMatrixView, DVectorViewMut};
use rand::{SeedableRng, rngs::ChaCha8Rng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::mlp::{Mlp, dot};
use super::{NeuralError, check_rows, check_targets, exact_f64};

/// μ is never decreased below this floor (far below any useful damping on normalised data).
pub const MU_FLOOR: f64 = 1e-20;

/// Settings of the Levenberg–Marquardt trainer.
///
/// | name | default | unit | range |
/// |------|---------|------|-------|
/// | `max_iterations` | 1000 | iterations | ≥ 0 |
/// | `error_goal` | 1e-6 | MSE of the (normalised) targets | > 0, finite |
/// | `mu_initial` | 1e-3 | — | > 0, finite, ≤ `mu_max` |
/// | `mu_increase` | 10 | factor | > 1, finite |
/// | `mu_decrease` | 0.1 | factor | in (0, 1) |
/// | `mu_max` | 1e10 | — | finite, ≥ `mu_initial` |
/// | `restarts` | 3 | independent initialisations (1 = no restart) | ≥ 1 |
/// | `seed` | 0 | — | any `u64` |
/// | `min_gradient` | 1e-10 | norm of ∇MSE | ≥ 0, finite (0 disables) |
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LmSettings {
    /// Maximum number of accepted iterations per run.
    pub max_iterations: usize,
    /// Stop when the MSE is at or below this value.
    pub error_goal: f64,
    /// Initial damping μ.
    pub mu_initial: f64,
    /// Factor applied to μ after a rejected step.
    pub mu_increase: f64,
    /// Factor applied to μ after an accepted step.
    pub mu_decrease: f64,
    /// Stop when μ would exceed this value (damping overflow).
    pub mu_max: f64,
    /// Number of independent runs; the one with the lowest final MSE is kept.
    pub restarts: usize,
    /// Seed of the initialisations (run `k` uses [`restart_seed`]`(seed, k)`).
    pub seed: u64,
    /// Stop when the Euclidean norm of the MSE gradient falls below this value.
    pub min_gradient: f64,
}

impl Default for LmSettings {
    fn default() -> Self {
        Self {
            max_iterations: 1000,
            error_goal: 1e-6,
            mu_initial: 1e-3,
            mu_increase: 10.0,
            mu_decrease: 0.1,
            mu_max: 1e10,
            restarts: 3,
            seed: 0,
            min_gradient: 1e-10,
        }
    }
}

fn bad(name: &'static str, value: impl fmt::Display, requirement: &'static str) -> NeuralError {
    NeuralError::InvalidSetting {
        name,
        value: value.to_string(),
        requirement,
    }
}

impl LmSettings {
    /// Checks every setting against the range in the table above.
    ///
    /// # Errors
    /// [`NeuralError::InvalidSetting`] naming the first bad setting and its value.
    pub fn validate(&self) -> Result<(), NeuralError> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(self.error_goal) {
            return Err(bad("error_goal", self.error_goal, "finite and > 0"));
        }
        if !pos(self.mu_initial) {
            return Err(bad("mu_initial", self.mu_initial, "finite and > 0"));
        }
        if !(self.mu_increase.is_finite() && self.mu_increase > 1.0) {
            return Err(bad("mu_increase", self.mu_increase, "finite and > 1"));
        }
        if !(self.mu_decrease > 0.0 && self.mu_decrease < 1.0) {
            return Err(bad("mu_decrease", self.mu_decrease, "in (0, 1)"));
        }
        if !(self.mu_max.is_finite() && self.mu_max >= self.mu_initial) {
            return Err(bad("mu_max", self.mu_max, "finite and >= mu_initial"));
        }
        if self.restarts == 0 {
            return Err(bad("restarts", 0, ">= 1"));
        }
        if !(self.min_gradient.is_finite() && self.min_gradient >= 0.0) {
            return Err(bad("min_gradient", self.min_gradient, "finite and >= 0"));
        }
        Ok(())
    }
}

/// Seed of run `index` derived from `seed` by SplitMix64 mixing (Steele, Lea & Flood 2014).
pub fn restart_seed(seed: u64, index: usize) -> u64 {
    let mut z = seed
        ^ (index as u64)
            .wrapping_add(1)
            .wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Progress hook called by the trainer; every method has a no-op default.
pub trait Observer {
    /// Called at each iteration (0 = initial point) with the current MSE and damping μ.
    fn observe(&mut self, iteration: usize, mse: f64, mu: f64) {
        let _ = (iteration, mse, mu);
    }
    /// Called before run `index` starts (restarts then run sequentially).
    fn restart(&mut self, index: usize) {
        let _ = index;
    }
}

/// An observer that does nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoObserver;

impl Observer for NoObserver {}

impl<F: FnMut(usize, f64, f64)> Observer for F {
    fn observe(&mut self, iteration: usize, mse: f64, mu: f64) {
        self(iteration, mse, mu)
    }
}

/// Why a training run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Termination {
    /// The MSE reached `error_goal`.
    ErrorGoal,
    /// `max_iterations` accepted iterations were done.
    MaxIterations,
    /// No step reduced the error before μ exceeded `mu_max`.
    DampingOverflow,
    /// The gradient norm fell below `min_gradient`.
    SmallGradient,
}

impl fmt::Display for Termination {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Termination::ErrorGoal => "error goal reached",
            Termination::MaxIterations => "maximum iterations reached",
            Termination::DampingOverflow => "damping overflow (mu > mu_max)",
            Termination::SmallGradient => "gradient below min_gradient",
        })
    }
}

/// Outcome of a (best-of-restarts) training.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LmResult {
    /// Final parameters of the kept run (layout of [`Mlp::params`]).
    #[serde(with = "exact_f64::vec")]
    pub params: Vec<f64>,
    /// Final MSE of the kept run (on the data given to the trainer, i.e. normalised).
    #[serde(with = "exact_f64")]
    pub mse: f64,
    /// Accepted iterations of the kept run.
    pub iterations: usize,
    /// Why the kept run stopped.
    pub termination: Termination,
    /// MSE at iteration 0 (initial), 1, ..., `iterations` of the kept run.
    #[serde(with = "exact_f64::vec")]
    pub history: Vec<f64>,
    /// Index of the kept run (0-based).
    pub restart_index: usize,
    /// Final damping μ of the kept run.
    #[serde(with = "exact_f64")]
    pub mu: f64,
    /// Final norm of the MSE gradient of the kept run.
    #[serde(with = "exact_f64")]
    pub gradient_norm: f64,
    /// Final MSE of every run, in restart order.
    #[serde(with = "exact_f64::vec")]
    pub restart_mse: Vec<f64>,
}

impl fmt::Display for LmResult {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "LM: {} after {} iterations, mse {:.3e}, |grad| {:.2e}, mu {:.1e}, run {} of {}",
            self.termination,
            self.iterations,
            self.mse,
            self.gradient_norm,
            self.mu,
            self.restart_index + 1,
            self.restart_mse.len()
        )
    }
}

/// Validated, flattened training data.
struct Data {
    x: Vec<f64>,
    t: Vec<f64>,
    n_inputs: usize,
    ranges: Vec<(f64, f64)>,
}

impl Data {
    fn new(inputs: &[Vec<f64>], targets: &[f64]) -> Result<Self, NeuralError> {
        let n_inputs = check_rows(inputs, "inputs")?;
        check_targets(targets, inputs.len())?;
        let mut ranges = vec![(f64::INFINITY, f64::NEG_INFINITY); n_inputs];
        let mut x = Vec::with_capacity(inputs.len() * n_inputs);
        for row in inputs {
            for (r, &v) in ranges.iter_mut().zip(row) {
                *r = (r.0.min(v), r.1.max(v));
            }
            x.extend_from_slice(row);
        }
        Ok(Data {
            x,
            t: targets.to_vec(),
            n_inputs,
            ranges,
        })
    }

    fn samples(&self) -> impl Iterator<Item = (&[f64], f64)> {
        self.x
            .chunks_exact(self.n_inputs)
            .zip(self.t.iter().copied())
    }
}

/// Per-run work arrays.
struct Workspace {
    n: usize,
    p: usize,
    jac: Vec<f64>,
    grad: Vec<f64>,
    hess: DMatrix<f64>,
    step: Vec<f64>,
    act: Vec<f64>,
    out: Vec<f64>,
}

impl Workspace {
    fn new(n: usize, mlp: &Mlp) -> Self {
        let p = mlp.n_params();
        Workspace {
            n,
            p,
            jac: vec![0.0; n * p],
            grad: vec![0.0; p],
            hess: DMatrix::zeros(p, p),
            step: vec![0.0; p],
            act: vec![0.0; n * mlp.n_hidden()],
            out: vec![0.0; n],
        }
    }

    /// Residuals e = y − t, Jacobian rows (row-major N×P) and gradient Jᵀe; returns the SSE.
    fn linearise(&mut self, mlp: &Mlp, data: &Data) -> f64 {
        let p = self.p;
        let mut sse = 0.0;
        self.grad.fill(0.0);
        for (s, (x, t)) in data.samples().enumerate() {
            let row = &mut self.jac[s * p..(s + 1) * p];
            let e = mlp.forward_jacobian_unchecked(x, row) - t;
            sse += e * e;
            for (g, &j) in self.grad.iter_mut().zip(row.iter()) {
                *g += e * j;
            }
        }
        sse
    }

    /// SSE of `mlp`, keeping its hidden activations and outputs for [`Workspace::relinearise`].
    fn trial_sse(&mut self, mlp: &Mlp, data: &Data) -> f64 {
        let h = mlp.n_hidden();
        let mut sse = 0.0;
        for (s, (x, t)) in data.samples().enumerate() {
            let y = mlp.forward_store(x, &mut self.act[s * h..(s + 1) * h]);
            self.out[s] = y;
            let e = y - t;
            sse += e * e;
        }
        sse
    }

    /// As [`Workspace::linearise`] for the `mlp` last passed to [`Workspace::trial_sse`],
    /// reusing its activations (bit-identical, without re-evaluating the sigmoids).
    fn relinearise(&mut self, mlp: &Mlp, data: &Data) -> f64 {
        let (p, h) = (self.p, mlp.n_hidden());
        let mut sse = 0.0;
        self.grad.fill(0.0);
        for (s, (x, t)) in data.samples().enumerate() {
            let row = &mut self.jac[s * p..(s + 1) * p];
            mlp.jacobian_from_activations(x, &self.act[s * h..(s + 1) * h], row);
            let e = self.out[s] - t;
            sse += e * e;
            for (g, &j) in self.grad.iter_mut().zip(row.iter()) {
                *g += e * j;
            }
        }
        sse
    }

    /// Lower triangle of H = JᵀJ by three single-threaded block products (fixed summation order).
    fn normal_matrix(&mut self) {
        let (p, n) = (self.p, self.n);
        let m = p / 2;
        let jt = DMatrixView::from_slice(&self.jac, p, n);
        let jm = DMatrixView::from_slice_with_strides(&self.jac, n, p, p, 1);
        for (r0, c0, nr, nc) in [(0, 0, m, m), (m, 0, p - m, m), (m, m, p - m, p - m)] {
            if nr > 0 && nc > 0 {
                self.hess.view_mut((r0, c0), (nr, nc)).gemm(
                    1.0,
                    &jt.rows(r0, nr),
                    &jm.columns(c0, nc),
                    0.0,
                );
            }
        }
    }

    /// Solves (H + μI) Δp = −g into `step` (Cholesky of the lower triangle of H + μI); false if
    /// the matrix is not numerically positive definite or the step is not finite.
    fn solve(&mut self, mu: f64) -> bool {
        let mut m = self.hess.clone();
        for j in 0..self.p {
            m[(j, j)] += mu;
        }
        let Some(chol) = Cholesky::new(m) else {
            return false;
        };
        for (s, g) in self.step.iter_mut().zip(&self.grad) {
            *s = -g;
        }
        chol.solve_mut(&mut DVectorViewMut::from_slice(&mut self.step, self.p));
        self.step.iter().all(|v| v.is_finite())
    }
}

/// Result of one run.
struct Run {
    mlp: Mlp,
    mse: f64,
    iterations: usize,
    termination: Termination,
    history: Vec<f64>,
    mu: f64,
    gradient_norm: f64,
}

/// One Levenberg–Marquardt run from `mlp` (Marquardt 1963; Hagan & Menhaj 1994 schedule for μ).
fn run<O: Observer + ?Sized>(mut mlp: Mlp, data: &Data, s: &LmSettings, observer: &mut O) -> Run {
    let n = data.t.len() as f64;
    let mut ws = Workspace::new(data.t.len(), &mlp);
    let mut trial = mlp.clone();
    let mut sse_now = ws.linearise(&mlp, data);
    let mut mu = s.mu_initial;
    let mut history = Vec::with_capacity(s.max_iterations.min(100_000) + 1);
    let mut iterations = 0;
    let mut gradient_norm;
    let termination = loop {
        let mse = sse_now / n;
        history.push(mse);
        observer.observe(iterations, mse, mu);
        gradient_norm = 2.0 / n * dot(&ws.grad, &ws.grad).sqrt();
        if mse <= s.error_goal {
            break Termination::ErrorGoal;
        }
        if gradient_norm < s.min_gradient {
            break Termination::SmallGradient;
        }
        if iterations >= s.max_iterations {
            break Termination::MaxIterations;
        }
        ws.normal_matrix();
        let accepted = loop {
            if mu > s.mu_max {
                break false;
            }
            if ws.solve(mu) {
                for ((t, &p), &d) in trial
                    .params_mut()
                    .iter_mut()
                    .zip(mlp.params())
                    .zip(&ws.step)
                {
                    *t = p + d;
                }
                let sse_trial = ws.trial_sse(&trial, data);
                if sse_trial < sse_now {
                    break true;
                }
            }
            mu *= s.mu_increase;
        };
        if !accepted {
            break Termination::DampingOverflow;
        }
        mu = (mu * s.mu_decrease).max(MU_FLOOR);
        std::mem::swap(&mut mlp, &mut trial);
        sse_now = ws.relinearise(&mlp, data);
        iterations += 1;
    };
    Run {
        mlp,
        mse: sse_now / n,
        iterations,
        termination,
        history,
        mu,
        gradient_norm,
    }
}

fn initial(n_hidden: usize, data: &Data, s: &LmSettings, k: usize) -> Result<Mlp, NeuralError> {
    let mut mlp = Mlp::new(data.n_inputs, n_hidden)?;
    let mut rng = ChaCha8Rng::seed_from_u64(restart_seed(s.seed, k));
    mlp.init_nguyen_widrow(&data.ranges, &mut rng)?;
    Ok(mlp)
}

/// Picks the lowest final MSE (NaN counts as +∞), ties broken by the lower restart index.
fn assemble(runs: Vec<Run>) -> Result<(Mlp, LmResult), NeuralError> {
    let key = |r: &Run| if r.mse.is_nan() { f64::INFINITY } else { r.mse };
    let mut best = 0;
    for (k, r) in runs.iter().enumerate() {
        if key(r) < key(&runs[best]) {
            best = k;
        }
    }
    let restart_mse = runs.iter().map(|r| r.mse).collect();
    let Some(r) = runs.into_iter().nth(best) else {
        return Err(bad("restarts", 0, ">= 1"));
    };
    let result = LmResult {
        params: r.mlp.params().to_vec(),
        mse: r.mse,
        iterations: r.iterations,
        termination: r.termination,
        history: r.history,
        restart_index: best,
        mu: r.mu,
        gradient_norm: r.gradient_norm,
        restart_mse,
    };
    Ok((r.mlp, result))
}

/// Trains a network with `n_hidden` hidden neurons on (normalised) `inputs` (rows = samples)
/// and `targets`; `settings.restarts` runs in parallel, the best kept.
///
/// # Errors
/// [`NeuralError::InvalidSetting`] for bad settings or `n_hidden == 0`; bad data
/// ([`NeuralError::EmptyData`], [`NeuralError::RaggedRows`], [`NeuralError::NonFinite`],
/// [`NeuralError::LengthMismatch`]).
pub fn train(
    inputs: &[Vec<f64>],
    targets: &[f64],
    n_hidden: usize,
    settings: &LmSettings,
) -> Result<(Mlp, LmResult), NeuralError> {
    settings.validate()?;
    let data = Data::new(inputs, targets)?;
    let runs = (0..settings.restarts)
        .into_par_iter()
        .map(|k| {
            Ok(run(
                initial(n_hidden, &data, settings, k)?,
                &data,
                settings,
                &mut NoObserver,
            ))
        })
        .collect::<Result<Vec<_>, NeuralError>>()?;
    assemble(runs)
}

/// As [`train`], running the restarts sequentially and reporting progress to `observer`;
/// the result is bit-identical to [`train`].
///
/// # Errors
/// As [`train`].
pub fn train_observed<O: Observer + ?Sized>(
    inputs: &[Vec<f64>],
    targets: &[f64],
    n_hidden: usize,
    settings: &LmSettings,
    observer: &mut O,
) -> Result<(Mlp, LmResult), NeuralError> {
    settings.validate()?;
    let data = Data::new(inputs, targets)?;
    let mut runs = Vec::with_capacity(settings.restarts);
    for k in 0..settings.restarts {
        observer.restart(k);
        runs.push(run(
            initial(n_hidden, &data, settings, k)?,
            &data,
            settings,
            observer,
        ));
    }
    assemble(runs)
}

/// One run (no restarts; `settings.restarts` and `seed` are ignored) starting from `mlp`.
///
/// # Errors
/// As [`train`], plus [`NeuralError::DimensionMismatch`] if the data do not have
/// `mlp.n_inputs()` columns and [`NeuralError::InvalidModel`] for an invalid `mlp`.
pub fn train_from<O: Observer + ?Sized>(
    mlp: &Mlp,
    inputs: &[Vec<f64>],
    targets: &[f64],
    settings: &LmSettings,
    observer: &mut O,
) -> Result<(Mlp, LmResult), NeuralError> {
    settings.validate()?;
    mlp.validate()?;
    let data = Data::new(inputs, targets)?;
    if data.n_inputs != mlp.n_inputs() {
        return Err(NeuralError::DimensionMismatch {
            what: "training input columns",
            expected: mlp.n_inputs(),
            found: data.n_inputs,
        });
    }
    observer.restart(0);
    assemble(vec![run(mlp.clone(), &data, settings, observer)])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neural::tests::sine;

    #[test]
    fn deterministic_for_seed_and_thread_count() {
        let (x, t) = sine(60);
        let s = LmSettings {
            max_iterations: 30,
            error_goal: 1e-12,
            seed: 9,
            ..LmSettings::default()
        };
        let (a, ra) = train(&x, &t, 5, &s).unwrap();
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let (b, rb) = one.install(|| train(&x, &t, 5, &s)).unwrap();
        let mut seen = Vec::new();
        let (c, rc) = train_observed(&x, &t, 5, &s, &mut |i: usize, m: f64, _mu: f64| {
            seen.push((i, m))
        })
        .unwrap();
        let bits = |m: &Mlp| m.params().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&b));
        assert_eq!(bits(&a), bits(&c));
        assert_eq!(ra, rb);
        assert_eq!(ra, rc);
        assert_eq!(ra.restart_mse.len(), 3);
        let min = ra.restart_mse.iter().copied().fold(f64::INFINITY, f64::min);
        assert_eq!(ra.mse, min);
        assert_eq!(ra.restart_mse[ra.restart_index], min);
        assert_eq!(seen.iter().filter(|(i, _)| *i == 0).count(), 3);
        assert!(seen.len() > ra.iterations);
        let other = LmSettings {
            seed: 10,
            ..s.clone()
        };
        let (d, _) = train(&x, &t, 5, &other).unwrap();
        assert_ne!(bits(&a), bits(&d));
        let i0 = initial(5, &Data::new(&x, &t).unwrap(), &s, 0).unwrap();
        let i1 = initial(5, &Data::new(&x, &t).unwrap(), &other, 0).unwrap();
        assert_ne!(i0.params(), i1.params());
    }

    #[test]
    fn observer_and_train_from() {
        struct Count(usize, usize);
        impl Observer for Count {
            fn observe(&mut self, _: usize, _: f64, _: f64) {
                self.0 += 1;
            }
            fn restart(&mut self, _: usize) {
                self.1 += 1;
            }
        }
        let (x, t) = sine(40);
        let s = LmSettings {
            max_iterations: 10,
            error_goal: 1e-30,
            restarts: 2,
            ..LmSettings::default()
        };
        let mut c = Count(0, 0);
        let (m, r) = train_observed(&x, &t, 3, &s, &mut c).unwrap();
        assert_eq!(c.1, 2);
        assert!(c.0 > r.iterations);
        let (m2, r2) = train_from(&m, &x, &t, &s, &mut NoObserver).unwrap();
        assert!(r2.mse <= r.mse);
        assert_eq!(m2.n_params(), m.n_params());
        let narrow = vec![vec![0.0, 1.0]; 3];
        assert!(matches!(
            train_from(&m, &narrow, &[0.0; 3], &s, &mut NoObserver),
            Err(NeuralError::DimensionMismatch { .. })
        ));
        let summary = r.to_string();
        assert!(
            summary.starts_with("LM: maximum iterations reached after 10 iterations"),
            "{summary}"
        );
    }

    #[test]
    fn damping_overflow_and_small_gradient() {
        // Identical inputs with conflicting targets: the best fit is the mean (MSE 1), where
        // the gradient vanishes and no step can reduce the error.
        let x = vec![vec![0.3]; 20];
        let t: Vec<f64> = (0..20)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let s = LmSettings {
            min_gradient: 1e-6,
            restarts: 1,
            ..LmSettings::default()
        };
        let (_, r) = train(&x, &t, 2, &s).unwrap();
        assert_eq!(r.termination, Termination::SmallGradient, "{r}");
        assert!((r.mse - 1.0).abs() < 1e-9);
        let s = LmSettings {
            min_gradient: 0.0,
            max_iterations: 100_000,
            restarts: 1,
            ..LmSettings::default()
        };
        let (_, r) = train(&x, &t, 2, &s).unwrap();
        assert_eq!(r.termination, Termination::DampingOverflow, "{r}");
        assert!(r.mu > s.mu_max);
    }

    #[test]
    fn settings_validation() {
        assert!(LmSettings::default().validate().is_ok());
        let with = |f: fn(&mut LmSettings)| {
            let mut s = LmSettings::default();
            f(&mut s);
            s
        };
        let cases: Vec<(LmSettings, &str)> = vec![
            (with(|s| s.error_goal = 0.0), "error_goal"),
            (with(|s| s.error_goal = -1.0), "error_goal"),
            (with(|s| s.error_goal = f64::NAN), "error_goal"),
            (with(|s| s.mu_initial = 0.0), "mu_initial"),
            (with(|s| s.mu_increase = 1.0), "mu_increase"),
            (with(|s| s.mu_decrease = 1.0), "mu_decrease"),
            (with(|s| s.mu_decrease = 0.0), "mu_decrease"),
            (with(|s| s.mu_max = 1e-4), "mu_max"),
            (with(|s| s.mu_max = f64::INFINITY), "mu_max"),
            (with(|s| s.restarts = 0), "restarts"),
            (with(|s| s.min_gradient = -1.0), "min_gradient"),
        ];
        for (s, name) in cases {
            match s.validate() {
                Err(NeuralError::InvalidSetting { name: n, value, .. }) => {
                    assert_eq!(n, name);
                    assert!(!value.is_empty());
                }
                other => panic!("{name}: {other:?}"),
            }
        }
        let e = LmSettings {
            error_goal: -2.5,
            ..Default::default()
        }
        .validate()
        .unwrap_err();
        assert!(e.to_string().contains("-2.5"), "{e}");
        let (x, t) = sine(10);
        assert!(train(&x, &t, 0, &LmSettings::default()).is_err());
        assert!(train(&x, &t[..5], 2, &LmSettings::default()).is_err());
        let partial: LmSettings = serde_json::from_str("{\"seed\": 4}").unwrap();
        assert_eq!(
            partial,
            LmSettings {
                seed: 4,
                ..Default::default()
            }
        );
    }

    #[test]
    fn damped_step_solves_the_normal_equations() {
        let (x, t) = sine(60);
        let data = Data::new(&x, &t).unwrap();
        let mlp = initial(5, &data, &LmSettings::default(), 0).unwrap();
        let mut ws = Workspace::new(data.t.len(), &mlp);
        ws.linearise(&mlp, &data);
        ws.normal_matrix();
        let p = ws.p;
        let j = DMatrix::from_row_slice(data.t.len(), p, &ws.jac);
        let mu = 1e-3;
        assert!(ws.solve(mu));
        let h = j.tr_mul(&j) + DMatrix::identity(p, p) * mu;
        let g = nalgebra::DVector::from_column_slice(&ws.grad);
        let reference = h.lu().solve(&(-&g)).unwrap();
        for (a, r) in ws.step.iter().zip(reference.iter()) {
            assert!((a - r).abs() <= 1e-8 * r.abs().max(1.0), "{a} vs {r}");
        }
        // An indefinite H + mu I is a rejected step.
        ws.hess = -DMatrix::identity(p, p);
        assert!(!ws.solve(0.5));
    }
}
