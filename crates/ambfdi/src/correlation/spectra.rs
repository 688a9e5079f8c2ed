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
    /// The running-speed sinusoid over one period, `cos`, `sin` of `w k h`.
    run_basis: (Vec<f64>, Vec<f64>),
    /// The same with its DC and line components removed (Frisch-Waugh: regressing on these gives
    /// the joint least-squares amplitude of the running-speed sinusoid beside the lines).
    run_resid: (Vec<f64>, Vec<f64>),
    /// Inverse Gram matrix of `run_resid`.
    run_gram_inv: [[f64; 2]; 2],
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
        let mut planner = RealFftPlanner::<f64>::new();
        let fft = planner.plan_fft_forward(period);
        let n = labels.len();
        let h = 1.0 / rate_hz;
        let c0: Vec<f64> = (0..period)
            .map(|k| (omega_run * k as f64 * h).cos())
            .collect();
        let s0: Vec<f64> = (0..period)
            .map(|k| (omega_run * k as f64 * h).sin())
            .collect();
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
        let (cr, sr) = (resid(&c0), resid(&s0));
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b.iter()).map(|(x, y)| x * y).sum::<f64>();
        let (gcc, gss, gcs) = (dot(&cr, &cr), dot(&sr, &sr), dot(&cr, &sr));
        let det = gcc * gss - gcs * gcs;
        let gram_inv = if det.abs() > 1e-12 * (gcc * gss).max(f64::MIN_POSITIVE) {
            [[gss / det, -gcs / det], [-gcs / det, gcc / det]]
        } else {
            [[0.0, 0.0], [0.0, 0.0]]
        };
        LineSpectrumSink {
            spectra: LineSpectra {
                labels,
                period,
                bins,
                rate_hz,
                periods: Vec::new(),
            },
            run_basis: (c0, s0),
            run_resid: (cr, sr),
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
        let (c0, s0) = &self.run_basis;
        let (cr, sr) = &self.run_resid;
        let g = self.run_gram_inv;
        for buf in self.buffer.iter_mut() {
            // The running-speed sinusoid over this period is a combination of c0 and s0 (a phase
            // shift); its joint least-squares amplitude comes from the residualised basis.
            let yc: f64 = buf.iter().zip(cr.iter()).map(|(v, c)| v * c).sum();
            let ys: f64 = buf.iter().zip(sr.iter()).map(|(v, s)| v * s).sum();
            let a = g[0][0] * yc + g[0][1] * ys;
            let b = g[1][0] * yc + g[1][1] * ys;
            for ((v, c), s) in buf.iter_mut().zip(c0.iter()).zip(s0.iter()) {
                *v -= a * c + b * s;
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
