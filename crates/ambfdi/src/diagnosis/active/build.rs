//! Building the active part of a detector: the line model, the healthy noise of one window from a
//! simulated record, and the model-computed signature tables.

use std::f64::consts::PI;

use nalgebra::Complex;

use super::decide::conclude;
use super::{ActiveDetector, ActiveSettings, ActiveSignatureEntry, ActiveSignatureTable};
use crate::analysis::{InjectionDesign, design_injection};
use crate::bearing::AxisId;
use crate::correlation::LineSpectra;
use crate::diagnosis::DiagnosisError;
use crate::diagnosis::verdict::DiagnosedFault;
use crate::excitation::InjectionSettings;
use crate::fault::{Fault, FaultKind, Location, apply};
use crate::residual::active::{
    AxisSpectra, LineModel, LineNoise, fit_axes, line_noise, predicted_spectra,
};
use crate::rig::Rig;
use crate::simulation::{RunOptions, SimulationPlan, View, run};

/// Simulate a record of a rig with the detector's test signals, returning its line spectra.
///
/// # Errors
/// An unstable loop or a simulation failure.
pub fn simulate_active(
    rig: &Rig,
    ad: &ActiveDetector,
    view: View,
    seconds: f64,
    seed: u64,
) -> Result<LineSpectra, DiagnosisError> {
    let cl = rig.closed_loop()?;
    let labels = ad.channels();
    let plan = SimulationPlan::with_injection(
        &cl,
        &rig.excitation,
        &labels,
        view,
        ad.design.rate_hz,
        &ad.design.signals,
    )?;
    let mut sink = ad.sink(labels, ad.design.rate_hz, cl.speed())?;
    let n = (seconds * ad.design.rate_hz).round() as u64;
    let n = n - n % ad.design.period as u64;
    run(
        &plan,
        RunOptions {
            seed,
            n_samples: n.max(ad.design.period as u64),
            stationary_start: true,
        },
        &mut sink,
        &mut |_| {},
    )?;
    Ok(sink.finish())
}

/// Candidate faults of the active signature: each kind at each injected axis.
fn candidates(ad: &ActiveDetector) -> Vec<Fault> {
    let mut v = Vec::new();
    for s in &ad.design.signals {
        let Some(i) = ad.model.axes.iter().position(|a| *a == s.axis) else {
            continue;
        };
        for (kind, value) in [
            (
                FaultKind::SensorGain,
                ad.model.ks[i] * crate::diagnosis::signature::TEST_SENSOR_GAIN,
            ),
            (
                FaultKind::BiasCurrent,
                ad.model.ib[i] * crate::diagnosis::signature::TEST_BIAS_CURRENT,
            ),
            (
                FaultKind::AmplifierGain,
                ad.model.kp[i] * crate::diagnosis::signature::TEST_AMPLIFIER_GAIN,
            ),
        ] {
            v.push(Fault {
                kind,
                location: Location::Axis(s.axis),
                value,
                phase: 0.0,
            });
        }
    }
    v
}

/// Build the active part of a detector: design the signals, model the lines, measure the healthy
/// residual noise of one window on a simulated record, and compute the signature tables.
///
/// # Errors
/// Bad injection settings, an unstable loop, or a failed simulation.
pub fn build_active(
    rig: &Rig,
    settings: &InjectionSettings,
    rate_hz: f64,
    window_s: f64,
    seed: u64,
) -> Result<ActiveDetector, DiagnosisError> {
    let cl = rig.closed_loop()?;
    cl.require_stable()?;
    let design = design_injection(&cl, &rig.excitation, settings, rate_hz)?;
    build_active_from(rig, design, window_s, seed)
}

/// As [`build_active`] for signals already designed.
///
/// # Errors
/// As [`build_active`].
pub fn build_active_from(
    rig: &Rig,
    design: InjectionDesign,
    window_s: f64,
    seed: u64,
) -> Result<ActiveDetector, DiagnosisError> {
    let cl = rig.closed_loop()?;
    let rate_hz = design.rate_hz;
    let mut bins: Vec<usize> = design
        .signals
        .iter()
        .flat_map(|s| s.bins.iter().copied())
        .collect();
    bins.sort_unstable();
    bins.dedup();
    let omega: Vec<f64> = bins
        .iter()
        .map(|m| 2.0 * PI * *m as f64 * rate_hz / design.period as f64)
        .collect();
    let model = LineModel::new(&cl, &omega, 1.0 / rate_hz)?;
    let window_periods = ((window_s * rate_hz).round() as usize / design.period).max(1);
    let mut ad = ActiveDetector {
        design,
        bins,
        model,
        noise: LineNoise {
            plant: vec![],
            controller: vec![],
            amplifier: vec![],
            periods: window_periods,
        },
        window_s,
        settings: ActiveSettings::default(),
        signatures: vec![],
        baseline: None,
    };
    // Healthy noise of one window, from a long healthy record at 30 % noise.
    let mut healthy = rig.clone();
    healthy.excitation.noise = healthy.excitation.noise.at_level(30.0);
    let spec = simulate_active(
        &healthy,
        &ad,
        View::True,
        4.0 * window_s,
        seed ^ 0x00AC_715E,
    )?;
    let s = AxisSpectra::new(&spec, &ad.model)?;
    ad.noise = line_noise(&ad.model, &s, window_periods);
    // Signatures computed from the model: noise-free responses of each candidate fault, judged
    // with the healthy noise of one window.
    let inputs: Vec<(AxisId, Vec<Complex<f64>>)> = ad
        .design
        .signals
        .iter()
        .map(|s| {
            (
                s.axis,
                ad.bins.iter().map(|m| s.bin_amplitude(*m)).collect(),
            )
        })
        .collect();
    let mut signatures = Vec::new();
    for view in [View::True, View::Sensor] {
        let mut entries = Vec::new();
        for f in candidates(&ad) {
            let faulty = apply(rig, std::slice::from_ref(&f))
                .map_err(|e| DiagnosisError::Settings(e.to_string()))?;
            let clf = faulty.closed_loop()?;
            let sp = predicted_spectra(&clf, &ad.model, &inputs, view == View::Sensor)?;
            let fits = fit_axes(&ad.model, &sp, Some(&ad.noise))?;
            let d = conclude(&ad, &fits, view, window_periods);
            let Location::Axis(axis) = f.location else {
                continue;
            };
            let me = DiagnosedFault::new(f.kind, f.location);
            let found: Vec<DiagnosedFault> = d
                .faults
                .iter()
                .map(|x| DiagnosedFault::new(x.kind, x.location))
                .collect();
            entries.push(ActiveSignatureEntry {
                test_fault: f,
                kind: f.kind,
                axis,
                indistinguishable_from: found.iter().filter(|x| !x.same_as(&me)).cloned().collect(),
                found,
            });
        }
        signatures.push(ActiveSignatureTable { view, entries });
    }
    ad.signatures = signatures;
    Ok(ad)
}
