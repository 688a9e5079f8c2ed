//! Lagged correlations from data by FFT: `R_ab(tau_m) = (1/(N-m)) sum_k a_k b_{k+m}`, m >= 0
//! (the unbiased estimator of `E[a(t) b(t+tau)]`, paper Eq. 12), means not removed.

use realfft::RealFftPlanner;

/// `R_ab(m)` for lags `m = 0..=max_lag` samples (max_lag is clipped to N-1).
pub fn lagged_correlation(a: &[f64], b: &[f64], max_lag: usize) -> Vec<f64> {
    let n = a.len().min(b.len());
    if n == 0 {
        return Vec::new();
    }
    let max_lag = max_lag.min(n - 1);
    let len = (2 * n).next_power_of_two();
    let mut planner = RealFftPlanner::<f64>::new();
    let fwd = planner.plan_fft_forward(len);
    let inv = planner.plan_fft_inverse(len);
    let mut xa = vec![0.0; len];
    let mut xb = vec![0.0; len];
    xa[..n].copy_from_slice(&a[..n]);
    xb[..n].copy_from_slice(&b[..n]);
    let mut fa = fwd.make_output_vec();
    let mut fb = fwd.make_output_vec();
    // Buffers were created with the right lengths; the FFT cannot fail on them.
    if fwd.process(&mut xa, &mut fa).is_err() || fwd.process(&mut xb, &mut fb).is_err() {
        return direct(a, b, max_lag);
    }
    // sum_k a_k b_{k+m} = IFFT(conj(A) B)[m]
    for (x, y) in fa.iter_mut().zip(fb.iter()) {
        *x = x.conj() * y;
    }
    let mut out = inv.make_output_vec();
    if inv.process(&mut fa, &mut out).is_err() {
        return direct(a, b, max_lag);
    }
    (0..=max_lag)
        .map(|m| out[m] / (len as f64) / ((n - m) as f64))
        .collect()
}

/// A streaming sink of lagged correlations over consecutive windows: it keeps one window of the
/// channels its pairs read, and when the window is complete replaces the samples by
/// [`lagged_correlation`] of each pair (the same numbers as over the whole window at once), so
/// that its memory is one window whatever the record's length. An incomplete last window is
/// dropped.
#[derive(Debug, Clone)]
pub struct LaggedWindows {
    window: usize,
    max_lag: usize,
    pairs: Vec<(usize, usize)>,
    /// Stream channel of each buffered channel.
    channels: Vec<usize>,
    /// Buffer index of each pair's channels.
    slots: Vec<(usize, usize)>,
    buffer: Vec<Vec<f64>>,
    /// Per complete window, per pair: `R_ab(m)` for `m = 0..=max_lag` (clipped to the window).
    pub windows: Vec<Vec<Vec<f64>>>,
}

impl LaggedWindows {
    /// Lagged correlations of `pairs` (stream channel indices) over windows of `window` samples.
    pub fn new(pairs: Vec<(usize, usize)>, window: usize, max_lag: usize) -> Self {
        let mut channels: Vec<usize> = Vec::new();
        let mut slot = |c: usize| match channels.iter().position(|&x| x == c) {
            Some(p) => p,
            None => {
                channels.push(c);
                channels.len() - 1
            }
        };
        let slots = pairs.iter().map(|&(a, b)| (slot(a), slot(b))).collect();
        let buffer = vec![Vec::with_capacity(window); channels.len()];
        LaggedWindows {
            window: window.max(1),
            max_lag,
            pairs,
            channels,
            slots,
            buffer,
            windows: Vec::new(),
        }
    }

    /// The pairs, as given.
    pub fn pairs(&self) -> &[(usize, usize)] {
        &self.pairs
    }

    fn close(&mut self) {
        let rows = self
            .slots
            .iter()
            .map(|&(a, b)| lagged_correlation(&self.buffer[a], &self.buffer[b], self.max_lag))
            .collect();
        self.windows.push(rows);
        self.buffer.iter_mut().for_each(Vec::clear);
    }
}

impl crate::simulation::SampleSink for LaggedWindows {
    fn accept(
        &mut self,
        _k: u64,
        _t: f64,
        y: &[f64],
    ) -> Result<(), crate::simulation::SimulationError> {
        for (buf, &c) in self.buffer.iter_mut().zip(self.channels.iter()) {
            buf.push(y[c]);
        }
        if self.buffer.first().is_none_or(|b| b.len() == self.window) {
            self.close();
        }
        Ok(())
    }

    fn accept_block(
        &mut self,
        _k0: u64,
        _rate: f64,
        b: usize,
        y: &[f64],
    ) -> Result<(), crate::simulation::SimulationError> {
        if self.channels.is_empty() {
            return Ok(());
        }
        let mut s0 = 0;
        while s0 < b {
            let len = (self.window - self.buffer[0].len()).min(b - s0);
            for (buf, &c) in self.buffer.iter_mut().zip(self.channels.iter()) {
                buf.extend_from_slice(&y[c * b + s0..c * b + s0 + len]);
            }
            s0 += len;
            if self.buffer[0].len() == self.window {
                self.close();
            }
        }
        Ok(())
    }
}

/// The same by direct summation (O(N max_lag)); the reference for tests.
pub fn direct(a: &[f64], b: &[f64], max_lag: usize) -> Vec<f64> {
    let n = a.len().min(b.len());
    if n == 0 {
        return Vec::new();
    }
    (0..=max_lag.min(n - 1))
        .map(|m| (0..n - m).map(|k| a[k] * b[k + m]).sum::<f64>() / (n - m) as f64)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streaming_windows_give_the_numbers_of_each_whole_window() {
        use crate::simulation::SampleSink;
        let (nch, n, w) = (3, 2500, 1000);
        let y: Vec<f64> = (0..nch * n).map(|k| (0.37 * k as f64).sin()).collect();
        let mut sink = LaggedWindows::new(vec![(0, 2), (1, 1)], w, 40);
        for start in (0..n).step_by(512) {
            let b = 512.min(n - start);
            let block: Vec<f64> = (0..nch)
                .flat_map(|c| y[c * n + start..c * n + start + b].to_vec())
                .collect();
            sink.accept_block(start as u64, 1.0, b, &block).unwrap();
        }
        assert_eq!(sink.windows.len(), 2);
        for (k, win) in sink.windows.iter().enumerate() {
            for (p, &(a, b)) in [(0, 2), (1, 1)].iter().enumerate() {
                let xa = &y[a * n + k * w..a * n + (k + 1) * w];
                let xb = &y[b * n + k * w..b * n + (k + 1) * w];
                assert_eq!(win[p], lagged_correlation(xa, xb, 40));
            }
        }
    }

    #[test]
    fn fft_matches_direct_sum() {
        let a: Vec<f64> = (0..1000)
            .map(|k| (0.37 * k as f64).sin() + 0.1 * (k % 7) as f64)
            .collect();
        let b: Vec<f64> = (0..1000)
            .map(|k| (0.11 * k as f64).cos() - 0.05 * (k % 5) as f64)
            .collect();
        let f = lagged_correlation(&a, &b, 50);
        let d = direct(&a, &b, 50);
        for (x, y) in f.iter().zip(d.iter()) {
            assert!((x - y).abs() < 1e-12, "{x} vs {y}");
        }
    }
}
