//! `commission`: the machine's healthy state from its own healthy records, written into a
//! commissioned detector (the domain logic is `ambfdi::diagnosis::commission`).

use anyhow::{Context, Result, bail};
use serde_json::json;

use super::args::CommissionArgs;
use super::detector::{load_detector, read_record};
use super::guard;
use super::options::{map_option, speed_option, view_option};
use super::output::json_text;
use ambfdi::diagnosis::{CommissionSettings, Commissioning, commission};
use ambfdi::record::{ReadOptions, write_atomic};

pub fn commission_cmd(a: CommissionArgs) -> Result<()> {
    let mut inputs: Vec<(&str, &std::path::Path)> = vec![("--detector", a.detector.as_path())];
    inputs.extend(a.data.iter().map(|p| ("--data", p.as_path())));
    if let Some(c) = &a.config {
        inputs.push(("--config", c.as_path()));
    }
    guard::output_file("--out", &a.out, false, &inputs)?;
    if let Some(r) = &a.rig_out {
        guard::output_file("--rig-out", r, false, &inputs)?;
        if a.fit.is_none() {
            bail!("--rig-out writes the rig that --fit updates; give --fit too");
        }
        if a.config.is_none() {
            bail!("--rig-out needs --config RIG.toml, the rig file the detector was trained from");
        }
    }
    let d = load_detector(&a.detector)?;
    let rig_text = match &a.config {
        Some(c) => {
            let text =
                std::fs::read_to_string(c).with_context(|| format!("reading {}", c.display()))?;
            let cfg = ambfdi::config::parse(&text, &c.display().to_string())?;
            if cfg.rig.hash() != d.rig_hash {
                bail!(
                    "{} describes rig `{}` (hash {}), the detector was trained for `{}` (hash {})",
                    c.display(),
                    cfg.rig.name,
                    cfg.rig.hash(),
                    d.rig_name,
                    d.rig_hash
                );
            }
            Some(text)
        }
        None => None,
    };
    let mut settings = CommissionSettings::default();
    if let Some(f) = &a.fit {
        settings.fit = ambfdi::diagnosis::FitParameter::parse_list(f, &d.rig)?;
        if d.active.is_none() {
            bail!(
                "--fit fits the model to the test-signal lines; the detector has no test signals (train with --inject)"
            );
        }
    }
    let options = ReadOptions {
        view: view_option(&a.view)?,
        window_s: None,
        speed_rpm: speed_option(a.speed)?,
        map: map_option(&a.map)?,
    };
    let t0 = std::time::Instant::now();
    let mut records = Vec::new();
    for p in &a.data {
        records.push(read_record(&d, p, &options)?.evidence);
    }
    if records.is_empty() {
        bail!("commission needs at least one --data record");
    }
    let c = commission(&d, &records, &settings)
        .with_context(|| format!("commissioning {}", a.detector.display()))?;
    let seconds = t0.elapsed().as_secs_f64();
    write_atomic(&a.out, c.detector.to_json().as_bytes())
        .with_context(|| format!("writing {}", a.out.display()))?;
    if let (Some(out), Some(text), Some(u)) = (&a.rig_out, &rig_text, &c.update) {
        let name = a
            .config
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_default();
        let updated = ambfdi::config::updated_rig_file(text, &name, u)?;
        write_atomic(out, updated.as_bytes())
            .with_context(|| format!("writing {}", out.display()))?;
    }
    for w in &c.warnings {
        eprintln!("{w}");
    }
    if a.json {
        print!("{}", json_text(&commission_json(&c, &a.out)));
    } else {
        print!("{}", summary(&c, &a.out, seconds));
    }
    Ok(())
}

/// The baseline, the thresholds and the warnings as JSON.
fn commission_json(c: &Commissioning, out: &std::path::Path) -> serde_json::Value {
    json!({
        "detector": out.display().to_string(),
        "records": c.records,
        "baseline": c.baseline,
        "rig": c.update.as_ref().map(|u| json!({
            "parameters": u.parameters,
            "chi2_before": u.chi2_before,
            "chi2_after": u.chi2_after,
            "residuals": u.residuals,
            "iterations": u.iterations,
        })),
        "thresholds": c.thresholds,
        "warnings": c.warnings,
    })
}

/// The human summary.
fn summary(c: &Commissioning, out: &std::path::Path, seconds: f64) -> String {
    let mut s = format!(
        "commissioned on {} healthy record(s) in {seconds:.2} s -> {}\n",
        c.records,
        out.display()
    );
    if !c.baseline.is_empty() {
        s.push_str(&format!(
            "{:<5} {:<15} {:>14} {:>31} {:>12}  unit\n",
            "axis", "parameter", "estimate", "95 % interval", "model"
        ));
        for e in &c.baseline {
            s.push_str(&format!(
                "{:<5} {:<15} {:>14.6e} [{:>13.6e}, {:>13.6e}] {:>12}  {}\n",
                e.axis,
                e.parameter,
                e.estimate,
                e.interval[0],
                e.interval[1],
                e.nominal.map(|v| format!("{v:.6e}")).unwrap_or("-".into()),
                e.unit
            ));
        }
    }
    if let Some(u) = &c.update {
        s.push_str(&format!(
            "model updating: whitened plant-row chi-square per residual {:.3} -> {:.3} ({} residuals, {} iterations)\n",
            u.chi2_before, u.chi2_after, u.residuals, u.iterations
        ));
        for p in &u.parameters {
            s.push_str(&format!(
                "  {:<16} {:>13.6e} +- {:>10.3e} {} (model {:.6e}, {:+.2} %)\n",
                p.name,
                p.value,
                p.sd,
                p.unit,
                p.nominal,
                100.0 * (p.value / p.nominal - 1.0)
            ));
        }
    }
    for (n, t) in &c.thresholds {
        s.push_str(&format!("threshold {n}: {t:.3} %\n"));
    }
    if c.warnings.is_empty() {
        s.push_str("no warnings: the records agree with the model within physical tolerance\n");
    } else {
        s.push_str(&format!("{} WARNING(S): see above\n", c.warnings.len()));
    }
    s
}
