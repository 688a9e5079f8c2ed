//! Design of the test signals of active diagnosis: lines, shape and size from the nominal
//! closed-loop response (method.md section 11), and the vibration, command and current they add.

use std::f64::consts::PI;

use nalgebra::{Complex, DVector};
use serde::{Deserialize, Serialize};

use super::{AnalysisError, harmonic_state_balanced, unbalance_response};
use crate::bearing::AxisId;
use crate::closed_loop::ClosedLoop;
use crate::excitation::Excitation;
use crate::excitation::test_signal::{
    InjectionSettings, SignalKind, TestSignal, line_bins, prbs, random_phases, schroeder_phases,
    synthesize,
};
use crate::linalg::balance;

/// Zero-order hold of a sampled signal: `Z(w) = (1 - e^{-j w h}) / (j w h)`, the factor between a
/// held signal's sample spectrum and its continuous fundamental.
pub fn zoh_factor(omega: f64, h: f64) -> Complex<f64> {
    let x = omega * h;
    if x.abs() < 1e-12 {
        return Complex::new(1.0, 0.0);
    }
    (Complex::new(1.0, 0.0) - Complex::from_polar(1.0, -x)) / Complex::new(0.0, x)
}

/// The designed test signals and what they add.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct InjectionDesign {
    /// Settings.
    pub settings: InjectionSettings,
    /// Sample rate (Hz).
    pub rate_hz: f64,
    /// Samples per period (common to every axis).
    pub period: usize,
    /// One signal per injected axis.
    pub signals: Vec<TestSignal>,
    /// RMS unbalance vibration at each injected axis (m).
    pub unbalance_rms: Vec<f64>,
    /// RMS displacement each axis's own signal adds there (m).
    pub added_rms: Vec<f64>,
    /// RMS displacement all signals together add at each injected axis (m).
    pub added_rms_total: Vec<f64>,
    /// RMS of each injected command (V).
    pub command_rms: Vec<f64>,
    /// RMS coil current the injection causes at each injected axis (A), `kp (u + d)`.
    pub current_rms: Vec<f64>,
}

/// Responses at frequency w of the state to a unit command added at axis `b` (held over a sample).
fn command_response(
    cl: &ClosedLoop,
    ab: &nalgebra::DMatrix<f64>,
    bal: &crate::linalg::Balancing,
    b: AxisId,
    omega: f64,
    h: f64,
) -> Result<DVector<Complex<f64>>, AnalysisError> {
    let ax = cl.axis(b).ok_or(AnalysisError::NotAnAmbAxis(b))?;
    let mut f = DVector::from_element(cl.n_dof(), Complex::new(0.0, 0.0));
    f[ax.dof] = zoh_factor(omega, h) * ax.force_per_command();
    harmonic_state_balanced(ab, bal, cl, &f, omega)
}

/// Design the test signals for a stable closed loop under its excitation.
///
/// # Errors
/// Bad settings ([`AnalysisError::Excitation`]), an axis that is not an AMB axis
/// ([`AnalysisError::NotAnAmbAxis`]), or a failed solve.
pub fn design_injection(
    cl: &ClosedLoop,
    excitation: &Excitation,
    settings: &InjectionSettings,
    rate_hz: f64,
) -> Result<InjectionDesign, AnalysisError> {
    settings.validate_at(rate_hz)?;
    let h = 1.0 / rate_hz;
    let (ab, bal) = balance(cl.a()).map_err(|e| AnalysisError::Linalg(e.to_string()))?;
    let r = Responses {
        cl,
        ab: &ab,
        bal: &bal,
        h,
        rate_hz,
        period: period_samples(settings, rate_hz)?,
    };
    // Waveforms before scaling.
    let mut raw: Vec<(AxisId, Vec<f64>, Vec<usize>)> = Vec::new();
    for (i, &axis) in settings.axes.iter().enumerate() {
        let (w, bins) = unscaled_waveform(&r, settings, i, axis)?;
        raw.push((axis, w, bins));
    }
    let x_unb = unbalance_response(cl, &excitation.unbalances, cl.speed())?;
    let mut signals = Vec::new();
    let mut unbalance_rms = Vec::new();
    let mut added_rms = Vec::new();
    for (axis, w, bins) in raw {
        let d = r.dof(axis)?;
        let sig = TestSignal {
            axis,
            rate_hz,
            waveform: w,
            bins,
        };
        let mut own = 0.0;
        for &m in &sig.bins {
            let g = r.command(axis, r.omega(m))?[d];
            own += (g * sig.bin_amplitude(m)).norm_sqr() / 2.0;
        }
        let u_rms = x_unb[d].norm() / 2f64.sqrt();
        let target = settings.level_percent / 100.0 * u_rms;
        let scale = if own > 0.0 { target / own.sqrt() } else { 0.0 };
        unbalance_rms.push(u_rms);
        added_rms.push(target);
        signals.push(sig.scaled(scale));
    }
    let (total_x, total_i) = mean_squares(&r, &signals)?;
    Ok(InjectionDesign {
        settings: settings.clone(),
        rate_hz,
        period: r.period,
        command_rms: signals.iter().map(|s| s.rms()).collect(),
        signals,
        unbalance_rms,
        added_rms,
        added_rms_total: total_x.iter().map(|v| v.sqrt()).collect(),
        current_rms: total_i.iter().map(|v| v.sqrt()).collect(),
    })
}

/// The balanced loop, the sample grid and the period the design's responses are computed on.
struct Responses<'a> {
    cl: &'a ClosedLoop,
    ab: &'a nalgebra::DMatrix<f64>,
    bal: &'a crate::linalg::Balancing,
    h: f64,
    rate_hz: f64,
    period: usize,
}

impl Responses<'_> {
    /// The state's response at `omega` to a unit command held over a sample at axis `b`.
    fn command(&self, b: AxisId, omega: f64) -> Result<DVector<Complex<f64>>, AnalysisError> {
        command_response(self.cl, self.ab, self.bal, b, omega, self.h)
    }

    /// The frequency (rad/s) of line m of the period.
    fn omega(&self, m: usize) -> f64 {
        2.0 * PI * m as f64 * self.rate_hz / self.period as f64
    }

    /// The translational DOF of an AMB axis.
    fn dof(&self, a: AxisId) -> Result<usize, AnalysisError> {
        self.cl
            .axis(a)
            .map(|x| x.dof)
            .ok_or(AnalysisError::NotAnAmbAxis(a))
    }
}

/// Samples per period: `rate / spacing` for the multisine and noise; a whole maximum-length
/// sequence of held bits for the PRBS.
fn period_samples(settings: &InjectionSettings, rate_hz: f64) -> Result<usize, AnalysisError> {
    Ok(match settings.signal {
        SignalKind::Multisine | SignalKind::Noise => settings.period_samples(rate_hz)?,
        SignalKind::Prbs => {
            let hold = ((rate_hz / (2.0 * settings.max_hz)).round() as usize).max(1);
            let want = rate_hz / settings.spacing_hz / hold as f64;
            let bits = [5u32, 6, 7, 9, 10, 11]
                .into_iter()
                .find(|b| ((1usize << b) - 1) as f64 >= want)
                .unwrap_or(11);
            hold * ((1usize << bits) - 1)
        }
    })
}

/// The waveform of axis `axis` (the i-th of the settings) before scaling, and its lines: a
/// multisine flat below `flat_below_hz` and inversely proportional to the displacement response
/// above, periodic noise, or a PRBS.
fn unscaled_waveform(
    r: &Responses,
    settings: &InjectionSettings,
    i: usize,
    axis: AxisId,
) -> Result<(Vec<f64>, Vec<usize>), AnalysisError> {
    let d = r.dof(axis)?;
    let (rate_hz, period) = (r.rate_hz, r.period);
    let speed_hz = r.cl.speed() / (2.0 * PI);
    match settings.signal {
        SignalKind::Multisine | SignalKind::Noise => {
            let bins = line_bins(settings, i, settings.axes.len(), speed_hz);
            let amp: Vec<f64> = if settings.signal == SignalKind::Multisine {
                let g_flat = {
                    let w = 2.0 * PI * settings.flat_below_hz.max(settings.spacing_hz);
                    r.command(axis, w)?[d].norm()
                };
                bins.iter()
                    .map(|&m| {
                        let f = m as f64 * rate_hz / period as f64;
                        if f <= settings.flat_below_hz {
                            Ok(1.0)
                        } else {
                            let g = r.command(axis, 2.0 * PI * f)?[d].norm();
                            Ok(g_flat / g)
                        }
                    })
                    .collect::<Result<_, AnalysisError>>()?
            } else {
                vec![1.0; bins.len()]
            };
            let phase = if settings.signal == SignalKind::Multisine {
                schroeder_phases(&amp)
            } else {
                random_phases(bins.len(), settings.seed, i as u64)
            };
            Ok((synthesize(period, &bins, &amp, &phase), bins))
        }
        SignalKind::Prbs => {
            let hold = ((rate_hz / (2.0 * settings.max_hz)).round() as usize).max(1);
            let bits = ((period / hold) + 1).trailing_zeros();
            let w = prbs(bits, hold, settings.seed.wrapping_add(i as u64 * 37))?;
            let max_m = (settings.max_hz * period as f64 / rate_hz).floor() as usize;
            let run = speed_hz * period as f64 / rate_hz;
            let bins = (1..=max_m)
                .filter(|&m| (m as f64 - run).abs() > 1e-6)
                .collect();
            Ok((w, bins))
        }
    }
}

/// Mean squares of the displacement and the coil current at each injected axis from all signals
/// together.
fn mean_squares(
    r: &Responses,
    signals: &[TestSignal],
) -> Result<(Vec<f64>, Vec<f64>), AnalysisError> {
    let cl = r.cl;
    let mut total_x = vec![0.0; signals.len()];
    let mut total_i = vec![0.0; signals.len()];
    let all_bins: Vec<usize> = {
        let mut v: Vec<usize> = signals
            .iter()
            .flat_map(|s| s.bins.iter().copied())
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    for &m in &all_bins {
        let omega = r.omega(m);
        let mut x = DVector::from_element(cl.n_states(), Complex::new(0.0, 0.0));
        for s in signals {
            let dm = s.bin_amplitude(m);
            if dm.norm() > 0.0 {
                x += r.command(s.axis, omega)? * dm;
            }
        }
        for (i, s) in signals.iter().enumerate() {
            let ax = cl.axis(s.axis).ok_or(AnalysisError::NotAnAmbAxis(s.axis))?;
            total_x[i] += x[ax.dof].norm_sqr() / 2.0;
            let u: Complex<f64> = (0..ax.controller.order())
                .map(|k| x[ax.state_offset + k] * ax.controller.c[k])
                .sum::<Complex<f64>>()
                + x[ax.dof] * (ax.controller.d * ax.params.sensor_gain);
            let i_amp =
                (u + zoh_factor(omega, r.h) * s.bin_amplitude(m)) * ax.params.amplifier_gain;
            total_i[i] += i_amp.norm_sqr() / 2.0;
        }
    }
    Ok((total_x, total_i))
}

/// A line of a periodic response: its frequency (rad/s) and complex state amplitudes.
pub type Line = (f64, DVector<Complex<f64>>);

/// The periodic response to test signals (held over each sample), line by line: `(w_m, X_m)` with
/// `X_m = sum_s (j w_m I - A)^{-1} b_s Z(w_m) D_s,m` for every line `m` of any signal, by frequency.
/// The state responds as `Re(X_m e^{j w_m t})` (0-peak amplitude `|X_m|`).
///
/// # Errors
/// A signal on an axis that is not an AMB axis, or a failed solve.
pub fn injection_lines(
    cl: &ClosedLoop,
    signals: &[TestSignal],
) -> Result<Vec<Line>, AnalysisError> {
    let n = cl.n_states();
    if signals.is_empty() {
        return Ok(Vec::new());
    }
    let (ab, bal) = balance(cl.a()).map_err(|e| AnalysisError::Linalg(e.to_string()))?;
    let mut bins: Vec<usize> = signals
        .iter()
        .flat_map(|s| s.bins.iter().copied())
        .collect();
    bins.sort_unstable();
    bins.dedup();
    let mut out = Vec::with_capacity(bins.len());
    for &m in &bins {
        let mut x = DVector::from_element(n, Complex::new(0.0, 0.0));
        let mut omega = 0.0;
        for s in signals {
            let h = 1.0 / s.rate_hz;
            omega = 2.0 * PI * m as f64 * s.rate_hz / s.period() as f64;
            let d = s.bin_amplitude(m);
            if d.norm() == 0.0 {
                continue;
            }
            x += command_response(cl, &ab, &bal, s.axis, omega, h)? * d;
        }
        out.push((omega, x));
    }
    Ok(out)
}

/// Zero-lag correlation of the periodic response to test signals (held over each sample):
/// `sum_m 0.5 Re(X_m X_m^H)` over the lines of [`injection_lines`].
///
/// # Errors
/// A signal on an axis that is not an AMB axis, or a failed solve.
pub fn injection_correlation(
    cl: &ClosedLoop,
    signals: &[TestSignal],
) -> Result<nalgebra::DMatrix<f64>, AnalysisError> {
    let n = cl.n_states();
    let mut p = nalgebra::DMatrix::zeros(n, n);
    for (_, x) in injection_lines(cl, signals)? {
        p += super::harmonic_correlation(&x);
    }
    Ok(p)
}
