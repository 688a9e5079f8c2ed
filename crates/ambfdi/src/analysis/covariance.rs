//! Stationary zero-lag correlations of the closed-loop states (paper Eq. 12-13; method.md
//! section 6): `P = P_noise + P_harm` with `A P_noise + P_noise A^T + B W B^T = 0`.

use nalgebra::{Complex, DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::{AnalysisError, harmonic_correlation, unbalance_response};
use crate::closed_loop::ClosedLoop;
use crate::excitation::{Excitation, force_intensity};
use crate::linalg::LyapunovSolver;
use crate::rotor::DofMap;

/// Analytic correlations of a closed loop under unbalance and white noise.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Covariance {
    /// State labels.
    pub state_labels: Vec<String>,
    /// `P = P_noise + P_harm`.
    pub p: DMatrix<f64>,
    /// Noise part.
    pub p_noise: DMatrix<f64>,
    /// Harmonic (unbalance) part.
    pub p_harmonic: DMatrix<f64>,
    /// `||A P_n + P_n A^T + Q||_F / ||Q||_F` in the states' own units.
    pub lyapunov_residual: f64,
    /// The same relative residual measured in the balanced coordinates the solve used.
    pub lyapunov_residual_balanced: f64,
    /// `Q = B W B^T`.
    pub q: DMatrix<f64>,
    /// Harmonic state amplitudes X (for lagged correlations), `[re, im]` per state.
    #[serde(skip)]
    pub x_harmonic: DVector<Complex<f64>>,
    /// Spin speed (rad/s) = forcing frequency of the unbalance.
    pub omega: f64,
    /// White-noise intensity W per translational DOF (N^2 s).
    pub noise_intensity: f64,
}

/// `Q = B W_f B^T` for white noise of intensity `w` on every translational DOF.
pub fn noise_input(cl: &ClosedLoop, w: f64) -> DMatrix<f64> {
    let map = DofMap {
        n_nodes: cl.n_dof() / 4,
    };
    let wf = force_intensity(map, w);
    cl.b() * wf * cl.b().transpose()
}

/// A Lyapunov solver for a closed loop (the Schur form is reused across noise levels).
///
/// # Errors
/// [`AnalysisError::Linalg`] if the Schur decomposition fails or the loop has `lambda_i + lambda_j = 0`.
pub fn lyapunov_solver(cl: &ClosedLoop) -> Result<LyapunovSolver, AnalysisError> {
    LyapunovSolver::new_balanced(cl.a()).map_err(|e| AnalysisError::Linalg(e.to_string()))
}

/// The noise covariance for unit intensity `W = 1 N^2 s` (P_noise scales linearly with W).
///
/// # Errors
/// As [`lyapunov_solver`].
pub fn unit_noise_covariance(
    cl: &ClosedLoop,
    solver: &LyapunovSolver,
) -> Result<(DMatrix<f64>, f64, f64), AnalysisError> {
    let q = noise_input(cl, 1.0);
    let sol = solver
        .solve(&q)
        .map_err(|e| AnalysisError::Linalg(e.to_string()))?;
    let balanced = balanced_residual(cl, solver, &sol.p, &q);
    Ok((sol.p, sol.relative_residual, balanced))
}

fn balanced_residual(
    cl: &ClosedLoop,
    solver: &LyapunovSolver,
    p: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> f64 {
    let Some(d) = solver.balancing() else {
        return f64::NAN;
    };
    let (Ok(ab), Ok(pb), Ok(qb)) = (
        d.to_balanced_square(cl.a()),
        d.to_balanced_sym(p),
        d.to_balanced_sym(q),
    ) else {
        return f64::NAN;
    };
    let r = &ab * &pb + &pb * ab.transpose() + &qb;
    let qn = qb.norm();
    if qn > 0.0 { r.norm() / qn } else { r.norm() }
}

/// Stationary correlations of a stable closed loop under an excitation.
///
/// ```
/// let rig = ambfdi::config::load(None)?.rig;
/// let cl = rig.closed_loop()?;
/// let c = ambfdi::analysis::covariance(&cl, &rig.excitation)?;
/// let z1 = cl.state_index("z1").unwrap();
/// println!("R(z1,z1) = {:e} m^2", c.p[(z1, z1)]);
/// // The residual of the solve relative to the noise input, in the balanced coordinates it used.
/// assert!(c.lyapunov_residual_balanced < 1e-8, "{}", c.lyapunov_residual_balanced);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// [`AnalysisError::ClosedLoop`] for an unstable loop (naming the eigenvalue), or a linear-algebra failure.
pub fn covariance(cl: &ClosedLoop, excitation: &Excitation) -> Result<Covariance, AnalysisError> {
    cl.require_stable()?;
    let solver = lyapunov_solver(cl)?;
    let (p1, res, res_b) = unit_noise_covariance(cl, &solver)?;
    let w = excitation.noise.intensity();
    let p_noise = &p1 * w;
    let x = unbalance_response(cl, &excitation.unbalances, cl.speed())?;
    let p_harmonic = harmonic_correlation(&x);
    Ok(Covariance {
        state_labels: cl.state_labels().to_vec(),
        p: &p_noise + &p_harmonic,
        p_noise,
        p_harmonic,
        lyapunov_residual: res,
        lyapunov_residual_balanced: res_b,
        q: noise_input(cl, w),
        x_harmonic: x,
        omega: cl.speed(),
        noise_intensity: w,
    })
}

impl Covariance {
    /// Lagged correlation `R(tau) = E[x(t) x(t+tau)^T]` for `tau >= 0`:
    /// `P_noise e^{A^T tau} + 0.5 Re(X X^H e^{-j Omega tau})`.
    ///
    /// # Errors
    /// [`AnalysisError::Settings`] for a negative or non-finite lag; a linear-algebra failure.
    pub fn lagged(&self, cl: &ClosedLoop, tau: f64) -> Result<DMatrix<f64>, AnalysisError> {
        if !(tau.is_finite() && tau >= 0.0) {
            return Err(AnalysisError::Settings(format!(
                "lag tau = {tau} s must be >= 0"
            )));
        }
        let phi = crate::linalg::expm_balanced(&(cl.a() * tau))
            .map_err(|e| AnalysisError::Linalg(e.to_string()))?;
        let noise = &self.p_noise * phi.transpose();
        let rot = Complex::from_polar(1.0, -self.omega * tau);
        let x = &self.x_harmonic;
        let n = x.len();
        let harm = DMatrix::from_fn(n, n, |i, j| 0.5 * (x[i] * x[j].conj() * rot).re);
        Ok(noise + harm)
    }

    /// Entry `R(a, b)` by state labels.
    pub fn get(&self, a: &str, b: &str) -> Option<f64> {
        let i = self.state_labels.iter().position(|l| l == a)?;
        let j = self.state_labels.iter().position(|l| l == b)?;
        Some(self.p[(i, j)])
    }
}
