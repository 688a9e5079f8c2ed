//! Line spectra of periodic test responses: every whole period of `N` samples of each channel is
//! cleared of the running-speed sinusoid (least squares), transformed (real FFT), and its
//! coefficients at the test-signal lines kept; means over periods are the parts of the signals
//! correlated with the periodic test signal, the scatter over periods their noise.

use nalgebra::Complex;
use realfft::RealFftPlanner;
use serde::{Deserialize, Serialize};

use crate::simulation::{SampleSink, SimulationError};

/// Coefficients `X_m = (2/N) sum_k x_k e^{-j 2 pi m k/N}` per period, per channel, per line.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LineSpectra {
    /// Channel labels.
    pub labels: Vec<String>,
    /// Samples per period.
    pub period: usize,
    /// Line bins.
    pub bins: Vec<usize>,
    /// Sample rate (Hz).
    pub rate_hz: f64,
    /// `periods[p][channel][line]`.
    pub periods: Vec<Vec<Vec<Complex<f64>>>>,
}

impl LineSpectra {
    /// Line frequency (rad/s) of line index `l`.
    pub fn omega(&self, l: usize) -> f64 {
        2.0 * std::f64::consts::PI * self.bins[l] as f64 * self.rate_hz / self.period as f64
    }

    /// Mean over periods of channel `c`, line `l`.
    pub fn mean(&self, c: usize, l: usize) -> Complex<f64> {
        let n = self.periods.len().max(1) as f64;
        self.periods.iter().map(|p| p[c][l]).sum::<Complex<f64>>() / n
    }

    /// Index of a channel.
    pub fn channel(&self, label: &str) -> Option<usize> {
        self.labels.iter().position(|l| l == label)
    }

    /// Keep only the lines of index `lines` (in that order).
    pub fn select(&self, lines: &[usize]) -> LineSpectra {
        LineSpectra {
            labels: self.labels.clone(),
            period: self.period,
            bins: lines.iter().map(|&l| self.bins[l]).collect(),
            rate_hz: self.rate_hz,
            periods: self
                .periods
                .iter()
                .map(|p| {
                    p.iter()
                        .map(|c| lines.iter().map(|&l| c[l]).collect())
                        .collect()
                })
                .collect(),
        }
    }

    /// Keep the first `n` periods.
    pub fn truncated(&self, n: usize) -> LineSpectra {
        LineSpectra {
            periods: self.periods.iter().take(n).cloned().collect(),
            ..self.clone()
        }
    }
}

/// A streaming sink that builds [`LineSpectra`]. Periods start at sample 0 of the stream.
pub struct LineSpectrumSink {
    spectra: LineSpectra,
    /// The running-speed harmonics over one period: `cos`, `sin` of `w k h` for every harmonic
    /// that is not itself a line of the period (those are absorbed by their own line).
    run_basis: Vec<Vec<f64>>,
    /// The same with their DC and line components removed (Frisch-Waugh: regressing on these
    /// gives the joint least-squares amplitudes of the harmonics beside the lines).
    run_resid: Vec<Vec<f64>>,
    /// Inverse Gram matrix of `run_resid`.
    run_gram_inv: nalgebra::DMatrix<f64>,
    buffer: Vec<Vec<f64>>,
    fill: usize,
    start: u64,
    planner_len: usize,
    fft: std::sync::Arc<dyn realfft::RealToComplex<f64>>,
}

impl LineSpectrumSink {
    /// Record `labels` over periods of `period` samples at `rate_hz`, keeping `bins`, removing the
    /// sinusoid at `omega_run` (rad/s, the running speed) from each period first.
    pub fn new(
        labels: Vec<String>,
        period: usize,
        bins: Vec<usize>,
        rate_hz: f64,
        omega_run: f64,
    ) -> Self {
        Self::with_harmonics(labels, period, bins, rate_hz, &[omega_run])
    }

    /// As [`LineSpectrumSink::new`], removing the sinusoids at every frequency of `harmonics`
    /// (rad/s; for example 1x, 2x and 3x of the running speed) jointly with the lines (least
    /// squares). A harmonic on a bin of the period is orthogonal to every other bin and only
    /// contaminates its own line (which the caller drops); a harmonic at or above the Nyquist
    /// frequency is skipped.
    pub fn with_harmonics(
        labels: Vec<String>,
        period: usize,
        bins: Vec<usize>,
        rate_hz: f64,
        harmonics: &[f64],
    ) -> Self {
        let mut planner = RealFftPlanner::<f64>::new();
        let fft = planner.plan_fft_forward(period);
        let n = labels.len();
        let h = 1.0 / rate_hz;
        let resid = |v: &[f64]| -> Vec<f64> {
            let mut input = v.to_vec();
            let mut spec = fft.make_output_vec();
            let _ = fft.process(&mut input, &mut spec);
            let nf = period as f64;
            let mut out = v.to_vec();
            let mean = spec[0].re / nf;
            for (k, o) in out.iter_mut().enumerate() {
                *o -= mean;
                for &m in &bins {
                    let c = spec.get(m).copied().unwrap_or_default() * (2.0 / nf);
                    let ph = 2.0 * std::f64::consts::PI * m as f64 * k as f64 / nf;
                    *o -= (c * Complex::from_polar(1.0, ph)).re;
                }
            }
            out
        };
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b.iter()).map(|(x, y)| x * y).sum::<f64>();
        let mut basis = Vec::new();
        let mut residual = Vec::new();
        for &w in harmonics {
            if !(w.is_finite() && w > 0.0 && w * h < std::f64::consts::PI) {
                continue;
            }
            for f in [f64::cos, f64::sin] {
                let b: Vec<f64> = (0..period).map(|k| f(w * k as f64 * h)).collect();
                let r = resid(&b);
                // A harmonic on a line (or on DC) leaves nothing to regress on.
                if dot(&r, &r) > 1e-8 * dot(&b, &b) {
                    basis.push(b);
                    residual.push(r);
                }
            }
        }
        let k = residual.len();
        let gram = nalgebra::DMatrix::from_fn(k, k, |i, j| dot(&residual[i], &residual[j]));
        let gram_inv = gram
            .clone()
            .cholesky()
            .map(|c| c.inverse())
            .unwrap_or_else(|| nalgebra::DMatrix::zeros(k, k));
        LineSpectrumSink {
            spectra: LineSpectra {
                labels,
                period,
                bins,
                rate_hz,
                periods: Vec::new(),
            },
            run_basis: basis,
            run_resid: residual,
            run_gram_inv: gram_inv,
            buffer: vec![vec![0.0; period]; n],
            fill: 0,
            start: 0,
            planner_len: period,
            fft,
        }
    }

    /// The spectra of every complete period.
    pub fn finish(self) -> LineSpectra {
        self.spectra
    }

    fn close_period(&mut self) {
        let n = self.planner_len;
        let mut out = Vec::with_capacity(self.buffer.len());
        let mut spec = self.fft.make_output_vec();
        let k = self.run_basis.len();
        for buf in self.buffer.iter_mut() {
            // The harmonics over this period are combinations of the basis (phase shifts); their
            // joint least-squares amplitudes come from the residualised basis.
            let y = nalgebra::DVector::from_fn(k, |j, _| {
                buf.iter()
                    .zip(self.run_resid[j].iter())
                    .map(|(v, c)| v * c)
                    .sum::<f64>()
            });
            let a = &self.run_gram_inv * y;
            for (j, b) in self.run_basis.iter().enumerate() {
                for (v, c) in buf.iter_mut().zip(b.iter()) {
                    *v -= a[j] * c;
                }
            }
            let mut input = buf.clone();
            // The FFT cannot fail on buffers of the planned length.
            let _ = self.fft.process(&mut input, &mut spec);
            out.push(
                self.spectra
                    .bins
                    .iter()
                    .map(|&m| spec.get(m).copied().unwrap_or_default() * (2.0 / n as f64))
                    .collect(),
            );
        }
        self.spectra.periods.push(out);
        self.start += n as u64;
        self.fill = 0;
    }
}

impl SampleSink for LineSpectrumSink {
    fn discontinuity(&mut self) -> Result<(), SimulationError> {
        // A period that spans the break is dropped; the next starts after it (any whole period
        // of a periodic test signal holds its lines, whatever its phase).
        self.start += self.fill as u64;
        self.fill = 0;
        Ok(())
    }

    fn accept(&mut self, _k: u64, _t: f64, y: &[f64]) -> Result<(), SimulationError> {
        for (c, v) in y.iter().enumerate() {
            self.buffer[c][self.fill] = *v;
        }
        self.fill += 1;
        if self.fill == self.planner_len {
            self.close_period();
        }
        Ok(())
    }

    fn accept_block(
        &mut self,
        _k0: u64,
        _rate: f64,
        b: usize,
        y: &[f64],
    ) -> Result<(), SimulationError> {
        let mut s0 = 0;
        while s0 < b {
            let len = (self.planner_len - self.fill).min(b - s0);
            for c in 0..self.buffer.len() {
                self.buffer[c][self.fill..self.fill + len]
                    .copy_from_slice(&y[c * b + s0..c * b + s0 + len]);
            }
            self.fill += len;
            s0 += len;
            if self.fill == self.planner_len {
                self.close_period();
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_lines_and_removes_the_running_speed() {
        let rate = 1e4;
        let n = 2000;
        let bins = vec![1usize, 3, 13];
        let mut sink = LineSpectrumSink::new(
            vec!["x".into()],
            n,
            bins.clone(),
            rate,
            2.0 * std::f64::consts::PI * 51.3,
        );
        for k in 0..(3 * n) as u64 {
            let t = k as f64 / rate;
            let x = 2.0 * (2.0 * std::f64::consts::PI * 5.0 * t + 0.3).cos()
                + 0.5 * (2.0 * std::f64::consts::PI * 65.0 * t - 1.0).cos()
                + 10.0 * (2.0 * std::f64::consts::PI * 51.3 * t).cos();
            sink.accept(k, t, &[x]).unwrap();
        }
        let s = sink.finish();
        assert_eq!(s.periods.len(), 3);
        let x1 = s.mean(0, 0);
        let x13 = s.mean(0, 2);
        assert!((x1 - Complex::from_polar(2.0, 0.3)).norm() < 1e-3, "{x1}");
        assert!(
            (x13 - Complex::from_polar(0.5, -1.0)).norm() < 1e-3,
            "{x13}"
        );
        assert!(s.mean(0, 1).norm() < 1e-3);
    }
}
