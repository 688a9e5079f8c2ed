//! A simulation plan: everything that depends on the model but not on the seed, built once and
//! run many times (method.md section 6: exact ZOH discretisation, Van Loan noise, stationary start,
//! unbalance by analytic superposition).

use nalgebra::{Complex, DMatrix};
use serde::{Deserialize, Serialize};

use super::SimulationError;
use super::channels::{Channel, View, build_channels};
use super::discretise::{Discretisation, psd_factor};
use super::modal::ModalBasis;
use super::stepper::BlockStepper;
use crate::analysis::{lyapunov_solver, noise_input, unbalance_response, unit_noise_covariance};
use crate::closed_loop::ClosedLoop;
use crate::excitation::Excitation;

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
    /// Unbalance frequency (rad/s).
    pub omega: f64,
    /// Figures of merit.
    pub info: PlanInfo,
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
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(SimulationError::Settings(format!(
                "rate = {rate_hz} Hz must be finite and positive"
            )));
        }
        cl.require_stable()?;
        let h = 1.0 / rate_hz;
        let n = cl.n_states();
        let channels = build_channels(cl, labels, view)?;
        let w = excitation.noise.intensity();
        let q = noise_input(cl, w);
        let disc = Discretisation::new(&cl.a, &q, h)?;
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
        let x = unbalance_response(cl, &excitation.unbalances, cl.speed)?;
        let harmonic = channels
            .iter()
            .map(|ch| ch.weights.iter().map(|&(i, wgt)| x[i] * wgt).sum())
            .collect();
        let stepper = BlockStepper::new(&basis, h, &qd_factor_b, &c_b);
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
            omega: cl.speed,
            info,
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
    // Accumulate the discarded part from the smallest direction upwards.
    let mut acc = DMatrix::zeros(nch, nch);
    let mut keep = order.len();
    let mut err = 0.0;
    for pos in (0..order.len()).rev() {
        let i = order[pos];
        let u: Vec<f64> = (0..n).map(|r| e.eigenvectors[(r, i)]).collect();
        let contrib = basis.stationary_channel_covariance(h, c_b, &u) * e.eigenvalues[i];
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
