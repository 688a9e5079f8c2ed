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
