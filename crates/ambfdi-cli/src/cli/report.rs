//! `report`: figures and an HTML page of a rig, its detector and optionally a record's diagnosis;
//! and the report of `reproduce --report`.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result, bail};

use super::args::ReportArgs;
use super::detector::{load_detector, read_record};
use super::model::load;
use super::options::{map_option, view_option, window_option};
use super::progress::bar;
use crate::plot::Amplitude;
use crate::report::{
    RecordEvidence, RecordSection, ReportInput, ReportSettings, bearing_channels, build_report,
    trace_from_sink, write_report,
};
use ambfdi::config::{self, RigConfig};
use ambfdi::correlation::{AveragedSpectra, WelchSink};
use ambfdi::diagnosis::active::active_trend;
use ambfdi::diagnosis::{Detector, diagnose, train_detector, window_msd};
use ambfdi::record::{ChannelMap, ReadOptions, Record};
use ambfdi::rig::Rig;
use ambfdi::simulation::{SampleSink, SimulationError, VecSink, View};
use ambfdi::study::StudyResult;

/// The command line as typed (program name shortened to `ambfdi`).
fn command_line() -> String {
    let mut v = vec!["ambfdi".to_string()];
    v.extend(std::env::args().skip(1));
    v.join(" ")
}

/// Keeps the first `limit` samples and averages the spectra of all (the report's view of a
/// record's samples, in bounded memory).
struct ReportSamples {
    limit: usize,
    kept: VecSink,
    spectra: WelchSink,
}

impl SampleSink for ReportSamples {
    fn accept(&mut self, k: u64, t: f64, y: &[f64]) -> Result<(), SimulationError> {
        if self.kept.t.len() < self.limit {
            self.kept.accept(k, t, y)?;
        }
        self.spectra.accept(k, t, y)
    }
}

/// Read the samples the report shows of a record (the only place the report reads samples): its
/// first `first` samples of `labels` for the signal figures, and the averaged spectra of those
/// channels over segments of `segment` samples at `rate_hz`, streamed (memory of one segment).
fn read_samples(
    data: &Path,
    map: Option<&ChannelMap>,
    labels: &[String],
    first: usize,
    segment: usize,
    rate_hz: f64,
) -> Result<(VecSink, AveragedSpectra)> {
    let mut sink = ReportSamples {
        limit: first.max(2),
        kept: VecSink::default(),
        spectra: WelchSink::new(labels.to_vec(), segment, rate_hz),
    };
    ambfdi::record::read_samples(data, map, Some(labels), &mut sink)?;
    Ok((sink.kept, sink.spectra.finish()))
}

/// The evidence window by window of a record read for a detector.
fn window_evidence(d: &Detector, record: &Record, view: View) -> Result<RecordEvidence> {
    let window_msd = if d.networks.is_empty() {
        Default::default()
    } else {
        window_msd(d, &record.evidence.windows)?
    };
    let active_trend = match (&d.active, &record.evidence.spectra) {
        (Some(ad), Some(s)) => {
            let period_s = ad.design.period as f64 / ad.design.rate_hz;
            let per = ((record.evidence.settings.window_s / period_s).round() as usize).max(3);
            active_trend(ad, s, view, per)?
        }
        _ => Vec::new(),
    };
    Ok(RecordEvidence {
        window_msd,
        active_trend,
        spectrum: None,
    })
}

/// Diagnose a record, compute its evidence window by window, and read its first samples and its
/// spectra at the bearings.
fn record_section(
    d: &Detector,
    rig: &Rig,
    data: &Path,
    options: &ReadOptions,
    settings: &ReportSettings,
) -> Result<RecordSection> {
    let record = read_record(d, data, options)?;
    let diagnosis = diagnose(d, &record)?;
    let mut evidence = window_evidence(d, &record, diagnosis.record.view)?;
    let rate = diagnosis.record.rate_hz;
    let name = data
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_else(|| data.display().to_string());
    let labels: Vec<String> = bearing_channels(rig)
        .into_iter()
        .flat_map(|(y, z)| [y, z])
        .collect();
    let have = ambfdi::record::read_header(data, options.map.as_ref())?.labels;
    let missing: Vec<&String> = labels.iter().filter(|l| !have.contains(l)).collect();
    let (trace, note) = if labels.is_empty() {
        (
            None,
            Some("The rig has no bearing: no signals shown.".to_string()),
        )
    } else if !missing.is_empty() {
        (
            None,
            Some(format!(
                "The record has no column {}: its signals and spectra are not shown.",
                missing
                    .iter()
                    .map(|s| s.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
        )
    } else {
        let first = (settings.signal_seconds * rate).round() as usize;
        let segment = ((settings.spectrum_segment_s * rate).round() as usize).max(8);
        let (kept, spectra) =
            read_samples(data, options.map.as_ref(), &labels, first, segment, rate)?;
        evidence.spectrum = (spectra.segments > 0).then_some(spectra);
        (
            Some(trace_from_sink(&format!("record {name}"), &labels, &kept)),
            None,
        )
    };
    Ok(RecordSection {
        name,
        diagnosis,
        trace,
        note,
        evidence,
    })
}

/// Build and write a report; prints where it went.
fn make_report(input: &ReportInput, out: &Path) -> Result<()> {
    let t0 = Instant::now();
    let pb = bar(3, "report");
    let report = build_report(input, &|_| pb.inc(1))?;
    pb.finish_and_clear();
    write_report(out, &report)
        .with_context(|| format!("writing the report into {}", out.display()))?;
    eprintln!(
        "wrote {} ({} bytes, self-contained) and its {} figures as SVG and PNG in {:.2} s",
        out.join("index.html").display(),
        report.html.len(),
        report.figures.len(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The report of a study (`reproduce --report DIR`).
pub fn study_report(cfg: &RigConfig, result: &StudyResult, out: &Path) -> Result<()> {
    let input = ReportInput {
        rig: &cfg.rig,
        rig_source: cfg.source_name.clone(),
        detector: &result.detector,
        study: Some(result),
        record: None,
        settings: ReportSettings {
            seed: result.settings.seed,
            noise_percent: Some(result.settings.noise_percent),
            view: result.settings.view,
            ..ReportSettings::default()
        },
        command: command_line(),
    };
    make_report(&input, out)
}

pub fn report_cmd(a: ReportArgs) -> Result<()> {
    super::guard::output_dir("--out", &a.out, &[])?;
    let view = view_option(&a.view)?;
    if a.window.is_some() && a.data.is_none() {
        bail!("--window applies to the record of --data, and there is none");
    }
    if let Some(p) = a.data.as_ref().filter(|p| !p.is_file()) {
        bail!("--data {}: no such file", p.display());
    }
    let (rig, rig_source, detector) = match &a.detector {
        Some(p) => {
            let d = load_detector(p)?;
            let cfg = match &a.config.config {
                Some(c) => {
                    let cfg = config::load(Some(c))?;
                    if cfg.rig.hash() != d.rig_hash {
                        bail!(
                            "the detector was trained for rig `{}` (hash {}), but {} describes `{}` (hash {}); train a detector for this rig or leave out --config",
                            d.rig_name,
                            d.rig_hash,
                            c.display(),
                            cfg.rig.name,
                            cfg.rig.hash()
                        );
                    }
                    (cfg.rig, cfg.source_name)
                }
                None => (d.rig.clone(), format!("the rig stored in {}", p.display())),
            };
            (cfg.0, cfg.1, d)
        }
        None => {
            let cfg = load(&a.config)?;
            let mut s = config::detector_settings(&cfg)?;
            s.training.seed = a.seed;
            s.training.network.lm.seed = a.seed;
            s.calibration.seed = a.seed;
            let total = (s.training.samples + s.training.validation_samples) as u64 + 3;
            let pb = bar(total, "train");
            let d = train_detector(&cfg.rig, &s, &|_| pb.inc(1))?;
            pb.finish_and_clear();
            (cfg.rig, cfg.source_name, d)
        }
    };
    let settings = ReportSettings {
        seed: a.seed,
        view: view.unwrap_or_default(),
        amplitude: if a.pk_pk {
            Amplitude::PeakPeak
        } else {
            Amplitude::ZeroPeak
        },
        ..ReportSettings::default()
    };
    let options = ReadOptions {
        view,
        window_s: window_option(a.window)?,
        speed_rpm: None,
        map: map_option(&a.map)?,
    };
    let record = match &a.data {
        Some(p) => Some(record_section(&detector, &rig, p, &options, &settings)?),
        None => None,
    };
    let input = ReportInput {
        rig: &rig,
        rig_source,
        detector: &detector,
        study: None,
        record,
        settings,
        command: command_line(),
    };
    make_report(&input, &a.out)
}
