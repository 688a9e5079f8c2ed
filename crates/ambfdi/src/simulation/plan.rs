//! A simulation plan: everything that depends on the model but not on the seed, built once and
//! run many times (method.md section 6: exact ZOH discretisation, Van Loan noise, stationary start,
//! unbalance by analytic superposition).

use nalgebra::{Complex, DMatrix};
use serde::{Deserialize, Serialize};

use super::SimulationError;
use super::channels::{Channel, View, build_channels_injected};
use super::discretise::{Discretisation, psd_factor};
use super::modal::ModalBasis;
use super::stepper::BlockStepper;
use crate::analysis::{lyapunov_solver, noise_input, unbalance_response, unit_noise_covariance};
use crate::closed_loop::ClosedLoop;
use crate::excitation::Excitation;
use crate::excitation::TestSignal;

/// Relative eigenvalue cutoff of the stationary-start factor of P_noise.
pub const NOISE_RANK_CUTOFF: f64 = 1e-13;

/// Default accuracy of the low-rank noise factor: the directions of Qd left without a random number
/// change no stationary correlation of the output channels by more than this fraction of
/// `sqrt(R_aa R_bb)` (computed exactly from the discrete Stein equation, see [`PlanInfo`]).
pub const NOISE_FACTOR_TOLERANCE: f64 = 1e-9;

/// Figures of merit of a plan (reported, and checked in tests).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanInfo {
    /// Sample rate (Hz).
    pub rate_hz: f64,
    /// Number of states.
    pub n_states: usize,
    /// Number of complex modal states stepped.
    pub n_modes: usize,
    /// Standard normals drawn per step (rank kept of Qd).
    pub noise_rank: usize,
    /// Fraction of trace(Qd_b) kept by the low-rank factor.
    pub qd_trace_kept: f64,
    /// Largest change of a stationary channel correlation caused by the truncation of Qd,
    /// relative to `sqrt(R_aa R_bb)` of the exact noise correlations (<= the tolerance).
    pub qd_truncation_error: f64,
    /// `||V Lambda V^-1 - A_b|| / ||A_b||` of the modal form.
    pub modal_reconstruction_error: f64,
    /// Noise intensity W per translational DOF (N^2 s).
    pub intensity: f64,
}

/// A reusable simulation plan.
#[derive(Debug, Clone)]
pub struct SimulationPlan {
    /// Output channels.
    pub channels: Vec<Channel>,
    /// Measurement view of the channels.
    pub view: View,
    /// Step h = 1/rate (s).
    pub h: f64,
    /// The discretisation (balanced).
    pub discretisation: Discretisation,
    /// The modal basis of `A_b`.
    pub basis: ModalBasis,
    pub(crate) stepper: BlockStepper,
    /// Factor of the stationary noise covariance, balanced coordinates (n x r0).
    pub p_noise_factor_b: DMatrix<f64>,
    /// Factor of Qd, balanced coordinates (n x r).
    pub qd_factor_b: DMatrix<f64>,
    /// Output matrix in balanced coordinates (n_ch x n).
    pub c_b: DMatrix<f64>,
    /// Harmonic output amplitudes per channel: `y_h = Re(Y e^{j w t})`.
    pub harmonic: Vec<Complex<f64>>,
    /// Harmonic (unbalance) response of every state, physical coordinates: `x_h = Re(X e^{j w t})`.
    pub harmonic_state: nalgebra::DVector<Complex<f64>>,
    /// Unbalance frequency (rad/s).
    pub omega: f64,
    /// Figures of merit.
    pub info: PlanInfo,
    /// Test signals added to the amplifier commands (their values are the last inputs of the stepper).
    pub signals: Vec<TestSignal>,
    /// Known-input matrix `Gamma_d` (balanced, n x n_signals).
    pub gamma_b: DMatrix<f64>,
    /// Periodic steady state of the test signals at t = 0 (balanced): `x_b(0) = sum_m Re(X_m)`,
    /// `X_m = (e^{j w_m h} I - Phi_b)^{-1} Gamma_d D_m` (exact for held inputs).
    pub periodic_start_b: nalgebra::DVector<f64>,
}

impl SimulationPlan {
    /// Build a plan for a stable closed loop.
    ///
    /// # Errors
    /// An unstable loop (naming the eigenvalue), an unknown channel, a bad rate, or a numerical failure.
    pub fn new(
        cl: &ClosedLoop,
        excitation: &Excitation,
        labels: &[String],
        view: View,
        rate_hz: f64,
    ) -> Result<Self, SimulationError> {
        Self::with_injection(cl, excitation, labels, view, rate_hz, &[])
    }

    /// A plan with known test signals added to the amplifier commands of their axes
    /// (`i = kp (u + d)`, d held over each sample: `x_{k+1} = Phi x_k + Gamma_d d_k`).
    ///
    /// # Errors
    /// As [`SimulationPlan::new`]; a signal on an axis that is not an AMB axis
    /// ([`SimulationError::SignalAxis`]), or at another rate ([`SimulationError::SignalRate`]).
    pub fn with_injection(
        cl: &ClosedLoop,
        excitation: &Excitation,
        labels: &[String],
        view: View,
        rate_hz: f64,
        signals: &[TestSignal],
    ) -> Result<Self, SimulationError> {
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(SimulationError::Settings(format!(
                "rate = {rate_hz} Hz must be finite and positive"
            )));
        }
        cl.require_stable()?;
        let h = 1.0 / rate_hz;
        let n = cl.n_states();
        let injected: Vec<crate::bearing::AxisId> = signals.iter().map(|s| s.axis).collect();
        for s in signals {
            if (s.rate_hz - rate_hz).abs() > 1e-9 * rate_hz {
                return Err(SimulationError::SignalRate {
                    axis: s.axis,
                    signal_hz: s.rate_hz,
                    rate_hz,
                });
            }
        }
        let channels = build_channels_injected(cl, labels, view, &injected)?;
        let w = excitation.noise.intensity();
        let q = noise_input(cl, w);
        let disc = Discretisation::new(cl.a(), &q, h)?;
        let basis = ModalBasis::new(&disc.a_b)?;
        let d = &disc.balancing.scale;
        let mut c_b = DMatrix::zeros(channels.len(), n);
        for (r, ch) in channels.iter().enumerate() {
            for &(i, wgt) in &ch.weights {
                c_b[(r, i)] += wgt * d[i];
            }
        }
        let (p_noise_factor_b, qd_factor_b, trunc) = if w > 0.0 {
            let solver = lyapunov_solver(cl)?;
            let (p1, _, _) = unit_noise_covariance(cl, &solver)?;
            let pb = DMatrix::from_fn(n, n, |i, j| p1[(i, j)] * w / (d[i] * d[j]));
            let r_exact = &c_b * &pb * c_b.transpose();
            let (l, err) = truncated_noise_factor(
                &basis,
                h,
                &disc.qd_b,
                &c_b,
                &r_exact,
                NOISE_FACTOR_TOLERANCE,
            );
            (psd_factor(&pb, NOISE_RANK_CUTOFF), l, err)
        } else {
            (DMatrix::zeros(n, 0), DMatrix::zeros(n, 0), 0.0)
        };
        let tr = disc.qd_b.trace();
        let kept = if tr > 0.0 {
            qd_factor_b.iter().map(|v| v * v).sum::<f64>() / tr
        } else {
            1.0
        };
        let x = unbalance_response(cl, &excitation.unbalances, cl.speed())?;
        let harmonic = channels
            .iter()
            .map(|ch| ch.weights.iter().map(|&(i, wgt)| x[i] * wgt).sum())
            .collect();
        // Known inputs: Gamma_d = int_0^h e^{A_b s} ds D^-1 b_d for each injected axis.
        let mut b_d = DMatrix::zeros(n, signals.len());
        for (j, s) in signals.iter().enumerate() {
            let ax = cl.axis(s.axis).ok_or(SimulationError::SignalAxis(s.axis))?;
            let col = cl.command_input(ax);
            for i in 0..n {
                b_d[(i, j)] = col[i] / d[i];
            }
        }
        let gamma_b = if signals.is_empty() {
            DMatrix::zeros(n, 0)
        } else {
            crate::linalg::zoh_input(&disc.a_b, &b_d, h)
                .map_err(|e| SimulationError::Linalg(e.to_string()))?
        };
        let r = qd_factor_b.ncols();
        let mut inputs = DMatrix::zeros(n, r + signals.len());
        inputs.view_mut((0, 0), (n, r)).copy_from(&qd_factor_b);
        inputs
            .view_mut((0, r), (n, signals.len()))
            .copy_from(&gamma_b);
        let stepper = BlockStepper::new(&basis, h, &inputs, &c_b);
        let periodic_start_b = periodic_start(&disc.phi_b, &gamma_b, signals)?;
        let info = PlanInfo {
            rate_hz,
            n_states: n,
            n_modes: basis.len(),
            noise_rank: qd_factor_b.ncols(),
            qd_trace_kept: kept,
            qd_truncation_error: trunc,
            modal_reconstruction_error: basis.reconstruction_error,
            intensity: w,
        };
        Ok(SimulationPlan {
            channels,
            view,
            h,
            discretisation: disc,
            basis,
            stepper,
            p_noise_factor_b,
            qd_factor_b,
            c_b,
            harmonic,
            harmonic_state: x,
            omega: cl.speed(),
            info,
            signals: signals.to_vec(),
            gamma_b,
            periodic_start_b,
        })
    }

    /// Channel labels.
    pub fn labels(&self) -> Vec<String> {
        self.channels.iter().map(|c| c.label.clone()).collect()
    }

    /// Index of a channel by label.
    pub fn channel_index(&self, label: &str) -> Option<usize> {
        self.channels.iter().position(|c| c.label == label)
    }
}

/// The smallest factor `L` (largest eigen-directions of Qd first) whose discarded directions
/// change no stationary channel correlation by more than `tol` of `sqrt(R_aa R_bb)`.
fn truncated_noise_factor(
    basis: &ModalBasis,
    h: f64,
    qd_b: &DMatrix<f64>,
    c_b: &DMatrix<f64>,
    r_exact: &DMatrix<f64>,
    tol: f64,
) -> (DMatrix<f64>, f64) {
    let n = qd_b.nrows();
    let sym = (qd_b + qd_b.transpose()) * 0.5;
    let e = nalgebra::SymmetricEigen::new(sym);
    let mut order: Vec<usize> = (0..n).filter(|&i| e.eigenvalues[i] > 0.0).collect();
    order.sort_by(|&a, &b| e.eigenvalues[b].total_cmp(&e.eigenvalues[a]));
    let nch = c_b.nrows();
    let norm = |dr: &DMatrix<f64>| {
        let mut worst: f64 = 0.0;
        for a in 0..nch {
            for b in 0..nch {
                let s = (r_exact[(a, a)] * r_exact[(b, b)]).sqrt();
                if s > 0.0 {
                    worst = worst.max(dr[(a, b)].abs() / s);
                }
            }
        }
        worst
    };
    let stationary = super::modal::StationaryCovariance::new(basis, h, c_b);
    // Accumulate the discarded part from the smallest direction upwards.
    let mut acc = DMatrix::zeros(nch, nch);
    let mut keep = order.len();
    let mut err = 0.0;
    for pos in (0..order.len()).rev() {
        let i = order[pos];
        let u: Vec<f64> = (0..n).map(|r| e.eigenvectors[(r, i)]).collect();
        let contrib = stationary.direction(basis, &u) * e.eigenvalues[i];
        let next = &acc + contrib;
        let next_err = norm(&next);
        if next_err > tol {
            break;
        }
        acc = next;
        err = next_err;
        keep = pos;
    }
    let l = DMatrix::from_fn(n, keep, |r, k| {
        let i = order[k];
        e.eigenvectors[(r, i)] * e.eigenvalues[i].sqrt()
    });
    (l, err)
}

/// The periodic steady state at t = 0 of `x_{k+1} = Phi x_k + Gamma d_k` for periodic inputs.
fn periodic_start(
    phi: &DMatrix<f64>,
    gamma: &DMatrix<f64>,
    signals: &[TestSignal],
) -> Result<nalgebra::DVector<f64>, SimulationError> {
    use nalgebra::Complex;
    let n = phi.nrows();
    let mut x0 = nalgebra::DVector::zeros(n);
    for (j, s) in signals.iter().enumerate() {
        let np = s.period();
        let mut planner = realfft::RealFftPlanner::<f64>::new();
        let fft = planner.plan_fft_forward(np);
        let mut input = s.waveform.clone();
        let mut spec = fft.make_output_vec();
        fft.process(&mut input, &mut spec)
            .map_err(|e| SimulationError::Settings(format!("test signal transform: {e}")))?;
        let peak = spec.iter().map(|c| c.norm()).fold(0.0, f64::max);
        for (m, coef) in spec.iter().enumerate() {
            if coef.norm() <= 1e-12 * peak {
                continue;
            }
            // d_k = sum_m Re(D_m e^{j 2 pi m k / N}); DC and Nyquist carry half weight.
            let edge = m == 0 || (np % 2 == 0 && m == np / 2);
            let d = *coef
                * if edge {
                    1.0 / np as f64
                } else {
                    2.0 / np as f64
                };
            let z = Complex::from_polar(1.0, 2.0 * std::f64::consts::PI * m as f64 / np as f64);
            let mat = DMatrix::from_fn(n, n, |r, c| {
                let e = if r == c { z } else { Complex::new(0.0, 0.0) };
                e - Complex::new(phi[(r, c)], 0.0)
            });
            let rhs = nalgebra::DVector::from_fn(n, |r, _| Complex::new(gamma[(r, j)], 0.0) * d);
            let x = mat.lu().solve(&rhs).ok_or_else(|| {
                SimulationError::Linalg(format!(
                    "no periodic steady state at bin {m} of the test signal of {}",
                    s.axis
                ))
            })?;
            for r in 0..n {
                x0[r] += x[r].re;
            }
        }
    }
    Ok(x0)
}
