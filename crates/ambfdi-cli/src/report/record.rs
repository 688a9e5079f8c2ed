//! The record's part of the page, first on it: the verdict with the faults, their estimates and
//! intervals against nominal, what to do, the caveats once; then the evidence: the networks' MSD,
//! the trends over the record, the test-signal fits and the spectra.

use std::fmt::Write;

use crate::plot::Figure;
use ambfdi::diagnosis::{Detector, Diagnosis, Status};

use super::advice::{advice, headline, nominal, share};
use super::html::{Cell, Page, escape, find, n, num, t};
use super::{RecordSection, ReportInput};

/// The caveats of a diagnosis in one paragraph: the fault kinds it cannot rule out (with their
/// remedies), the record's data problems (when it was still diagnosed) and the notes.
pub(super) fn caveats(d: &Diagnosis) -> Vec<String> {
    let mut out = Vec::new();
    if !d.blind_spots.is_empty() {
        let kinds: Vec<&str> = d.blind_spots.iter().map(|b| b.kind.words()).collect();
        out.push(format!(
            "The residuals in use cannot see {} faults at any location, so this verdict does not rule them out.",
            kinds.join(" or ")
        ));
    }
    if d.status != Status::Unusable {
        out.extend(d.data_problems.iter().map(|p| format!("Data: {p}.")));
    }
    for note in &d.notes {
        let s = note.to_string();
        let mut c = s.chars();
        if let Some(first) = c.next() {
            out.push(format!("{}{}.", first.to_uppercase(), c.as_str()));
        }
    }
    out
}

fn status_class(s: Status) -> &'static str {
    match s {
        Status::Healthy => "healthy",
        Status::Fault | Status::Ambiguous => "alarm",
        _ => "noverdict",
    }
}

/// The verdict, first on a record's page.
pub(super) fn verdict_section(pg: &mut Page, r: &RecordSection, d: &Detector) {
    let dg = &r.diagnosis;
    let rec = &dg.record;
    let _ = writeln!(
        pg.o,
        "<section class=\"verdict {}\">\n<h2 id=\"verdict\">Verdict on {}: {}</h2>",
        status_class(dg.status),
        escape(&r.name),
        escape(dg.status.name())
    );
    let _ = writeln!(
        pg.o,
        "<p class=\"headline\">{}</p>",
        escape(&headline(dg, d))
    );
    let faults = dg.candidates();
    if !faults.is_empty() {
        let rows: Vec<Vec<Cell>> = faults
            .iter()
            .map(|f| {
                let e = f.estimate;
                let unit = f.kind.unit().symbol();
                vec![
                    t(f.kind.words()),
                    t(f.location.to_string()),
                    e.map(|e| n(e.value, 5)).unwrap_or_else(|| t("-")),
                    e.map(|e| {
                        t(format!(
                            "{} - {}",
                            num(e.interval[0], 5),
                            num(e.interval[1], 5)
                        ))
                    })
                    .unwrap_or_else(|| t("-")),
                    nominal(d, f).map(|v| n(v, 5)).unwrap_or_else(|| t("-")),
                    t(share(d, f).unwrap_or_else(|| "-".into())),
                    t(if unit.is_empty() { "-" } else { unit }),
                    t(e.map(|e| format!("{:?}", e.source).to_lowercase())
                        .unwrap_or_else(|| "-".into())),
                ]
            })
            .collect();
        pg.table(
            &[
                "fault",
                "at",
                "estimate",
                "95 % interval",
                "nominal",
                "of nominal",
                "unit",
                "evidence",
            ],
            &rows,
        );
    }
    pg.el("h3", "What to do");
    pg.raw("<ol class=\"todo\">\n");
    for a in advice(dg, d) {
        pg.el("li", &a);
    }
    pg.raw("</ol>\n");
    for c in caveats(dg) {
        let _ = writeln!(pg.o, "<p class=\"caveat\">{}</p>", escape(&c));
    }
    pg.p(&format!(
        "Record {}: {} samples at {} Hz ({} s), {} window{} of {} s ({} samples left over), {} view, diagnosed at {} rpm.",
        r.name,
        rec.samples,
        num(rec.rate_hz, 5),
        num(rec.samples as f64 / rec.rate_hz, 4),
        rec.windows,
        if rec.windows == 1 { "" } else { "s" },
        num(rec.window_s, 3),
        rec.leftover_samples,
        rec.view.name(),
        num(rec.speed_rpm, 5)
    ));
    pg.raw("</section>\n");
}

/// The evidence behind the verdict.
pub(super) fn evidence_section(
    pg: &mut Page,
    input: &ReportInput,
    r: &RecordSection,
    figs: &[Figure],
) {
    let d = &r.diagnosis;
    pg.h2("evidence", "The evidence");
    if let Some(p) = &d.passive {
        pg.el("h3", "Passive residuals (the networks)");
        let rows: Vec<Vec<Cell>> = p
            .msd
            .iter()
            .map(|(nw, m)| {
                let th = p.thresholds.get(nw).copied().unwrap_or(f64::NAN);
                let per = r.evidence.window_msd.get(nw);
                let range = per
                    .map(|v| {
                        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
                        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                        format!("{} - {}", num(lo, 3), num(hi, 3))
                    })
                    .unwrap_or_else(|| "-".into());
                vec![
                    t(nw.clone()),
                    Cell {
                        hit: *m > th,
                        ..n(*m, 4)
                    },
                    n(th, 3),
                    n(m / th, 3),
                    t(range),
                    n(p.level.get(nw).copied().unwrap_or(f64::NAN), 3),
                ]
            })
            .collect();
        pg.table(
            &[
                "network",
                "MSD (%)",
                "threshold (%)",
                "MSD / threshold (-)",
                "per window, min - max (%)",
                "level variant (%)",
            ],
            &rows,
        );
        if let Some(f) = find(figs, "record_msd") {
            pg.figure(f, "MSD (%) of every network for the whole record, labelled, with each network's threshold (scaled to the window length) as a black mark, on a log scale.");
        }
    }
    if let Some(a) = &d.active {
        pg.el("h3", "Active residuals (the test signals)");
        pg.p(&a.to_string());
        let ci = |e: &ambfdi::residual::active::Estimate| {
            t(format!(
                "{} - {}",
                num(e.value - 1.96 * e.sd, 5),
                num(e.value + 1.96 * e.sd, 5)
            ))
        };
        let rows: Vec<Vec<Cell>> = a
            .axes
            .iter()
            .map(|x| {
                vec![
                    t(x.axis.label()),
                    n(x.fit.ks.value, 5),
                    ci(&x.fit.ks),
                    n(x.fit.bias_current.value, 4),
                    ci(&x.fit.bias_current),
                    x.fit.kp.map(|k| n(k.value, 4)).unwrap_or_else(|| t("-")),
                    t(if x.kinds.is_empty() {
                        "healthy".to_string()
                    } else {
                        x.kinds
                            .iter()
                            .map(|k| k.words())
                            .collect::<Vec<_>>()
                            .join(" or ")
                    }),
                ]
            })
            .collect();
        pg.table(
            &[
                "axis",
                "sensor gain (V/m)",
                "95 % interval (V/m)",
                "bias current (A)",
                "95 % interval (A)",
                "amplifier gain (A/V)",
                "test-signal finding",
            ],
            &rows,
        );
    }
    if let Some(f) = find(figs, "record_trend") {
        pg.figure(f, &format!(
            "The evidence over the record. Passive: the MSD of each network in each {} s window alone (dots at the window centres; pooled, they give the record's MSD), its threshold dashed; a single window scatters more than the pooled value. Active: the test-signal estimates of consecutive blocks of whole periods, each block fitted alone, as deviations from nominal with 95 % intervals, the decision tolerances dashed. A steady fault sits at one level; a drift or a step shows here first.",
            num(d.record.window_s, 3)
        ));
    }
    spectra_figure(pg, input, figs);
    if let Some(note) = &r.note {
        pg.p(note);
    }
}

/// The spectra figure with its caption (the record's evidence, or the model's alone).
pub(super) fn spectra_figure(pg: &mut Page, input: &ReportInput, figs: &[Figure]) {
    let Some(f) = find(figs, "spectra") else {
        return;
    };
    let s = &input.settings;
    let rate = input.detector.calibration.rate_hz;
    let seg = (s.spectrum_segment_s * rate).round();
    let record = input
        .record
        .as_ref()
        .and_then(|r| r.evidence.spectrum.as_ref());
    let averaged = match record {
        Some(sp) => format!(
            "The record's spectrum (blue) averages {} Hann-windowed segments of {} s overlapping by half (Welch; resolution {} Hz, equivalent noise bandwidth {} Hz); each bin reads the {} amplitude of a sinusoid centred on it. ",
            sp.segments,
            num(seg / rate, 3),
            num(sp.resolution_hz(), 3),
            num(sp.enbw_hz(), 3),
            s.amplitude.name()
        ),
        None => String::new(),
    };
    pg.figure(f, &format!(
        "Amplitude spectra ({}, um) of the displacements at the bearings. {}The healthy model's prediction: the noise response (dashed: its PSD from the closed loop's transfer function from the noise forces, read in a bin of {} Hz resolution), the unbalance line at 1x (ring) and, with test signals, their lines (orange dots). Dotted: the orders of the running speed (1x, 2x, ...). A fault shows as the record departing from the model: a line higher or lower than predicted, a floor raised in a band.",
        s.amplitude.name(),
        averaged,
        num(rate / seg, 3)
    ));
}
