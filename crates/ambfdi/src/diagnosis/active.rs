//! Active diagnosis (beyond the paper; method.md section 11): test signals on chosen AMB axes, the
//! plant, controller and amplifier rows at the test lines, per-axis estimates of the sensor gain,
//! bias current and amplifier gain with intervals, decided with physical tolerances, and a
//! signature table computed from the model that says which faults stay indistinguishable in
//! which measurement view.

use std::f64::consts::PI;

use nalgebra::Complex;
use serde::{Deserialize, Serialize};

use super::DiagnosisError;
use super::isolate::{DiagnosedFault, Status};
use crate::analysis::{InjectionDesign, design_injection};
use crate::bearing::AxisId;
use crate::correlation::{LineSpectra, LineSpectrumSink};
use crate::excitation::InjectionSettings;
use crate::fault::{Fault, FaultKind, Location, apply, format_faults};
use crate::residual::active::{
    AxisFit, AxisSpectra, LineModel, LineNoise, active_channels, fit_axes, line_noise,
    predicted_spectra,
};
use crate::rig::Rig;
use crate::simulation::{ChannelKind, RunOptions, SimulationPlan, View, run};

/// Decision settings of active diagnosis.
///
/// | name | default | unit | range |
/// |---|---|---|---|
/// | `tolerance_sensor_gain` | 0.01 | relative | > 0 |
/// | `tolerance_bias_current` | 0.03 | relative | > 0 |
/// | `tolerance_amplifier_gain` | 0.03 | relative | > 0 |
/// | `significance` | 4 | standard deviations | > 0 |
/// | `misfit` | 25 | whitened chi-square improvement a plant hypothesis needs | > 0 |
/// | `distinguish` | 9 | chi-square difference that tells two hypotheses apart | > 0 |
///
/// Faults are decided on physical tolerances (method.md section 11: |d ib| > 3 %, |d ks| > 1 %),
/// not on a percentile taken at one noise level, and must also be significant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActiveSettings {
    /// Relative change of ks that counts as a fault.
    pub tolerance_sensor_gain: f64,
    /// Relative change of ib that counts as a fault.
    pub tolerance_bias_current: f64,
    /// Relative change of kp that counts as a fault.
    pub tolerance_amplifier_gain: f64,
    /// The change must also exceed this many standard deviations.
    pub significance: f64,
    /// A plant-row hypothesis must lower the whitened chi-square by this much.
    pub misfit: f64,
    /// Hypotheses closer than this in chi-square cannot be told apart.
    pub distinguish: f64,
}

impl Default for ActiveSettings {
    fn default() -> Self {
        ActiveSettings {
            tolerance_sensor_gain: 0.01,
            tolerance_bias_current: 0.03,
            tolerance_amplifier_gain: 0.03,
            significance: 4.0,
            misfit: 25.0,
            distinguish: 9.0,
        }
    }
}

/// The findings at one axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AxisFinding {
    /// The axis.
    pub axis: AxisId,
    /// The fits.
    pub fit: AxisFit,
    /// Fault kinds found at the axis (several: ambiguous).
    pub kinds: Vec<FaultKind>,
    /// One estimate per kind.
    pub faults: Vec<DiagnosedFault>,
}

/// The outcome of active diagnosis of a record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActiveDiagnosis {
    /// Verdict.
    pub status: Status,
    /// Faults found (an ambiguous axis lists every candidate, each with its estimate).
    pub faults: Vec<DiagnosedFault>,
    /// Per-axis findings.
    pub axes: Vec<AxisFinding>,
    /// Whole periods of the test signal used.
    pub periods: usize,
    /// A readable account.
    pub text: String,
}

/// One candidate fault of the active signature table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActiveSignatureEntry {
    /// The test fault in the grammar.
    pub test_fault: String,
    /// Kind.
    pub kind: FaultKind,
    /// Axis.
    pub axis: String,
    /// What noise-free active diagnosis of the fault concludes (with the healthy noise of a window).
    pub found: Vec<String>,
    /// Other `kind:axis` the diagnosis cannot tell it from.
    pub indistinguishable_from: Vec<String>,
}

/// Model-computed active signatures for one view.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActiveSignatureTable {
    /// The view.
    pub view: View,
    /// Entries.
    pub entries: Vec<ActiveSignatureEntry>,
}

/// Everything active diagnosis needs, stored in a detector.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ActiveDetector {
    /// The designed test signals.
    pub design: InjectionDesign,
    /// Line bins (all signals).
    pub bins: Vec<usize>,
    /// The nominal model at the lines.
    pub model: LineModel,
    /// Healthy residual variances of one calibration window (30 % noise), for model signatures.
    pub noise: LineNoise,
    /// Calibration window (s).
    pub window_s: f64,
    /// Decision settings.
    pub settings: ActiveSettings,
    /// Model-computed signatures, one table per view.
    pub signatures: Vec<ActiveSignatureTable>,
}

impl ActiveDetector {
    /// Channels a record must hold.
    pub fn channels(&self) -> Vec<String> {
        let inj: Vec<AxisId> = self.design.signals.iter().map(|s| s.axis).collect();
        active_channels(&self.model, &inj)
    }

    /// Channels without which active diagnosis cannot run (the coil currents are optional).
    pub fn required_channels(&self) -> Vec<String> {
        self.channels()
            .into_iter()
            .filter(|c| ChannelKind::of(c) != Some(ChannelKind::CoilCurrent))
            .collect()
    }

    /// A sink that collects the line spectra of a record whose channels are `labels`.
    pub fn sink(&self, labels: Vec<String>, omega_run: f64) -> LineSpectrumSink {
        LineSpectrumSink::new(
            labels,
            self.design.period,
            self.bins.clone(),
            self.design.rate_hz,
            omega_run,
        )
    }

    /// The signature table of a view.
    pub fn signature(&self, view: View) -> Option<&ActiveSignatureTable> {
        self.signatures.iter().find(|s| s.view == view)
    }
}

fn interval(e: &crate::residual::active::Estimate) -> [f64; 2] {
    [e.value - 1.96 * e.sd, e.value + 1.96 * e.sd]
}

fn diagnosed(
    kind: FaultKind,
    axis: AxisId,
    e: &crate::residual::active::Estimate,
) -> DiagnosedFault {
    DiagnosedFault {
        kind,
        axis: axis.label(),
        estimate: Some(e.value),
        interval: Some(interval(e)),
        unit: Some(kind.unit().to_string()),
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
    let sig = |dev: f64, sd: f64, tol: f64, scale: f64| {
        dev.abs() > tol * scale.abs() && dev.abs() > s.significance * sd
    };
    let mut kinds = Vec::new();
    let mut faults = Vec::new();
    if view == View::True
        && sig(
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
        fit.bias_current.value - model.ib[a],
        fit.bias_current.sd,
        s.tolerance_bias_current,
        model.ib[a],
    ) {
        cands.push((FaultKind::BiasCurrent, h[1], fit.bias_current));
    }
    if let Some(kp) = &fit.amplifier_gain_plant
        && sig(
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
    }
}

fn fmt_fault(f: &DiagnosedFault) -> String {
    let (e, i) = (
        f.estimate.unwrap_or(f64::NAN),
        f.interval.unwrap_or([f64::NAN; 2]),
    );
    let name = match f.kind {
        FaultKind::SensorGain => "sensor gain",
        FaultKind::BiasCurrent => "bias current",
        FaultKind::AmplifierGain => "amplifier gain",
        FaultKind::ShaftStiffness => "shaft stiffness",
        FaultKind::Unbalance => "unbalance",
    };
    let unit = f.unit.clone().unwrap_or_default();
    match f.kind {
        FaultKind::SensorGain => format!(
            "{name} {}: {e:.0} {unit} [{:.0}, {:.0}]",
            f.axis, i[0], i[1]
        ),
        _ => format!(
            "{name} {}: {e:.4} {unit} [{:.4}, {:.4}]",
            f.axis, i[0], i[1]
        ),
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
fn estimate_of(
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

fn conclude(ad: &ActiveDetector, fits: &[AxisFit], view: View, periods: usize) -> ActiveDiagnosis {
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
                let partners: Vec<String> = table
                    .entries
                    .iter()
                    .filter(|e| e.kind == k && e.axis == a.axis.label())
                    .flat_map(|e| e.indistinguishable_from.iter().cloned())
                    .collect();
                for p in partners {
                    let Some((kname, axis)) = p.split_once(':') else {
                        continue;
                    };
                    let Some(kind) = FaultKind::from_name(kname) else {
                        continue;
                    };
                    if axis != a.axis.label() || a.kinds.contains(&kind) {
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
    let mut text = match status {
        Status::Healthy => format!(
            "Active: no sensor-gain, bias-current or amplifier-gain fault at {} (tolerances {:.0} %, {:.0} %, {:.0} %, {} sigma).",
            injected
                .iter()
                .map(|a| a.label())
                .collect::<Vec<_>>()
                .join(", "),
            100.0 * ad.settings.tolerance_sensor_gain,
            100.0 * ad.settings.tolerance_bias_current,
            100.0 * ad.settings.tolerance_amplifier_gain,
            ad.settings.significance
        ),
        _ => format!(
            "Active: {}.",
            faults.iter().map(fmt_fault).collect::<Vec<_>>().join("; ")
        ),
    };
    for a in axes.iter().filter(|a| a.kinds.len() > 1) {
        text.push_str(&format!(
            " At {} the test signal cannot tell apart {} in the {} view.",
            a.axis,
            a.kinds
                .iter()
                .map(|k| k.name())
                .collect::<Vec<_>>()
                .join(" and "),
            view.name()
        ));
    }
    ActiveDiagnosis {
        status,
        faults,
        axes,
        periods,
        text,
    }
}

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
    let mut sink = ad.sink(labels, cl.speed());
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
                ad.model.ks[i] * super::signature::TEST_SENSOR_GAIN,
            ),
            (
                FaultKind::BiasCurrent,
                ad.model.ib[i] * super::signature::TEST_BIAS_CURRENT,
            ),
            (
                FaultKind::AmplifierGain,
                ad.model.kp[i] * super::signature::TEST_AMPLIFIER_GAIN,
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
            let found: Vec<String> = d
                .faults
                .iter()
                .map(|x| format!("{}:{}", x.kind.name(), x.axis))
                .collect();
            let me = format!("{}:{}", f.kind.name(), f.location);
            entries.push(ActiveSignatureEntry {
                test_fault: format_faults(std::slice::from_ref(&f)),
                kind: f.kind,
                axis: f.location.to_string(),
                indistinguishable_from: found.iter().filter(|x| **x != me).cloned().collect(),
                found,
            });
        }
        signatures.push(ActiveSignatureTable { view, entries });
    }
    ad.signatures = signatures;
    Ok(ad)
}

/// Passive and active evidence together: the active findings decide the electrical faults at the
/// injected axes (with estimates); the passive networks speak for everything else.
pub fn combine(
    passive: &super::isolate::Diagnosis,
    active: &ActiveDiagnosis,
    injected: &[AxisId],
) -> super::isolate::Diagnosis {
    let inj: Vec<String> = injected.iter().map(|a| a.label()).collect();
    let mut faults = active.faults.clone();
    let mut notes = Vec::new();
    for f in &passive.faults {
        let covered = f.kind.is_electrical() && inj.contains(&f.axis);
        if covered {
            if let Some(a) = faults
                .iter_mut()
                .find(|a| a.kind == f.kind && a.axis == f.axis)
            {
                // Keep the narrower interval of the two estimates.
                let w =
                    |x: &DiagnosedFault| x.interval.map(|i| i[1] - i[0]).unwrap_or(f64::INFINITY);
                if w(f) < w(a) {
                    *a = f.clone();
                }
            } else {
                notes.push(format!(
                    "the passive networks point at {} {} but the test signal does not confirm it",
                    f.kind.name(),
                    f.axis
                ));
                faults.push(f.clone());
            }
        } else {
            faults.push(f.clone());
        }
    }
    let status = if active.status == Status::Ambiguous
        || passive.status == Status::Ambiguous
        || !notes.is_empty()
    {
        Status::Ambiguous
    } else if faults.is_empty() {
        Status::Healthy
    } else {
        Status::Fault
    };
    let invisible_kinds: Vec<FaultKind> = passive
        .invisible_kinds
        .iter()
        .copied()
        .filter(|k| {
            !matches!(
                k,
                FaultKind::SensorGain | FaultKind::BiasCurrent | FaultKind::AmplifierGain
            )
        })
        .collect();
    // The passive account's sentence on blind kinds no longer holds for what the test signal sees.
    let passive_text = match passive.text.find(" The residuals in use cannot see") {
        Some(i) => passive.text[..i].to_string(),
        None => passive.text.clone(),
    };
    let mut text = format!("Passive: {passive_text} {}", active.text);
    if !invisible_kinds.is_empty() {
        text.push_str(&format!(
            " Neither the networks nor the test signal see {} faults; this verdict does not rule them out.",
            invisible_kinds.iter().map(|k| k.name()).collect::<Vec<_>>().join(" or ")
        ));
    }
    if !notes.is_empty() {
        text.push_str(&format!(" Note: {}.", notes.join("; ")));
    }
    let mut candidates = passive.candidates.clone();
    for a in active.axes.iter().filter(|a| a.kinds.len() > 1) {
        candidates.push(
            a.kinds
                .iter()
                .map(|k| format!("{}:{}", k.name(), a.axis))
                .collect(),
        );
    }
    super::isolate::Diagnosis {
        status,
        faults,
        candidates,
        exceeded: passive.exceeded.clone(),
        strength: passive.strength,
        invisible_kinds,
        text,
    }
}
