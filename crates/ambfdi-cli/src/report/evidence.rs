//! A record's evidence for the page and its figures: the per-window MSD and the active blocks (from
//! the library's trend functions), the record's averaged spectra beside the healthy model's, the
//! record's MSD bars, and the per-window values for `diagnosis.json`.

use std::collections::BTreeMap;

use serde_json::json;

use crate::plot::{
    EstimateTrend, Figure, MsdCase, MsdPanel, MsdTrend, SpectrumMarks, SpectrumPanel,
    msd_bars_figure, spectrum_figure, trend_figure,
};
use ambfdi::correlation::{AveragedSpectra, WelchSink};
use ambfdi::diagnosis::Detector;
use ambfdi::diagnosis::active::ActiveBlock;

use super::figures::{ModelData, keep, network_names};
use super::{RecordSection, ReportError, ReportInput};

/// What the report shows of a record beyond its diagnosis.
#[derive(Debug, Clone, Default)]
pub struct RecordEvidence {
    /// The MSD (%) of every network in each window alone, by network.
    pub window_msd: BTreeMap<String, Vec<f64>>,
    /// The active fits of consecutive blocks of periods (empty without test signals).
    pub active_trend: Vec<ActiveBlock>,
    /// The record's averaged spectra at the bearing channels, when it has them.
    pub spectrum: Option<AveragedSpectra>,
}

/// The per-window values of a record as JSON: each window's span and the MSD of every network in
/// it, the thresholds they compare with, and the active blocks' estimates.
pub fn per_window_json(r: &RecordSection) -> serde_json::Value {
    let w = r.diagnosis.record.window_s;
    let n = r
        .evidence
        .window_msd
        .values()
        .map(Vec::len)
        .max()
        .unwrap_or(0);
    let windows: Vec<serde_json::Value> = (0..n)
        .map(|i| {
            let msd: BTreeMap<&String, f64> = r
                .evidence
                .window_msd
                .iter()
                .filter_map(|(k, v)| v.get(i).map(|x| (k, *x)))
                .collect();
            json!({"index": i, "start_s": i as f64 * w, "end_s": (i + 1) as f64 * w, "msd_percent": msd})
        })
        .collect();
    let thresholds = r
        .diagnosis
        .passive
        .as_ref()
        .map(|p| p.thresholds.clone())
        .unwrap_or_default();
    json!({
        "window_s": w,
        "windows": windows,
        "thresholds_percent": thresholds,
        "active_blocks": r.evidence.active_trend,
    })
}

/// The spectra figure: the healthy model at the bearing channels, beside the record's spectra
/// when there are some.
fn spectra_figure(
    input: &ReportInput,
    model: &ModelData,
) -> Result<Figure, crate::plot::PlotError> {
    let (segment, rate) = model.spectrum_segment;
    let record = input
        .record
        .as_ref()
        .and_then(|r| r.evidence.spectrum.as_ref());
    // The bins' scaling (its equivalent noise bandwidth) without a record: an empty average.
    let empty;
    let scale = match record {
        Some(s) => s,
        None => {
            empty = WelchSink::new(model.spectrum.labels.clone(), segment, rate).finish();
            &empty
        }
    };
    let m = &model.spectrum;
    let panels: Vec<SpectrumPanel> = m
        .labels
        .iter()
        .enumerate()
        .map(|(c, label)| SpectrumPanel {
            channel: label.clone(),
            record: record.and_then(|s| {
                let k = s.channel(label)?;
                let n = s.power[k].len();
                Some((
                    (0..n).map(|i| s.frequency(i)).collect(),
                    (0..n).map(|i| s.amplitude(k, i)).collect(),
                ))
            }),
            model_floor: (
                m.frequencies_hz.clone(),
                m.psd[c].iter().map(|g| scale.noise_amplitude(*g)).collect(),
            ),
            model_lines: m
                .lines
                .iter()
                .map(|l| {
                    (
                        l.frequency_hz,
                        l.amplitude[c],
                        l.source == ambfdi::analysis::LineSource::TestSignal,
                    )
                })
                .collect(),
        })
        .collect();
    spectrum_figure(
        &panels,
        &SpectrumMarks {
            running_hz: input
                .record
                .as_ref()
                .map(|r| r.diagnosis.record.speed_rpm)
                .unwrap_or(input.rig.speed_rpm())
                / 60.0,
            max_hz: input.settings.spectrum_max_hz,
            amplitude: input.settings.amplitude,
            record: input.record.as_ref().map(|r| r.name.clone()),
        },
    )
}

/// The MSD of one record for every network of the detector against the thresholds, each bar
/// labelled with its value and network.
fn msd_figure(r: &RecordSection, d: &Detector) -> Result<Option<Figure>, ReportError> {
    let Some(p) = &r.diagnosis.passive else {
        return Ok(None);
    };
    let nets = network_names(d);
    let th: Vec<f64> = nets
        .iter()
        .map(|n| p.thresholds.get(n).copied().unwrap_or(f64::NAN))
        .collect();
    let panels = vec![MsdPanel {
        title: format!("record {}", r.name),
        cases: vec![MsdCase {
            label: r.name.clone(),
            ours: nets
                .iter()
                .map(|n| p.msd.get(n).copied().unwrap_or(f64::NAN))
                .collect(),
            paper: None,
        }],
    }];
    Ok(Some(msd_bars_figure(
        "record_msd",
        "MSD of every network for the record, against its threshold",
        &panels,
        &nets,
        &th,
        true,
    )?))
}

/// The trends over the record: each network's MSD window by window, and the active estimates
/// block by block.
fn trends(r: &RecordSection, d: &Detector) -> Result<Figure, crate::plot::PlotError> {
    let w = r.diagnosis.record.window_s;
    let thresholds = r
        .diagnosis
        .passive
        .as_ref()
        .map(|p| p.thresholds.clone())
        .unwrap_or_default();
    let msd: Vec<MsdTrend> = network_names(d)
        .into_iter()
        .filter_map(|n| {
            let v = r.evidence.window_msd.get(&n)?;
            Some(MsdTrend {
                t_s: (0..v.len()).map(|i| (i as f64 + 0.5) * w).collect(),
                msd: v.clone(),
                threshold: thresholds.get(&n).copied().unwrap_or(f64::NAN),
                network: n,
            })
        })
        .collect();
    let mut active: Vec<EstimateTrend> = Vec::new();
    for b in &r.evidence.active_trend {
        for e in &b.estimates {
            let label = format!("{} {}", e.kind.words(), e.axis);
            let pct = |v: f64| 100.0 * (v - e.nominal) / e.nominal;
            let i = match active.iter().position(|a| a.label == label) {
                Some(i) => i,
                None => {
                    active.push(EstimateTrend {
                        label,
                        t_s: vec![],
                        deviation: vec![],
                        interval: vec![],
                        tolerance: e.tolerance_percent,
                    });
                    active.len() - 1
                }
            };
            let a = &mut active[i];
            a.t_s.push(0.5 * (b.start_s + b.end_s));
            a.deviation.push(e.deviation_percent);
            let (lo, hi) = (pct(e.interval[0]), pct(e.interval[1]));
            a.interval.push([lo.min(hi), lo.max(hi)]);
        }
    }
    let rec = &r.diagnosis.record;
    trend_figure(&msd, &active, rec.samples as f64 / rec.rate_hz)
}

/// The figures of the evidence: the spectra (the healthy model's alone without a record), and
/// for a record its MSD bars and its trends; with a note for each figure left out.
///
/// # Errors
/// A plotting failure other than having nothing to draw.
pub fn record_figures(
    input: &ReportInput,
    model: &ModelData,
) -> Result<(Vec<Figure>, Vec<String>), ReportError> {
    let (mut out, mut notes) = (Vec::new(), Vec::new());
    keep(spectra_figure(input, model), &mut out, &mut notes)?;
    if let Some(r) = &input.record {
        if let Some(f) = msd_figure(r, input.detector)? {
            out.push(f);
        }
        keep(trends(r, input.detector), &mut out, &mut notes)?;
    }
    Ok((out, notes))
}
