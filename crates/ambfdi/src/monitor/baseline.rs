//! The healthy distribution of the per-window residuals, by simulation of the detector's own
//! healthy model through the monitor's own window path: several noise levels (those the
//! detector was calibrated at) at the rig's unbalance, and random unbalances, so that the
//! spread covers the operating conditions and not one noise level.

use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::MonitorError;
use super::window::{WindowEvaluator, residual_shift};
use crate::diagnosis::{Detector, EvidenceSettings};
use crate::excitation::Unbalance;
use crate::simulation::{RunOptions, SimulationPlan, View, run};

/// One window's residuals by name.
type Residuals = Vec<(String, f64)>;

/// How the healthy baseline is simulated.
///
/// | name | default | unit | range |
/// |---|---|---|---|
/// | `noise_percent` | the detector's calibration levels (10, 20, 30, 40) | % | >= 0 |
/// | `random_unbalance` | 4 records at 30 % noise | - | >= 0 |
/// | `windows` | 8 per record | - | >= 2 |
/// | `seed` | 1 | - | any |
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BaselineSettings {
    /// Noise levels of the records at the rig's unbalance (%).
    pub noise_percent: Vec<f64>,
    /// Records at 30 % noise with random unbalance (the training range, random phases).
    pub random_unbalance: usize,
    /// Windows per record.
    pub windows: usize,
    /// Seed.
    pub seed: u64,
}

impl BaselineSettings {
    /// The defaults for a detector: its calibration noise levels.
    pub fn for_detector(detector: &Detector) -> Self {
        let mut levels: Vec<f64> = detector
            .calibration
            .records
            .iter()
            .map(|r| r.noise_percent)
            .collect();
        levels.sort_by(f64::total_cmp);
        levels.dedup();
        if levels.is_empty() {
            levels = vec![10.0, 20.0, 30.0, 40.0];
        }
        BaselineSettings {
            noise_percent: levels,
            random_unbalance: 4,
            windows: 8,
            seed: 1,
        }
    }
}

/// One residual's healthy distribution and its chart's tuning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResidualBaseline {
    /// Residual name (`A4c`, `active:z1:bias-current`).
    pub name: String,
    /// Healthy mean.
    pub mean: f64,
    /// Healthy standard deviation: the largest over the records of each record's RMS
    /// deviation from the common mean (`n - 1` weights), so that the charts hold at the
    /// noisiest calibrated condition.
    pub sd: f64,
    /// The shift the chart is tuned to (relative; the network's threshold or the fit's tolerance).
    pub shift: f64,
}

/// The healthy per-window residuals of a detector and their distribution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Baseline {
    /// The settings it was simulated with.
    pub settings: BaselineSettings,
    /// The window (s) and rate (Hz).
    pub window_s: f64,
    /// Sample rate (Hz).
    pub rate_hz: f64,
    /// Per residual.
    pub residuals: Vec<ResidualBaseline>,
    /// Every healthy window's residuals (in the order of `residuals`), for resampling.
    pub windows: Vec<Vec<f64>>,
}

/// Simulate the healthy baseline of `detector` in `view` with windows of `window_s`.
///
/// # Errors
/// [`MonitorError`] for an unstable loop, a failed simulation or diagnosis, or no usable
/// healthy window.
pub fn healthy_baseline(
    detector: &Detector,
    view: View,
    window_s: f64,
    settings: &BaselineSettings,
) -> Result<Baseline, MonitorError> {
    let rig = &detector.rig;
    let rate = detector.calibration.rate_hz;
    let mut jobs: Vec<Vec<Unbalance>> = Vec::new();
    let mut levels = Vec::new();
    for p in &settings.noise_percent {
        jobs.push(rig.excitation.unbalances.clone());
        levels.push(*p);
    }
    let [m0, m1] = detector.training.unbalance_mass;
    for k in 0..settings.random_unbalance {
        let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
        rng.set_stream(0x40A1_0000 + k as u64);
        let unb = rig
            .excitation
            .unbalances
            .iter()
            .map(|u| Unbalance {
                mass: m0 + (m1 - m0) * rng.random::<f64>(),
                phase: std::f64::consts::TAU * rng.random::<f64>(),
                ..*u
            })
            .collect();
        jobs.push(unb);
        levels.push(30.0);
    }
    let signals = detector
        .active
        .as_ref()
        .map(|a| a.design.signals.clone())
        .unwrap_or_default();
    let labels = detector.record_channels();
    let es = EvidenceSettings {
        view,
        window_s,
        rate_hz: rate,
        speed_rpm: None,
    };
    let per: Vec<Result<Vec<Residuals>, MonitorError>> = jobs
        .par_iter()
        .zip(levels.par_iter())
        .enumerate()
        .map(|(i, (unb, p))| {
            let mut r = rig.clone();
            r.excitation.noise = r.excitation.noise.at_level(*p);
            r.excitation.unbalances = unb.clone();
            let cl = r.closed_loop()?;
            let mut ev = WindowEvaluator::new(detector, &labels, es)?;
            let plan = SimulationPlan::with_injection(
                &cl,
                &r.excitation,
                ev.labels(),
                view,
                rate,
                &signals,
            )?;
            let options = RunOptions {
                seed: settings.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (0x40A1 << 32) ^ i as u64,
                n_samples: ev.window_samples() * settings.windows as u64,
                stationary_start: true,
            };
            run(&plan, options, &mut ev, &mut |_| {}).map_err(|e| match ev.take() {
                Err(m) => m,
                Ok(_) => MonitorError::from(e),
            })?;
            Ok(ev
                .take()?
                .into_iter()
                .filter(|w| w.diagnosis.data_problems.is_empty())
                .map(|w| w.residuals)
                .collect())
        })
        .collect();
    let mut rows: Vec<(usize, Residuals)> = Vec::new();
    for (i, r) in per.into_iter().enumerate() {
        rows.extend(r?.into_iter().map(|w| (i, w)));
    }
    let Some((_, first)) = rows.first() else {
        return Err(MonitorError::Baseline(
            "no usable healthy window was simulated".into(),
        ));
    };
    let names: Vec<String> = first.iter().map(|(n, _)| n.clone()).collect();
    let mut windows = Vec::new();
    let mut record = Vec::new();
    for (i, r) in &rows {
        let v: Option<Vec<f64>> = names
            .iter()
            .map(|n| r.iter().find(|(m, _)| m == n).map(|x| x.1))
            .collect();
        match v {
            Some(v) if v.iter().all(|x| x.is_finite()) => {
                windows.push(v);
                record.push(*i);
            }
            _ => {
                return Err(MonitorError::Baseline(
                    "a healthy window lacks a residual or has a non-finite one".into(),
                ));
            }
        }
    }
    let n = windows.len() as f64;
    let mut residuals = Vec::new();
    for (j, name) in names.iter().enumerate() {
        let mean = windows.iter().map(|w| w[j]).sum::<f64>() / n;
        // The spread of the worst record: each record's RMS about the common mean (its bias
        // included), the largest over the records (the highest noise level, as a rule).
        let sd = (0..jobs.len())
            .filter_map(|i| {
                let v: Vec<f64> = windows
                    .iter()
                    .zip(record.iter())
                    .filter(|(_, r)| **r == i)
                    .map(|(w, _)| w[j] - mean)
                    .collect();
                (v.len() >= 2)
                    .then(|| (v.iter().map(|d| d * d).sum::<f64>() / (v.len() - 1) as f64).sqrt())
            })
            .fold(0.0, f64::max);
        residuals.push(ResidualBaseline {
            name: name.clone(),
            mean,
            sd,
            shift: residual_shift(detector, name, window_s).unwrap_or(f64::NAN),
        });
    }
    Ok(Baseline {
        settings: settings.clone(),
        window_s,
        rate_hz: rate,
        residuals,
        windows,
    })
}
