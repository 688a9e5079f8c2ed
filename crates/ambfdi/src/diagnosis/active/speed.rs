//! Active diagnosis at the record's running speed: the line model evaluated at that speed (the
//! gyroscopic terms move the rotor's dynamic stiffness), the test lines near the running-speed
//! harmonics dropped, the growth of the intervals that costs, and the commissioned baseline.

use std::f64::consts::PI;

use nalgebra::Complex;

use super::decide::conclude;
use super::{ActiveDetector, ActiveDiagnosis};
use crate::bearing::AxisId;
use crate::correlation::LineSpectra;
use crate::diagnosis::DiagnosisError;
use crate::residual::active::{AxisSpectra, LineModel, LineNoise, fit_axes, predicted_spectra};
use crate::rig::{Rig, rad_s_to_rpm};
use crate::simulation::View;

impl ActiveDetector {
    /// The rig the line model is built from: the commissioned (updated) one, else `rig`.
    pub fn model_rig<'a>(&'a self, rig: &'a Rig) -> &'a Rig {
        self.baseline
            .as_ref()
            .and_then(|b| b.rig.as_ref())
            .unwrap_or(rig)
    }

    /// The detector restricted to lines `lines` with its line model at `speed` (rad/s), built
    /// from `rig` (the commissioned baseline is not applied).
    ///
    /// # Errors
    /// An unstable loop or a singular dynamic stiffness at a line.
    pub fn restricted(
        &self,
        rig: &Rig,
        speed: f64,
        lines: &[usize],
    ) -> Result<ActiveDetector, DiagnosisError> {
        let cl = rig.closed_loop_at(speed)?;
        let omega: Vec<f64> = lines.iter().map(|&l| self.model.omega[l]).collect();
        let model = LineModel::new(&cl, &omega, 1.0 / self.design.rate_hz)?;
        let pick = |v: &Vec<Vec<f64>>| -> Vec<Vec<f64>> {
            v.iter()
                .map(|row| lines.iter().map(|&l| row[l]).collect())
                .collect()
        };
        let noise = LineNoise {
            plant: pick(&self.noise.plant),
            controller: pick(&self.noise.controller),
            amplifier: pick(&self.noise.amplifier),
            periods: self.noise.periods,
        };
        Ok(ActiveDetector {
            bins: lines.iter().map(|&l| self.bins[l]).collect(),
            model,
            noise,
            ..self.clone()
        })
    }

    /// The test signals' amplitudes at the lines of `ad`.
    fn inputs(ad: &ActiveDetector) -> Vec<(AxisId, Vec<Complex<f64>>)> {
        ad.design
            .signals
            .iter()
            .map(|s| {
                (
                    s.axis,
                    ad.bins.iter().map(|m| s.bin_amplitude(*m)).collect(),
                )
            })
            .collect()
    }

    /// The growth of the estimates' standard deviations when only `lines` are kept: the largest
    /// ratio over axes and parameters (sensor gain, bias current) of the model-predicted standard
    /// deviations with the calibration window's noise.
    ///
    /// # Errors
    /// As [`ActiveDetector::restricted`].
    pub fn interval_growth(
        &self,
        rig: &Rig,
        speed: f64,
        lines: &[usize],
    ) -> Result<f64, DiagnosisError> {
        let all: Vec<usize> = (0..self.model.omega.len()).collect();
        if lines.len() == all.len() {
            return Ok(1.0);
        }
        let cl = rig.closed_loop_at(speed)?;
        let sd = |ad: &ActiveDetector| -> Result<Vec<f64>, DiagnosisError> {
            let sp = predicted_spectra(&cl, &ad.model, &Self::inputs(ad), false)?;
            let fits = fit_axes(&ad.model, &sp, Some(&ad.noise))?;
            Ok(fits
                .iter()
                .flat_map(|f| [f.ks.sd, f.bias_current.sd])
                .collect())
        };
        let full = sd(&self.restricted(rig, speed, &all)?)?;
        let kept = sd(&self.restricted(rig, speed, lines)?)?;
        Ok(full
            .iter()
            .zip(kept.iter())
            .filter(|(a, b)| a.is_finite() && b.is_finite() && **a > 0.0)
            .map(|(a, b)| b / a)
            .fold(1.0, f64::max))
    }
}

/// Active diagnosis of line spectra recorded at `speed` (rad/s): the line model of `rig` (or of
/// the commissioned rig) at that speed, the lines near the running-speed harmonics dropped, the
/// decision relative to the commissioned baseline when there is one.
///
/// # Errors
/// Missing channels, too few periods, an unstable loop at that speed.
pub fn diagnose_active_at(
    ad: &ActiveDetector,
    rig: &Rig,
    spectra: &LineSpectra,
    view: View,
    speed: f64,
) -> Result<ActiveDiagnosis, DiagnosisError> {
    let rig = ad.model_rig(rig);
    let lines = ad.kept_lines(speed);
    let mut adk = ad.restricted(rig, speed, &lines)?;
    if let Some(b) = &ad.baseline {
        b.apply(&mut adk.model);
    }
    let spec = spectra.select(&lines);
    let s = AxisSpectra::new(&spec, &adk.model)?;
    let mut fits = fit_axes(&adk.model, &s, None)?;
    if let Some(b) = &ad.baseline {
        b.to_nominal(&mut adk.model, &mut fits);
    }
    let mut d = conclude(&adk, &fits, view, s.periods());
    d.speed_rpm = rad_s_to_rpm(speed);
    d.dropped_lines_hz = (0..ad.model.omega.len())
        .filter(|l| !lines.contains(l))
        .map(|l| ad.model.omega[l] / (2.0 * PI))
        .collect();
    d.interval_growth = ad.interval_growth(rig, speed, &lines)?;
    d.commissioned = ad.baseline.is_some();
    Ok(d)
}

/// The fits of every axis of line spectra recorded at `speed` (rad/s), with the line model of
/// `rig` at that speed, the lines near the running-speed harmonics dropped, no baseline applied:
/// what commissioning learns the machine's healthy state from.
///
/// # Errors
/// As [`diagnose_active_at`].
pub fn fit_active_at(
    ad: &ActiveDetector,
    rig: &Rig,
    spectra: &LineSpectra,
    speed: f64,
) -> Result<(Vec<crate::residual::active::AxisFit>, usize), DiagnosisError> {
    let lines = ad.kept_lines(speed);
    let adk = ad.restricted(rig, speed, &lines)?;
    let s = AxisSpectra::new(&spectra.select(&lines), &adk.model)?;
    Ok((fit_axes(&adk.model, &s, None)?, s.periods()))
}
