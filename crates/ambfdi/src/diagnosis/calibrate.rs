//! Thresholds calibrated on healthy simulations at training time: the largest healthy MSD of each
//! network over records at several noise levels and unbalance states, times a margin.

use std::collections::BTreeMap;

use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::DiagnosisError;
use super::detector::{Calibration, CalibrationRecord};
use super::msd::{WindowValues, network_msd};
use super::record::{RecordSettings, simulate_windows_derived};
use super::signature::analytic_values;
use crate::excitation::{TestSignal, Unbalance};
use crate::residual::{CorrRef, TrainedNetwork};
use crate::rig::Rig;
use crate::simulation::View;

/// Settings of the calibration.
///
/// | name | default | unit | range |
/// |---|---|---|---|
/// | `rate_hz` | 10000 | Hz | > 0 |
/// | `window_s` | 4 | s | > 0 |
/// | `windows` | 8 | - | >= 2 |
/// | `noise_percent` | 10, 20, 30, 40 | % | >= 0 |
/// | `random_unbalance_records` | 4 (at 30 % noise) | - | >= 0 |
/// | `margin` | 3 | - | >= 1 |
/// | `floor_percent` | 0.5 | % | >= 0 |
/// | `seed` | 1 | - | any |
/// | `band_points` | 9 | speeds across the band with their own healthy records (0: none) | 0 or >= 2 |
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrationSettings {
    /// Sample rate (Hz).
    pub rate_hz: f64,
    /// Window (s).
    pub window_s: f64,
    /// Windows per record.
    pub windows: usize,
    /// Noise levels of the nominal-unbalance records (%).
    pub noise_percent: Vec<f64>,
    /// Extra records at random unbalance (within the training range) and 30 % noise.
    pub random_unbalance_records: usize,
    /// Factor on the largest healthy MSD.
    pub margin: f64,
    /// Lowest threshold (%).
    pub floor_percent: f64,
    /// Seed.
    pub seed: u64,
    /// Speeds, evenly across the training band from end to end, calibrated with their own
    /// healthy records (0: thresholds of the rig's speed everywhere).
    #[serde(default = "default_band_points")]
    pub band_points: usize,
}

fn default_band_points() -> usize {
    9
}

impl Default for CalibrationSettings {
    fn default() -> Self {
        CalibrationSettings {
            rate_hz: 10_000.0,
            window_s: 4.0,
            windows: 8,
            noise_percent: vec![10.0, 20.0, 30.0, 40.0],
            random_unbalance_records: 4,
            margin: 3.0,
            floor_percent: 0.5,
            seed: 1,
            band_points: default_band_points(),
        }
    }
}

impl CalibrationSettings {
    /// Check the settings.
    ///
    /// # Errors
    /// [`DiagnosisError::Settings`] naming the setting.
    pub fn validate(&self) -> Result<(), DiagnosisError> {
        let bad = |m: String| Err(DiagnosisError::Settings(m));
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) {
            return bad(format!(
                "calibration rate_hz = {} must be positive",
                self.rate_hz
            ));
        }
        if !(self.window_s.is_finite() && self.window_s > 0.0) {
            return bad(format!(
                "calibration window_s = {} must be positive",
                self.window_s
            ));
        }
        if self.windows < 2 {
            return bad(format!(
                "calibration windows = {} must be at least 2",
                self.windows
            ));
        }
        if self
            .noise_percent
            .iter()
            .any(|p| !(p.is_finite() && *p >= 0.0))
        {
            return bad("calibration noise levels must be >= 0".into());
        }
        if !(self.margin.is_finite() && self.margin >= 1.0) {
            return bad(format!("calibration margin = {} must be >= 1", self.margin));
        }
        if !(self.floor_percent.is_finite() && self.floor_percent >= 0.0) {
            return bad(format!(
                "calibration floor_percent = {} must be >= 0",
                self.floor_percent
            ));
        }
        Ok(())
    }
}

/// Seed of healthy record `i` of a purpose (`0xCA11`: calibration, `0x5E1E`: selection).
fn record_seed(seed: u64, purpose: u64, i: usize) -> u64 {
    seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ ((purpose << 32) + i as u64)
}

/// A simulated healthy record: its description and its windowed correlations.
pub struct HealthyRecord {
    /// Noise level (%).
    pub noise_percent: f64,
    /// `nominal` or `random k`.
    pub unbalance: String,
    /// Seed of the simulation.
    pub seed: u64,
    /// The windows.
    pub values: WindowValues,
}

/// One healthy record to simulate: the rig (at its speed), the noise level, the unbalance and the
/// seed. Planned apart from the simulation so that records of several purposes (selection,
/// calibration, every speed of the band) run in one parallel batch: each record's seed and
/// settings are its own, so the batch gives the same values as one batch per purpose.
#[derive(Debug, Clone)]
pub struct HealthyJob {
    /// The rig at the record's speed.
    pub rig: Rig,
    /// Noise level (%).
    pub noise_percent: f64,
    /// `nominal` or `random k`.
    pub unbalance: String,
    /// The unbalances simulated.
    pub unbalances: Vec<Unbalance>,
    /// Seed of the simulation.
    pub seed: u64,
}

/// Plan healthy records: one per noise level at the rig's unbalance, and `random` more at 30 %
/// noise with random unbalance in `unbalance_mass` (independent phases), all with seeds of
/// `purpose`.
pub fn healthy_jobs(
    rig: &Rig,
    settings: &CalibrationSettings,
    noise_levels: &[f64],
    random: usize,
    unbalance_mass: [f64; 2],
    purpose: u64,
) -> Vec<HealthyJob> {
    let mut jobs: Vec<(f64, String, Vec<Unbalance>)> = noise_levels
        .iter()
        .map(|p| (*p, "nominal".to_string(), rig.excitation.unbalances.clone()))
        .collect();
    for k in 0..random {
        let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
        rng.set_stream((purpose << 20) + k as u64);
        let unb = rig
            .rotor
            .discs
            .iter()
            .map(|d| Unbalance {
                node: d.node,
                mass: unbalance_mass[0]
                    + (unbalance_mass[1] - unbalance_mass[0]) * rng.random::<f64>(),
                radius: rig
                    .excitation
                    .unbalances
                    .iter()
                    .find(|u| u.node == d.node)
                    .map(|u| u.radius)
                    .unwrap_or(0.025),
                phase: std::f64::consts::TAU * rng.random::<f64>(),
            })
            .collect();
        jobs.push((30.0, format!("random {}", k + 1), unb));
    }
    jobs.into_iter()
        .enumerate()
        .map(|(i, (noise_percent, unbalance, unbalances))| HealthyJob {
            rig: rig.clone(),
            noise_percent,
            unbalance,
            unbalances,
            seed: record_seed(settings.seed, purpose, i),
        })
        .collect()
}

/// Simulate planned healthy records, in parallel, in the order of `jobs`.
///
/// # Errors
/// A failed simulation.
pub fn simulate_healthy(
    jobs: &[HealthyJob],
    correlations: &[CorrRef],
    settings: &CalibrationSettings,
    signals: &[TestSignal],
) -> Result<Vec<HealthyRecord>, DiagnosisError> {
    let mut groups = simulate_grouped(&[jobs], correlations, settings, signals)?;
    Ok(groups.pop().unwrap_or_default())
}

/// Simulate groups of planned healthy records (purposes, speeds) in one parallel batch; the
/// records come back in their groups, in the order of each group.
///
/// # Errors
/// A failed simulation.
pub fn simulate_grouped(
    groups: &[&[HealthyJob]],
    correlations: &[CorrRef],
    settings: &CalibrationSettings,
    signals: &[TestSignal],
) -> Result<Vec<Vec<HealthyRecord>>, DiagnosisError> {
    let jobs: Vec<&HealthyJob> = groups.iter().flat_map(|g| g.iter()).collect();
    let records: Vec<HealthyRecord> = jobs
        .par_iter()
        .map(|job| {
            let mut r = job.rig.clone();
            r.excitation.noise = r.excitation.noise.at_level(job.noise_percent);
            r.excitation.unbalances = job.unbalances.clone();
            let values = simulate_windows_derived(
                &r,
                correlations,
                &RecordSettings {
                    rate_hz: settings.rate_hz,
                    window_s: settings.window_s,
                    windows: settings.windows,
                    seed: job.seed,
                    view: View::True,
                },
                signals,
            )?;
            Ok(HealthyRecord {
                noise_percent: job.noise_percent,
                unbalance: job.unbalance.clone(),
                seed: job.seed,
                values,
            })
        })
        .collect::<Result<_, DiagnosisError>>()?;
    let mut records = records.into_iter();
    Ok(groups
        .iter()
        .map(|g| records.by_ref().take(g.len()).collect())
        .collect())
}

/// Simulate healthy records ([`healthy_jobs`], then [`simulate_healthy`]).
///
/// # Errors
/// A failed simulation.
#[allow(clippy::too_many_arguments)]
pub fn healthy_records(
    rig: &Rig,
    correlations: &[CorrRef],
    settings: &CalibrationSettings,
    noise_levels: &[f64],
    random: usize,
    unbalance_mass: [f64; 2],
    purpose: u64,
    signals: &[TestSignal],
) -> Result<Vec<HealthyRecord>, DiagnosisError> {
    let jobs = healthy_jobs(rig, settings, noise_levels, random, unbalance_mass, purpose);
    simulate_healthy(&jobs, correlations, settings, signals)
}

/// The calibration's healthy records at the rig's speed (its noise levels and random
/// unbalances).
pub fn calibration_jobs(
    rig: &Rig,
    settings: &CalibrationSettings,
    unbalance_mass: [f64; 2],
) -> Vec<HealthyJob> {
    healthy_jobs(
        rig,
        settings,
        &settings.noise_percent,
        settings.random_unbalance_records,
        unbalance_mass,
        0xCA11,
    )
}

/// The band's healthy records, speed by speed (none at the rig's own speed, whose thresholds
/// are the calibration's): 0, 30 and 60 % noise with the rig's unbalance and two at 30 % with
/// random unbalance of `unbalance_mass` per disc.
pub fn band_jobs(
    rig: &Rig,
    settings: &CalibrationSettings,
    speeds: &[f64],
    unbalance_mass: [f64; 2],
) -> Vec<Vec<HealthyJob>> {
    speeds
        .iter()
        .enumerate()
        .map(|(k, &rpm)| {
            if at_rig_speed(rig, rpm) {
                return Vec::new();
            }
            let r = rig.with_speed(crate::rig::rpm_to_rad_s(rpm));
            healthy_jobs(
                &r,
                settings,
                &[0.0, 30.0, 60.0],
                2,
                unbalance_mass,
                0xBA4D_0000 + k as u64,
            )
        })
        .collect()
}

fn at_rig_speed(rig: &Rig, rpm: f64) -> bool {
    (rpm - rig.speed_rpm()).abs() < 1e-6
}

/// Calibrate thresholds on healthy records ([`calibration_jobs`], simulated here).
///
/// # Errors
/// A failed simulation or evaluation.
pub fn calibrate(
    rig: &Rig,
    networks: &[TrainedNetwork],
    correlations: &[CorrRef],
    settings: &CalibrationSettings,
    unbalance_mass: [f64; 2],
    signals: &[TestSignal],
) -> Result<Calibration, DiagnosisError> {
    settings.validate()?;
    let jobs = calibration_jobs(rig, settings, unbalance_mass);
    let recs = simulate_healthy(&jobs, correlations, settings, signals)?;
    calibrate_on(rig, networks, correlations, settings, &recs, signals)
}

/// Calibrate thresholds on the simulated records of [`calibration_jobs`]: each threshold
/// `max(margin * max healthy MSD, floor)`.
///
/// # Errors
/// A failed evaluation.
pub fn calibrate_on(
    rig: &Rig,
    networks: &[TrainedNetwork],
    correlations: &[CorrRef],
    settings: &CalibrationSettings,
    recs: &[HealthyRecord],
    signals: &[TestSignal],
) -> Result<Calibration, DiagnosisError> {
    settings.validate()?;
    let mut records = Vec::new();
    for r in recs {
        let mut msd = BTreeMap::new();
        for n in networks {
            let m = network_msd(n, &r.values, 1.0).map_err(DiagnosisError::Data)?;
            msd.insert(n.spec.name.clone(), m.msd_percent);
        }
        records.push(CalibrationRecord {
            noise_percent: r.noise_percent,
            seed: r.seed,
            unbalance: r.unbalance.clone(),
            msd,
        });
    }
    let mut thresholds = BTreeMap::new();
    for n in networks {
        let worst = records
            .iter()
            .filter_map(|r| r.msd.get(&n.spec.name))
            .cloned()
            .fold(0.0, f64::max);
        thresholds.insert(
            n.spec.name.clone(),
            (settings.margin * worst).max(settings.floor_percent),
        );
    }
    let vals = analytic_values(rig, View::True, correlations, signals)?;
    let mut healthy_level = BTreeMap::new();
    for n in networks {
        if let Some(i) = correlations.iter().position(|c| *c == n.spec.output) {
            healthy_level.insert(n.spec.name.clone(), vals[i]);
        }
    }
    Ok(Calibration {
        rate_hz: settings.rate_hz,
        window_s: settings.window_s,
        windows: settings.windows,
        margin: settings.margin,
        floor_percent: settings.floor_percent,
        records,
        thresholds,
        healthy_level,
        band: vec![],
    })
}

/// Speeds (rpm) of the band calibration: `points` evenly from one end of the band to the other.
pub fn band_speeds(band: [f64; 2], points: usize) -> Vec<f64> {
    let n = points.max(2);
    (0..n)
        .map(|i| {
            let v = band[0] + (band[1] - band[0]) * i as f64 / (n - 1) as f64;
            (v * 1e6).round() / 1e6
        })
        .collect()
}

/// Thresholds across the speed band: at each of `speeds` (rpm), the healthy records of
/// [`band_jobs`] (simulated here); each threshold `max(margin * max healthy MSD, floor)`. At the
/// rig's own speed the calibration's thresholds `base` stand.
///
/// # Errors
/// A failed simulation or evaluation.
#[allow(clippy::too_many_arguments)]
pub fn calibrate_band(
    rig: &Rig,
    networks: &[TrainedNetwork],
    correlations: &[CorrRef],
    settings: &CalibrationSettings,
    speeds: &[f64],
    unbalance_mass: [f64; 2],
    signals: &[TestSignal],
    base: &Calibration,
) -> Result<Vec<super::detector::SpeedThresholds>, DiagnosisError> {
    let jobs = band_jobs(rig, settings, speeds, unbalance_mass);
    let groups: Vec<&[HealthyJob]> = jobs.iter().map(Vec::as_slice).collect();
    let per_speed = simulate_grouped(&groups, correlations, settings, signals)?;
    calibrate_band_on(rig, networks, settings, speeds, &per_speed, base)
}

/// Thresholds across the speed band on the simulated records of [`band_jobs`], speed by speed.
///
/// # Errors
/// A failed evaluation.
pub fn calibrate_band_on(
    rig: &Rig,
    networks: &[TrainedNetwork],
    settings: &CalibrationSettings,
    speeds: &[f64],
    records: &[Vec<HealthyRecord>],
    base: &Calibration,
) -> Result<Vec<super::detector::SpeedThresholds>, DiagnosisError> {
    let mut out = Vec::new();
    for (&rpm, recs) in speeds.iter().zip(records) {
        if at_rig_speed(rig, rpm) {
            out.push(super::detector::SpeedThresholds {
                rpm,
                thresholds: base.thresholds.clone(),
            });
            continue;
        }
        let mut thresholds = BTreeMap::new();
        for n in networks {
            let mut worst: f64 = 0.0;
            for rec in recs {
                let m = network_msd(n, &rec.values, 1.0).map_err(DiagnosisError::Data)?;
                worst = worst.max(m.msd_percent);
            }
            thresholds.insert(
                n.spec.name.clone(),
                (settings.margin * worst).max(settings.floor_percent),
            );
        }
        out.push(super::detector::SpeedThresholds { rpm, thresholds });
    }
    Ok(out)
}
