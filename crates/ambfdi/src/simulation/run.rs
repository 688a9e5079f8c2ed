//! Running a plan: a seeded, streaming time-domain simulation feeding sample sinks.

use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;
use rand_distr::{Distribution, StandardNormal};

use super::stepper::BLOCK;

use super::SimulationError;
use super::plan::SimulationPlan;

/// A consumer of simulated samples (CSV writers, correlation accumulators, buffers).
pub trait SampleSink {
    /// Take sample `k` at time `t` with channel values `y`.
    ///
    /// # Errors
    /// A sink may fail (e.g. an I/O error); the simulation stops and passes the error on.
    fn accept(&mut self, k: u64, t: f64, y: &[f64]) -> Result<(), SimulationError>;

    /// The stream breaks here (a gap or a dropped sample in a record): samples after it do not
    /// continue those before it. Windowed consumers drop their incomplete window. The default
    /// does nothing.
    ///
    /// # Errors
    /// As [`SampleSink::accept`].
    fn discontinuity(&mut self) -> Result<(), SimulationError> {
        Ok(())
    }

    /// Take `b` consecutive samples starting at sample `k0` (times `k / rate`), channel-major:
    /// `y[ch * b + s]`. The default gathers each sample and calls [`SampleSink::accept`].
    ///
    /// # Errors
    /// As [`SampleSink::accept`].
    fn accept_block(
        &mut self,
        k0: u64,
        rate: f64,
        b: usize,
        y: &[f64],
    ) -> Result<(), SimulationError> {
        let nch = y.len() / b.max(1);
        let mut sample = vec![0.0; nch];
        for s in 0..b {
            for (ch, v) in sample.iter_mut().enumerate() {
                *v = y[ch * b + s];
            }
            let k = k0 + s as u64;
            self.accept(k, k as f64 / rate, &sample)?;
        }
        Ok(())
    }
}

/// Keeps every sample in memory (tests, plots, short records).
#[derive(Debug, Clone, Default)]
pub struct VecSink {
    /// Times (s).
    pub t: Vec<f64>,
    /// Samples, one row per time.
    pub y: Vec<Vec<f64>>,
}

impl SampleSink for VecSink {
    fn accept(&mut self, _k: u64, t: f64, y: &[f64]) -> Result<(), SimulationError> {
        self.t.push(t);
        self.y.push(y.to_vec());
        Ok(())
    }
}

/// Several sinks fed in turn.
pub struct FanOut<'a>(pub Vec<&'a mut dyn SampleSink>);

impl SampleSink for FanOut<'_> {
    fn accept(&mut self, k: u64, t: f64, y: &[f64]) -> Result<(), SimulationError> {
        for s in self.0.iter_mut() {
            s.accept(k, t, y)?;
        }
        Ok(())
    }

    fn discontinuity(&mut self) -> Result<(), SimulationError> {
        for s in self.0.iter_mut() {
            s.discontinuity()?;
        }
        Ok(())
    }

    fn accept_block(
        &mut self,
        k0: u64,
        rate: f64,
        b: usize,
        y: &[f64],
    ) -> Result<(), SimulationError> {
        for s in self.0.iter_mut() {
            s.accept_block(k0, rate, b, y)?;
        }
        Ok(())
    }
}

/// Options of one run.
///
/// | name | default | unit | range |
/// |---|---|---|---|
/// | `seed` | 1 | - | any u64 (Xoshiro256++ generator, rand's `seed_from_u64`) |
/// | `n_samples` | - | samples | >= 1 |
/// | `stationary_start` | true | - | - |
#[derive(Debug, Clone, Copy)]
pub struct RunOptions {
    /// Seed of the Xoshiro256++ generator.
    pub seed: u64,
    /// Number of samples (t = 0, h, 2h, ...).
    pub n_samples: u64,
    /// Start from a draw of the stationary noise covariance (otherwise from the harmonic state alone).
    pub stationary_start: bool,
}

/// Run a plan, feeding every sample to `sink` in blocks; `progress` is called with the number of
/// samples done after each block.
///
/// # Errors
/// [`SimulationError::Settings`] for zero samples; any sink error.
pub fn run(
    plan: &SimulationPlan,
    options: RunOptions,
    sink: &mut dyn SampleSink,
    progress: &mut dyn FnMut(u64),
) -> Result<(), SimulationError> {
    if options.n_samples == 0 {
        return Err(SimulationError::Settings(
            "a simulation needs at least one sample".into(),
        ));
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(options.seed);
    let mut stepper = plan.stepper.clone();
    let n = plan.info.n_states;
    if options.stationary_start {
        // Stationary start: a draw from the noise covariance plus the periodic steady state of
        // the test signals (the unbalance is superposed analytically).
        let mut x0 = plan.periodic_start_b.clone();
        let r0 = plan.p_noise_factor_b.ncols();
        if r0 > 0 {
            let eta: Vec<f64> = (0..r0).map(|_| StandardNormal.sample(&mut rng)).collect();
            x0 += &plan.p_noise_factor_b * nalgebra::DVector::from_vec(eta);
        }
        stepper.set_state(&plan.basis, x0.as_slice());
    } else {
        stepper.set_state(&plan.basis, &vec![0.0; n]);
    }
    let nch = plan.channels.len();
    let n_in = stepper.noise_rank();
    let n_sig = plan.signals.len();
    let r = n_in - n_sig;
    let mut eta = vec![0.0; n_in * BLOCK];
    let mut y = vec![0.0; nch * BLOCK];
    let mut cos = vec![0.0; BLOCK];
    let mut sin = vec![0.0; BLOCK];
    let hr: Vec<f64> = plan.harmonic.iter().map(|c| c.re).collect();
    let hi: Vec<f64> = plan.harmonic.iter().map(|c| c.im).collect();
    let mut k0 = 0u64;
    while k0 < options.n_samples {
        let b = (options.n_samples - k0).min(BLOCK as u64) as usize;
        if n_sig == 0 {
            for e in eta[..r * b].iter_mut() {
                *e = StandardNormal.sample(&mut rng);
            }
        } else {
            for s in 0..b {
                let col = &mut eta[s * n_in..(s + 1) * n_in];
                for e in col[..r].iter_mut() {
                    *e = StandardNormal.sample(&mut rng);
                }
                for (j, sig) in plan.signals.iter().enumerate() {
                    col[r + j] = sig.value(k0 + s as u64);
                }
            }
        }
        stepper.block(b, &eta, &mut y);
        // Unbalance response, superposed analytically: Re(Y e^{j w t}); the phase is computed
        // exactly at the start of each block and rotated within it.
        let (s0, c0) = (plan.omega * (k0 as f64 * plan.h)).sin_cos();
        let (sd, cd) = (plan.omega * plan.h).sin_cos();
        let (mut c, mut s) = (c0, s0);
        for i in 0..b {
            cos[i] = c;
            sin[i] = s;
            let nc = c * cd - s * sd;
            s = s * cd + c * sd;
            c = nc;
        }
        for ch in 0..nch {
            let row = &mut y[ch * b..(ch + 1) * b];
            let (a, bb) = (hr[ch], hi[ch]);
            for i in 0..b {
                row[i] += a * cos[i] - bb * sin[i];
            }
        }
        for (ch, c) in plan.channels.iter().enumerate() {
            if let Some((j, gain)) = c.injected {
                let sig = &plan.signals[j];
                for i in 0..b {
                    y[ch * b + i] += gain * sig.value(k0 + i as u64);
                }
            }
        }
        sink.accept_block(k0, plan.info.rate_hz, b, &y[..nch * b])?;
        k0 += b as u64;
        progress(k0);
    }
    Ok(())
}
