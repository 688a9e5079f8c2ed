//! Known test signals added to the amplifier command of chosen AMB axes (`i = kp (u + d)`), as AMB
//! controllers do for in-situ identification (beyond the paper; method.md section 11). Every
//! signal is periodic with a whole number of samples per period, held over each sample.

use std::f64::consts::PI;

use nalgebra::Complex;
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

use super::ExcitationError;
use crate::bearing::AxisId;

/// Kinds of test signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SignalKind {
    /// Shaped, interleaved multisine with Schroeder phases (the default, method.md section 11).
    Multisine,
    /// Band-limited white noise, generated as periodic noise: flat amplitude on every line of the
    /// axis, random phases.
    Noise,
    /// A maximum-length pseudo-random binary sequence, each bit held for several samples.
    Prbs,
}

impl SignalKind {
    /// Parse `multisine`, `noise` or `prbs`.
    pub fn parse(s: &str) -> Option<SignalKind> {
        match s {
            "multisine" => Some(SignalKind::Multisine),
            "noise" => Some(SignalKind::Noise),
            "prbs" => Some(SignalKind::Prbs),
            _ => None,
        }
    }
}

/// The longest test-signal period (samples): 2^22, 7 minutes at 10 kHz.
pub const MAX_PERIOD_SAMPLES: usize = 1 << 22;

/// The most lines of one test signal.
pub const MAX_LINES: usize = 5000;

/// The largest test-signal level (% of the RMS unbalance vibration).
pub const MAX_LEVEL_PERCENT: f64 = 1000.0;

/// Settings of the injection.
///
/// | name | default | unit | range |
/// |---|---|---|---|
/// | `axes` | z1, z4 (the rig's z axes) | - | AMB axes |
/// | `signal` | multisine | - | multisine, noise, prbs |
/// | `level_percent` | 10 | % of the RMS unbalance vibration at the axis | > 0, <= 1000 |
/// | `spacing_hz` | 5 | Hz (line spacing; the period is 1/spacing) | > 0, rate/spacing whole |
/// | `max_hz` | 500 | Hz | > spacing, < rate / 2 |
/// | `flat_below_hz` | 40 | Hz (above it the amplitude follows 1/|displacement response|) | >= 0 |
/// | `seed` | 1 | - | phases of `noise` |
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InjectionSettings {
    /// Axes that receive a test signal.
    pub axes: Vec<AxisId>,
    /// Signal kind.
    pub signal: SignalKind,
    /// Size: RMS displacement added at each injected axis, in % of its RMS unbalance vibration.
    pub level_percent: f64,
    /// Line spacing (Hz).
    pub spacing_hz: f64,
    /// Highest line (Hz).
    pub max_hz: f64,
    /// Below this, flat command amplitude; above, amplitude inversely proportional to the
    /// nominal displacement response.
    pub flat_below_hz: f64,
    /// Seed of the random phases (noise) or of the sequence (prbs).
    pub seed: u64,
}

impl InjectionSettings {
    /// The method.md design on the given axes.
    pub fn multisine(axes: Vec<AxisId>) -> Self {
        InjectionSettings {
            axes,
            signal: SignalKind::Multisine,
            level_percent: 10.0,
            spacing_hz: 5.0,
            max_hz: 500.0,
            flat_below_hz: 40.0,
            seed: 1,
        }
    }

    /// Samples per period at a sample rate.
    ///
    /// # Errors
    /// [`ExcitationError::PeriodNotWhole`] when the period is not a whole number of samples.
    pub fn period_samples(&self, rate_hz: f64) -> Result<usize, ExcitationError> {
        let n = rate_hz / self.spacing_hz;
        if (n - n.round()).abs() > 1e-9 * n || n.round() < 8.0 {
            return Err(ExcitationError::PeriodNotWhole {
                spacing_hz: self.spacing_hz,
                rate_hz,
                samples: n,
            });
        }
        Ok(n.round() as usize)
    }

    /// Check the settings for a sample rate: every line below the Nyquist frequency, a period of
    /// at most [`MAX_PERIOD_SAMPLES`] samples and at most [`MAX_LINES`] lines.
    ///
    /// # Errors
    /// As [`InjectionSettings::validate`]; [`ExcitationError::Invalid`] naming the key, its value
    /// and the rate.
    pub fn validate_at(&self, rate_hz: f64) -> Result<(), ExcitationError> {
        self.validate()?;
        let bad = |m: String| Err(ExcitationError::Invalid(format!("injection: {m}")));
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return bad(format!("sample rate {rate_hz} Hz must be positive"));
        }
        let nyquist = rate_hz / 2.0;
        if self.max_hz >= nyquist {
            return bad(format!(
                "max_hz = {} Hz is not below the Nyquist frequency {nyquist} Hz of the sample rate {rate_hz} Hz: lines there cannot be sampled (they alias, and the command to reach the level grows without bound); give max_hz < {nyquist}",
                self.max_hz
            ));
        }
        let period = rate_hz / self.spacing_hz;
        if period > MAX_PERIOD_SAMPLES as f64 {
            return bad(format!(
                "spacing_hz = {} Hz at {rate_hz} Hz gives a period of {period:.0} samples, more than {MAX_PERIOD_SAMPLES}; give a larger spacing_hz",
                self.spacing_hz
            ));
        }
        let lines = self.max_hz / self.spacing_hz;
        if lines > MAX_LINES as f64 {
            return bad(format!(
                "max_hz = {} Hz with spacing_hz = {} Hz gives {lines:.0} lines, more than {MAX_LINES}",
                self.max_hz, self.spacing_hz
            ));
        }
        Ok(())
    }

    /// Check the settings.
    ///
    /// # Errors
    /// [`ExcitationError::NoInjectionAxis`], [`ExcitationError::DuplicateInjectionAxis`], or
    /// [`ExcitationError::Invalid`] naming the key and value.
    pub fn validate(&self) -> Result<(), ExcitationError> {
        let bad = |m: String| Err(ExcitationError::Invalid(format!("injection: {m}")));
        if self.axes.is_empty() {
            return Err(ExcitationError::NoInjectionAxis);
        }
        for (i, a) in self.axes.iter().enumerate() {
            if self.axes[..i].contains(a) {
                return Err(ExcitationError::DuplicateInjectionAxis(*a));
            }
        }
        if !(self.level_percent.is_finite()
            && self.level_percent > 0.0
            && self.level_percent <= MAX_LEVEL_PERCENT)
        {
            return bad(format!(
                "level_percent = {} must be positive and at most {MAX_LEVEL_PERCENT} (% of the unbalance vibration)",
                self.level_percent
            ));
        }
        if !(self.spacing_hz.is_finite() && self.spacing_hz > 0.0) {
            return bad(format!("spacing_hz = {} must be positive", self.spacing_hz));
        }
        if !(self.max_hz.is_finite() && self.max_hz > self.spacing_hz) {
            return bad(format!(
                "max_hz = {} must exceed spacing_hz = {}",
                self.max_hz, self.spacing_hz
            ));
        }
        if !(self.flat_below_hz.is_finite() && self.flat_below_hz >= 0.0) {
            return bad(format!(
                "flat_below_hz = {} must be >= 0",
                self.flat_below_hz
            ));
        }
        Ok(())
    }
}

/// One axis's periodic test signal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TestSignal {
    /// The axis.
    pub axis: AxisId,
    /// Sample rate (Hz).
    pub rate_hz: f64,
    /// One period of samples (V, added to the amplifier command).
    pub waveform: Vec<f64>,
    /// DFT bins (of a period) the signal excites.
    pub bins: Vec<usize>,
}

impl TestSignal {
    /// Samples per period.
    pub fn period(&self) -> usize {
        self.waveform.len()
    }

    /// The value at sample k.
    pub fn value(&self, k: u64) -> f64 {
        self.waveform[(k % self.waveform.len() as u64) as usize]
    }

    /// RMS value (V).
    pub fn rms(&self) -> f64 {
        (self.waveform.iter().map(|v| v * v).sum::<f64>() / self.waveform.len() as f64).sqrt()
    }

    /// Complex amplitude of bin `m` of the period: `d(t) = sum_m Re(D_m e^{j w_m t})`,
    /// `D_m = (2/N) sum_k d_k e^{-j 2 pi m k / N}`.
    pub fn bin_amplitude(&self, m: usize) -> Complex<f64> {
        let n = self.waveform.len();
        let w = -2.0 * PI * m as f64 / n as f64;
        let s: Complex<f64> = self
            .waveform
            .iter()
            .enumerate()
            .map(|(k, v)| Complex::from_polar(*v, w * k as f64))
            .sum();
        s * (2.0 / n as f64)
    }

    /// Scale the waveform.
    pub fn scaled(mut self, factor: f64) -> Self {
        self.waveform.iter_mut().for_each(|v| *v *= factor);
        self
    }
}

/// The line bins of axis `index` of `n_axes`: every `spacing` multiple up to `max_hz`, interleaved
/// across axes (axis i takes the multiples m with m = i + 1 mod n_axes), leaving out the bin of
/// the running speed.
pub fn line_bins(
    settings: &InjectionSettings,
    index: usize,
    n_axes: usize,
    speed_hz: f64,
) -> Vec<usize> {
    let max_m = (settings.max_hz / settings.spacing_hz + 1e-9).floor() as usize;
    let run = speed_hz / settings.spacing_hz;
    (1..=max_m)
        .filter(|m| m % n_axes == (index + 1) % n_axes)
        .filter(|&m| (m as f64 - run).abs() > 1e-6)
        .collect()
}

/// Synthesize one period from bin amplitudes `amp[l]` at bins `bins[l]` with given phases.
pub fn synthesize(n: usize, bins: &[usize], amp: &[f64], phase: &[f64]) -> Vec<f64> {
    (0..n)
        .map(|k| {
            bins.iter()
                .zip(amp.iter().zip(phase.iter()))
                .map(|(&m, (a, p))| a * (2.0 * PI * m as f64 * k as f64 / n as f64 + p).cos())
                .sum()
        })
        .collect()
}

/// Schroeder phases for a power spectrum `amp^2` (Schroeder 1970): `phi_l = -2 pi sum_{k<l} (l-k) p_k`.
pub fn schroeder_phases(amp: &[f64]) -> Vec<f64> {
    let total: f64 = amp.iter().map(|a| a * a).sum();
    let p: Vec<f64> = amp
        .iter()
        .map(|a| a * a / total.max(f64::MIN_POSITIVE))
        .collect();
    (0..amp.len())
        .map(|l| -2.0 * PI * (0..l).map(|k| (l - k) as f64 * p[k]).sum::<f64>())
        .collect()
}

/// Random phases for periodic noise.
pub fn random_phases(n: usize, seed: u64, stream: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    (0..n).map(|_| 2.0 * PI * rng.random::<f64>()).collect()
}

/// A maximum-length sequence (+-1) of period `2^bits - 1`, each bit held `hold` samples
/// (Fibonacci LFSR with primitive taps), started from a seed-dependent non-zero state.
///
/// # Errors
/// [`ExcitationError::PrbsLength`] for an unsupported register length.
pub fn prbs(bits: u32, hold: usize, seed: u64) -> Result<Vec<f64>, ExcitationError> {
    // Primitive polynomials x^bits + x^tap + 1.
    let tap = match bits {
        5 => 3,
        6 => 5,
        7 => 6,
        9 => 5,
        10 => 7,
        11 => 9,
        _ => return Err(ExcitationError::PrbsLength(bits)),
    };
    let period = (1usize << bits) - 1;
    let mut state: u32 = ((seed as u32) % (period as u32)) + 1;
    let mut out = Vec::with_capacity(period * hold);
    for _ in 0..period {
        let bit = state & 1;
        let v = if bit == 1 { 1.0 } else { -1.0 };
        for _ in 0..hold {
            out.push(v);
        }
        let fb = ((state >> (bits - 1)) ^ (state >> (tap - 1))) & 1;
        state = ((state << 1) | fb) & ((1 << bits) - 1);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interleaved_lines_leave_out_the_running_speed() {
        let s = InjectionSettings::multisine(vec![
            AxisId::parse("z1").unwrap(),
            AxisId::parse("z4").unwrap(),
        ]);
        let a = line_bins(&s, 0, 2, 50.0);
        let b = line_bins(&s, 1, 2, 50.0);
        assert_eq!(a[..3], [1, 3, 5]);
        assert_eq!(b[..3], [2, 4, 6]);
        assert!(!b.contains(&10), "50 Hz is left out");
        assert_eq!(a.len() + b.len(), 99);
        assert!(a.iter().all(|m| !b.contains(m)));
    }

    #[test]
    fn synthesized_lines_are_recovered_by_the_dft() {
        let bins = [1usize, 3, 7];
        let amp = [1.0, 0.5, 0.25];
        let ph = schroeder_phases(&amp);
        let w = synthesize(2000, &bins, &amp, &ph);
        let sig = TestSignal {
            axis: AxisId::parse("z1").unwrap(),
            rate_hz: 1e4,
            waveform: w,
            bins: bins.to_vec(),
        };
        for (l, m) in bins.iter().enumerate() {
            let d = sig.bin_amplitude(*m);
            assert!((d.norm() - amp[l]).abs() < 1e-12);
            assert!((d - Complex::from_polar(amp[l], ph[l])).norm() < 1e-12);
        }
        assert!(sig.bin_amplitude(2).norm() < 1e-12);
        let rms_want = (amp.iter().map(|a| a * a / 2.0).sum::<f64>()).sqrt();
        assert!((sig.rms() - rms_want).abs() < 1e-12);
    }

    #[test]
    fn prbs_is_balanced_and_periodic() {
        let s = prbs(7, 1, 3).unwrap();
        assert_eq!(s.len(), 127);
        let sum: f64 = s.iter().sum();
        assert!(
            (sum.abs() - 1.0).abs() < 1e-12,
            "an m-sequence has one more +1 than -1: {sum}"
        );
    }
}
