//! The healthy model's spectrum at chosen states: the one-sided power spectral density of the
//! white-noise response, `G(f) = 2 W sum_k |H_k(j 2 pi f)|^2` with `H = (jw I - A)^{-1} B` over the
//! noise's force inputs (its integral over `0..inf` is the Lyapunov variance, method.md section 6),
//! and the lines of the periodic inputs: the unbalance at 1x and the test signals at theirs.

use std::f64::consts::PI;

use nalgebra::{Complex, DMatrix};
use serde::{Deserialize, Serialize};

use super::{AnalysisError, injection_lines, unbalance_response};
use crate::closed_loop::ClosedLoop;
use crate::excitation::{Excitation, TestSignal};
use crate::linalg::balance;
use crate::rotor::{DofKind, DofMap};

/// What drives a line of the spectrum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LineSource {
    /// The unbalance, at the running speed (1x).
    Unbalance,
    /// A test signal of active diagnosis.
    TestSignal,
}

/// One line: a sinusoid at a frequency, its amplitude (0-peak, state units) at each state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpectralLine {
    /// Frequency (Hz).
    pub frequency_hz: f64,
    /// Amplitude (0-peak) per state, in the order of the request.
    pub amplitude: Vec<f64>,
    /// What drives it.
    pub source: LineSource,
}

/// The model's spectrum at some states.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelSpectrum {
    /// The states.
    pub labels: Vec<String>,
    /// Frequencies of the continuous part (Hz).
    pub frequencies_hz: Vec<f64>,
    /// One-sided PSD of the noise response, `psd[state][frequency]` (state units^2 / Hz).
    pub psd: Vec<Vec<f64>>,
    /// The lines (unbalance first, then the test signals by frequency).
    pub lines: Vec<SpectralLine>,
}

/// One-sided PSD (state units^2 / Hz) at `states` and `frequencies_hz` of the response to white
/// noise of two-sided intensity `w` (N^2 s) on every translational DOF (method.md section 5):
/// `G(f) = 2 w sum_k |e_s^T (jw I - A)^{-1} b_k|^2` over the noise's force columns `b_k` of `B`.
/// Solved on the balanced state matrix, one LU per frequency. `psd[state][frequency]`.
///
/// # Errors
/// [`AnalysisError::Settings`] for a state index out of range or a negative or non-finite
/// frequency; [`AnalysisError::SingularAtFrequency`] on an undamped resonance.
pub fn noise_psd(
    cl: &ClosedLoop,
    w: f64,
    states: &[usize],
    frequencies_hz: &[f64],
) -> Result<Vec<Vec<f64>>, AnalysisError> {
    let n = cl.n_states();
    if let Some(s) = states.iter().find(|&&s| s >= n) {
        return Err(AnalysisError::Settings(format!(
            "state index {s} out of range (the loop has {n} states)"
        )));
    }
    if let Some(f) = frequencies_hz
        .iter()
        .find(|f| !(f.is_finite() && **f >= 0.0))
    {
        return Err(AnalysisError::Settings(format!(
            "frequency {f} Hz must be finite and >= 0"
        )));
    }
    let (ab, bal) = balance(cl.a()).map_err(|e| AnalysisError::Linalg(e.to_string()))?;
    let map = DofMap {
        n_nodes: cl.n_dof() / 4,
    };
    // The noise's force inputs, balanced: D^-1 b_k for every translational DOF k.
    let cols: Vec<usize> = (0..map.n_nodes)
        .flat_map(|node| [map.index(DofKind::Y, node), map.index(DofKind::Z, node)])
        .collect();
    let rhs = DMatrix::from_fn(n, cols.len(), |i, k| cl.b()[(i, cols[k])] / bal.scale[i]);
    let mut out = vec![Vec::with_capacity(frequencies_hz.len()); states.len()];
    for &f in frequencies_hz {
        let x = solve_shifted(&ab, &rhs, 2.0 * PI * f)?;
        for (row, &s) in out.iter_mut().zip(states) {
            let d = bal.scale[s];
            let sum: f64 = (0..cols.len()).map(|k| (x[(s, k)] * d).norm_sqr()).sum();
            row.push(2.0 * w * sum);
        }
    }
    Ok(out)
}

/// `(j omega I - ab)^{-1} rhs` for a real right-hand side.
fn solve_shifted(
    ab: &DMatrix<f64>,
    rhs: &DMatrix<f64>,
    omega: f64,
) -> Result<DMatrix<Complex<f64>>, AnalysisError> {
    let n = ab.nrows();
    let m = DMatrix::<Complex<f64>>::from_fn(n, n, |i, j| {
        let d = if i == j { omega } else { 0.0 };
        Complex::new(-ab[(i, j)], d)
    });
    let r = rhs.map(|v| Complex::new(v, 0.0));
    let x = crate::linalg::dense::solve_complex_many(&m, &r);
    if !x.iter().all(|v| v.re.is_finite() && v.im.is_finite()) {
        return Err(AnalysisError::SingularAtFrequency { omega });
    }
    Ok(x)
}

/// The healthy model's spectrum at the states `labels` of a stable loop under `excitation`
/// (noise PSD at `frequencies_hz`, the unbalance line at the loop's speed) and the lines of the
/// test signals `signals` (none without active diagnosis).
///
/// ```
/// use ambfdi::analysis::model_spectrum;
/// let rig = ambfdi::config::load(None)?.rig;
/// let cl = rig.closed_loop()?;
/// let s = model_spectrum(&cl, &rig.excitation, &[], &["z1".to_string()], &[10.0, 100.0])?;
/// assert_eq!(s.psd[0].len(), 2);
/// // The unbalance line at 1x (3000 rpm = 50 Hz), about 6.6 um 0-peak at z1.
/// assert!((s.lines[0].frequency_hz - 50.0).abs() < 1e-9);
/// assert!(s.lines[0].amplitude[0] > 1e-6);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// [`AnalysisError::NoSuchState`] for an unknown label; [`AnalysisError::ClosedLoop`] for an
/// unstable loop; the failures of [`noise_psd`] and of the harmonic solves.
pub fn model_spectrum(
    cl: &ClosedLoop,
    excitation: &Excitation,
    signals: &[TestSignal],
    labels: &[String],
    frequencies_hz: &[f64],
) -> Result<ModelSpectrum, AnalysisError> {
    cl.require_stable()?;
    let idx: Vec<usize> = labels
        .iter()
        .map(|l| {
            cl.state_index(l)
                .ok_or_else(|| AnalysisError::NoSuchState(l.clone()))
        })
        .collect::<Result<_, _>>()?;
    let psd = noise_psd(cl, excitation.noise.intensity(), &idx, frequencies_hz)?;
    let mut lines = Vec::new();
    if !excitation.unbalances.is_empty() {
        let x = unbalance_response(cl, &excitation.unbalances, cl.speed())?;
        lines.push(SpectralLine {
            frequency_hz: cl.speed() / (2.0 * PI),
            amplitude: idx.iter().map(|&i| x[i].norm()).collect(),
            source: LineSource::Unbalance,
        });
    }
    for (omega, x) in injection_lines(cl, signals)? {
        lines.push(SpectralLine {
            frequency_hz: omega / (2.0 * PI),
            amplitude: idx.iter().map(|&i| x[i].norm()).collect(),
            source: LineSource::TestSignal,
        });
    }
    Ok(ModelSpectrum {
        labels: labels.to_vec(),
        frequencies_hz: frequencies_hz.to_vec(),
        psd,
        lines,
    })
}
