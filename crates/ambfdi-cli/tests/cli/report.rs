//! The report: `reproduce --report` and `report` write a self-contained page (figures inline as
//! SVG, PNG copies as data URIs) and the figures beside it; every SVG is well-formed XML carrying
//! its axis labels, every PNG decodes at its size, the page parses, refers to no file or URL and
//! names every case of the study; a record's page opens with its verdict and what to do.
//! Failures are clear and leave no partial page.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crate::common::{assert_user_error, passive_detector, run, scratch, shared, stderr};
use ambfdi::study::paper;
use ambfdi_cli::plot;

/// The figures of a study's report, their size and the axis labels each must carry.
fn study_figures() -> Vec<(&'static str, (u32, u32), Vec<&'static str>)> {
    let std = (plot::FIGURE_WIDTH, plot::FIGURE_HEIGHT);
    vec![
        (
            "campbell",
            std,
            vec![
                plot::SPEED_LABEL,
                plot::FREQUENCY_LABEL,
                plot::DAMPING_LABEL,
                "forward whirl",
                "backward whirl",
                "1x",
                "2x",
                "operating band",
            ],
        ),
        ("modes", std, vec![plot::POSITION_LABEL, plot::SHAPE_LABEL]),
        (
            "unbalance",
            std,
            vec![
                plot::SPEED_LABEL,
                plot::AMPLITUDE_LABEL,
                plot::PHASE_LABEL,
                "y1",
                "z4",
            ],
        ),
        (
            "signals",
            std,
            vec![plot::TIME_LABEL, plot::DISPLACEMENT_LABEL],
        ),
        (
            "orbits",
            std,
            vec![plot::ORBIT_Y_LABEL, plot::ORBIT_Z_LABEL],
        ),
        (
            "spectra",
            std,
            vec![
                plot::SPECTRUM_FREQUENCY_LABEL,
                plot::AMPLITUDE_LABEL,
                "model: noise",
                "1x",
                "z4",
            ],
        ),
        (
            "signatures",
            std,
            vec![
                plot::FAULT_LABEL,
                plot::NETWORK_LABEL,
                plot::RATIO_LABEL,
                "true view",
            ],
        ),
        (
            "study_msd",
            (plot::FIGURE_WIDTH, plot::TALL_FIGURE_HEIGHT),
            vec![plot::MSD_LABEL, plot::CASE_LABEL, "threshold", "A1c", "A4c"],
        ),
    ]
}

/// One `reproduce --report` run shared by the tests (a few seconds).
fn study_report() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = shared("study-report").join("out/report");
        let o = run(&["reproduce", "--report", dir.to_str().unwrap()]);
        assert!(
            o.status.success(),
            "reproduce --report failed: {}",
            stderr(&o)
        );
        dir
    })
}

/// One detector trained for the tests that need one (a few seconds).
fn detector() -> &'static str {
    static PATH: OnceLock<String> = OnceLock::new();
    PATH.get_or_init(|| passive_detector().path.to_string_lossy().into_owned())
}

fn svg_texts(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text)
        .unwrap_or_else(|e| panic!("{} is not well-formed XML: {e}", path.display()));
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text().map(|t| t.trim().to_string()))
        .collect()
}

fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .unwrap_or_else(|e| panic!("{} does not decode: {e}", path.display()));
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    // Not a blank image: some pixels are dark (text, axes).
    assert!(buf.iter().any(|&b| b < 64), "{} is blank", path.display());
    (info.width, info.height)
}

fn check_figures(dir: &Path, figures: &[(&str, (u32, u32), Vec<&str>)]) {
    for (name, size, labels) in figures {
        let texts = svg_texts(&dir.join(format!("{name}.svg")));
        for l in labels {
            assert!(
                texts.iter().any(|t| t == l),
                "{name}.svg lacks the text {l:?}; it has {texts:?}"
            );
        }
        assert_eq!(
            png_size(&dir.join(format!("{name}.png"))),
            *size,
            "{name}.png"
        );
    }
}

/// Parse index.html as XML; check that it is self-contained (every figure inline as SVG, no
/// link or image to a file or URL but the PNG copies as data URIs, no script), that its anchors
/// resolve, and return its text content.
fn check_page(dir: &Path) -> String {
    let text = std::fs::read_to_string(dir.join("index.html")).unwrap();
    let opt = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..roxmltree::ParsingOptions::default()
    };
    let doc = roxmltree::Document::parse_with_options(&text, opt)
        .unwrap_or_else(|e| panic!("index.html does not parse: {e}"));
    assert_eq!(doc.root_element().tag_name().name(), "html");
    let mut ids = BTreeSet::new();
    let mut targets = Vec::new();
    for n in doc.descendants().filter(|n| n.is_element()) {
        assert_ne!(n.tag_name().name(), "script", "the page needs no script");
        assert_ne!(n.tag_name().name(), "img", "figures are inline, not images");
        if let Some(id) = n.attribute("id") {
            ids.insert(id.to_string());
        }
        for a in ["src", "href"] {
            if let Some(v) = n.attribute(a) {
                targets.push(v.to_string());
            }
        }
    }
    for t in &targets {
        if let Some(id) = t.strip_prefix('#') {
            assert!(ids.contains(id), "link to a missing anchor {t}");
            continue;
        }
        assert!(
            t.starts_with("data:image/png;base64,"),
            "the page refers to something outside it: {}",
            &t[..t.len().min(60)]
        );
    }
    // Every figure holds its SVG inline, with its frames and axis labels for the layout check.
    let figures: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("figure"))
        .collect();
    assert!(!figures.is_empty());
    for f in &figures {
        assert!(
            f.children().any(|c| c.tag_name().name() == "svg"),
            "{:?} has no inline SVG",
            f.attribute("id")
        );
        assert!(!f.attribute("data-frames").unwrap_or("").is_empty());
        let axes = f.attribute("data-axes").unwrap_or("");
        for a in axes
            .split('|')
            .filter(|a| !plot::CATEGORY_LABELS.contains(a))
        {
            assert!(
                a.contains('(') && a.ends_with(')'),
                "{:?}: axis label {a:?} has no unit",
                f.attribute("id")
            );
        }
    }
    doc.descendants()
        .filter(|n| n.is_text())
        .filter(|n| {
            n.ancestors()
                .all(|a| !a.has_tag_name("svg") && !a.has_tag_name("style"))
        })
        .filter_map(|n| n.text())
        .collect::<Vec<_>>()
        .join(" ")
}

#[test]
fn every_figure_of_the_study_report_is_valid_svg_and_png() {
    check_figures(study_report(), &study_figures());
}

#[test]
fn the_study_page_parses_links_files_beside_it_and_names_every_case() {
    let dir = study_report();
    let text = check_page(dir);
    let mut cases: Vec<&str> = vec!["healthy"];
    cases.extend(paper::TABLE4.iter().map(|(c, _)| *c));
    cases.extend(paper::TABLE5.iter().map(|(c, _)| *c));
    for c in cases {
        assert!(text.contains(c), "the page does not name the case {c}");
    }
    for noise in [
        "healthy, 10 % noise",
        "healthy, 20 % noise",
        "healthy, 30 % noise",
    ] {
        assert!(text.contains(noise), "the page lacks {noise}");
    }
    for must in [
        "The rig",
        "Stability and modes",
        "The detector",
        "What reproduces, and why",
        "sensor gain ks (V/m)",
        "held-out MSD (%)",
        env!("CARGO_PKG_VERSION"),
        "seed 1",
    ] {
        assert!(text.contains(must), "the page lacks {must:?}");
    }
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    for (name, _, _) in study_figures() {
        assert!(
            html.contains(&format!("<figure id=\"fig-{name}\"")),
            "the page does not show {name}"
        );
    }
    // Each caveat once: the blind spots every case shares are stated a single time.
    let caveat = "cannot see";
    let n = text.matches(caveat).count();
    assert!(n <= 2, "the caveat {caveat:?} appears {n} times");
    // Nothing but the report in the directory: no partial file left behind.
    for e in std::fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.ends_with(".partial"), "left behind: {name}");
    }
}

#[test]
fn a_report_of_a_record_diagnoses_it_and_shows_its_signals() {
    let dir = scratch("record-report");
    let data = dir.join("r.csv");
    let o = run(&[
        "simulate",
        "--duration",
        "2",
        "--noise",
        "30",
        "--fault",
        "sensor-gain:z1=16000",
        "--out",
        data.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.join("rep");
    let o = run(&[
        "report",
        "--detector",
        detector(),
        "--data",
        data.to_str().unwrap(),
        "--window",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut figs: Vec<_> = study_figures()
        .into_iter()
        .filter(|(n, _, _)| *n != "study_msd")
        .collect();
    figs.push((
        "record_msd",
        (plot::FIGURE_WIDTH, plot::TALL_FIGURE_HEIGHT),
        vec![plot::MSD_LABEL, "threshold", "A1c", "15.8"],
    ));
    figs.push((
        "record_trend",
        (plot::FIGURE_WIDTH, plot::FIGURE_HEIGHT),
        vec![plot::RECORD_TIME_LABEL, plot::WINDOW_MSD_LABEL, "A1c"],
    ));
    check_figures(&out, &figs);
    let text = check_page(&out);
    // The verdict first: before the evidence, the rig and the modes.
    let at = |s: &str| {
        text.find(s)
            .unwrap_or_else(|| panic!("the page lacks {s:?}"))
    };
    assert!(at("Verdict on r.csv: fault") < at("The evidence"));
    assert!(at("What to do") < at("The evidence"));
    assert!(at("The evidence") < at("Stability and modes"));
    assert!(
        text.contains("The z1 probe reads 84.2 % of its nominal 19000 V/m"),
        "what to do names the probe: {text}"
    );
    assert!(
        text.contains("sensor gain z1"),
        "the diagnosis names the fault"
    );
    // The same files through `detect`: the same diagnosis.
    let v: serde_json::Value = serde_json::from_slice(
        &run(&[
            "detect",
            "--detector",
            detector(),
            "--data",
            data.to_str().unwrap(),
            "--window",
            "1",
            "--json",
        ])
        .stdout,
    )
    .unwrap();
    let mut from_report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("diagnosis.json")).unwrap())
            .unwrap();
    // The report adds the per-window values; the rest is detect's document.
    let per_window = from_report
        .as_object_mut()
        .unwrap()
        .remove("per_window")
        .expect("diagnosis.json carries the per-window values");
    let windows = per_window["windows"].as_array().unwrap();
    assert_eq!(windows.len(), 2, "{per_window}");
    assert!(windows[0]["msd_percent"]["A1c"].as_f64().unwrap() > 10.0);
    assert_eq!(per_window["window_s"], 1.0);
    assert_eq!(from_report, v, "report and detect disagree");
    assert_eq!(v["status"], "fault", "{v}");
    assert!(
        !out.join("study_msd.svg").exists(),
        "no study without reproduce"
    );
    let signals = svg_texts(&out.join("signals.svg"));
    assert!(signals.iter().any(|t| t.starts_with("record r.csv")));
}

#[test]
fn a_report_without_a_detector_trains_one() {
    let dir = scratch("plain-report");
    let out = dir.join("rep");
    let o = run(&["report", "--seed", "3", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = check_page(&out);
    assert!(text.contains("seed 3"));
    assert!(
        text.contains("sensor-gain:z1=16000"),
        "the comparison fault is named"
    );
    assert!(out.join("campbell.png").is_file() && out.join("signatures.svg").is_file());
}

#[test]
fn bad_input_fails_clearly_and_leaves_no_page() {
    let dir = scratch("report-errors");
    let out = dir.join("rep");
    let o = run(&[
        "report",
        "--data",
        "/nonexistent/r.csv",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_user_error(&o, &["--data", "no such file"]);
    assert!(!out.join("index.html").exists());
    let o = run(&["report", "--window", "1", "--out", out.to_str().unwrap()]);
    assert_user_error(&o, &["--window"]);
    let bad = crate::common::write(&dir, "bad.json", "{\"format\": \"ambfdi-detector\"");
    let o = run(&["report", "--detector", &bad, "--out", out.to_str().unwrap()]);
    assert_user_error(&o, &["corrupt"]);
    let o = run(&[
        "report",
        "--view",
        "sideways",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_user_error(&o, &["--view"]);
    let file = crate::common::write(&dir, "plain-file", "x");
    let o = run(&["reproduce", "--report", &format!("{file}/sub")]);
    assert_user_error(&o, &["--report"]);
}

#[test]
fn a_failed_write_leaves_no_index_html() {
    let dir = scratch("report-fail");
    let out = dir.join("rep");
    std::fs::create_dir_all(out.join("campbell.svg")).unwrap();
    std::fs::write(out.join("index.html"), "old").unwrap();
    let o = run(&[
        "report",
        "--detector",
        detector(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_user_error(&o, &["campbell.svg"]);
    assert!(
        !out.join("index.html").exists(),
        "an index.html survived the failure"
    );
    for e in std::fs::read_dir(&out).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.ends_with(".partial"), "left behind: {name}");
    }
}

#[test]
fn the_readme_shows_a_figure_that_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let section = readme
        .split("\n## ")
        .find(|s| s.starts_with("Report"))
        .expect("a Report section in the README");
    let start = section.find("![").expect("an image in the Report section");
    let rest = &section[start..];
    let open = rest.find("](").unwrap() + 2;
    let close = rest[open..].find(')').unwrap() + open;
    let path = root.join(&rest[open..close]);
    assert_eq!(png_size(&path), (plot::FIGURE_WIDTH, plot::FIGURE_HEIGHT));
    assert!(std::fs::metadata(&path).unwrap().len() < 200_000);
}
