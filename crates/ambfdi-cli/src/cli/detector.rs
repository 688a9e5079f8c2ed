//! `train`, `equations` and `detect`.

use std::path::Path;

use anyhow::{Context, Result, bail};
use serde_json::json;

use super::args::{DetectArgs, EquationsArgs, TrainArgs};
use super::guard;
use super::model::load;
use super::options::{map_option, speed_option, view_option, window_option};
use super::output::{diagnosis_json, json_text};
use super::progress::bar;
use super::rig_check::{check_tables, check_training};
use ambfdi::bearing::AxisId;
use ambfdi::diagnosis::{Detector, Stage, diagnose, train_detector};
use ambfdi::record::{ReadOptions, Record, write_atomic};
use ambfdi::residual::{AxisEquations, MeasurementSet, Status, paper_networks, quantity_label};

pub fn train_cmd(a: TrainArgs) -> Result<()> {
    let stream = ambfdi::record::is_stdout(&a.out);
    if stream && a.json {
        bail!(
            "--out - and --json both write to standard output; give --out a file, or leave out --json"
        );
    }
    guard::output_file("--out", &a.out, true, &guard::config_inputs(&a.config))?;
    let cfg = load(&a.config)?;
    let mut s = check_tables(&cfg)?;
    if let Some(seed) = a.seed {
        s.training.seed = seed;
        s.training.network.lm.seed = seed;
        s.calibration.seed = seed;
    }
    if let Some(n) = a.samples {
        let max = ambfdi::residual::MAX_TRAINING_SAMPLES as u64;
        if !(10..=max).contains(&n) {
            bail!(
                "--samples {n}: give 10 to {max} training samples (each is a Lyapunov solve of the closed loop)"
            );
        }
        s.training.samples = n as usize;
    }
    if !a.inject.inject.is_empty() || a.inject.inject_level.is_some() {
        s.injection =
            ambfdi::config::injection_settings(&cfg, &a.inject.inject, a.inject.inject_level)?;
        if s.injection.is_none() {
            bail!("--inject-level needs --inject AXES or an [injection] table in the rig file");
        }
    }
    // Everything training builds before its first sample: a rig file `rig check` calls valid is
    // one this accepts, and the reverse.
    check_training(&cfg, &s)?;
    let total = (s.training.samples + s.training.validation_samples) as u64 + 3;
    let pb = bar(total, "train");
    let t0 = std::time::Instant::now();
    let d = train_detector(&cfg.rig, &s, &|stage| {
        let _ = stage == Stage::Samples;
        pb.inc(1);
    })
    .with_context(|| cfg.source_name.clone())?;
    pb.finish_and_clear();
    let seconds = t0.elapsed().as_secs_f64();
    write_atomic(&a.out, d.to_json().as_bytes())
        .with_context(|| format!("writing {}", a.out.display()))?;
    if a.json {
        print!("{}", json_text(&train_json(&d, &a.out)));
    } else if stream {
        eprint!("{}", train_summary(&d, &a.out));
    } else {
        print!("{}", train_summary(&d, &a.out));
    }
    eprintln!("trained in {seconds:.2} s");
    Ok(())
}

/// The trained networks as JSON.
fn train_json(d: &Detector, out: &Path) -> serde_json::Value {
    json!({
        "detector": out.display().to_string(),
        "networks": d.networks.iter().map(|n| json!({
            "name": n.spec.name,
            "inputs": n.spec.inputs.iter().map(|c| c.to_string()).collect::<Vec<_>>(),
            "output": n.spec.output.to_string(),
            "mse": n.report.mse,
            "iterations": n.report.iterations,
            "termination": n.report.termination,
            "validation_msd_percent": n.report.validation_msd_percent,
            "linear_validation_msd_percent": n.report.linear_validation_msd_percent,
            "threshold_percent": d.calibration.thresholds.get(&n.spec.name),
        })).collect::<Vec<_>>(),
    })
}

/// The trained networks and signatures as text.
fn train_summary(d: &Detector, out: &Path) -> String {
    use std::fmt::Write as _;
    let mut t = String::new();
    let _ = writeln!(
        t,
        "trained {} networks on {} analytic samples of the healthy {} (seed {}); wrote {}",
        d.networks.len(),
        d.training.samples,
        d.rig_name,
        d.training.seed,
        if ambfdi::record::is_stdout(out) {
            "the detector to standard output".to_string()
        } else {
            out.display().to_string()
        }
    );
    let _ = writeln!(
        t,
        "{:<6} {:>10} {:>5} {:<15} {:>10} {:>10} {:>9}  inputs -> output",
        "net", "norm. MSE", "iter", "termination", "held-out%", "linear%", "thresh%"
    );
    for n in &d.networks {
        let _ = writeln!(
            t,
            "{:<6} {:>10.3e} {:>5} {:<15} {:>10.4} {:>10.2e} {:>9.3}  {} -> {}",
            n.spec.name,
            n.report.mse,
            n.report.iterations,
            format!("{:?}", n.report.termination),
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
    for sig in &d.signatures {
        let kinds: Vec<&str> = sig.invisible_kinds().iter().map(|k| k.name()).collect();
        let _ = writeln!(
            t,
            "{} view: {} of {} candidate faults have a signature; invisible kinds: {}",
            sig.view.name(),
            sig.entries
                .iter()
                .filter(|e| !e.responds.is_empty())
                .count(),
            sig.entries.len(),
            if kinds.is_empty() {
                "none".to_string()
            } else {
                kinds.join(", ")
            }
        );
    }
    t
}

pub fn equations_cmd(a: EquationsArgs) -> Result<()> {
    let cfg = load(&a.config)?;
    let cl = cfg
        .rig
        .closed_loop()
        .with_context(|| cfg.source_name.clone())?;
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
    use std::io::Read;
    /// A detector of the largest rig is a few MB.
    const MAX_DETECTOR_BYTES: u64 = 64 << 20;
    let mut text = String::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_DETECTOR_BYTES + 1).read_to_string(&mut text))
        .with_context(|| format!("cannot read detector {}", path.display()))?;
    if text.len() as u64 > MAX_DETECTOR_BYTES {
        bail!(
            "detector {}: more than {} MiB, not a detector file",
            path.display(),
            MAX_DETECTOR_BYTES >> 20
        );
    }
    Detector::from_json(&text).with_context(|| format!("{}", path.display()))
}

/// Read a record for a detector, printing how it was read to stderr.
pub fn read_record(d: &Detector, data: &Path, options: &ReadOptions) -> Result<Record> {
    let record = Record::read(data, d, options)?;
    for n in &record.notes {
        eprintln!("note: {n}");
    }
    Ok(record)
}

/// The exit code of a verdict for `detect --exit-status` (errors exit 2).
pub fn exit_code(s: ambfdi::diagnosis::Status) -> u8 {
    use ambfdi::diagnosis::Status as S;
    match s {
        S::Healthy => 0,
        S::Fault => 1,
        S::Ambiguous => 3,
        S::Inconclusive => 4,
        S::OutOfEnvelope => 5,
        S::Unusable => 6,
    }
}

pub fn detect_cmd(a: DetectArgs) -> Result<u8> {
    let d = load_detector(&a.detector)?;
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
    let options = ReadOptions {
        view: view_option(&a.view)?,
        window_s: window_option(a.window)?,
        speed_rpm: speed_option(a.speed)?,
        map: map_option(&a.map)?,
    };
    let record = read_record(&d, &a.data, &options)?;
    let diagnosis = diagnose(&d, &record)?;
    let code = if a.exit_status {
        exit_code(diagnosis.status)
    } else {
        0
    };
    if a.json {
        print!("{}", json_text(&diagnosis_json(&diagnosis)));
        return Ok(code);
    }
    let r = &diagnosis.record;
    println!(
        "{}: {} windows of {} s ({} samples left over), {} view, {:.0} rpm",
        a.data.display(),
        r.windows,
        r.window_s,
        r.leftover_samples,
        r.view.name(),
        r.speed_rpm
    );
    if let Some(p) = &diagnosis.passive {
        println!(
            "{:<6} {:>10} {:>11} {:>10}",
            "net", "MSD %", "threshold %", "level %"
        );
        for (n, m) in &p.msd {
            let over = if *m > p.thresholds[n] {
                "  EXCEEDED"
            } else {
                ""
            };
            println!(
                "{:<6} {:>10.4} {:>11.3} {:>10.3}{over}",
                n, m, p.thresholds[n], p.level[n]
            );
        }
    }
    if let Some(act) = &diagnosis.active {
        println!("{act}");
    }
    println!("\n{diagnosis}");
    Ok(code)
}
