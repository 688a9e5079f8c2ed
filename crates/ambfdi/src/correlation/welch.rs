//! Averaged spectra of a stream (Welch's method): segments of `N` samples overlapping by half,
//! each with its mean removed and a Hann window applied, transformed (real FFT) and their squared
//! magnitudes averaged. Memory is one segment per channel, whatever the record's length.
//!
//! Scaling (one-sided, `0 < k < N/2`): `P_k = 2 |X_k|^2 / (sum w)^2` is the mean square in bin `k`,
//! so a sinusoid of amplitude `A` centred on a bin reads `P = A^2 / 2` there and its 0-peak
//! amplitude is `sqrt(2 P)`; the PSD is `P_k / ENBW` with the equivalent noise bandwidth
//! `ENBW = fs sum w^2 / (sum w)^2` (1.5 bins for Hann).

use std::sync::Arc;

use realfft::{RealFftPlanner, RealToComplex};
use serde::{Deserialize, Serialize};

use crate::simulation::{SampleSink, SimulationError};

/// Averaged spectra of some channels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AveragedSpectra {
    /// Channel labels.
    pub labels: Vec<String>,
    /// Sample rate (Hz).
    pub rate_hz: f64,
    /// Samples per segment.
    pub segment: usize,
    /// Segments averaged.
    pub segments: usize,
    /// Mean square per bin `power[channel][k]`, `k = 0..=N/2` (bin `k` at `k fs / N` Hz).
    pub power: Vec<Vec<f64>>,
}

impl AveragedSpectra {
    /// Bin spacing (Hz).
    pub fn resolution_hz(&self) -> f64 {
        self.rate_hz / self.segment as f64
    }

    /// Equivalent noise bandwidth of a bin (Hz): 1.5 bins for the Hann window.
    pub fn enbw_hz(&self) -> f64 {
        let w = hann(self.segment);
        let s1: f64 = w.iter().sum();
        let s2: f64 = w.iter().map(|v| v * v).sum();
        self.rate_hz * s2 / (s1 * s1)
    }

    /// Frequency of bin `k` (Hz).
    pub fn frequency(&self, k: usize) -> f64 {
        k as f64 * self.resolution_hz()
    }

    /// 0-peak amplitude of a bin-centred sinusoid that would give bin `k`'s mean square.
    pub fn amplitude(&self, channel: usize, k: usize) -> f64 {
        (2.0 * self.power[channel][k]).sqrt()
    }

    /// The 0-peak reading, in a bin of this spectrum, of a noise of one-sided PSD `psd`
    /// (units^2 / Hz): `sqrt(2 psd ENBW)`, so that a model's PSD can be drawn beside the bins.
    pub fn noise_amplitude(&self, psd: f64) -> f64 {
        (2.0 * psd * self.enbw_hz()).sqrt()
    }

    /// One-sided PSD of bin `k` (units^2 / Hz).
    pub fn psd(&self, channel: usize, k: usize) -> f64 {
        self.power[channel][k] / self.enbw_hz()
    }

    /// Index of a channel.
    pub fn channel(&self, label: &str) -> Option<usize> {
        self.labels.iter().position(|l| l == label)
    }
}

/// The periodic Hann window of `n` samples.
fn hann(n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / n as f64).cos())
        .collect()
}

/// A sample sink that averages the spectra of its channels over half-overlapping segments.
pub struct WelchSink {
    spectra: AveragedSpectra,
    window: Vec<f64>,
    /// `buffer[channel]`: the current segment (the first `fill` samples filled).
    buffer: Vec<Vec<f64>>,
    fill: usize,
    fft: Arc<dyn RealToComplex<f64>>,
    norm: f64,
}

impl WelchSink {
    /// Spectra of `labels` (the sink's columns, in order) over segments of `segment` samples
    /// (at least 4, made even) at `rate_hz`.
    pub fn new(labels: Vec<String>, segment: usize, rate_hz: f64) -> Self {
        let n = (segment.max(4) / 2) * 2;
        let window = hann(n);
        let s1: f64 = window.iter().sum();
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
        let channels = labels.len();
        WelchSink {
            spectra: AveragedSpectra {
                labels,
                rate_hz,
                segment: n,
                segments: 0,
                power: vec![vec![0.0; n / 2 + 1]; channels],
            },
            window,
            buffer: vec![vec![0.0; n]; channels],
            fill: 0,
            fft,
            norm: 1.0 / (s1 * s1),
        }
    }

    /// The averages over every complete segment (all zero without one).
    pub fn finish(mut self) -> AveragedSpectra {
        let m = self.spectra.segments.max(1) as f64;
        for row in self.spectra.power.iter_mut() {
            for v in row.iter_mut() {
                *v /= m;
            }
        }
        self.spectra
    }

    fn close_segment(&mut self) {
        let n = self.spectra.segment;
        let mut spec = self.fft.make_output_vec();
        for (c, buf) in self.buffer.iter().enumerate() {
            let mean = buf.iter().sum::<f64>() / n as f64;
            let mut input: Vec<f64> = buf
                .iter()
                .zip(self.window.iter())
                .map(|(v, w)| (v - mean) * w)
                .collect();
            // The FFT cannot fail on buffers of the planned length.
            let _ = self.fft.process(&mut input, &mut spec);
            for (k, x) in spec.iter().enumerate() {
                let one_sided = if k == 0 || k == n / 2 { 1.0 } else { 2.0 };
                self.spectra.power[c][k] += one_sided * x.norm_sqr() * self.norm;
            }
        }
        self.spectra.segments += 1;
        // Keep the second half: the next segment starts there.
        for buf in self.buffer.iter_mut() {
            buf.copy_within(n / 2.., 0);
        }
        self.fill = n - n / 2;
    }
}

impl SampleSink for WelchSink {
    fn accept(&mut self, _k: u64, _t: f64, y: &[f64]) -> Result<(), SimulationError> {
        for (buf, v) in self.buffer.iter_mut().zip(y.iter()) {
            buf[self.fill] = *v;
        }
        self.fill += 1;
        if self.fill == self.spectra.segment {
            self.close_segment();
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
        let n = self.spectra.segment;
        let mut s0 = 0;
        while s0 < b {
            let len = (n - self.fill).min(b - s0);
            for (c, buf) in self.buffer.iter_mut().enumerate() {
                buf[self.fill..self.fill + len].copy_from_slice(&y[c * b + s0..c * b + s0 + len]);
            }
            self.fill += len;
            s0 += len;
            if self.fill == n {
                self.close_segment();
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn feed(sink: &mut WelchSink, n: usize, rate: f64, f: &dyn Fn(f64) -> Vec<f64>) {
        for k in 0..n as u64 {
            let t = k as f64 / rate;
            sink.accept(k, t, &f(t)).unwrap();
        }
    }

    #[test]
    fn a_bin_centred_sinusoid_reads_its_amplitude() {
        let (rate, n) = (1e4, 8000);
        let mut s = WelchSink::new(vec!["x".into(), "y".into()], n, rate);
        // 50 Hz and 127.5 Hz sit on bins 40 and 102 of 1.25 Hz.
        feed(&mut s, 5 * n, rate, &|t| {
            vec![
                3e-6 * (2.0 * PI * 50.0 * t + 0.4).cos() + 1e-3,
                0.5 * (2.0 * PI * 127.5 * t).sin(),
            ]
        });
        let a = s.finish();
        assert_eq!(a.segments, 9);
        assert!((a.resolution_hz() - 1.25).abs() < 1e-12);
        assert!((a.enbw_hz() - 1.5 * 1.25).abs() < 1e-9);
        assert!((a.amplitude(0, 40) / 3e-6 - 1.0).abs() < 1e-9);
        assert!((a.amplitude(1, 102) / 0.5 - 1.0).abs() < 1e-9);
        // Hann: nothing beyond the main lobe, the mean removed.
        assert!(a.amplitude(0, 45) < 1e-12 && a.power[0][0] < 1e-20);
    }

    /// White noise of variance s^2 sampled at fs has the one-sided PSD 2 s^2 / fs; the average of
    /// the bins approaches it, and the bins sum to the variance (Parseval, within the window's
    /// spreading).
    #[test]
    fn white_noise_has_its_flat_psd() {
        let (rate, n, sd) = (1e3, 256, 0.3);
        let mut s = WelchSink::new(vec!["w".into()], n, rate);
        // A deterministic uniform generator (LCG), variance 1/12 scaled to sd^2.
        let mut state: u64 = 12345;
        let mut next = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * (12f64).sqrt() * sd
        };
        let total = 400 * n;
        let mut block = Vec::with_capacity(total);
        for _ in 0..total {
            block.push(next());
        }
        s.accept_block(0, rate, total, &block).unwrap();
        let a = s.finish();
        assert_eq!(a.segments, 2 * 400 - 1);
        let mid: Vec<f64> = (10..n / 2 - 10).map(|k| a.psd(0, k)).collect();
        let mean = mid.iter().sum::<f64>() / mid.len() as f64;
        let expect = 2.0 * sd * sd / rate;
        assert!((mean / expect - 1.0).abs() < 0.02, "{mean} vs {expect}");
        let bins: Vec<f64> = (10..n / 2 - 10).map(|k| a.amplitude(0, k)).collect();
        let rms_reading = (bins.iter().map(|v| v * v).sum::<f64>() / bins.len() as f64).sqrt();
        assert!((rms_reading / a.noise_amplitude(expect) - 1.0).abs() < 0.02);
        let var: f64 = a.power[0].iter().sum::<f64>() * a.resolution_hz() / a.enbw_hz();
        assert!((var / (sd * sd) - 1.0).abs() < 0.03, "{var}");
    }

    #[test]
    fn blocks_and_samples_give_the_same_spectra() {
        let (rate, n) = (1e3, 64);
        let f = |t: f64| vec![(2.0 * PI * 31.0 * t).sin() + 0.1 * (2.0 * PI * 7.0 * t).cos()];
        let mut a = WelchSink::new(vec!["x".into()], n, rate);
        feed(&mut a, 300, rate, &f);
        let mut b = WelchSink::new(vec!["x".into()], n, rate);
        let block: Vec<f64> = (0..300).map(|k| f(k as f64 / rate)[0]).collect();
        b.accept_block(0, rate, 170, &block[..170]).unwrap();
        b.accept_block(170, rate, 130, &block[170..]).unwrap();
        assert_eq!(a.finish(), b.finish());
    }
}
