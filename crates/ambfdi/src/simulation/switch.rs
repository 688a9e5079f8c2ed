//! A simulation whose machine changes during the run: the healthy closed loop up to a sample,
//! then the faulty one, the physical state carried over, so that a stream goes from healthy to
//! faulty the way a machine does when a fault appears (`simulate --fault-at T`).

use super::SimulationError;
use super::plan::SimulationPlan;
use super::run::{Noise, Outputs, RunOptions, SampleSink, check, start_state};
use super::stepper::BLOCK;

/// Run `before` for samples `0..switch_at`, then `after` from sample `switch_at` on, feeding
/// every sample to `sink` in blocks. One generator draws every random number in sample order
/// (the stationary start of `before` first). At the switch the physical state carries over:
/// the state of `after` is that of `before` plus the unbalance response of `before` minus that
/// of `after` at the switch time (the unbalance response of each loop is superposed
/// analytically, [`SimulationPlan::harmonic_state`]), so the displacements, velocities and
/// controller states are continuous and the new loop's transient follows. A `switch_at` at or
/// beyond the end is [`super::run`] of `before`.
///
/// # Errors
/// [`SimulationError::Settings`] for zero samples, or plans of different state dimension,
/// channels, rate, speed or test signals (a fault changes the loop's matrices, not its states);
/// any sink error.
pub fn run_switched(
    before: &SimulationPlan,
    after: &SimulationPlan,
    switch_at: u64,
    options: RunOptions,
    sink: &mut dyn SampleSink,
    progress: &mut dyn FnMut(u64),
) -> Result<(), SimulationError> {
    check(options)?;
    compatible(before, after)?;
    let mut noise = Noise::new(before, options);
    let mut stepper = before.stepper.clone();
    let start = noise.start();
    start_state(before, options, &mut stepper, &start);
    let mut out = Outputs::new(before);
    let mut eta = vec![0.0; noise.n_in * BLOCK];
    let end_before = switch_at.min(options.n_samples);
    let mut k0 = 0u64;
    while k0 < end_before {
        let b = (end_before - k0).min(BLOCK as u64) as usize;
        noise.block(k0, b, &mut eta);
        out.block(before, k0, b, sink, |y| stepper.block(b, &eta, y))?;
        k0 += b as u64;
        progress(k0);
    }
    if k0 >= options.n_samples {
        return Ok(());
    }
    // Carry the physical state over: x = D x_b, plus the unbalance response of the old loop,
    // minus that of the new one, at t = k0 h.
    let xb = stepper.state(&before.basis);
    let (s, c) = (before.omega * (k0 as f64 * before.h)).sin_cos();
    let harmonic = |p: &SimulationPlan, i: usize| {
        let x = p.harmonic_state[i];
        x.re * c - x.im * s
    };
    let d0 = &before.discretisation.balancing.scale;
    let d1 = &after.discretisation.balancing.scale;
    let x1: Vec<f64> = (0..xb.len())
        .map(|i| (xb[i] * d0[i] + harmonic(before, i) - harmonic(after, i)) / d1[i])
        .collect();
    let mut stepper = after.stepper.clone();
    stepper.set_state(&after.basis, &x1);
    let mut noise = noise.continued(after);
    let mut eta = vec![0.0; noise.n_in * BLOCK];
    let mut out = Outputs::new(after);
    while k0 < options.n_samples {
        let b = (options.n_samples - k0).min(BLOCK as u64) as usize;
        noise.block(k0, b, &mut eta);
        out.block(after, k0, b, sink, |y| stepper.block(b, &eta, y))?;
        k0 += b as u64;
        progress(k0);
    }
    Ok(())
}

/// Two plans one stream can switch between.
fn compatible(a: &SimulationPlan, b: &SimulationPlan) -> Result<(), SimulationError> {
    let bad = |what: &str| {
        Err(SimulationError::Settings(format!(
            "the healthy and the faulty loop differ in {what}: a fault may change the loop's matrices, not its states, channels, rate or speed"
        )))
    };
    if a.info.n_states != b.info.n_states {
        return bad(&format!(
            "state dimension ({} and {})",
            a.info.n_states, b.info.n_states
        ));
    }
    if a.labels() != b.labels() || a.view != b.view {
        return bad("channels");
    }
    if a.h != b.h {
        return bad("sample rate");
    }
    if a.omega != b.omega {
        return bad("speed");
    }
    if a.signals.len() != b.signals.len() {
        return bad("test signals");
    }
    Ok(())
}
