//! `reproduce`: the paper's study on the embedded rig.

use anyhow::{Context, Result};
use serde_json::json;

use super::args::ReproduceArgs;
use super::output::{diagnosis_json, json_text};
use super::progress::bar;
use crate::report::{study_markdown, study_table_text};
use ambfdi::config;
use ambfdi::record::write_atomic;
use ambfdi::study::{CaseResult, MAX_WINDOWS, StudySettings, run_study};

fn row_json(r: &CaseResult) -> serde_json::Value {
    let mut v = json!({
        "case": r.case,
        "noise_percent": r.noise_percent,
        "msd": r.msd,
        "paper": r.paper,
        "level": r.level,
        "msd_all": r.msd_all,
        "seed": r.seed,
        "diagnosis": diagnosis_json(&r.diagnosis),
    });
    if r.table == "table3" {
        v.as_object_mut().map(|o| o.remove("case"));
    }
    v
}

pub fn reproduce_cmd(a: ReproduceArgs) -> Result<()> {
    super::guard::no_config(
        "reproduce",
        a.config.as_deref(),
        "the study sets the paper's published values beside ours, and they belong to the embedded reference rig; run train, simulate and detect with --config for your rig",
    )?;
    if !(2..=MAX_WINDOWS).contains(&a.windows) {
        anyhow::bail!(
            "--windows {}: give 2 to {MAX_WINDOWS} windows per case (each case simulates that many windows of 4 s)",
            a.windows
        );
    }
    if let Some(dir) = &a.report {
        super::guard::output_dir("--report", dir, &[])?;
    }
    if let Some(dir) = &a.out {
        super::guard::output_dir("--out", dir, &[])?;
    }
    if let Some(p) = &a.save_detector {
        super::guard::output_file("--save-detector", p, true, &[])?;
    }
    let cfg = config::load(None)?;
    let ds = config::detector_settings(&cfg)?;
    let settings = StudySettings {
        seed: a.seed,
        windows: a.windows,
        ..StudySettings::default()
    };
    let pb = bar(21, "reproduce");
    let t0 = std::time::Instant::now();
    let result = run_study(&cfg.rig, &ds, &settings, &|_| pb.inc(1))?;
    pb.finish_and_clear();
    let seconds = t0.elapsed().as_secs_f64();
    let v = json!({
        "tool": "ambfdi",
        "version": result.version,
        "seed": result.settings.seed,
        "windows": result.settings.windows,
        "window_s": result.settings.window_s,
        "view": result.settings.view.name(),
        "thresholds": result.detector.calibration.thresholds,
        "tables": {
            "table3": result.table3.iter().map(row_json).collect::<Vec<_>>(),
            "table4": result.table4.iter().map(row_json).collect::<Vec<_>>(),
            "table5": result.table5.iter().map(row_json).collect::<Vec<_>>(),
        },
        "account": result.account,
        "active": result.active.as_ref().map(|a| json!({
            "axes": a.design.signals.iter().map(|s| s.axis.label()).collect::<Vec<_>>(),
            "added_rms_m": a.design.added_rms_total,
            "command_rms_v": a.design.command_rms,
            "current_rms_a": a.design.current_rms,
            "rows": a.rows.iter().map(|r| json!({
                "table": r.table,
                "case": r.case,
                "passive_status": r.passive_status,
                "diagnosis": diagnosis_json(&r.diagnosis),
                "estimate_error_percent": r.estimate_error_percent,
            })).collect::<Vec<_>>(),
        })),
    });
    if let Some(dir) = &a.out {
        let created = !dir.exists();
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let written =
            write_atomic(&dir.join("reproduce.json"), json_text(&v).as_bytes()).and_then(|()| {
                write_atomic(
                    &dir.join("reproduce.md"),
                    study_markdown(&result).as_bytes(),
                )
            });
        if written.is_err() && created {
            let _ = std::fs::remove_file(dir.join("reproduce.json"));
            let _ = std::fs::remove_dir(dir);
        }
        written?;
    }
    if let Some(p) = &a.save_detector {
        write_atomic(p, result.detector.to_json().as_bytes())?;
    }
    if let Some(dir) = &a.report {
        super::report::study_report(&cfg, &result, dir)?;
    }
    if a.json {
        print!("{}", json_text(&v));
        eprintln!("whole study {seconds:.2} s");
        return Ok(());
    }
    println!(
        "ambfdi {} reproduce: Silva & Pederiva, Tables 3-5, on the embedded reference rig (seed {}, {} windows of {} s per case, {} view)\n",
        result.version,
        result.settings.seed,
        result.settings.windows,
        result.settings.window_s,
        result.settings.view.name()
    );
    print!("{}", study_table_text(&result));
    println!("What reproduces, and why:");
    for line in &result.account {
        println!("  - {line}");
    }
    if let Some(d) = &a.out {
        println!("\nwrote {}/reproduce.md and reproduce.json", d.display());
    }
    eprintln!("whole study {seconds:.2} s");
    Ok(())
}
