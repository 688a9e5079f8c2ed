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
    check(options)?;
    let mut noise = Noise::new(plan, options);
    let mut stepper = plan.stepper.clone();
    let start = noise.start();
    start_state(plan, options, &mut stepper, &start);
    let mut out = Outputs::new(plan);
    let mut eta = vec![0.0; noise.n_in * BLOCK];
    let mut k0 = 0u64;
    while k0 < options.n_samples {
        let b = (options.n_samples - k0).min(BLOCK as u64) as usize;
        noise.block(k0, b, &mut eta);
        out.block(plan, k0, b, sink, |y| stepper.block(b, &eta, y))?;
        k0 += b as u64;
        progress(k0);
    }
    Ok(())
}

/// As [`run`], with the random numbers drawn on a second thread while this one steps the loop
/// and feeds the sink; the modal input `G H` of each block is formed by whichever thread has time
/// for it (the noise thread while the stepper has work queued, else the stepper), the same
/// product either way: the same numbers in the same order and the same products, so the same
/// samples to the bit as [`run`], in about half the time of the two halves together. For one long
/// simulation on a machine with a core to spare (many simulations at once are better run side by
/// side).
///
/// # Errors
/// As [`run`].
pub fn run_pipelined(
    plan: &SimulationPlan,
    options: RunOptions,
    sink: &mut dyn SampleSink,
    progress: &mut dyn FnMut(u64),
) -> Result<(), SimulationError> {
    pipelined(plan, options, sink, progress, &|queued, _| queued > 0)
}

/// [`run_pipelined`] with the choice of where block `j` of a batch has its modal input formed
/// given to `on_noise_thread(batches queued, j)`: any choice gives the same bits (a hook for
/// `tests/simulation.rs`, which tries several).
#[doc(hidden)]
pub fn pipelined(
    plan: &SimulationPlan,
    options: RunOptions,
    sink: &mut dyn SampleSink,
    progress: &mut dyn FnMut(u64),
    on_noise_thread: &(dyn Fn(usize, usize) -> bool + Sync),
) -> Result<(), SimulationError> {
    check(options)?;
    /// Blocks per message (a few milliseconds of work, so that the hand-over, which can wait for
    /// the scheduler on a busy machine, is rare) and messages in flight.
    const BATCH: usize = 8;
    const DEPTH: usize = 4;
    /// The normals of `BATCH` blocks and their modal inputs, those formed marked `done`.
    struct Batch {
        eta: Vec<f64>,
        u: Vec<f64>,
        done: [bool; BATCH],
    }
    let mut noise = Noise::new(plan, options);
    let start = noise.start();
    let e_len = noise.n_in * BLOCK;
    let u_len = plan.stepper.input_len();
    let (full_tx, full_rx) = std::sync::mpsc::sync_channel::<Batch>(DEPTH);
    let (empty_tx, empty_rx) = std::sync::mpsc::channel::<Batch>();
    for _ in 0..DEPTH + 1 {
        let _ = empty_tx.send(Batch {
            eta: vec![0.0; e_len * BATCH],
            u: vec![0.0; u_len * BATCH],
            done: [false; BATCH],
        });
    }
    // Batches sent and not yet taken by the stepper.
    let queued = std::sync::atomic::AtomicUsize::new(0);
    let blocks = |k0: u64| {
        (0..BATCH)
            .map(move |j| k0 + (j * BLOCK) as u64)
            .take_while(move |&k| k < options.n_samples)
            .map(move |k| (k, (options.n_samples - k).min(BLOCK as u64) as usize))
    };
    std::thread::scope(|scope| {
        let queued = &queued;
        // The noise thread: the normals of every block, and the modal input of those blocks
        // drawn while the stepper has a batch waiting (it is then the slower half).
        scope.spawn(move || {
            let mut k0 = 0u64;
            while k0 < options.n_samples {
                let Ok(mut batch) = empty_rx.recv() else {
                    return;
                };
                for (j, (k, b)) in blocks(k0).enumerate() {
                    let eta = &mut batch.eta[j * e_len..(j + 1) * e_len];
                    noise.block(k, b, eta);
                    let here =
                        on_noise_thread(queued.load(std::sync::atomic::Ordering::Relaxed), j);
                    if here {
                        plan.stepper
                            .input(b, eta, &mut batch.u[j * u_len..(j + 1) * u_len]);
                    }
                    batch.done[j] = here;
                }
                queued.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                if full_tx.send(batch).is_err() {
                    return;
                }
                k0 += (BATCH * BLOCK) as u64;
            }
        });
        // Owned here, so that an early return drops both ends and the noise thread stops
        // (it is joined when the scope ends).
        let (full_rx, empty_tx) = (full_rx, empty_tx);
        let mut stepper = plan.stepper.clone();
        let lost = || SimulationError::Settings("the noise thread stopped".into());
        start_state(plan, options, &mut stepper, &start);
        let mut out = Outputs::new(plan);
        let mut k0 = 0u64;
        while k0 < options.n_samples {
            let mut batch = full_rx.recv().map_err(|_| lost())?;
            queued.fetch_sub(1, std::sync::atomic::Ordering::Relaxed);
            for (j, (k, b)) in blocks(k0).enumerate() {
                let uj = &mut batch.u[j * u_len..(j + 1) * u_len];
                if !batch.done[j] {
                    stepper.input(b, &batch.eta[j * e_len..(j + 1) * e_len], uj);
                }
                out.block(plan, k, b, sink, |y| stepper.advance(b, uj, y))?;
                progress(k + b as u64);
            }
            let _ = empty_tx.send(batch);
            k0 += (BATCH * BLOCK) as u64;
        }
        Ok(())
    })
}

pub(super) fn check(options: RunOptions) -> Result<(), SimulationError> {
    if options.n_samples == 0 {
        return Err(SimulationError::Settings(
            "a simulation needs at least one sample".into(),
        ));
    }
    Ok(())
}

/// The random (and known) inputs of the stepper: one seeded generator, drawn in a fixed order
/// (the stationary start first, then every sample's normals).
pub(super) struct Noise<'a> {
    plan: &'a SimulationPlan,
    rng: Xoshiro256PlusPlus,
    stationary: bool,
    /// Inputs per sample: `r` normals, then the test signals' values.
    pub(super) n_in: usize,
    r: usize,
}

impl<'a> Noise<'a> {
    pub(super) fn new(plan: &'a SimulationPlan, options: RunOptions) -> Self {
        let n_in = plan.stepper.noise_rank();
        Noise {
            plan,
            rng: Xoshiro256PlusPlus::seed_from_u64(options.seed),
            stationary: options.stationary_start,
            n_in,
            r: n_in - plan.signals.len(),
        }
    }

    /// The inputs of another plan, drawn from where this generator stands (a loop switched
    /// during a run, [`super::run_switched`]).
    pub(super) fn continued<'b>(&self, plan: &'b SimulationPlan) -> Noise<'b> {
        let n_in = plan.stepper.noise_rank();
        Noise {
            plan,
            rng: self.rng.clone(),
            stationary: self.stationary,
            n_in,
            r: n_in - plan.signals.len(),
        }
    }

    /// The normals of the stationary start (none without one).
    pub(super) fn start(&mut self) -> Vec<f64> {
        let r0 = if self.stationary {
            self.plan.p_noise_factor_b.ncols()
        } else {
            0
        };
        (0..r0)
            .map(|_| StandardNormal.sample(&mut self.rng))
            .collect()
    }

    /// The inputs of samples `k0..k0 + b`, sample by sample.
    pub(super) fn block(&mut self, k0: u64, b: usize, eta: &mut [f64]) {
        let (n_in, r) = (self.n_in, self.r);
        if self.plan.signals.is_empty() {
            for e in eta[..r * b].iter_mut() {
                *e = StandardNormal.sample(&mut self.rng);
            }
        } else {
            for s in 0..b {
                let col = &mut eta[s * n_in..(s + 1) * n_in];
                for e in col[..r].iter_mut() {
                    *e = StandardNormal.sample(&mut self.rng);
                }
                for (j, sig) in self.plan.signals.iter().enumerate() {
                    col[r + j] = sig.value(k0 + s as u64);
                }
            }
        }
    }
}

/// Set the stepper's initial state: a draw from the noise covariance plus the periodic steady
/// state of the test signals (the unbalance is superposed analytically), or zero.
pub(super) fn start_state(
    plan: &SimulationPlan,
    options: RunOptions,
    stepper: &mut super::stepper::BlockStepper,
    eta: &[f64],
) {
    if options.stationary_start {
        let mut x0 = plan.periodic_start_b.clone();
        if !eta.is_empty() {
            x0 += &plan.p_noise_factor_b * nalgebra::DVector::from_column_slice(eta);
        }
        stepper.set_state(&plan.basis, x0.as_slice());
    } else {
        stepper.set_state(&plan.basis, &vec![0.0; plan.info.n_states]);
    }
}

/// Work space of the outputs: the stepper's channels plus the unbalance response and the test
/// signals' direct parts.
pub(super) struct Outputs {
    y: Vec<f64>,
    cos: Vec<f64>,
    sin: Vec<f64>,
    hr: Vec<f64>,
    hi: Vec<f64>,
}

impl Outputs {
    pub(super) fn new(plan: &SimulationPlan) -> Self {
        Outputs {
            y: vec![0.0; plan.channels.len() * BLOCK],
            cos: vec![0.0; BLOCK],
            sin: vec![0.0; BLOCK],
            hr: plan.harmonic.iter().map(|c| c.re).collect(),
            hi: plan.harmonic.iter().map(|c| c.im).collect(),
        }
    }

    /// Step samples `k0..k0 + b` (`step` writes the stepper's outputs) and feed them to the sink.
    pub(super) fn block(
        &mut self,
        plan: &SimulationPlan,
        k0: u64,
        b: usize,
        sink: &mut dyn SampleSink,
        step: impl FnOnce(&mut [f64]),
    ) -> Result<(), SimulationError> {
        let nch = plan.channels.len();
        let y = &mut self.y[..nch * b];
        step(y);
        // Unbalance response, superposed analytically: Re(Y e^{j w t}); the phase is computed
        // exactly at the start of each block and rotated within it.
        let (s0, c0) = (plan.omega * (k0 as f64 * plan.h)).sin_cos();
        let (sd, cd) = (plan.omega * plan.h).sin_cos();
        let (mut c, mut s) = (c0, s0);
        for i in 0..b {
            self.cos[i] = c;
            self.sin[i] = s;
            let nc = c * cd - s * sd;
            s = s * cd + c * sd;
            c = nc;
        }
        let (cos, sin) = (&self.cos[..b], &self.sin[..b]);
        for ch in 0..nch {
            let row = &mut y[ch * b..(ch + 1) * b];
            let (a, bb) = (self.hr[ch], self.hi[ch]);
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
        sink.accept_block(k0, plan.info.rate_hz, b, y)
    }
}
