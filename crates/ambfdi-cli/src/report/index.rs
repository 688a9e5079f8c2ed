//! The report page: one XHTML-style document (inline CSS, no script, no external URL) assembled
//! from its sections, linking the figures beside it.

use std::fmt::Write;

use crate::plot::Figure;

use super::ReportInput;
use super::figures::ModelData;
use super::html::{CSS, Page, escape, find};
use super::sections::{
    detector_section, modes_section, record_section, rig_section, signals_section, study_section,
};

/// The whole page; `notes` say which figures were left out and why.
pub fn page(input: &ReportInput, data: &ModelData, figs: &[Figure], notes: &[String]) -> String {
    let mut pg = Page {
        o: String::new(),
        figure_no: 0,
    };
    let title = format!("ambfdi report: {}", input.rig.name);
    pg.raw("<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n");
    let _ = writeln!(pg.o, "<title>{}</title>", escape(&title));
    let _ = writeln!(pg.o, "<style>{CSS}</style>\n</head>\n<body>");
    pg.el("h1", &title);
    let _ = writeln!(
        pg.o,
        "<p class=\"meta\">ambfdi {}, seed {}; made by <code>{}</code>. Rig from {}. Everything on this page is computed from the model and the detector; the figures are SVG files beside this page, with PNG copies.</p>",
        escape(env!("CARGO_PKG_VERSION")),
        input.settings.seed,
        escape(&input.command),
        escape(&input.rig_source)
    );
    let mut toc = vec![("rig", "The rig"), ("stability", "Stability and modes")];
    if find(figs, "signals").is_some() {
        toc.push(("signals", "Signals at the bearings"));
    }
    toc.push(("detector", "The detector"));
    if input.study.is_some() {
        toc.push(("study", "The study: Tables 3-5"));
        toc.push(("account", "What reproduces, and why"));
    }
    if input.record.is_some() {
        toc.push(("record", "Diagnosis of the record"));
    }
    toc.push(("about", "Software, seed and files"));
    pg.raw("<nav><ul>\n");
    for (id, text) in &toc {
        let _ = writeln!(pg.o, "<li><a href=\"#{id}\">{}</a></li>", escape(text));
    }
    pg.raw("</ul></nav>\n");
    rig_section(&mut pg, input);
    modes_section(&mut pg, input, data, figs);
    signals_section(&mut pg, input, data, figs);
    detector_section(&mut pg, input.detector, figs);
    if let Some(s) = input.study {
        study_section(&mut pg, s, figs);
    }
    if let Some(r) = &input.record {
        record_section(&mut pg, r, figs);
    }
    pg.h2("about", "Software, seed and files");
    for n in notes {
        pg.p(&format!("Figure left out: {n}."));
    }
    pg.p(&format!(
        "ambfdi {} (detector written by ambfdi {}), seed {}. Figures: {}. Each is an SVG file beside this page, with a PNG copy of {} x {} pixels or taller; no network access is needed to view the page.",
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
