//! The training set of method.md section 8 (analytic correlations of the healthy model at random
//! operating conditions) and the training of the networks by Levenberg–Marquardt.

use nalgebra::DMatrix;
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use rand_distr::Distribution;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{CorrRef, CorrelationSet, NetworkSpec, ResidualError};
use crate::analysis::{
    Covariance, harmonic_correlation, lyapunov_solver, unbalance_response, unit_noise_covariance,
};
use crate::closed_loop::ClosedLoop;
use crate::excitation::{TestSignal, Unbalance};
use crate::neural::{
    LinearModel, LinearSettings, LmResult, NetworkModel, NetworkSettings, Termination,
};
use crate::rig::{Rig, rad_s_to_rpm, rpm_to_rad_s};

/// Settings of the training set and the training.
///
/// | name | default | unit | range |
/// |---|---|---|---|
/// | `samples` | 400 | - | >= 10 |
/// | `validation_samples` | 100 | - | >= 0 |
/// | `unbalance_mass` | [5e-5, 2e-4] (0.05-0.2 g per disc, random phases with a random spread) | kg | 0 <= lo <= hi |
/// | `speed_rpm` | operating speed -10 %, +10 % (2700-3300 rpm) | rpm | 0 <= lo <= hi |
/// | `noise_percent` | [0, 40] | % | 0 <= lo <= hi |
/// | `seed` | 1 | - | any |
/// | `single_point` | false | - | the paper's single noise-free point (makes inputs collinear) |
/// | `network` | 10 hidden neurons, LM goal 1e-7, 3 restarts | - | see `NetworkSettings` |
/// | `scale_free` | true | - | train on correlations divided by the RMS of the sample's inputs |
/// | `jitter` | 0 | relative | >= 0; inputs of a copy of each sample multiplied by 1 + jitter N(0,1) |
/// | `jitter_copies` | 1 | - | >= 0 |
/// | `candidates` | 4 | - | >= 1 |
///
/// Why candidates: the inputs of the mechanical networks (A1, A4) are nearly collinear, and a fit
/// to exact analytic samples reaches the error goal with an input gain that depends on the
/// initialisation. Windowed estimates carry a statistical scatter of a few 0.1 %, which a high-gain
/// network amplifies: measured on the reference rig over four seeds, the healthy MSD of A1 on 4 s
/// windows ranged from 0.1 % to 1.3 %. Training several candidates and keeping the one that does
/// best on simulated healthy windows removes that lottery. (Input jitter, a Tikhonov regulariser,
/// also lowers the gain, but it puts a floor under the training error that the goal then never
/// reaches; it is offered, off by default.)
///
/// The paper and method.md name an error goal of 1e-6 on the normalised MSE. Measured on the
/// reference rig, that goal leaves network A1 at 0.056 % MSD on held-out healthy samples, above the
/// 0.05 % the detector is meant to add at most; the default is therefore 1e-7 (0.02 % or less, a few
/// more iterations). `error_goal = 1e-6` restores the paper's value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingSettings {
    /// Training samples N.
    pub samples: usize,
    /// Held-out samples for the reported generalisation error.
    pub validation_samples: usize,
    /// Range of the unbalance mass per disc (kg).
    pub unbalance_mass: [f64; 2],
    /// Range of the speed (rpm); `None`: +-10 % of the operating speed.
    pub speed_rpm: Option<[f64; 2]>,
    /// Range of the noise level (%).
    pub noise_percent: [f64; 2],
    /// Seed.
    pub seed: u64,
    /// Use the paper's single noise-free operating point for every sample (an option only).
    pub single_point: bool,
    /// Network and Levenberg–Marquardt settings.
    pub network: NetworkSettings,
    /// Train on the scale-free form `y/s = g(x/s)` with `s` the RMS of the sample's inputs
    /// (see [`TrainedNetwork`]); `false` trains on the raw correlations as the paper does.
    pub scale_free: bool,
    /// Relative input jitter: each training sample is repeated `jitter_copies` times with every
    /// input multiplied by `1 + jitter N(0,1)` (training with noise, a Tikhonov regulariser of the
    /// network's input gain: Bishop, Neural Computation 7, 1995).
    pub jitter: f64,
    /// Jittered copies per sample.
    pub jitter_copies: usize,
    /// Networks trained per definition (each with its own seed); the detector keeps the one with
    /// the lowest MSD on simulated healthy windows (see `diagnosis::train_detector`).
    pub candidates: usize,
}

impl Default for TrainingSettings {
    fn default() -> Self {
        TrainingSettings {
            samples: 400,
            validation_samples: 100,
            unbalance_mass: [0.05e-3, 0.2e-3],
            speed_rpm: None,
            noise_percent: [0.0, 40.0],
            seed: 1,
            single_point: false,
            network: {
                let mut n = NetworkSettings::default();
                n.lm.error_goal = 1e-7;
                n
            },
            scale_free: true,
            jitter: 0.0,
            jitter_copies: 1,
            candidates: 4,
        }
    }
}

/// The most training samples: each is a Lyapunov solve of the closed loop.
pub const MAX_TRAINING_SAMPLES: usize = 100_000;

impl TrainingSettings {
    /// Check the settings.
    ///
    /// # Errors
    /// [`ResidualError::Settings`] naming the setting and value.
    pub fn validate(&self) -> Result<(), ResidualError> {
        let bad = |m: String| Err(ResidualError::Settings(m));
        if self.samples < 10 {
            return bad(format!("samples = {} must be at least 10", self.samples));
        }
        if self.validation_samples > MAX_TRAINING_SAMPLES {
            return bad(format!(
                "validation_samples = {} is more than {MAX_TRAINING_SAMPLES}",
                self.validation_samples
            ));
        }
        if self.samples > MAX_TRAINING_SAMPLES {
            return bad(format!(
                "samples = {} is more than {MAX_TRAINING_SAMPLES}",
                self.samples
            ));
        }
        let range = |name: &str, r: [f64; 2]| -> Result<(), ResidualError> {
            if !(r[0].is_finite() && r[1].is_finite() && r[0] >= 0.0 && r[0] <= r[1]) {
                return Err(ResidualError::Settings(format!(
                    "{name} = [{}, {}] must be finite with 0 <= low <= high",
                    r[0], r[1]
                )));
            }
            Ok(())
        };
        range("unbalance_mass", self.unbalance_mass)?;
        range("noise_percent", self.noise_percent)?;
        if let Some(s) = self.speed_rpm {
            range("speed_rpm", s)?;
        }
        if self.candidates == 0 {
            return bad("candidates = 0: at least one network per definition is needed".into());
        }
        if !(self.jitter.is_finite() && self.jitter >= 0.0) {
            return bad(format!("jitter = {} must be >= 0", self.jitter));
        }
        self.network
            .validate()
            .map_err(|e| ResidualError::Settings(e.to_string()))
    }

    /// The speed range (rpm) for a rig.
    pub fn speed_range(&self, rig: &Rig) -> [f64; 2] {
        self.speed_rpm
            .unwrap_or_else(|| [0.9 * rig.speed_rpm(), 1.1 * rig.speed_rpm()])
    }
}

/// Analytic correlations at random healthy operating conditions.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrainingSet {
    /// The correlations, one column each.
    pub correlations: Vec<CorrRef>,
    /// One row per sample.
    pub rows: Vec<Vec<f64>>,
    /// Speed of each sample (rpm).
    pub speed_rpm: Vec<f64>,
    /// Noise level of each sample (%).
    pub noise_percent: Vec<f64>,
}

impl TrainingSet {
    /// Column of a correlation.
    pub fn column(&self, c: &CorrRef) -> Option<usize> {
        self.correlations.iter().position(|x| x == c)
    }

    /// Inputs and targets of a network.
    ///
    /// # Errors
    /// [`ResidualError::MissingCorrelation`] when the set lacks a correlation of the network.
    pub fn network_data(
        &self,
        spec: &NetworkSpec,
    ) -> Result<(Vec<Vec<f64>>, Vec<f64>), ResidualError> {
        let cols: Result<Vec<usize>, ResidualError> = spec
            .inputs
            .iter()
            .map(|c| {
                self.column(c)
                    .ok_or_else(|| ResidualError::MissingCorrelation(c.clone()))
            })
            .collect();
        let cols = cols?;
        let out = self
            .column(&spec.output)
            .ok_or_else(|| ResidualError::MissingCorrelation(spec.output.clone()))?;
        let x = self
            .rows
            .iter()
            .map(|r| cols.iter().map(|&c| r[c]).collect())
            .collect();
        let y = self.rows.iter().map(|r| r[out]).collect();
        Ok((x, y))
    }
}

/// Random operating condition of sample `index` (its own ChaCha8 stream of `seed`).
fn condition(rig: &Rig, settings: &TrainingSettings, index: u64) -> (f64, f64, Vec<Unbalance>) {
    if settings.single_point {
        return (rig.speed, 0.0, rig.excitation.unbalances.clone());
    }
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    rng.set_stream(index);
    let [s0, s1] = settings.speed_range(rig);
    let speed_rpm = s0 + (s1 - s0) * rng.random::<f64>();
    let [n0, n1] = settings.noise_percent;
    let noise = n0 + (n1 - n0) * rng.random::<f64>();
    let [m0, m1] = settings.unbalance_mass;
    // Random phases with a random spread: a common phase plus per-disc deviations of up to
    // +-spread*180 degrees, spread uniform in [0, 1]. Spread 0 is the in-phase set of the paper's
    // own operating point (0.1 g at 0 degrees on every disc), which independent phases would leave
    // at the edge of the training range.
    let common = std::f64::consts::TAU * rng.random::<f64>();
    let spread = rng.random::<f64>();
    let unbalances = rig
        .rotor
        .discs
        .iter()
        .map(|d| {
            let radius = rig
                .excitation
                .unbalances
                .iter()
                .find(|u| u.node == d.node)
                .map(|u| u.radius)
                .unwrap_or(0.025);
            let mass = m0 + (m1 - m0) * rng.random::<f64>();
            let phase = common + spread * std::f64::consts::PI * (2.0 * rng.random::<f64>() - 1.0);
            Unbalance {
                node: d.node,
                mass,
                radius,
                phase,
            }
        })
        .collect();
    (rpm_to_rad_s(speed_rpm), noise, unbalances)
}

/// Analytic correlations of one closed loop under given unbalances and noise intensity.
///
/// # Errors
/// An unstable loop or a failed solve.
pub fn analytic_correlations(
    cl: &ClosedLoop,
    unbalances: &[Unbalance],
    noise_intensity: f64,
    signals: &[TestSignal],
) -> Result<(DMatrix<f64>, nalgebra::DVector<nalgebra::Complex<f64>>), ResidualError> {
    cl.require_stable()?;
    let x = unbalance_response(cl, unbalances, cl.speed())?;
    let mut p = harmonic_correlation(&x);
    if !signals.is_empty() {
        p += crate::analysis::injection_correlation(cl, signals)?;
    }
    if noise_intensity > 0.0 {
        let solver = lyapunov_solver(cl)?;
        let (p1, _, _) = unit_noise_covariance(cl, &solver)?;
        p += p1 * noise_intensity;
    }
    Ok((p, x))
}

/// Generate `count` samples starting at stream `first` (training: 0.., validation: after them).
///
/// # Errors
/// An unstable loop at a sampled speed, a bad correlation name, or a failed solve.
pub fn generate_training_set(
    rig: &Rig,
    correlations: &[CorrRef],
    settings: &TrainingSettings,
    first: u64,
    count: usize,
    progress: &(dyn Fn() + Sync),
    signals: &[TestSignal],
) -> Result<TrainingSet, ResidualError> {
    settings.validate()?;
    let base = rig.closed_loop()?;
    let idx: Result<Vec<(usize, usize)>, ResidualError> =
        correlations.iter().map(|c| c.indices(&base)).collect();
    let idx = idx?;
    let noise = &rig.excitation.noise;
    let samples: Result<Vec<(Vec<f64>, f64, f64)>, ResidualError> = (0..count as u64)
        .into_par_iter()
        .map(|i| {
            let (speed, level, unb) = condition(rig, settings, first + i);
            let cl = rig.closed_loop_at(speed)?;
            let w = crate::excitation::Noise::intensity_for(
                level,
                noise.reference_force_rms,
                noise.correlation_time,
            );
            let (p, _) = analytic_correlations(&cl, &unb, w, signals)?;
            progress();
            Ok((
                idx.iter().map(|&(a, b)| p[(a, b)]).collect(),
                rad_s_to_rpm(speed),
                level,
            ))
        })
        .collect();
    let samples = samples?;
    Ok(TrainingSet {
        correlations: correlations.to_vec(),
        rows: samples.iter().map(|s| s.0.clone()).collect(),
        speed_rpm: samples.iter().map(|s| s.1).collect(),
        noise_percent: samples.iter().map(|s| s.2).collect(),
    })
}

/// The exact-residual oracle's inputs from an analytic covariance.
pub fn correlation_set(
    cl: &ClosedLoop,
    cov: &Covariance,
    unbalances: &[Unbalance],
) -> CorrelationSet {
    let map = crate::rotor::DofMap {
        n_nodes: cl.n_dof() / 4,
    };
    let f = crate::excitation::unbalance_forces(map, unbalances, cl.speed());
    let x = &cov.x_harmonic;
    let s = DMatrix::from_fn(cl.n_dof(), cl.n_states(), |m, l| {
        0.5 * (f[m] * x[l].conj()).re
    });
    CorrelationSet {
        p: cov.p.clone(),
        force_state: s,
        noise_intensity: cov.noise_intensity,
    }
}

/// `100 RMS(meas - pred) / RMS(meas)` (method.md section 8).
pub fn msd_percent(measured: &[f64], predicted: &[f64]) -> f64 {
    let n = measured.len().min(predicted.len());
    if n == 0 {
        return f64::NAN;
    }
    let num: f64 = (0..n)
        .map(|i| (measured[i] - predicted[i]).powi(2))
        .sum::<f64>();
    let den: f64 = measured[..n].iter().map(|v| v * v).sum::<f64>();
    100.0 * (num / den).sqrt()
}

/// A trained network with its baseline and training summary.
///
/// Zero-lag correlations scale with the square of the vibration amplitude, and the healthy
/// relation between them is homogeneous of degree one: scaling every unbalance and the noise
/// intensity by `c` scales inputs and output by `c`. The training set spans more than a thousand to
/// one in level (unbalance phases can add up or cancel), and a network fitted to raw, z-scored
/// correlations spends its accuracy on the largest ones: measured on the reference rig, it is off by
/// 0.15-0.3 % at the paper's own operating point, three times the statistical scatter of a 4 s window.
/// With `scale_free` (the default) the network maps `x/s` to `y/s`, `s = RMS(x)`, and predicts
/// `y = s g(x/s)`: the same relation, with the same relative accuracy at every level.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrainedNetwork {
    /// The definition.
    pub spec: NetworkSpec,
    /// Whether the model maps scale-free correlations (`x/s -> y/s`, `s = RMS(x)`).
    pub scale_free: bool,
    /// The MLP with its normalisations.
    pub model: NetworkModel,
    /// The linear least-squares baseline on the same inputs.
    pub linear: LinearModel,
    /// Summary of the Levenberg–Marquardt run kept.
    pub report: TrainingReport,
}

/// What training a network did.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrainingReport {
    /// Final normalised MSE.
    pub mse: f64,
    /// Iterations of the kept run.
    pub iterations: usize,
    /// Why it stopped.
    pub termination: Termination,
    /// Which restart was kept.
    pub restart_index: usize,
    /// MSD (%) on the held-out samples, network.
    pub validation_msd_percent: f64,
    /// MSD (%) on the held-out samples, linear baseline.
    pub linear_validation_msd_percent: f64,
    /// Which candidate was kept (0-based).
    #[serde(default)]
    pub candidate: usize,
    /// Largest MSD (%) of the kept candidate on the simulated healthy selection records.
    #[serde(default)]
    pub selection_msd_percent: f64,
}

/// The RMS of a sample's inputs, the scale of the scale-free form.
pub fn input_scale(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len().max(1) as f64).sqrt()
}

fn scale_free_data(x: &[Vec<f64>], y: &[f64]) -> (Vec<Vec<f64>>, Vec<f64>) {
    let mut xs = Vec::with_capacity(x.len());
    let mut ys = Vec::with_capacity(y.len());
    for (r, t) in x.iter().zip(y.iter()) {
        let s = input_scale(r);
        let s = if s > 0.0 { s } else { 1.0 };
        xs.push(r.iter().map(|v| v / s).collect());
        ys.push(t / s);
    }
    (xs, ys)
}

impl TrainedNetwork {
    /// Predicted output for inputs in the order of `spec.inputs`.
    pub fn predict(&self, x: &[f64]) -> f64 {
        if self.scale_free {
            let s = input_scale(x);
            if s.is_nan() || s <= 0.0 {
                return f64::NAN;
            }
            let xs: Vec<f64> = x.iter().map(|v| v / s).collect();
            s * self.model.predict(&xs)
        } else {
            self.model.predict(x)
        }
    }
}

/// Train every network on a training set (in parallel), and measure each on a validation set.
///
/// # Errors
/// [`ResidualError::Training`] naming the network.
pub fn train_networks(
    specs: &[NetworkSpec],
    train: &TrainingSet,
    validation: &TrainingSet,
    settings: &TrainingSettings,
) -> Result<Vec<TrainedNetwork>, ResidualError> {
    specs
        .par_iter()
        .map(|spec| {
            let err = |e: crate::neural::NeuralError| ResidualError::Training {
                network: spec.name.clone(),
                message: e.to_string(),
            };
            let (mut x, mut y) = train.network_data(spec)?;
            if settings.jitter > 0.0 {
                let (x0, y0) = (x.clone(), y.clone());
                let mut rng = ChaCha8Rng::seed_from_u64(settings.seed ^ 0x717E_u64);
                for _ in 0..settings.jitter_copies {
                    for (r, t) in x0.iter().zip(y0.iter()) {
                        let row: Vec<f64> = r
                            .iter()
                            .map(|v| {
                                let e: f64 = rand_distr::StandardNormal.sample(&mut rng);
                                v * (1.0 + settings.jitter * e)
                            })
                            .collect();
                        x.push(row);
                        y.push(*t);
                    }
                }
            }
            let (model, res): (NetworkModel, LmResult) = if settings.scale_free {
                let (xs, ys) = scale_free_data(&x, &y);
                NetworkModel::fit(&xs, &ys, &settings.network).map_err(err)?
            } else {
                NetworkModel::fit(&x, &y, &settings.network).map_err(err)?
            };
            let (linear, _) = LinearModel::fit(&x, &y, &LinearSettings::default()).map_err(err)?;
            let (vx, vy) = validation.network_data(spec)?;
            let trained = TrainedNetwork {
                spec: spec.clone(),
                scale_free: settings.scale_free,
                model,
                linear,
                report: TrainingReport {
                    mse: res.mse,
                    iterations: res.iterations,
                    termination: res.termination,
                    restart_index: res.restart_index,
                    validation_msd_percent: f64::NAN,
                    linear_validation_msd_percent: f64::NAN,
                    candidate: 0,
                    selection_msd_percent: f64::NAN,
                },
            };
            let (vmsd, lmsd) = if vy.is_empty() {
                (f64::NAN, f64::NAN)
            } else {
                let p: Vec<f64> = vx.iter().map(|r| trained.predict(r)).collect();
                let pl: Vec<f64> = vx.iter().map(|r| trained.linear.predict(r)).collect();
                (msd_percent(&vy, &p), msd_percent(&vy, &pl))
            };
            Ok(TrainedNetwork {
                spec: trained.spec,
                scale_free: trained.scale_free,
                model: trained.model,
                linear: trained.linear,
                report: TrainingReport {
                    mse: res.mse,
                    iterations: res.iterations,
                    termination: res.termination,
                    restart_index: res.restart_index,
                    validation_msd_percent: vmsd,
                    linear_validation_msd_percent: lmsd,
                    candidate: 0,
                    selection_msd_percent: f64::NAN,
                },
            })
        })
        .collect()
}
