//! The data behind the report's figures, computed from the rig, the detector and the study with
//! the numerical modules, and the figures drawn from it.

use std::collections::BTreeMap;

use crate::plot::{
    BearingChannels, CampbellOptions, Figure, MsdCase, MsdPanel, PlotError, Trace, campbell_figure,
    mode_shapes_figure, msd_bars_figure, orbits_figure, signals_figure, signature_figure,
    unbalance_figure,
};
use ambfdi::analysis::{
    CampbellResult, ModalResult, ModalSettings, UnbalanceSweep, campbell, modal_analysis,
    unbalance_sweep,
};
use ambfdi::bearing::Bearing;
use ambfdi::diagnosis::Detector;
use ambfdi::fault::{Fault, FaultKind, Location, apply, format_faults};
use ambfdi::rig::Rig;
use ambfdi::rotor::Direction;
use ambfdi::simulation::{RunOptions, SimulationPlan, VecSink, View, run};
use ambfdi::study::{StudyResult, paper};

use super::{ReportError, ReportSettings};

/// Everything computed from the model for the report.
#[derive(Debug, Clone)]
pub struct ModelData {
    /// The Campbell diagram over 0 - `campbell_max_factor` x the operating speed.
    pub campbell: CampbellResult,
    /// Modal analysis at the operating speed, with shapes.
    pub modal: ModalResult,
    /// Unbalance response at the bearing axes.
    pub sweep: UnbalanceSweep,
    /// The y and z channels of each bearing.
    pub bearings: Vec<BearingChannels>,
    /// The simulated healthy record and the comparison record (faulty, or the user's data).
    pub traces: Vec<Trace>,
    /// The fault of the comparison simulation (grammar), when simulated.
    pub demo_fault: Option<String>,
    /// What the Campbell diagram and the modal table show.
    pub options: CampbellOptions,
}

/// The y and z displacement labels at every bearing (magnetic or not), in rig order.
pub fn bearing_channels(rig: &Rig) -> Vec<BearingChannels> {
    let mut out: Vec<BearingChannels> = Vec::new();
    for b in &rig.bearings {
        let n = b.node() + 1;
        let pair = (format!("y{n}"), format!("z{n}"));
        if !out.contains(&pair) {
            out.push(pair);
        }
    }
    out
}

/// The default comparison fault: the sensor gain of the first z axis at 16/19 of nominal
/// (`sensor-gain:z1=16000` on the reference rig, the paper's first fault).
pub fn default_demo_fault(rig: &Rig) -> Option<Fault> {
    let axis = rig
        .amb_axes()
        .into_iter()
        .find(|a| a.direction == Direction::Z)?;
    let ks = rig.bearings.iter().find_map(|b| match b {
        Bearing::Magnetic(m) if m.node == axis.node => Some(m.axis(axis.direction).sensor_gain),
        _ => None,
    })?;
    let v = ks * 16000.0 / 19000.0;
    let mag = 10f64.powf(v.abs().log10().floor() - 2.0);
    Some(Fault {
        kind: FaultKind::SensorGain,
        location: Location::Axis(axis),
        value: (v / mag).round() * mag,
        phase: 0.0,
    })
}

/// Simulate the bearing channels of a rig for a short time.
fn simulate_trace(
    rig: &Rig,
    title: &str,
    bearings: &[BearingChannels],
    settings: &ReportSettings,
    rate_hz: f64,
    view: View,
) -> Result<Trace, ReportError> {
    let mut r = rig.clone();
    if let Some(p) = settings.noise_percent {
        r.excitation.noise = r.excitation.noise.at_level(p);
    }
    let cl = r.closed_loop()?;
    let labels: Vec<String> = bearings
        .iter()
        .flat_map(|(y, z)| [y.clone(), z.clone()])
        .collect();
    let plan = SimulationPlan::new(&cl, &r.excitation, &labels, view, rate_hz)?;
    let n = (settings.signal_seconds * rate_hz).round().max(2.0) as u64;
    let mut sink = VecSink::default();
    run(
        &plan,
        RunOptions {
            seed: settings.seed,
            n_samples: n,
            stationary_start: true,
        },
        &mut sink,
        &mut |_| {},
    )?;
    let mut trace = trace_from_sink(title, &labels, &sink);
    // The unbalance response alone: Re(Y e^{j w t}) per channel (as the simulation superposes it).
    trace.steady = plan
        .harmonic
        .iter()
        .zip(labels.iter())
        .map(|(y, l)| {
            let v = sink
                .t
                .iter()
                .map(|t| {
                    let (s, c) = (plan.omega * t).sin_cos();
                    y.re * c - y.im * s
                })
                .collect();
            (l.clone(), v)
        })
        .collect();
    Ok(trace)
}

/// A [`Trace`] of a sink's samples (columns named by `labels`).
pub fn trace_from_sink(title: &str, labels: &[String], sink: &VecSink) -> Trace {
    Trace {
        title: title.to_string(),
        t: sink.t.clone(),
        channels: labels
            .iter()
            .enumerate()
            .map(|(j, l)| {
                (
                    l.clone(),
                    sink.y
                        .iter()
                        .map(|row| row.get(j).copied().unwrap_or(f64::NAN))
                        .collect(),
                )
            })
            .collect(),
        steady: Vec::new(),
    }
}

/// Compute the model's figures' data: Campbell, modes, unbalance sweep and the short
/// simulations (healthy, and faulty unless a record replaces it).
///
/// # Errors
/// Any failure of the analyses or simulations (an unstable loop names its eigenvalue).
pub fn model_data(
    rig: &Rig,
    detector: &Detector,
    settings: &ReportSettings,
    record: Option<&Trace>,
) -> Result<ModelData, ReportError> {
    settings.validate()?;
    let op = rig.speed_rpm();
    let top = settings.campbell_max_factor * op.max(1.0);
    let n = settings.campbell_speeds;
    let speeds: Vec<f64> = (0..n).map(|i| top * i as f64 / (n - 1) as f64).collect();
    let campbell = campbell(rig, &speeds, false)?;
    let cl = rig.closed_loop()?;
    let modal = modal_analysis(&cl, &ModalSettings { shapes: true })?;
    let bearings = bearing_channels(rig);
    let labels: Vec<String> = bearings
        .iter()
        .flat_map(|(y, z)| [y.clone(), z.clone()])
        .collect();
    let m = settings.sweep_speeds;
    let sweep_speeds: Vec<f64> = (1..=m).map(|i| top * i as f64 / m as f64).collect();
    let sweep = unbalance_sweep(rig, &labels, &sweep_speeds)?;
    let rate = detector.calibration.rate_hz;
    let mut traces = vec![simulate_trace(
        rig,
        "healthy model",
        &bearings,
        settings,
        rate,
        settings.view,
    )?];
    let mut demo_fault = None;
    match record {
        Some(t) => traces.push(t.clone()),
        None => {
            let fault = match &settings.demo_fault {
                Some(f) => Some(f.clone()),
                None => default_demo_fault(rig).map(|f| vec![f]),
            };
            if let Some(f) = fault {
                let faulty = apply(rig, &f)?;
                let name = format_faults(&f);
                traces.push(simulate_trace(
                    &faulty,
                    &name,
                    &bearings,
                    settings,
                    rate,
                    settings.view,
                )?);
                demo_fault = Some(name);
            }
        }
    }
    Ok(ModelData {
        campbell,
        modal,
        sweep,
        bearings,
        traces,
        demo_fault,
        options: CampbellOptions {
            operating_rpm: op,
            max_frequency_hz: settings.max_frequency_hz,
            ..CampbellOptions::default()
        },
    })
}

/// Keep a figure, or note why there is nothing to draw ([`PlotError::Data`]); other failures
/// are errors.
fn keep(
    figure: Result<Figure, PlotError>,
    out: &mut Vec<Figure>,
    notes: &mut Vec<String>,
) -> Result<(), ReportError> {
    match figure {
        Ok(f) => out.push(f),
        Err(PlotError::Data(why)) => notes.push(why),
        Err(e) => return Err(e.into()),
    }
    Ok(())
}

/// The model's figures: Campbell, mode shapes, unbalance response, signals and orbits; and a note
/// for each figure left out because there was nothing to draw (e.g. no unbalance).
///
/// # Errors
/// A plotting failure.
pub fn model_figures(
    rig: &Rig,
    data: &ModelData,
    settings: &ReportSettings,
) -> Result<(Vec<Figure>, Vec<String>), ReportError> {
    let (mut out, mut notes) = (Vec::new(), Vec::new());
    keep(
        campbell_figure(&data.campbell, &data.options),
        &mut out,
        &mut notes,
    )?;
    let x = rig.rotor.node_positions();
    let bx: Vec<f64> = rig
        .bearings
        .iter()
        .filter_map(|b| x.get(b.node()).copied())
        .collect();
    let shown: Vec<_> = data
        .modal
        .modes
        .iter()
        .filter(|m| data.options.shows(m))
        .take(settings.modes)
        .cloned()
        .collect();
    keep(
        mode_shapes_figure(&x, &bx, &shown, rig.speed_rpm()),
        &mut out,
        &mut notes,
    )?;
    keep(
        unbalance_figure(&data.sweep, rig.speed_rpm()),
        &mut out,
        &mut notes,
    )?;
    keep(
        signals_figure(&data.traces, &data.bearings),
        &mut out,
        &mut notes,
    )?;
    keep(
        orbits_figure(&data.traces, &data.bearings),
        &mut out,
        &mut notes,
    )?;
    Ok((out, notes))
}

/// The detector's networks: the paper's four first (in its column order), then the others in the
/// detector's order.
pub fn network_names(d: &Detector) -> Vec<String> {
    let mut v: Vec<String> = paper::NETWORKS
        .iter()
        .filter(|n| d.network(n).is_some())
        .map(|n| n.to_string())
        .collect();
    for n in &d.networks {
        if !v.contains(&n.spec.name) {
            v.push(n.spec.name.clone());
        }
    }
    v
}

/// The signature heat map of a detector.
///
/// # Errors
/// A plotting failure.
pub fn signature_figures(d: &Detector) -> Result<Vec<Figure>, ReportError> {
    if d.signatures.is_empty() {
        return Ok(Vec::new());
    }
    Ok(vec![signature_figure(
        &d.signatures,
        &network_names(d),
        &d.calibration.thresholds,
    )?])
}

/// The label of a study row under its bars: the noise for Table 3, the faults without the kind
/// (which the panel names) otherwise.
fn short_case(table: &str, case: &str, noise: f64) -> String {
    if table == "table3" {
        return format!("{} % noise", crate::plot::style::number(noise));
    }
    match case.split_once(':') {
        Some((_, rest)) => rest.replace(',', ", "),
        None => case.to_string(),
    }
}

/// The study's bars: one panel per table, the paper's four networks, ours beside the paper's.
///
/// # Errors
/// A plotting failure.
pub fn study_figures(s: &StudyResult) -> Result<Vec<Figure>, ReportError> {
    let nets: Vec<String> = paper::NETWORKS.iter().map(|n| n.to_string()).collect();
    let th: Vec<f64> = nets
        .iter()
        .map(|n| {
            s.detector
                .calibration
                .thresholds
                .get(n)
                .copied()
                .unwrap_or(f64::NAN)
        })
        .collect();
    let panel = |title: &str, rows: &[ambfdi::study::CaseResult]| MsdPanel {
        title: title.to_string(),
        cases: rows
            .iter()
            .map(|r| MsdCase {
                label: short_case(&r.table, &r.case, r.noise_percent),
                ours: nets
                    .iter()
                    .map(|n| r.msd.get(n).copied().unwrap_or(f64::NAN))
                    .collect(),
                paper: Some(
                    nets.iter()
                        .map(|n| r.paper.get(n).copied().unwrap_or(f64::NAN))
                        .collect(),
                ),
            })
            .collect(),
    };
    let panels = vec![
        panel("Table 3: healthy, white noise 10 / 20 / 30 %", &s.table3),
        panel(
            &format!(
                "Table 4: sensor-gain faults (V/m), 30 % noise, {} view",
                s.settings.view.name()
            ),
            &s.table4,
        ),
        panel("Table 5: bias-current faults (A), 30 % noise", &s.table5),
    ];
    Ok(vec![msd_bars_figure(
        "study_msd",
        "MSD of the paper's networks for every case of the study, ours beside the paper's",
        &panels,
        &nets,
        &th,
    )?])
}

/// The MSD of one record for every network of the detector, against the thresholds.
///
/// # Errors
/// A plotting failure.
pub fn record_figures(
    name: &str,
    msd: &BTreeMap<String, f64>,
    thresholds: &BTreeMap<String, f64>,
    d: &Detector,
) -> Result<Vec<Figure>, ReportError> {
    let nets = network_names(d);
    let th: Vec<f64> = nets
        .iter()
        .map(|n| thresholds.get(n).copied().unwrap_or(f64::NAN))
        .collect();
    let panels = vec![MsdPanel {
        title: format!("record {name}"),
        cases: vec![MsdCase {
            label: name.to_string(),
            ours: nets
                .iter()
                .map(|n| msd.get(n).copied().unwrap_or(f64::NAN))
                .collect(),
            paper: None,
        }],
    }];
    Ok(vec![msd_bars_figure(
        "record_msd",
        "MSD of every network for the record, against its threshold",
        &panels,
        &nets,
        &th,
    )?])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reference_rigs_demo_fault_is_the_papers_first() {
        let rig = ambfdi::config::load(None).unwrap().rig;
        let f = default_demo_fault(&rig).unwrap();
        assert_eq!(format_faults(&[f]), "sensor-gain:z1=16000");
        assert_eq!(
            bearing_channels(&rig),
            vec![
                ("y1".to_string(), "z1".to_string()),
                ("y4".to_string(), "z4".to_string())
            ]
        );
        assert_eq!(
            short_case("table4", "sensor-gain:z1=16000,z4=16000", 30.0),
            "z1=16000, z4=16000"
        );
    }
}
