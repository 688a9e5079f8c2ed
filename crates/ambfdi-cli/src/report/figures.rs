//! The data behind the report's figures, computed from the rig, the detector and the study with
//! the numerical modules, and the figures drawn from it.

use crate::plot::{
    BearingChannels, CampbellOptions, Figure, ModeCurve, MsdCase, MsdPanel, PlotError, Trace,
    active_signature_figure, campbell_figure, mode_shapes_figure, msd_bars_figure, orbits_figure,
    signals_figure, signature_figure, unbalance_figure,
};
use ambfdi::analysis::{
    CampbellResult, Crossing, ModalResult, ModalSettings, Mode, ModeTrack, ModelSpectrum,
    SeparationMargin, ShapeKind, UnbalanceSweep, Whirl, campbell, crossings, modal_analysis,
    model_spectrum, separation_margin, shape_kind, track_modes, unbalance_sweep,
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
    /// Its rotor modes followed across speeds.
    pub tracks: Vec<ModeTrack>,
    /// The tracks' crossings with 1x and 2x, by speed.
    pub crossings: Vec<Crossing>,
    /// The separation margin of each crossing from the operating band.
    pub margins: Vec<SeparationMargin>,
    /// The operating band (rpm): the detector's speed band.
    pub band_rpm: [f64; 2],
    /// The shape kind of each mode of `modal` (in its order), when it has a shape.
    pub shape_kinds: Vec<Option<ShapeKind>>,
    /// The shown modes' shapes along the shaft (the FE field between the nodes).
    pub curves: Vec<ModeCurve>,
    /// The healthy model's spectrum at the bearing channels, on the record spectra's bins.
    pub spectrum: ModelSpectrum,
    /// The spectra's segment (samples) and rate (Hz).
    pub spectrum_segment: (usize, f64),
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
    let options = CampbellOptions {
        operating_rpm: op,
        band_rpm: Some(detector.speed_band()),
        max_frequency_hz: settings.max_frequency_hz,
        ..CampbellOptions::default()
    };
    let tracks = track_modes(&campbell, &|m| options.shows(m));
    let crossings = crossings(&tracks, &[1.0, 2.0]);
    let band_rpm = detector.speed_band();
    let margins = crossings
        .iter()
        .map(|c| separation_margin(c, band_rpm))
        .collect();
    let cl = rig.closed_loop()?;
    let modal = modal_analysis(&cl, &ModalSettings { shapes: true })?;
    let shape_kinds = modal
        .modes
        .iter()
        .map(|m| m.shape.as_ref().map(|s| shape_kind(&rig.rotor, s)))
        .collect();
    let curves = mode_curves(rig, &modal, &options, settings.modes);
    let bearings = bearing_channels(rig);
    let labels: Vec<String> = bearings
        .iter()
        .flat_map(|(y, z)| [y.clone(), z.clone()])
        .collect();
    let m = settings.sweep_speeds;
    let sweep_speeds: Vec<f64> = (1..=m).map(|i| top * i as f64 / m as f64).collect();
    let sweep = unbalance_sweep(rig, &labels, &sweep_speeds)?;
    let rate = detector.calibration.rate_hz;
    let segment = ((settings.spectrum_segment_s * rate).round() as usize).max(8);
    let bins: Vec<f64> = (1..=segment / 2)
        .map(|k| k as f64 * rate / segment as f64)
        .take_while(|f| *f <= settings.spectrum_max_hz)
        .collect();
    let signals: Vec<_> = detector
        .active
        .as_ref()
        .map(|a| a.design.signals.clone())
        .unwrap_or_default();
    let mut excited = rig.clone();
    if let Some(p) = settings.noise_percent {
        excited.excitation.noise = excited.excitation.noise.at_level(p);
    }
    let spectrum = model_spectrum(&cl, &excited.excitation, &signals, &labels, &bins)?;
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
        tracks,
        crossings,
        margins,
        band_rpm,
        shape_kinds,
        curves,
        spectrum,
        spectrum_segment: (segment, rate),
        modal,
        sweep,
        bearings,
        traces,
        demo_fault,
        options,
    })
}

/// The mode shapes drawn: the first `count` shown modes with shapes, each along the shaft through
/// the elements' Hermite shape functions (20 points per element).
fn mode_curves(
    rig: &Rig,
    modal: &ModalResult,
    options: &CampbellOptions,
    count: usize,
) -> Vec<ModeCurve> {
    let per = 20;
    let line = |u: &[[f64; 2]], s: &[[f64; 2]], part: usize| -> Option<Vec<[f64; 2]>> {
        let u: Vec<f64> = u.iter().map(|c| c[part]).collect();
        let s: Vec<f64> = s.iter().map(|c| c[part]).collect();
        rig.rotor.deflection_line(&u, &s, per)
    };
    let complex = |u: &[[f64; 2]], s: &[[f64; 2]]| -> Option<(Vec<f64>, Vec<[f64; 2]>)> {
        let (re, im) = (line(u, s, 0)?, line(u, s, 1)?);
        Some((
            re.iter().map(|p| p[0]).collect(),
            re.iter()
                .zip(im.iter())
                .map(|(a, b)| [a[1], b[1]])
                .collect(),
        ))
    };
    // Numbered as in the modal table: every rotor mode, overdamped ones included.
    let shown: Vec<(usize, &Mode)> = modal
        .modes
        .iter()
        .filter(|m| options.is_rotor_mode(m))
        .enumerate()
        .filter(|(_, m)| options.shows(m))
        .collect();
    shown
        .into_iter()
        .filter_map(|(i, m)| {
            let s = m.shape.as_ref()?;
            let (x, y) = complex(&s.y, &s.phi)?;
            let (_, z) = complex(&s.z, &s.theta)?;
            Some(ModeCurve {
                caption: format!(
                    "mode {}: {} Hz, {}",
                    i + 1,
                    crate::plot::style::number(m.damped_frequency_hz),
                    match m.whirl {
                        Whirl::Forward => "forward",
                        Whirl::Backward => "backward",
                    }
                ),
                forward: m.whirl == Whirl::Forward,
                nodes: (0..rig.rotor.n_nodes()).map(|n| n * per).collect(),
                x,
                y,
                z,
            })
        })
        .take(count)
        .collect()
}

/// Keep a figure, or note why there is nothing to draw ([`PlotError::Data`]); other failures
/// are errors.
pub(super) fn keep(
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
    let max_rpm = data
        .campbell
        .points
        .iter()
        .map(|p| p.speed_rpm)
        .fold(0.0, f64::max);
    keep(
        campbell_figure(&data.tracks, &data.crossings, max_rpm, &data.options),
        &mut out,
        &mut notes,
    )?;
    let x = rig.rotor.node_positions();
    let bx: Vec<f64> = rig
        .bearings
        .iter()
        .filter_map(|b| x.get(b.node()).copied())
        .collect();
    keep(
        mode_shapes_figure(&data.curves, &bx, rig.speed_rpm()),
        &mut out,
        &mut notes,
    )?;
    keep(
        unbalance_figure(&data.sweep, rig.speed_rpm(), settings.amplitude),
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

/// The signature heat map of a detector, and beside it its active signature table when it has
/// test signals.
///
/// # Errors
/// A plotting failure.
pub fn signature_figures(d: &Detector) -> Result<Vec<Figure>, ReportError> {
    let mut out = Vec::new();
    if !d.signatures.is_empty() && !d.networks.is_empty() {
        out.push(signature_figure(
            &d.signatures,
            &network_names(d),
            &d.calibration.thresholds,
        )?);
    }
    if let Some(a) = d.active.as_ref().filter(|a| !a.signatures.is_empty()) {
        out.push(active_signature_figure(&a.signatures)?);
    }
    Ok(out)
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
        false,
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
