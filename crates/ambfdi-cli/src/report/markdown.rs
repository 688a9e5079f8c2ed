//! The study as plain-text tables (terminal) and Markdown (files).

use std::fmt::Write;

use ambfdi::diagnosis::{DiagnosedFault, Diagnosis, Status};
use ambfdi::study::{CaseResult, StudyResult, paper};

/// A fault in a few words: `sensor-gain z1 (16000 V/m)`.
fn fault_words(f: &DiagnosedFault) -> String {
    match f.estimate {
        Some(e) => {
            let d = e.unit.decimals();
            format!(
                "{} {} ({:.d$} {})",
                f.kind.name(),
                f.location,
                e.value,
                e.unit
            )
        }
        None => format!("{} {}", f.kind.name(), f.location),
    }
}

/// A row's diagnosis in a few words.
pub(crate) fn status(r: &CaseResult) -> String {
    let d = &r.diagnosis;
    match d.status {
        Status::Fault => d
            .faults
            .iter()
            .map(fault_words)
            .collect::<Vec<_>>()
            .join(" + "),
        Status::Ambiguous => format!(
            "ambiguous: {}",
            d.hypotheses
                .iter()
                .map(|h| h
                    .faults
                    .iter()
                    .map(|f| f.key())
                    .collect::<Vec<_>>()
                    .join("+"))
                .collect::<Vec<_>>()
                .join(" | ")
        ),
        other => other.name().to_string(),
    }
}

/// The title of a table of the study.
pub(crate) fn title(table: &str) -> &'static str {
    match table {
        "table3" => "Table 3: healthy, white noise 10/20/30 %",
        "table4" => "Table 4: sensor-gain faults, 3000 rpm, 30 % noise",
        _ => "Table 5: bias-current faults, 3000 rpm, 30 % noise",
    }
}

/// A row's label (the noise for Table 3, the case otherwise).
pub(crate) fn row_label(r: &CaseResult) -> String {
    if r.table == "table3" {
        format!("healthy, {} % noise", r.noise_percent)
    } else {
        r.case.clone()
    }
}

/// The tables for a terminal: ours and the paper's MSD side by side, with each row's diagnosis.
pub fn study_table_text(s: &StudyResult) -> String {
    let mut o = String::new();
    for (table, rows) in [
        ("table3", &s.table3),
        ("table4", &s.table4),
        ("table5", &s.table5),
    ] {
        let _ = writeln!(o, "{}  (MSD %, ours / paper)", title(table));
        let _ = write!(o, "  {:<32}", "case");
        for n in paper::NETWORKS {
            let _ = write!(o, " {n:>15}");
        }
        let _ = writeln!(o, "  diagnosis");
        for r in rows.iter() {
            let _ = write!(o, "  {:<32}", row_label(r));
            for n in paper::NETWORKS {
                let ours = r.msd.get(n).copied().unwrap_or(f64::NAN);
                let theirs = r.paper.get(n).copied().unwrap_or(f64::NAN);
                let _ = write!(o, " {:>7.3}/{:<7.2}", ours, theirs);
            }
            let _ = writeln!(o, "  {}", status(r));
        }
        let _ = writeln!(o);
    }
    if let Some(a) = &s.active {
        let _ = writeln!(
            o,
            "Tables 4 and 5 under active diagnosis (test signals on {}, beyond the paper)",
            a.design
                .signals
                .iter()
                .map(|x| x.axis.label())
                .collect::<Vec<_>>()
                .join(", ")
        );
        let _ = writeln!(
            o,
            "  {:<32} {:<10} {:<10}  active diagnosis (95 % intervals)",
            "case", "passive", "active"
        );
        for r in &a.rows {
            let _ = writeln!(
                o,
                "  {:<32} {:<10} {:<10}  {}",
                r.case,
                r.passive_status.name(),
                r.diagnosis.status.name(),
                active_faults(&r.diagnosis)
            );
        }
        let _ = writeln!(o);
    }
    o
}

/// The faults of a diagnosis with estimates and intervals (every hypothesis's), or `healthy`.
pub fn active_faults(d: &Diagnosis) -> String {
    let c = d.candidates();
    if c.is_empty() {
        return "healthy".into();
    }
    c.iter()
        .map(|f| match f.estimate {
            Some(e) => {
                let d = e.unit.decimals();
                format!(
                    "{} {}: {:.d$} {} [{:.d$}, {:.d$}]",
                    f.kind.name(),
                    f.location,
                    e.value,
                    e.unit,
                    e.interval[0],
                    e.interval[1]
                )
            }
            None => format!("{} {}", f.kind.name(), f.location),
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// The whole study as Markdown.
pub fn study_markdown(s: &StudyResult) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "# ambfdi reproduce: Silva & Pederiva, Tables 3-5\n");
    let _ = writeln!(
        o,
        "ambfdi {}, seed {}, {} windows of {} s per case, {} view.\n",
        s.version,
        s.settings.seed,
        s.settings.windows,
        s.settings.window_s,
        s.settings.view.name()
    );
    for (table, rows) in [
        ("table3", &s.table3),
        ("table4", &s.table4),
        ("table5", &s.table5),
    ] {
        let _ = writeln!(o, "## {}\n", title(table));
        let _ = write!(o, "| case |");
        for n in paper::NETWORKS {
            let _ = write!(o, " {n} ours | {n} paper |");
        }
        let _ = writeln!(o, " diagnosis |");
        let _ = write!(o, "|---|");
        for _ in paper::NETWORKS {
            let _ = write!(o, "---:|---:|");
        }
        let _ = writeln!(o, "---|");
        for r in rows.iter() {
            let _ = write!(o, "| {} |", row_label(r));
            for n in paper::NETWORKS {
                let _ = write!(
                    o,
                    " {:.3} | {:.3} |",
                    r.msd.get(n).copied().unwrap_or(f64::NAN),
                    r.paper.get(n).copied().unwrap_or(f64::NAN)
                );
            }
            let _ = writeln!(o, " {} |", status(r));
        }
        let _ = writeln!(o);
    }
    if let Some(a) = &s.active {
        let _ = writeln!(
            o,
            "## Tables 4 and 5 under active diagnosis (beyond the paper)\n"
        );
        let _ = writeln!(
            o,
            "| case | passive (paper's method) | active | estimates (95 % intervals) |"
        );
        let _ = writeln!(o, "|---|---|---|---|");
        for r in &a.rows {
            let _ = writeln!(
                o,
                "| {} | {:?} | {:?} | {} |",
                r.case,
                r.passive_status,
                r.diagnosis.status,
                active_faults(&r.diagnosis)
            );
        }
        let _ = writeln!(o);
    }
    let _ = writeln!(o, "## Thresholds (%)\n");
    let _ = writeln!(o, "| network | threshold |");
    let _ = writeln!(o, "|---|---:|");
    for (n, t) in &s.detector.calibration.thresholds {
        let _ = writeln!(o, "| {n} | {t:.3} |");
    }
    let _ = writeln!(o, "\n## What reproduces, and why\n");
    for a in &s.account {
        let _ = writeln!(o, "- {a}");
    }
    let _ = writeln!(o, "\n## Diagnoses\n");
    for r in s.rows() {
        let _ = writeln!(o, "- **{}**: {}", row_label(r), r.diagnosis);
    }
    o
}
