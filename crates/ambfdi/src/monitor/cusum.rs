//! Page's cumulative sum (Page 1954) over standardized per-window residuals, two-sided, with its
//! threshold from the mean run length to a false alarm for normal increments: Brook & Evans'
//! Markov chain (1972), and Siegmund's approximation (Basseville & Nikiforov 1993, section
//! 5.2.2) for comparison.

use serde::{Deserialize, Serialize};

/// Siegmund's approximation of the average run length of the one-sided CUSUM
/// `g_w = max(0, g_{w-1} + u_w - k)`, alarm at `g_w > h`, when the increments `u_w` are
/// independent standard normals: `ARL0 = (exp(2 k b) - 2 k b - 1) / (2 k^2)` with
/// `b = h + 1.166` (Basseville & Nikiforov 1993, eq. 5.2.44, drift `-k`, unit variance).
/// For `k -> 0` the limit `b^2`.
pub fn siegmund_arl0(k: f64, h: f64) -> f64 {
    let b = h + 1.166;
    let x = 2.0 * k * b;
    if x.abs() < 1e-6 {
        return b * b;
    }
    (x.exp() - x - 1.0) / (2.0 * k * k)
}

/// The upper tail of the standard normal, `P(U > x)` (an erfc with relative error below 1.2e-7,
/// Numerical Recipes' Chebyshev fit).
pub fn normal_tail(x: f64) -> f64 {
    let z = x.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let erfc = t * poly.exp();
    if x >= 0.0 {
        0.5 * erfc
    } else {
        1.0 - 0.5 * erfc
    }
}

/// The average run length of the one-sided CUSUM `g = max(0, g + u - k)`, alarm at `g > h`,
/// started at 0, for independent standard-normal `u`: the Markov-chain approximation of Brook &
/// Evans (1972) with `n` states over `[0, h]` (accurate to a fraction of a per cent at
/// `n = 200`). With `h = 0` every window alarms with probability `P(u > k)`.
pub fn normal_arl0(k: f64, h: f64, n: usize) -> f64 {
    if h <= 0.0 {
        return 1.0 / normal_tail(k).max(f64::MIN_POSITIVE);
    }
    let n = n.max(2);
    // State i holds g near i w (state 0: g = 0); g > h - w / 2 ... the last state ends at h.
    let w = 2.0 * h / (2 * n - 1) as f64;
    let mut m = nalgebra::DMatrix::<f64>::zeros(n, n);
    for i in 0..n {
        let g = i as f64 * w;
        let cdf = |x: f64| 1.0 - normal_tail(x - g + k);
        m[(i, 0)] = cdf(0.5 * w);
        for j in 1..n {
            m[(i, j)] = cdf((j as f64 + 0.5) * w) - cdf((j as f64 - 0.5) * w);
        }
    }
    let a = nalgebra::DMatrix::<f64>::identity(n, n) - m;
    let ones = nalgebra::DVector::<f64>::from_element(n, 1.0);
    match a.lu().solve(&ones) {
        Some(x) if x[0].is_finite() && x[0] > 0.0 => x[0],
        _ => f64::INFINITY,
    }
}

/// The threshold `h >= 0` whose ARL0 for normal increments ([`normal_arl0`], Brook & Evans)
/// is `arl0` windows for reference `k` (bisection: the ARL grows with `h`); 0 when the chart
/// already reaches `arl0` at `h = 0`. Siegmund's approximation ([`siegmund_arl0`]) overstates
/// the ARL for large `k` (by about 25 % at `k = 1.5`), so it is not used for thresholds.
pub fn normal_threshold(k: f64, arl0: f64) -> f64 {
    const N: usize = 200;
    if normal_arl0(k, 0.0, N) >= arl0 {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    while normal_arl0(k, hi, N) < arl0 {
        hi *= 2.0;
        if hi > 1e6 {
            return hi;
        }
    }
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if normal_arl0(k, mid, N) < arl0 {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-6 * hi {
            break;
        }
    }
    hi
}

/// The threshold `h >= 0` whose Siegmund ARL0 is `arl0` windows for reference `k` (bisection;
/// the ARL grows with `h`). An `arl0` the CUSUM reaches at `h = 0` gives 0.
pub fn siegmund_threshold(k: f64, arl0: f64) -> f64 {
    if siegmund_arl0(k, 0.0) >= arl0 {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    while siegmund_arl0(k, hi) < arl0 {
        hi *= 2.0;
        if hi > 1e9 {
            return hi;
        }
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if siegmund_arl0(k, mid) < arl0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

/// One residual's two-sided CUSUM: `g+ = max(0, g+ + u - k)` and `g- = max(0, g- - u - k)`
/// on the standardized residual `u = (x - mean) / sd`, tuned to a shift of `2 k` standard
/// deviations, alarm when either exceeds `h`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cusum {
    /// Reference value (standard deviations): half the shift the chart is tuned to.
    pub k: f64,
    /// Threshold (standard deviations).
    pub h: f64,
    /// The upward sum.
    pub up: f64,
    /// The downward sum.
    pub down: f64,
    /// Windows since the sum that is the larger last left zero (the change-time estimate).
    pub run: u64,
}

impl Cusum {
    /// A chart at rest.
    pub fn new(k: f64, h: f64) -> Self {
        Cusum {
            k,
            h,
            up: 0.0,
            down: 0.0,
            run: 0,
        }
    }

    /// Take one standardized residual; true when the chart is over its threshold.
    pub fn update(&mut self, u: f64) -> bool {
        self.up = (self.up + u - self.k).max(0.0);
        self.down = (self.down - u - self.k).max(0.0);
        if self.up > 0.0 || self.down > 0.0 {
            self.run += 1;
        } else {
            self.run = 0;
        }
        self.over()
    }

    /// Either sum over the threshold.
    pub fn over(&self) -> bool {
        self.up > self.h || self.down > self.h
    }

    /// The larger sum relative to the threshold (1 at the threshold).
    pub fn level(&self) -> f64 {
        let g = self.up.max(self.down);
        if self.h > 0.0 { g / self.h } else { g }
    }

    /// Cap both sums at the threshold (while an alarm stands, so that the chart comes back to
    /// zero within about `h / k` windows once the residual is healthy again).
    pub fn cap(&mut self) {
        self.up = self.up.min(self.h);
        self.down = self.down.min(self.h);
    }

    /// Both sums at zero.
    pub fn at_rest(&self) -> bool {
        self.up == 0.0 && self.down == 0.0
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        self.up = 0.0;
        self.down = 0.0;
        self.run = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn siegmund_threshold_inverts_the_arl() {
        for k in [0.25, 0.5, 1.0, 2.5] {
            for arl in [100.0, 1e4, 1e7] {
                let h = siegmund_threshold(k, arl);
                let back = siegmund_arl0(k, h);
                assert!((back / arl - 1.0).abs() < 1e-9, "k {k}, arl {arl}: {back}");
            }
        }
        // Basseville & Nikiforov's classic case: k = 0.5, h = 5 gives an ARL0 near 930.
        let a = siegmund_arl0(0.5, 5.0);
        assert!((a - 930.0).abs() < 15.0, "{a}");
        // The Markov chain agrees there (the exact value is about 930).
        let b = normal_arl0(0.5, 5.0, 200);
        assert!((b - 930.0).abs() < 20.0, "{b}");
        for k in [0.5, 2.0] {
            for arl in [100.0, 1e6] {
                let h = normal_threshold(k, arl);
                let back = normal_arl0(k, h, 200);
                assert!((back / arl - 1.0).abs() < 1e-3, "k {k}, arl {arl}: {back}");
            }
        }
        assert!((normal_tail(3.0) - 1.349_898e-3).abs() < 1e-9);
        assert!((normal_tail(-1.0) - 0.841_344_7).abs() < 1e-6);
    }

    #[test]
    fn the_threshold_gives_the_run_length_it_promises_on_normal_noise() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, StandardNormal};
        // Monte Carlo of the one-sided chart: the mean run length to a false alarm against
        // the Markov-chain ARL the threshold was set from.
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(5);
        for (k, arl) in [(0.5, 500.0), (1.5, 2000.0), (3.0, 2000.0)] {
            let h = normal_threshold(k, arl);
            let runs = 400;
            let mut total = 0u64;
            for _ in 0..runs {
                let mut c = Cusum::new(k, h);
                let mut n = 0u64;
                loop {
                    n += 1;
                    let u: f64 = StandardNormal.sample(&mut rng);
                    c.update(u);
                    if c.up > c.h {
                        break;
                    }
                }
                total += n;
            }
            let mean = total as f64 / runs as f64;
            // 400 runs of a roughly exponential length: a standard error of 5 %.
            assert!(
                (mean / arl - 1.0).abs() < 0.2,
                "k {k}: mean run length {mean} for an ARL0 of {arl}"
            );
        }
    }

    #[test]
    fn a_shift_crosses_and_the_chart_returns_to_rest() {
        let mut c = Cusum::new(1.0, 4.0);
        assert!(!c.update(0.5));
        assert!(c.at_rest());
        assert!(!c.update(3.0));
        assert!(c.update(3.5));
        assert_eq!(c.run, 2);
        c.cap();
        for _ in 0..4 {
            c.update(0.0);
        }
        assert!(c.at_rest());
        let mut d = Cusum::new(1.0, 4.0);
        assert!(d.update(-6.0), "a downward shift alarms too");
    }
}
