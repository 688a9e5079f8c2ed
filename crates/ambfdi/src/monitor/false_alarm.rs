//! The false-alarm rate of the charts over long healthy streams, by the fast path: the
//! per-window residuals drawn from their healthy distribution (a normal with the baseline's mean
//! and standard deviation, each residual independent; or resampled whole windows of the
//! simulated healthy baseline, which keeps the residuals' correlation and shape) and run through
//! the same charts as a stream's windows.

use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use super::baseline::Baseline;
use super::stream::{MonitorSettings, charts};

/// How healthy windows are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HealthyDraw {
    /// Independent normals with each residual's healthy mean and standard deviation.
    Normal,
    /// Whole simulated healthy windows, resampled with replacement.
    Resampled,
}

/// Alarms counted over a healthy stream.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FalseAlarms {
    /// Windows run.
    pub windows: u64,
    /// Hours of stream.
    pub hours: f64,
    /// Alarms (the charts restart after each).
    pub alarms: u64,
    /// The alarms the target allows on average: `hours / false_alarm_hours`.
    pub allowed: f64,
}

/// Run `windows` healthy windows drawn by `draw` through the charts of `baseline` with target
/// `settings.false_alarm_hours`, counting alarms (each alarm restarts the charts).
pub fn false_alarms(
    baseline: &Baseline,
    settings: &MonitorSettings,
    windows: u64,
    draw: HealthyDraw,
    seed: u64,
) -> FalseAlarms {
    let mut ch = charts(baseline, settings);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = baseline.windows.len();
    let mut alarms = 0;
    for _ in 0..windows {
        let row = match draw {
            HealthyDraw::Resampled if n > 0 => Some(&baseline.windows[rng.random_range(0..n)]),
            _ => None,
        };
        let mut over = false;
        for (j, c) in ch.iter_mut().enumerate() {
            let u = match row {
                Some(r) => (r[j] - c.mean) / c.sd,
                None => StandardNormal.sample(&mut rng),
            };
            over |= c.cusum.update(u);
        }
        if over {
            alarms += 1;
            ch.iter_mut().for_each(|c| c.cusum.reset());
        }
    }
    let hours = windows as f64 * baseline.window_s / 3600.0;
    FalseAlarms {
        windows,
        hours,
        alarms,
        allowed: hours / settings.false_alarm_hours,
    }
}
