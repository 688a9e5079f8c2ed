//! The decision of active diagnosis: per axis, which parameter fits leave their physical tolerance
//! significantly, which plant-row hypotheses explain the lines, and which kinds the view cannot
//! tell apart (from the model-computed signature table).

use super::{ActiveDetector, ActiveDiagnosis, ActiveSettings, AxisFinding};
use crate::bearing::AxisId;
use crate::correlation::LineSpectra;
use crate::diagnosis::DiagnosisError;
use crate::diagnosis::verdict::{DiagnosedFault, Estimate, Exceedance, ResidualId, Source, Status};
use crate::fault::{FaultKind, Location};
use crate::residual::active::{AxisFit, AxisSpectra, LineModel, fit_axes};
use crate::simulation::View;

/// A fault at an axis with the fit's estimate and its 95 % interval (normal, 1.96 sd).
fn diagnosed(
    kind: FaultKind,
    axis: AxisId,
    e: &crate::residual::active::Estimate,
) -> DiagnosedFault {
    DiagnosedFault {
        kind,
        location: Location::Axis(axis),
        estimate: Some(Estimate {
            value: e.value,
            interval: [e.value - 1.96 * e.sd, e.value + 1.96 * e.sd],
            unit: kind.unit(),
            source: Source::Active,
        }),
    }
}

/// Decide the findings of one axis from its fits.
pub fn decide(
    fit: &AxisFit,
    model: &LineModel,
    index: usize,
    view: View,
    s: &ActiveSettings,
) -> AxisFinding {
    let a = index;
    let mut exceeded: Vec<Exceedance> = Vec::new();
    let mut sig = |kind: FaultKind, dev: f64, sd: f64, tol: f64, scale: f64| {
        let over = dev.abs() > tol * scale.abs() && dev.abs() > s.significance * sd;
        if over {
            let residual = ResidualId::ActiveFit {
                axis: fit.axis,
                parameter: kind,
            };
            if !exceeded.iter().any(|e| e.residual == residual) {
                exceeded.push(Exceedance {
                    residual,
                    value: 100.0 * dev.abs() / scale.abs(),
                    threshold: 100.0 * tol,
                });
            }
        }
        over
    };
    let mut kinds = Vec::new();
    let mut faults = Vec::new();
    if view == View::True
        && sig(
            FaultKind::SensorGain,
            fit.ks.value - model.ks[a],
            fit.ks.sd,
            s.tolerance_sensor_gain,
            model.ks[a],
        )
    {
        kinds.push(FaultKind::SensorGain);
        faults.push(diagnosed(FaultKind::SensorGain, fit.axis, &fit.ks));
    }
    if let Some(kp) = &fit.kp
        && sig(
            FaultKind::AmplifierGain,
            kp.value - model.kp[a],
            kp.sd.max(1e-6 * model.kp[a].abs()),
            s.tolerance_amplifier_gain,
            model.kp[a],
        )
    {
        kinds.push(FaultKind::AmplifierGain);
        faults.push(diagnosed(FaultKind::AmplifierGain, fit.axis, kp));
    }
    // Plant-row hypotheses: bias current; amplifier gain (command form only); sensor gain
    // (sensor view only: in the true view the plant rows read true displacements).
    let h = fit.chi2_hypotheses;
    let mut cands: Vec<(FaultKind, f64, crate::residual::active::Estimate)> = Vec::new();
    if sig(
        FaultKind::BiasCurrent,
        fit.bias_current.value - model.ib[a],
        fit.bias_current.sd,
        s.tolerance_bias_current,
        model.ib[a],
    ) {
        cands.push((FaultKind::BiasCurrent, h[1], fit.bias_current));
    }
    if let Some(kp) = &fit.amplifier_gain_plant
        && sig(
            FaultKind::AmplifierGain,
            kp.value - model.kp[a],
            kp.sd,
            s.tolerance_amplifier_gain,
            model.kp[a],
        )
    {
        cands.push((FaultKind::AmplifierGain, h[2], *kp));
    }
    if view == View::Sensor
        && sig(
            FaultKind::SensorGain,
            fit.sensor_gain_plant.value - model.ks[a],
            fit.sensor_gain_plant.sd,
            s.tolerance_sensor_gain,
            model.ks[a],
        )
    {
        cands.push((FaultKind::SensorGain, h[3], fit.sensor_gain_plant));
    }
    let best = cands.iter().map(|c| c.1).fold(f64::INFINITY, f64::min);
    if best.is_finite() && h[0] - best > s.misfit {
        for (k, chi, e) in cands {
            if chi - best < s.distinguish && !kinds.contains(&k) {
                kinds.push(k);
                faults.push(diagnosed(k, fit.axis, &e));
            }
        }
    }
    AxisFinding {
        axis: fit.axis,
        fit: fit.clone(),
        kinds,
        faults,
        exceeded,
    }
}

/// Active diagnosis of line spectra.
///
/// # Errors
/// Missing channels or too few periods.
pub fn diagnose_active(
    ad: &ActiveDetector,
    spectra: &LineSpectra,
    view: View,
) -> Result<ActiveDiagnosis, DiagnosisError> {
    let s = AxisSpectra::new(spectra, &ad.model)?;
    let fits = fit_axes(&ad.model, &s, None)?;
    Ok(conclude(ad, &fits, view, s.periods()))
}

/// The estimate of `kind` at an axis from its fits, in a view.
pub fn estimate_of(
    fit: &AxisFit,
    kind: FaultKind,
    view: View,
) -> Option<crate::residual::active::Estimate> {
    match kind {
        FaultKind::SensorGain => Some(if view == View::True {
            fit.ks
        } else {
            fit.sensor_gain_plant
        }),
        FaultKind::BiasCurrent => Some(fit.bias_current),
        FaultKind::AmplifierGain => fit.kp.or(fit.amplifier_gain_plant),
        _ => None,
    }
}

/// The active diagnosis from the fits of every axis.
pub(super) fn conclude(
    ad: &ActiveDetector,
    fits: &[AxisFit],
    view: View,
    periods: usize,
) -> ActiveDiagnosis {
    let injected: Vec<AxisId> = ad.design.signals.iter().map(|s| s.axis).collect();
    let mut axes: Vec<AxisFinding> = fits
        .iter()
        .enumerate()
        .filter(|(_, f)| injected.contains(&f.axis))
        .map(|(i, f)| decide(f, &ad.model, i, view, &ad.settings))
        .collect();
    // Kinds the model-computed signature says this view cannot tell apart join as candidates.
    if let Some(table) = ad.signature(view) {
        for a in axes.iter_mut() {
            let found = a.kinds.clone();
            for k in found {
                let partners: Vec<FaultKind> = table
                    .entries
                    .iter()
                    .filter(|e| e.kind == k && e.axis == a.axis)
                    .flat_map(|e| e.indistinguishable_from.iter())
                    .filter(|p| p.location == Location::Axis(a.axis))
                    .map(|p| p.kind)
                    .collect();
                for kind in partners {
                    if a.kinds.contains(&kind) {
                        continue;
                    }
                    if let Some(e) = estimate_of(&a.fit, kind, view) {
                        a.kinds.push(kind);
                        a.faults.push(diagnosed(kind, a.axis, &e));
                    }
                }
            }
        }
    }
    let faults: Vec<DiagnosedFault> = axes.iter().flat_map(|a| a.faults.iter().cloned()).collect();
    let ambiguous = axes.iter().any(|a| a.kinds.len() > 1);
    let status = if faults.is_empty() {
        Status::Healthy
    } else if ambiguous {
        Status::Ambiguous
    } else {
        Status::Fault
    };
    ActiveDiagnosis {
        status,
        faults,
        axes,
        periods,
        view,
        settings: ad.settings.clone(),
        speed_rpm: 0.0,
        dropped_lines_hz: vec![],
        interval_growth: 1.0,
        commissioned: false,
    }
}
