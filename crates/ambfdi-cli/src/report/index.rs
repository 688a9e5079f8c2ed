//! The report page: one self-contained XHTML-style document (inline CSS and figures, no script,
//! no external URL) assembled from its sections. A record's report opens with the verdict and
//! what to do, then the evidence, then the machine; a study's with the rig.

use std::fmt::Write;

use crate::plot::Figure;

use super::ReportInput;
use super::figures::ModelData;
use super::html::{CSS, Page, escape, find};
use super::record::{evidence_section, verdict_section};
use super::sections::{
    detector_section, modes_section, rig_section, signals_section, study_section,
};

/// The whole page; `notes` say which figures were left out and why.
pub fn page(input: &ReportInput, data: &ModelData, figs: &[Figure], notes: &[String]) -> String {
    let mut pg = Page {
        o: String::new(),
        figure_no: 0,
    };
    let title = match &input.record {
        Some(r) => format!("ambfdi report: {} on {}", r.name, input.rig.name),
        None => format!("ambfdi report: {}", input.rig.name),
    };
    pg.raw("<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n");
    let _ = writeln!(pg.o, "<title>{}</title>", escape(&title));
    let _ = writeln!(pg.o, "<style>{CSS}</style>\n</head>\n<body>");
    pg.el("h1", &title);
    if let Some(r) = &input.record {
        verdict_section(&mut pg, r, input.detector);
    }
    let _ = writeln!(
        pg.o,
        "<p class=\"meta\">ambfdi {}, seed {}; made by <code>{}</code>. Rig from {}. Everything on this page is computed from the model, the detector{}; the page is self-contained (figures inline), so it can be mailed or attached to a ticket as it is.</p>",
        escape(env!("CARGO_PKG_VERSION")),
        input.settings.seed,
        escape(&input.command),
        escape(&input.rig_source),
        if input.record.is_some() {
            " and the record"
        } else {
            ""
        }
    );
    let signals = find(figs, "signals").is_some();
    let mut toc = Vec::new();
    if input.record.is_some() {
        toc.push(("verdict", "Verdict and what to do"));
        toc.push(("evidence", "The evidence"));
        if signals {
            toc.push(("signals", "Signals at the bearings"));
        }
        toc.push(("rig", "The rig"));
        toc.push(("stability", "Stability and modes"));
    } else {
        toc.push(("rig", "The rig"));
        toc.push(("stability", "Stability and modes"));
        if signals {
            toc.push(("signals", "Signals at the bearings"));
        }
    }
    toc.push(("detector", "The detector"));
    if input.study.is_some() {
        toc.push(("study", "The study: Tables 3-5"));
        toc.push(("account", "What reproduces, and why"));
    }
    toc.push(("about", "Software, seed and files"));
    pg.raw("<nav><ul>\n");
    for (id, text) in &toc {
        let _ = writeln!(pg.o, "<li><a href=\"#{id}\">{}</a></li>", escape(text));
    }
    pg.raw("</ul></nav>\n");
    if let Some(r) = &input.record {
        evidence_section(&mut pg, input, r, figs);
        signals_section(&mut pg, input, data, figs);
        rig_section(&mut pg, input);
    } else {
        rig_section(&mut pg, input);
    }
    modes_section(&mut pg, input, data, figs);
    if input.record.is_none() {
        signals_section(&mut pg, input, data, figs);
    }
    detector_section(&mut pg, input.detector, figs);
    if let Some(s) = input.study {
        study_section(&mut pg, s, figs);
    }
    pg.h2("about", "Software, seed and files");
    for n in notes {
        pg.p(&format!("Figure left out: {n}."));
    }
    pg.p(&format!(
        "ambfdi {} (detector written by ambfdi {}), seed {}. Figures: {}. Each is inline in this page as SVG, with a PNG copy of {} x {} pixels or taller as a download link; the same files are written beside this page. No network access is needed to view it.",
        env!("CARGO_PKG_VERSION"),
        input.detector.tool_version,
        input.settings.seed,
        figs.iter()
            .map(|f| f.name.as_str())
            .collect::<Vec<_>>()
            .join(", "),
        crate::plot::FIGURE_WIDTH,
        crate::plot::FIGURE_HEIGHT
    ));
    pg.raw("</body>\n</html>\n");
    pg.o
}
