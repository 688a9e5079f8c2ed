//! The detector's signals derived from what a machine records (method.md sections 9 and 12):
//! bearing displacements from the sensor outputs (`v / ks_nominal`, the sensor view), the
//! controller states by replaying the rig's known controller on the recorded sensor signal, the
//! amplifier command likewise where it is not recorded, and velocities by a five-point central
//! difference of the displacements.
//!
//! The replay is discretised exactly for an input that is, over each step, the cubic through the
//! four nearest samples (a cubic hold: the polynomial-input discretisation of Franklin, Powell &
//! Workman, *Digital Control of Dynamic Systems*, section 6.3, one degree above their first-order
//! hold). Its error is of order `(w h)^4` at frequency `w` and step `h`; a first-order hold's is
//! `(w h)^2 / 12` (0.8 % at 500 Hz and 10 kHz, too close to a 1 % sensor-gain tolerance) and a
//! zero-order hold's `w h / 2`. The start-up transient decays with the controller's own poles;
//! the first [`Derivation::discard`] samples are dropped. The velocity stencil
//! `(z[k-2] - 8 z[k-1] + 8 z[k+1] - z[k+2]) / (12 h)` has a relative error of `(w h)^4 / 30`.
//! Both look two samples ahead: every output lags its input by two samples.

use nalgebra::{DMatrix, DVector};

use super::{SampleSink, SimulationError};
use crate::closed_loop::ClosedLoop;
use crate::linalg::{StateSpace, expm};

/// Coefficients of the five-point first derivative at offsets -2..=2 (times `1 / h`).
const STENCIL: [f64; 5] = [1.0 / 12.0, -8.0 / 12.0, 0.0, 8.0 / 12.0, -1.0 / 12.0];

/// Monomial coefficients `[c0, c1, c2, c3]` of the cubic Lagrange basis through `s = -1, 0, 1, 2`,
/// row `j` for the sample `v[k - 1 + j]`: `v(t_k + s h) = sum_j sum_m CUBIC[j][m] s^m v[k - 1 + j]`.
const CUBIC: [[f64; 4]; 4] = [
    [0.0, -1.0 / 3.0, 0.5, -1.0 / 6.0],
    [1.0, -0.5, -1.0, 0.5],
    [0.0, 1.0, 0.5, -0.5],
    [0.0, -1.0 / 6.0, 0.0, 1.0 / 6.0],
];

/// How one derived channel is computed.
#[derive(Debug, Clone, PartialEq)]
enum Op {
    /// An input as it is.
    Input(usize),
    /// An input times a factor.
    Scaled(usize, f64),
    /// State `k` of replay `r`.
    ReplayState(usize, usize),
    /// The output of replay `r`.
    ReplayOutput(usize),
    /// The five-point derivative of channel `c`.
    Velocity(usize),
}

/// A controller replayed on a recorded sensor signal.
#[derive(Debug, Clone)]
struct Replay {
    /// The sensor input.
    input: usize,
    controller: StateSpace,
    /// `x[k+1] = phi x[k] + sum_j g[j] v[k-1+j]` (cubic hold).
    phi: DMatrix<f64>,
    g: [DVector<f64>; 4],
}

/// Which inputs give which of the detector's channels, and how.
#[derive(Debug, Clone)]
pub struct Derivation {
    inputs: Vec<String>,
    /// Channels computed: the requested outputs first, then intermediates.
    channels: Vec<String>,
    ops: Vec<Op>,
    outputs: usize,
    replays: Vec<Replay>,
    rate_hz: f64,
    discard: usize,
}

impl Derivation {
    /// Plan the derivation of `outputs` (the detector's channel labels) from `inputs` (native
    /// labels such as `z3`, `i_z1`, `d_z1`, or `sensor:<axis>` in volts) at `rate_hz`, with the
    /// nominal closed loop `cl` (its sensor gains and controllers).
    ///
    /// # Errors
    /// [`SimulationError::CannotDerive`] naming an output no input gives, with what it needs.
    pub fn plan(
        cl: &ClosedLoop,
        inputs: &[String],
        outputs: &[String],
        rate_hz: f64,
    ) -> Result<Self, SimulationError> {
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(SimulationError::Settings(format!(
                "rate = {rate_hz} Hz must be finite and positive"
            )));
        }
        let mut d = Derivation {
            inputs: inputs.to_vec(),
            channels: outputs.to_vec(),
            ops: Vec::new(),
            outputs: outputs.len(),
            replays: Vec::new(),
            rate_hz,
            discard: 0,
        };
        let mut i = 0;
        while i < d.channels.len() {
            let label = d.channels[i].clone();
            let op = d.op_for(cl, &label)?;
            d.ops.push(op);
            i += 1;
        }
        // The replay's start-up transient decays with its slowest pole other than the integrator.
        let mut slowest = f64::INFINITY;
        for r in &d.replays {
            for l in r.controller.a.clone().complex_eigenvalues().iter() {
                let re = -l.re;
                if re > 1e-9 * (1.0 + l.norm()) {
                    slowest = slowest.min(re);
                }
            }
        }
        if slowest.is_finite() {
            d.discard = ((20.0 / slowest) * rate_hz).ceil() as usize;
        }
        Ok(d)
    }

    /// Whether `label` can be derived from `inputs` (without planning the rest).
    pub fn can_derive(
        cl: &ClosedLoop,
        inputs: &[String],
        label: &str,
        rate_hz: f64,
    ) -> Result<(), SimulationError> {
        Derivation::plan(cl, inputs, &[label.to_string()], rate_hz).map(|_| ())
    }

    fn input(&self, label: &str) -> Option<usize> {
        self.inputs.iter().position(|x| x == label)
    }

    /// The channel index of `label`, added as an intermediate when absent.
    fn channel(&mut self, label: String) -> usize {
        match self.channels.iter().position(|c| *c == label) {
            Some(i) => i,
            None => {
                self.channels.push(label);
                self.channels.len() - 1
            }
        }
    }

    fn replay_of(&mut self, cl: &ClosedLoop, axis: &str) -> Result<Option<usize>, SimulationError> {
        let Some(input) = self.input(&format!("sensor:{axis}")) else {
            return Ok(None);
        };
        if let Some(r) = self.replays.iter().position(|r| r.input == input) {
            return Ok(Some(r));
        }
        let ax = cl
            .axes()
            .iter()
            .find(|a| a.id.label() == axis)
            .ok_or_else(|| SimulationError::NoSuchAxis {
                label: format!("sensor:{axis}"),
                axis: axis.to_string(),
            })?;
        let (phi, g) = cubic_hold(&ax.controller, 1.0 / self.rate_hz)?;
        self.replays.push(Replay {
            input,
            controller: ax.controller.clone(),
            phi,
            g,
        });
        Ok(Some(self.replays.len() - 1))
    }

    fn op_for(&mut self, cl: &ClosedLoop, label: &str) -> Result<Op, SimulationError> {
        if let Some(i) = self.input(label) {
            return Ok(Op::Input(i));
        }
        let cannot = |needs: String| SimulationError::CannotDerive {
            channel: label.to_string(),
            needs,
        };
        // A displacement of an AMB axis, from its sensor (the sensor view).
        if let Some(ax) = cl.axes().iter().find(|a| a.id.label() == label)
            && let Some(i) = self.input(&format!("sensor:{label}"))
        {
            return Ok(Op::Scaled(i, 1.0 / ax.nominal.sensor_gain));
        }
        // A velocity `d<dof>`, from the displacement of the DOF.
        if let Some(dof) = label.strip_prefix('d')
            && cl.state_index(dof).is_some_and(|i| i < cl.n_dof())
        {
            let c = self.channel(dof.to_string());
            return Ok(Op::Velocity(c));
        }
        // A controller state `xc<k>_<axis>`.
        if let Some(rest) = label.strip_prefix("xc")
            && let Some((k, axis)) = rest.split_once('_')
            && let Ok(k) = k.parse::<usize>()
        {
            let r = self.replay_of(cl, axis)?.ok_or_else(|| {
                cannot(format!(
                    "the sensor output of {axis} (sensor:{axis}) to replay its controller"
                ))
            })?;
            if k == 0 || k > self.replays[r].controller.order() {
                return Err(cannot(format!(
                    "a controller state 1..={} of {axis}",
                    self.replays[r].controller.order()
                )));
            }
            return Ok(Op::ReplayState(r, k - 1));
        }
        if let Some(axis) = label.strip_prefix("u_")
            && let Some(r) = self.replay_of(cl, axis)?
        {
            return Ok(Op::ReplayOutput(r));
        }
        let needs = match label.split_once('_') {
            Some(("i", axis)) => format!("the coil current of {axis} (current:{axis})"),
            Some(("d", axis)) => format!("the test signal of {axis} (test:{axis})"),
            Some(("u", axis)) => format!(
                "the amplifier command of {axis} (command:{axis}) or its sensor output (sensor:{axis})"
            ),
            _ if cl.axes().iter().any(|a| a.id.label() == label) => format!(
                "the sensor output of {label} (sensor:{label}) or a probe (displacement:{label})"
            ),
            _ => format!("a probe of {label} (displacement:{label})"),
        };
        Err(cannot(needs))
    }

    /// Samples dropped at the start (the replay's transient and the stencil's reach).
    pub fn discard(&self) -> usize {
        self.discard
    }

    /// The channels produced, in order.
    pub fn outputs(&self) -> &[String] {
        &self.channels[..self.outputs]
    }

    /// Whether every output is an input as it is (nothing to derive).
    pub fn is_identity(&self) -> bool {
        self.ops.iter().all(|o| matches!(o, Op::Input(_)))
    }

    /// When every output is an input times a factor (no replay, no velocity: nothing that
    /// remembers past samples), per output its input's index and factor; `None` otherwise.
    pub fn per_sample(&self) -> Option<Vec<(usize, f64)>> {
        self.ops[..self.outputs]
            .iter()
            .map(|o| match o {
                Op::Input(i) => Some((*i, 1.0)),
                Op::Scaled(i, f) => Some((*i, *f)),
                _ => None,
            })
            .collect()
    }
}

/// Cubic-hold discretisation of a SISO system at step `h`: `x[k+1] = phi x[k] + sum_j g[j]
/// v[k-1+j]`, from `exp(F)`, `F` the system in `s = (t - t_k) / h` with the input and its first
/// three derivatives as extra states (the last one constant over the step).
fn cubic_hold(
    c: &StateSpace,
    h: f64,
) -> Result<(DMatrix<f64>, [DVector<f64>; 4]), SimulationError> {
    let n = c.order();
    let mut f = DMatrix::zeros(n + 4, n + 4);
    f.view_mut((0, 0), (n, n)).copy_from(&(&c.a * h));
    for i in 0..n {
        f[(i, n)] = c.b[i] * h;
    }
    for m in 0..3 {
        f[(n + m, n + m + 1)] = 1.0;
    }
    let e = expm(&f).map_err(|e| SimulationError::Linalg(e.to_string()))?;
    let phi = e.view((0, 0), (n, n)).into_owned();
    // The m-th derivative in s at s = 0 is m! c_m, and column n + m of exp(F) multiplies it.
    let fact = [1.0, 1.0, 2.0, 6.0];
    let g = std::array::from_fn(|j| {
        DVector::from_fn(n, |i, _| {
            (0..4).map(|m| e[(i, n + m)] * fact[m] * CUBIC[j][m]).sum()
        })
    });
    Ok((phi, g))
}

/// Samples handed on to the inner sink at a time.
const OUT_BLOCK: usize = 512;

/// Stride of a channel in the pending outputs: one cache line more than [`OUT_BLOCK`], so that
/// the channels of one sample do not all fall in the same cache set (a 4 KiB stride would).
const PENDING_STRIDE: usize = OUT_BLOCK + 8;

/// The plan's ops grouped by kind (channel first), so that each sample runs one tight loop per
/// kind; every value is computed by the same operations as [`Op`] describes.
#[derive(Debug, Default)]
struct Kernels {
    /// `(channel, input)`.
    input: Vec<(usize, usize)>,
    /// `(channel, input, factor)`.
    scaled: Vec<(usize, usize, f64)>,
    /// `(channel, replay, state)`.
    state: Vec<(usize, usize, usize)>,
    /// `(channel, replay)`.
    output: Vec<(usize, usize)>,
    /// `(channel, source channel)`.
    velocity: Vec<(usize, usize)>,
}

impl Kernels {
    fn new(ops: &[Op]) -> Self {
        let mut k = Kernels::default();
        for (c, op) in ops.iter().enumerate() {
            match *op {
                Op::Input(i) => k.input.push((c, i)),
                Op::Scaled(i, f) => k.scaled.push((c, i, f)),
                Op::ReplayState(r, s) => k.state.push((c, r, s)),
                Op::ReplayOutput(r) => k.output.push((c, r)),
                Op::Velocity(src) => k.velocity.push((c, src)),
            }
        }
        k
    }
}

/// A replay's recurrence and state, flat: `phi` column-major (`phi[j * k + i]`), `g[j * k + i]`.
#[derive(Debug)]
struct ReplayRun {
    input: usize,
    phi: Vec<f64>,
    g: Vec<f64>,
    c: Vec<f64>,
    d: f64,
    /// State at the latest sample reached, and the next one being formed.
    x: Vec<f64>,
    next: Vec<f64>,
    /// The last four sensor inputs, oldest first.
    v: [f64; 4],
}

impl ReplayRun {
    fn new(r: &Replay) -> Self {
        let k = r.controller.order();
        ReplayRun {
            input: r.input,
            phi: r.phi.as_slice().to_vec(),
            g: (0..4 * k).map(|e| r.g[e / k][e % k]).collect(),
            c: r.controller.c.iter().copied().collect(),
            d: r.controller.d,
            x: vec![0.0; k],
            next: vec![0.0; k],
            v: [0.0; 4],
        }
    }

    /// Advance by one sample: `x <- phi x + sum_j g_j v_j` (the cubic hold). Column by column,
    /// so the `k` sums run side by side, each still adding its terms in the order of `j`.
    fn advance(&mut self) {
        match self.x.len() {
            2 => self.advance_fixed::<2>(),
            4 => self.advance_fixed::<4>(),
            6 => self.advance_fixed::<6>(),
            8 => self.advance_fixed::<8>(),
            _ => self.advance_any(),
        }
    }

    /// [`ReplayRun::advance`] for order `K`, the sums held in registers (the same terms in the
    /// same order as [`ReplayRun::advance_any`], so the same bits).
    fn advance_fixed<const K: usize>(&mut self) {
        let mut acc = [0.0_f64; K];
        for (j, xj) in self.x.iter().enumerate() {
            let col = &self.phi[j * K..(j + 1) * K];
            for i in 0..K {
                acc[i] += col[i] * xj;
            }
        }
        for (j, vj) in self.v.iter().enumerate() {
            let gj = &self.g[j * K..(j + 1) * K];
            for i in 0..K {
                acc[i] += vj * gj[i];
            }
        }
        self.x.copy_from_slice(&acc);
    }

    /// [`ReplayRun::advance`] for any order.
    fn advance_any(&mut self) {
        let k = self.x.len();
        self.next.fill(0.0);
        for (j, xj) in self.x.iter().enumerate() {
            let col = &self.phi[j * k..(j + 1) * k];
            for (acc, p) in self.next.iter_mut().zip(col) {
                *acc += p * xj;
            }
        }
        for (j, vj) in self.v.iter().enumerate() {
            let gj = &self.g[j * k..(j + 1) * k];
            for (acc, g) in self.next.iter_mut().zip(gj) {
                *acc += vj * g;
            }
        }
        self.x.copy_from_slice(&self.next);
    }

    /// The controller output `c x + d v` at the sample the state has reached.
    fn output(&self) -> f64 {
        let cx: f64 = self.c.iter().zip(self.x.iter()).map(|(a, b)| a * b).sum();
        cx + self.d * self.v[2]
    }
}

/// A sample sink that derives the detector's channels from recorded inputs and feeds them to
/// another sink, in the order of [`Derivation::outputs`], in blocks: call
/// [`DerivingSink::finish`] after the last sample to hand on the rest.
pub struct DerivingSink<'a> {
    plan: Derivation,
    inner: &'a mut dyn SampleSink,
    kernels: Kernels,
    replays: Vec<ReplayRun>,
    /// The last five rows of every channel (a ring by sample index), row `s` at `s * channels`.
    ring: Vec<f64>,
    /// Samples seen since the start or the last discontinuity.
    seen: u64,
    /// Samples emitted.
    emitted: u64,
    /// Outputs not yet handed on, channel-major with stride [`PENDING_STRIDE`], and how many
    /// samples it holds; `block` compacts them for the hand-over.
    pending: Vec<f64>,
    fill: usize,
    block: Vec<f64>,
}

impl<'a> DerivingSink<'a> {
    /// Derive with `plan` into `inner`.
    pub fn new(plan: Derivation, inner: &'a mut dyn SampleSink) -> Self {
        let n = plan.channels.len();
        DerivingSink {
            kernels: Kernels::new(&plan.ops),
            replays: plan.replays.iter().map(ReplayRun::new).collect(),
            ring: vec![0.0; 5 * n],
            seen: 0,
            emitted: 0,
            pending: vec![0.0; plan.outputs * PENDING_STRIDE],
            fill: 0,
            block: Vec::with_capacity(plan.outputs * OUT_BLOCK),
            plan,
            inner,
        }
    }

    /// Samples emitted so far.
    pub fn emitted(&self) -> u64 {
        self.emitted
    }

    /// Hand the samples not yet handed on to the inner sink (after the last sample).
    ///
    /// # Errors
    /// The inner sink's.
    pub fn finish(&mut self) -> Result<(), SimulationError> {
        let (nout, b) = (self.plan.outputs, self.fill);
        if nout == 0 || b == 0 {
            return Ok(());
        }
        self.fill = 0;
        let k0 = self.emitted - b as u64;
        self.block.clear();
        for c in 0..nout {
            self.block
                .extend_from_slice(&self.pending[c * PENDING_STRIDE..c * PENDING_STRIDE + b]);
        }
        self.inner
            .accept_block(k0, self.plan.rate_hz, b, &self.block)
    }

    fn step(&mut self, y: &[f64]) -> Result<(), SimulationError> {
        let n = self.seen as usize;
        let nch = self.plan.channels.len();
        let row = (n % 5) * nch;
        let ring = &mut self.ring[row..row + nch];
        for &(c, i) in &self.kernels.input {
            ring[c] = y[i];
        }
        for &(c, i, f) in &self.kernels.scaled {
            ring[c] = y[i] * f;
        }
        // With sample n in, each replay reaches sample n - 1 (its cubic needs v[n]).
        for rep in self.replays.iter_mut() {
            rep.v = [rep.v[1], rep.v[2], rep.v[3], y[rep.input]];
            if n == 0 {
                // The sample before the first: the first, held.
                rep.v[2] = rep.v[3];
            }
            if n >= 2 {
                rep.advance();
            }
        }
        if n >= 1 {
            let row = ((n - 1) % 5) * nch;
            let ring = &mut self.ring[row..row + nch];
            for &(c, r, k) in &self.kernels.state {
                ring[c] = self.replays[r].x[k];
            }
            for &(c, r) in &self.kernels.output {
                ring[c] = self.replays[r].output();
            }
        }
        self.seen += 1;
        // Sample m = n - 2 is complete once its stencil m - 2 ..= m + 2 is in.
        if n < 4 {
            return Ok(());
        }
        let m = n - 2;
        let h = 1.0 / self.plan.rate_hz;
        let rows: [usize; 5] = std::array::from_fn(|j| ((m - 2 + j) % 5) * nch);
        let at = (m % 5) * nch;
        for &(c, src) in &self.kernels.velocity {
            let s: f64 = STENCIL
                .iter()
                .zip(rows.iter())
                .map(|(w, r)| w * self.ring[r + src])
                .sum();
            self.ring[at + c] = s / h;
        }
        if m < 2 + self.plan.discard {
            return Ok(());
        }
        let fill = self.fill;
        for (c, v) in self.ring[at..at + self.plan.outputs].iter().enumerate() {
            self.pending[c * PENDING_STRIDE + fill] = *v;
        }
        self.fill += 1;
        self.emitted += 1;
        if self.fill == OUT_BLOCK {
            self.finish()?;
        }
        Ok(())
    }
}

impl SampleSink for DerivingSink<'_> {
    fn accept(&mut self, _k: u64, _t: f64, y: &[f64]) -> Result<(), SimulationError> {
        self.step(y)
    }

    fn discontinuity(&mut self) -> Result<(), SimulationError> {
        self.finish()?;
        self.seen = 0;
        for rep in self.replays.iter_mut() {
            rep.x.fill(0.0);
        }
        self.inner.discontinuity()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A replay of order `k` with seeded coefficients and inputs.
    fn replay(k: usize, seed: u64) -> ReplayRun {
        let mut s = seed;
        let mut r = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        ReplayRun {
            input: 0,
            phi: (0..k * k).map(|_| 0.3 * r()).collect(),
            g: (0..4 * k).map(|_| r()).collect(),
            c: (0..k).map(|_| r()).collect(),
            d: r(),
            x: (0..k).map(|_| r()).collect(),
            next: vec![0.0; k],
            v: [r(), r(), r(), r()],
        }
    }

    /// The register form for orders 2-8 gives the bits of the general loop (same terms, same order).
    #[test]
    fn fixed_orders_give_the_bits_of_the_general_recurrence() {
        for k in [2, 4, 6, 8] {
            let (mut a, mut b) = (replay(k, k as u64), replay(k, k as u64));
            for _ in 0..50 {
                a.advance();
                b.advance_any();
                let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&a.x), bits(&b.x), "order {k}");
                assert_eq!(a.output().to_bits(), b.output().to_bits());
            }
        }
    }
}
