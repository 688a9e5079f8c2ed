//! The report in a real browser: `scripts/render_page.sh` renders the page with headless Chromium
//! (Debian's package) and checks every figure by the SVG's own text bounding boxes: no text
//! outside the figure, across the edge of a plotting frame or over another text, and every axis
//! label drawn (each with its unit, checked here from the page). Skips, with a note, where
//! Chromium is not installed; CI installs it.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::{active_detector, run, scratch, stderr};
use ambfdi_cli::plot;

fn chromium() -> bool {
    Command::new("sh")
        .args(["-c", "command -v chromium"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
}

fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/render_page.sh")
}

/// Render a report directory; the exit code and the check's lines.
fn render(dir: &Path) -> (Option<i32>, Vec<String>) {
    let shot = dir.join("screenshot.png");
    let o = Command::new("sh")
        .arg(script())
        .arg(dir)
        .arg(&shot)
        .arg("1400x1800")
        .output()
        .expect("sh runs");
    let lines = String::from_utf8_lossy(&o.stdout)
        .lines()
        .filter(|l| l.starts_with("OK ") || l.starts_with("FAIL "))
        .map(String::from)
        .collect();
    (o.status.code(), lines)
}

/// Every figure of a page passes, and every axis label that is not categorical ends with a unit.
fn check_report(dir: &Path) {
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    let figures = html.matches("<figure id=").count();
    let (code, lines) = render(dir);
    let fails: Vec<&String> = lines.iter().filter(|l| l.starts_with("FAIL")).collect();
    assert!(fails.is_empty(), "{}:\n{}", dir.display(), lines.join("\n"));
    assert_eq!(code, Some(0), "{lines:?}");
    assert_eq!(lines.len(), figures, "one line per figure: {lines:?}");
    for part in html.split("data-axes=\"").skip(1) {
        let axes = &part[..part.find('"').unwrap()];
        for a in axes
            .split('|')
            .filter(|a| !plot::CATEGORY_LABELS.contains(a))
        {
            let a = a.replace("&#39;", "'");
            assert!(
                a.ends_with(')') && a.contains(" ("),
                "axis label {a:?} lacks a unit"
            );
        }
    }
    let shot = std::fs::read(dir.join("screenshot.png")).unwrap();
    assert_eq!(&shot[..8], b"\x89PNG\r\n\x1a\n", "the screenshot is a PNG");
}

#[test]
fn the_pages_figures_keep_their_text_clear_of_the_frames_in_chromium() {
    if !chromium() {
        println!(
            "note: chromium is not installed; the browser check is skipped (apt-get install -y chromium)"
        );
        return;
    }
    let dir = scratch("browser");
    let det = &active_detector().path;
    let data = dir.join("r.csv");
    let o = run(&[
        "simulate",
        "--duration",
        "4",
        "--inject",
        "z1,z4",
        "--fault",
        "bias-current:z4=0.25",
        "--out",
        data.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let record = dir.join("record");
    let o = run(&[
        "report",
        "--detector",
        det.to_str().unwrap(),
        "--data",
        data.to_str().unwrap(),
        "--window",
        "1",
        "--out",
        record.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    check_report(&record);
    let study = dir.join("study");
    let o = run(&[
        "reproduce",
        "--windows",
        "2",
        "--report",
        study.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    check_report(&study);
}

/// The check finds what it looks for: a label across a frame's edge, a label outside the figure
/// and two labels on each other fail.
#[test]
fn the_browser_check_catches_text_across_a_frame() {
    if !chromium() {
        println!("note: chromium is not installed; the browser check is skipped");
        return;
    }
    let dir = scratch("browser-bad");
    let page = r##"<!DOCTYPE html>
<html xmlns="http://www.w3.org/1999/xhtml"><head><meta charset="utf-8"/><title>t</title></head><body>
<figure id="fig-bad" data-frames="100,100,300,300" data-axes="Time (s)">
<svg width="400" height="400" viewBox="0 0 400 400" xmlns="http://www.w3.org/2000/svg">
<rect x="100" y="100" width="200" height="200" fill="none" stroke="#000"/>
<text x="280" y="150" font-family="DejaVu Sans" font-size="16">across the edge</text>
<text x="150" y="390" font-family="DejaVu Sans" font-size="16">Time (s)</text>
<text x="380" y="20" font-family="DejaVu Sans" font-size="16">outside</text>
<text x="120" y="200" font-family="DejaVu Sans" font-size="16">one</text>
<text x="125" y="202" font-family="DejaVu Sans" font-size="16">two</text>
</svg></figure>
</body></html>
"##;
    std::fs::write(dir.join("index.html"), page).unwrap();
    let (code, lines) = render(&dir);
    assert_eq!(code, Some(1), "{lines:?}");
    let all = lines.join("\n");
    assert!(
        all.contains("\"across the edge\"") && all.contains("crosses the frame"),
        "{all}"
    );
    assert!(
        all.contains("\"outside\"") && all.contains("leaves the figure"),
        "{all}"
    );
    assert!(all.contains("overlap"), "{all}");
    assert!(!all.contains("\"Time (s)\" is not drawn"), "{all}");
}
