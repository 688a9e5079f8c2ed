//! Harmonic steady state under unbalance: `X = (j Omega I - A)^{-1} B F`, `x(t) = Re(X e^{j Omega t})`,
//! and its zero-lag correlation `P_harm = 0.5 Re(X X^H)` (method.md section 6).

use nalgebra::{Complex, DMatrix, DVector};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::AnalysisError;
use crate::closed_loop::ClosedLoop;
use crate::excitation::{Unbalance, unbalance_forces};
use crate::linalg::dense::solve_complex;
use crate::linalg::{Balancing, balance};
use crate::rotor::DofMap;

/// Complex state amplitudes of the response to `f(t) = Re(F e^{j omega t})`, solved on the
/// balanced system: `(j w I - A_b) X_b = D^-1 B F`, `X = D X_b`.
///
/// # Errors
/// [`AnalysisError::SingularAtFrequency`] when `j omega` is an eigenvalue of A (resonance of an
/// undamped system).
pub fn harmonic_state(
    cl: &ClosedLoop,
    forces: &DVector<Complex<f64>>,
    omega: f64,
) -> Result<DVector<Complex<f64>>, AnalysisError> {
    let (ab, bal) = balance(cl.a()).map_err(|e| AnalysisError::Linalg(e.to_string()))?;
    harmonic_state_balanced(&ab, &bal, cl, forces, omega)
}

/// As [`harmonic_state`] with a balancing computed once by the caller.
///
/// # Errors
/// As [`harmonic_state`].
pub fn harmonic_state_balanced(
    ab: &DMatrix<f64>,
    bal: &Balancing,
    cl: &ClosedLoop,
    forces: &DVector<Complex<f64>>,
    omega: f64,
) -> Result<DVector<Complex<f64>>, AnalysisError> {
    let n = ab.nrows();
    if forces.len() != cl.n_dof() {
        return Err(AnalysisError::Settings(format!(
            "force vector has {} entries, the rotor has {} DOF",
            forces.len(),
            cl.n_dof()
        )));
    }
    // B F, then D^-1 (B F).
    let mut rhs = DVector::from_element(n, Complex::new(0.0, 0.0));
    for i in 0..n {
        let mut s = Complex::new(0.0, 0.0);
        for j in 0..cl.n_dof() {
            let b = cl.b()[(i, j)];
            if b != 0.0 {
                s += forces[j] * b;
            }
        }
        rhs[i] = s / bal.scale[i];
    }
    let m = DMatrix::<Complex<f64>>::from_fn(n, n, |i, j| {
        let d = if i == j {
            Complex::new(0.0, omega)
        } else {
            Complex::new(0.0, 0.0)
        };
        d - Complex::new(ab[(i, j)], 0.0)
    });
    let x = solve_complex(&m, &rhs);
    let out = DVector::from_fn(n, |i, _| x[i] * bal.scale[i]);
    if out.iter().any(|v| !v.re.is_finite() || !v.im.is_finite()) {
        return Err(AnalysisError::SingularAtFrequency { omega });
    }
    Ok(out)
}

/// Harmonic state amplitudes of a set of unbalances at speed `omega` (rad/s).
///
/// # Errors
/// As [`harmonic_state`].
pub fn unbalance_response(
    cl: &ClosedLoop,
    unbalances: &[Unbalance],
    omega: f64,
) -> Result<DVector<Complex<f64>>, AnalysisError> {
    let map = DofMap {
        n_nodes: cl.n_dof() / 4,
    };
    harmonic_state(cl, &unbalance_forces(map, unbalances, omega), omega)
}

/// `0.5 Re(X X^H)`: the zero-lag correlation of `Re(X e^{j w t})` averaged over a period.
pub fn harmonic_correlation(x: &DVector<Complex<f64>>) -> DMatrix<f64> {
    let n = x.len();
    DMatrix::from_fn(n, n, |i, j| 0.5 * (x[i] * x[j].conj()).re)
}

/// The response at selected states over a range of speeds (rpm), the loop rebuilt at each speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnbalanceSweep {
    /// Speeds (rpm).
    pub speeds_rpm: Vec<f64>,
    /// The states reported.
    pub labels: Vec<String>,
    /// Amplitude |X| per speed and state (state units, m for displacements).
    pub amplitude: Vec<Vec<f64>>,
    /// Phase arg X per speed and state (degrees).
    pub phase_deg: Vec<Vec<f64>>,
}

/// Unbalance response versus speed at the named states (in parallel over speeds).
///
/// # Errors
/// [`AnalysisError::NoSuchState`] for an unknown label, or any failure of [`unbalance_response`].
pub fn unbalance_sweep(
    rig: &crate::rig::Rig,
    labels: &[String],
    speeds_rpm: &[f64],
) -> Result<UnbalanceSweep, AnalysisError> {
    type AmpPhase = (Vec<f64>, Vec<f64>);
    let rows: Result<Vec<AmpPhase>, AnalysisError> = speeds_rpm
        .par_iter()
        .map(|&rpm| {
            let w = crate::rig::rpm_to_rad_s(rpm);
            let cl = rig.closed_loop_at(w)?;
            let idx: Result<Vec<usize>, AnalysisError> = labels
                .iter()
                .map(|l| {
                    cl.state_index(l)
                        .ok_or_else(|| AnalysisError::NoSuchState(l.clone()))
                })
                .collect();
            let idx = idx?;
            let x = unbalance_response(&cl, &rig.excitation.unbalances, w)?;
            Ok((
                idx.iter().map(|&i| x[i].norm()).collect(),
                idx.iter().map(|&i| x[i].arg().to_degrees()).collect(),
            ))
        })
        .collect();
    let rows = rows?;
    Ok(UnbalanceSweep {
        speeds_rpm: speeds_rpm.to_vec(),
        labels: labels.to_vec(),
        amplitude: rows.iter().map(|r| r.0.clone()).collect(),
        phase_deg: rows.iter().map(|r| r.1.clone()).collect(),
    })
}
