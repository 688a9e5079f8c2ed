//! `train`, `equations` and `detect`.

use std::path::Path;

use anyhow::{Context, Result, bail};
use serde_json::json;

use super::args::{DetectArgs, EquationsArgs, TrainArgs};
use super::model::load;
use super::output::json_text;
use super::progress::bar;
use super::signals::view_arg;
use ambfdi::bearing::AxisId;
use ambfdi::correlation::WindowedCorrelation;
use ambfdi::diagnosis::{
    Detection, Detector, Stage, WindowValues, channel_labels, channel_pairs, detect, train_detector,
};
use ambfdi::record::{read_csv, write_atomic};
use ambfdi::residual::{AxisEquations, MeasurementSet, Status, paper_networks, quantity_label};

pub fn train_cmd(a: TrainArgs) -> Result<()> {
    let cfg = load(&a.config)?;
    let mut s = ambfdi::config::detector_settings(&cfg)?;
    if let Some(seed) = a.seed {
        s.training.seed = seed;
        s.training.network.lm.seed = seed;
        s.calibration.seed = seed;
    }
    if let Some(n) = a.samples {
        if n < 10 {
            bail!("--samples {n}: at least 10 training samples are needed");
        }
        s.training.samples = n;
    }
    if !a.inject.inject.is_empty() || a.inject.inject_level.is_some() {
        s.injection =
            ambfdi::config::injection_settings(&cfg, &a.inject.inject, a.inject.inject_level)?;
        if s.injection.is_none() {
            bail!("--inject-level needs --inject AXES or an [injection] table in the rig file");
        }
    }
    let total = (s.training.samples + s.training.validation_samples) as u64 + 3;
    let pb = bar(total, "train");
    let d = train_detector(&cfg.rig, &cfg.text, &s, &|stage| {
        let _ = stage == Stage::Samples;
        pb.inc(1);
    })?;
    pb.finish_and_clear();
    write_atomic(&a.out, d.to_json().as_bytes())
        .with_context(|| format!("writing {}", a.out.display()))?;
    if a.json {
        let v = json!({
            "detector": a.out.display().to_string(),
            "seconds": d.training_seconds,
            "networks": d.networks.iter().map(|n| json!({
                "name": n.spec.name,
                "inputs": n.spec.inputs.iter().map(|c| c.to_string()).collect::<Vec<_>>(),
                "output": n.spec.output.to_string(),
                "mse": n.report.mse,
                "iterations": n.report.iterations,
                "termination": n.report.termination,
                "seconds": n.report.seconds,
                "validation_msd_percent": n.report.validation_msd_percent,
                "linear_validation_msd_percent": n.report.linear_validation_msd_percent,
                "threshold_percent": d.calibration.thresholds.get(&n.spec.name),
            })).collect::<Vec<_>>(),
        });
        print!("{}", json_text(&v));
        return Ok(());
    }
    println!(
        "trained {} networks on {} analytic samples of the healthy {} (seed {}) in {:.2} s; wrote {}",
        d.networks.len(),
        d.training.samples,
        d.rig_name,
        d.training.seed,
        d.training_seconds,
        a.out.display()
    );
    println!(
        "{:<6} {:>10} {:>5} {:<15} {:>8} {:>10} {:>10} {:>9}  inputs -> output",
        "net", "norm. MSE", "iter", "termination", "time s", "held-out%", "linear%", "thresh%"
    );
    for n in &d.networks {
        println!(
            "{:<6} {:>10.3e} {:>5} {:<15} {:>8.3} {:>10.4} {:>10.2e} {:>9.3}  {} -> {}",
            n.spec.name,
            n.report.mse,
            n.report.iterations,
            format!("{:?}", n.report.termination),
            n.report.seconds,
            n.report.validation_msd_percent,
            n.report.linear_validation_msd_percent,
            d.calibration
                .thresholds
                .get(&n.spec.name)
                .copied()
                .unwrap_or(f64::NAN),
            n.spec
                .inputs
                .iter()
                .map(|c| c.to_string())
                .collect::<Vec<_>>()
                .join(" "),
            n.spec.output
        );
    }
    for t in &d.signatures {
        let kinds: Vec<&str> = t.invisible_kinds().iter().map(|k| k.name()).collect();
        println!(
            "{} view: {} of {} candidate faults have a signature; invisible kinds: {}",
            t.view.name(),
            t.entries.iter().filter(|e| !e.responds.is_empty()).count(),
            t.entries.len(),
            if kinds.is_empty() {
                "none".to_string()
            } else {
                kinds.join(", ")
            }
        );
    }
    Ok(())
}

pub fn equations_cmd(a: EquationsArgs) -> Result<()> {
    let cfg = load(&a.config)?;
    let cl = cfg.rig.closed_loop()?;
    let s = ambfdi::config::detector_settings(&cfg)?;
    let ms = MeasurementSet::default_for(&cl, &s.measured_extra);
    let axes: Vec<AxisId> = match &a.axis {
        None => cfg.rig.amb_axes(),
        Some(l) => {
            let ax = AxisId::parse(l)
                .with_context(|| format!("--axis {l}: expected an axis such as z1"))?;
            if !cfg.rig.amb_axes().contains(&ax) {
                bail!(
                    "--axis {l}: not an AMB axis of this rig (AMB axes: {})",
                    cfg.rig
                        .amb_axes()
                        .iter()
                        .map(|a| a.label())
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
            vec![ax]
        }
    };
    let mut all = Vec::new();
    for ax in axes {
        let eqs = AxisEquations::derive(&cl, ax, &ms)?;
        let nets = paper_networks(&eqs, &cl);
        if a.json {
            let eq_json: Vec<serde_json::Value> = eqs
                .all()
                .map(|e| {
                    json!({
                        "name": e.name,
                        "row": cl.state_labels()[e.entry.0],
                        "column": cl.state_labels()[e.entry.1],
                        "terms": e.terms.iter().map(|t| json!({
                            "coefficient": t.coefficient,
                            "term": quantity_label(t.quantity, cl.state_labels(), cl.dof_labels()),
                            "status": t.status,
                        })).collect::<Vec<_>>(),
                    })
                })
                .collect();
            all.push(json!({
                "axis": ax.label(),
                "equations": eq_json,
                "networks": nets.iter().map(|n| json!({
                    "name": n.name,
                    "inputs": n.inputs.iter().map(|c| c.to_string()).collect::<Vec<_>>(),
                    "output": n.output.to_string(),
                })).collect::<Vec<_>>(),
            }));
            continue;
        }
        println!(
            "axis {ax}: rows of A P + P A^T + B S + S^T B^T + B W B^T = 0 multiplied by diag(I, M, I)"
        );
        for e in eqs.all() {
            println!(
                "\n  {} (entry ({}, {})):",
                e.name,
                cl.state_labels()[e.entry.0],
                cl.state_labels()[e.entry.1]
            );
            for t in &e.terms {
                let tag = match t.status {
                    Status::Measured => "measured",
                    Status::Unmeasured => "unmeasured",
                    Status::Vanishes => "zero at zero lag",
                };
                println!(
                    "    {:>+15.6e}  {:<24} {}",
                    t.coefficient,
                    quantity_label(t.quantity, cl.state_labels(), cl.dof_labels()),
                    tag
                );
            }
            println!("    = 0");
        }
        println!("\n  networks (paper Table 1):");
        for n in &nets {
            println!(
                "    {:<5} {} -> {}",
                n.name,
                n.inputs
                    .iter()
                    .map(|c| c.to_string())
                    .collect::<Vec<_>>()
                    .join(" "),
                n.output
            );
        }
        println!();
    }
    if a.json {
        print!("{}", json_text(&serde_json::Value::Array(all)));
    } else {
        println!("measured: {}", ms.labels.join(", "));
        println!(
            "E[f_q x]: unbalance force with a state (not measured); W: white-noise intensity."
        );
    }
    Ok(())
}

/// Load and check a detector file.
pub fn load_detector(path: &Path) -> Result<Detector> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read detector {}", path.display()))?;
    Detector::from_json(&text).with_context(|| format!("{}", path.display()))
}

/// A record read for a detector: its windows, and its line spectra when the detector has an
/// active part and the record carries the injected signals.
pub struct Record {
    /// Windowed correlations.
    pub values: WindowValues,
    /// Samples after the last whole window.
    pub leftover: u64,
    /// Line spectra for active diagnosis.
    pub spectra: Option<ambfdi::correlation::LineSpectra>,
    /// Why there are no spectra (the detector is passive, or the record lacks channels).
    pub active_note: Option<String>,
}

/// Read a CSV record for a detector.
pub fn read_record(d: &Detector, data: &Path, window_s: f64) -> Result<Record> {
    let corrs = d.correlations();
    let mut labels = channel_labels(&corrs);
    let rate = d.calibration.rate_hz;
    let window = (window_s * rate).round() as u64;
    if window < 2 {
        bail!("--window {window_s} s is shorter than two samples at {rate} Hz");
    }
    let header = ambfdi::record::read_csv_header(data)?;
    let active_note = None;
    let active = match &d.active {
        None => None,
        Some(ad) => {
            let missing: Vec<String> = ad
                .required_channels()
                .into_iter()
                .filter(|c| !header.contains(c))
                .collect();
            if missing.is_empty() {
                for c in ad.channels() {
                    if header.contains(&c) && !labels.contains(&c) {
                        labels.push(c);
                    }
                }
                Some(ad)
            } else {
                bail!(
                    "{}: the detector was trained with test signals on {} (its networks expect them), but the record lacks {}; record with the test signals on (ambfdi simulate --inject ...) or train a detector without them",
                    data.display(),
                    ad.design
                        .signals
                        .iter()
                        .map(|s| s.axis.label())
                        .collect::<Vec<_>>()
                        .join(", "),
                    missing.join(", ")
                );
            }
        }
    };
    let pairs = channel_pairs(&labels, &corrs)?;
    let mut acc = WindowedCorrelation::new(labels.clone(), pairs, window)?;
    let rig = ambfdi::config::parse(&d.rig_toml, "detector rig")?.rig;
    let mut spec_sink = active.map(|ad| ad.sink(labels.clone(), rig.speed));
    let info = match spec_sink.as_mut() {
        Some(s) => {
            let mut fan = ambfdi::simulation::FanOut(vec![&mut acc, s]);
            read_csv(data, Some(&labels), &mut fan)?
        }
        None => read_csv(data, Some(&labels), &mut acc)?,
    };
    if ((info.rate_hz - rate) / rate).abs() > 1e-6 {
        bail!(
            "{}: sample rate {} Hz does not match the detector's {} Hz (it was calibrated at that rate)",
            data.display(),
            info.rate_hz,
            rate
        );
    }
    acc.finish();
    if acc.windows.is_empty() {
        bail!(
            "{}: {} samples ({:.3} s) are too little data for one window of {} s",
            data.display(),
            info.samples,
            info.samples as f64 / info.rate_hz,
            window_s
        );
    }
    Ok(Record {
        values: WindowValues {
            correlations: corrs,
            rows: acc.windows.iter().map(|w| w.values.clone()).collect(),
        },
        leftover: acc.leftover,
        spectra: spec_sink.map(|s| s.finish()),
        active_note,
    })
}

/// Windowed correlations of a CSV record for a detector.
pub fn windows_from_csv(
    d: &Detector,
    data: &Path,
    window_s: f64,
) -> Result<(WindowValues, u64, f64)> {
    let r = read_record(d, data, window_s)?;
    Ok((r.values, r.leftover, d.calibration.rate_hz))
}

pub fn detect_cmd(a: DetectArgs) -> Result<()> {
    let d = load_detector(&a.detector)?;
    let view = view_arg(&a.view)?;
    if let Some(c) = &a.config {
        let cfg = ambfdi::config::load(Some(c))?;
        if cfg.rig.hash() != d.rig_hash {
            bail!(
                "the detector was trained for rig `{}` (hash {}), but {} describes `{}` (hash {}); train a detector for this rig",
                d.rig_name,
                d.rig_hash,
                c.display(),
                cfg.rig.name,
                cfg.rig.hash()
            );
        }
    }
    let meta = ambfdi::record::metadata_path(&a.data);
    let meta_view = std::fs::read_to_string(&meta)
        .ok()
        .and_then(|text| serde_json::from_str::<serde_json::Value>(&text).ok())
        .and_then(|m| m.get("view").and_then(|v| v.as_str()).map(String::from));
    if let Some(v) = meta_view.filter(|v| v != view.name()) {
        eprintln!(
            "note: {} says the record is in the {v} view; diagnosing it in the {} view as asked",
            meta.display(),
            view.name()
        );
    }
    let window_s = match a.window {
        None => d.calibration.window_s,
        Some(w) if w.is_finite() && w > 0.0 => w,
        Some(w) => bail!("--window {w}: the window must be a positive duration (s)"),
    };
    let record = read_record(&d, &a.data, window_s)?;
    let leftover = record.leftover;
    let mut det: Detection = detect(&d, &record.values, view, window_s)?;
    let mut active_json = serde_json::Value::Null;
    if let (Some(ad), Some(spec)) = (&d.active, &record.spectra) {
        let act = ambfdi::diagnosis::active::diagnose_active(ad, spec, view)?;
        let injected: Vec<ambfdi::bearing::AxisId> =
            ad.design.signals.iter().map(|s| s.axis).collect();
        det.diagnosis = ambfdi::diagnosis::active::combine(&det.diagnosis, &act, &injected);
        active_json = serde_json::to_value(&act)?;
    }
    if let Some(n) = &record.active_note {
        eprintln!("note: {n}");
    }
    if a.json {
        let v = json!({
            "msd": det.msd,
            "level": det.level,
            "thresholds": det.thresholds,
            "diagnosis": det.diagnosis,
            "view": view.name(),
            "windows": det.windows,
            "window_s": window_s,
            "leftover_samples": leftover,
            "active": active_json,
        });
        print!("{}", json_text(&v));
        return Ok(());
    }
    println!(
        "{}: {} windows of {} s ({} samples left over), {} view",
        a.data.display(),
        det.windows,
        window_s,
        leftover,
        view.name()
    );
    println!(
        "{:<6} {:>10} {:>11} {:>10}",
        "net", "MSD %", "threshold %", "level %"
    );
    for (n, m) in &det.msd {
        let over = if *m > det.thresholds[n] {
            "  EXCEEDED"
        } else {
            ""
        };
        println!(
            "{:<6} {:>10.4} {:>11.3} {:>10.3}{over}",
            n, m, det.thresholds[n], det.level[n]
        );
    }
    println!("\n{}", det.diagnosis.text);
    Ok(())
}
