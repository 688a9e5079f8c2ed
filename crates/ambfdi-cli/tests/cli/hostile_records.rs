//! Hostile and broken records (issue defects 2 and 6): a record that is dead, non-finite,
//! saturated or implausible for the rig is never called healthy (text, JSON, HTML); a record of
//! another rig is said to be so; and a fuzz-like property: no generated record makes `detect`
//! crash, and none whose read channels were broken is called healthy.

use crate::common::*;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Generated records tried by [`generated_records_never_crash_detect`].
const RECORD_CASES: usize = 40;

/// The window the records are read with (s): short records keep the tests fast.
const WINDOW: &str = "0.5";

/// A detector trained on the reference rig (few samples: the tests only need its channels).
fn detector() -> &'static PathBuf {
    static P: OnceLock<PathBuf> = OnceLock::new();
    P.get_or_init(|| {
        let dir = shared("hostile-detector");
        let p = dir.join("d.json");
        let o = run(&["train", "--samples", "10", "--out", p.to_str().unwrap()]);
        assert!(o.status.success(), "{}", stderr(&o));
        p
    })
}

/// A healthy record of 1 s, as text.
fn healthy() -> &'static String {
    static T: OnceLock<String> = OnceLock::new();
    T.get_or_init(|| {
        let dir = shared("hostile-healthy");
        let p = dir.join("h.csv");
        let o = run(&["simulate", "--duration", "1", "--out", p.to_str().unwrap()]);
        assert!(o.status.success(), "{}", stderr(&o));
        std::fs::read_to_string(p).unwrap()
    })
}

/// Rewrite the columns of a record whose label satisfies `pick` with `f(row, value)`.
fn edited(text: &str, pick: impl Fn(&str) -> bool, f: impl Fn(usize, &str) -> String) -> String {
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let cols: Vec<bool> = header.split(',').map(|l| l != "t" && pick(l)).collect();
    let mut out = format!("{header}\n");
    for (r, l) in lines.enumerate() {
        let row: Vec<String> = l
            .split(',')
            .enumerate()
            .map(|(c, v)| {
                if cols.get(c) == Some(&true) {
                    f(r, v)
                } else {
                    v.to_string()
                }
            })
            .collect();
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

fn detect(record: &Path, json: bool) -> std::process::Output {
    let mut args = vec![
        "detect",
        "--detector",
        detector().to_str().unwrap(),
        "--data",
        record.to_str().unwrap(),
        "--window",
        WINDOW,
    ];
    if json {
        args.push("--json");
    }
    run(&args)
}

/// Assert a record is not called healthy, in text and JSON: an error or another status.
fn not_healthy(dir: &Path, name: &str, text: &str) {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    let o = detect(&p, true);
    assert_no_crash(&o, name);
    if o.status.success() {
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        assert_ne!(v["status"], "healthy", "{name}: {}", v["text"]);
        let o = detect(&p, false);
        assert!(o.status.success());
        let out = stdout(&o);
        assert!(
            !out.contains("Healthy") && !out.contains("healthy:"),
            "{name}: {out}"
        );
    } else {
        assert_clean_message(&o, name);
        assert!(stderr(&o).contains(name), "{name}: {}", stderr(&o));
    }
}

#[test]
fn broken_records_are_never_healthy() {
    let dir = scratch("broken-records");
    let h = healthy();
    let zero = |_: usize, _: &str| "0".to_string();
    not_healthy(&dir, "all-zero.csv", &edited(h, |_| true, zero));
    not_healthy(
        &dir,
        "axis-zero.csv",
        &edited(h, |l| l.ends_with("z1"), zero),
    );
    not_healthy(
        &dir,
        "constant.csv",
        &edited(h, |l| l == "z4", |_, _| "1e-5".into()),
    );
    let huge = |r: usize, v: &str| {
        if r == 700 {
            "1e308".into()
        } else {
            v.to_string()
        }
    };
    not_healthy(&dir, "one-huge.csv", &edited(h, |l| l == "z1", huge));
    let inf = |r: usize, v: &str| if r == 5 { "inf".into() } else { v.to_string() };
    not_healthy(&dir, "one-inf.csv", &edited(h, |l| l == "y4", inf));
    let nan = |r: usize, v: &str| {
        if r == 9000 {
            "NaN".into()
        } else {
            v.to_string()
        }
    };
    not_healthy(&dir, "one-nan.csv", &edited(h, |l| l == "z1", nan));
    let mm = |_: usize, v: &str| format!("{:e}", 1000.0 * v.parse::<f64>().unwrap());
    not_healthy(&dir, "millimetres.csv", &edited(h, |l| l == "z4", mm));
    let clip = |_: usize, v: &str| format!("{:e}", v.parse::<f64>().unwrap().clamp(-2e-6, 2e-6));
    not_healthy(
        &dir,
        "saturated.csv",
        &edited(h, |l| l == "z1" || l == "y1", clip),
    );
    // The healthy record itself is healthy: the checks above are not blind refusals.
    let p = dir.join("healthy.csv");
    std::fs::write(&p, h).unwrap();
    let o = detect(&p, true);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["status"], "healthy", "{}", v["text"]);
}

#[test]
fn a_broken_record_is_not_healthy_in_the_report_either() {
    let dir = scratch("broken-report");
    let p = dir.join("zero.csv");
    std::fs::write(&p, edited(healthy(), |_| true, |_, _| "0".into())).unwrap();
    let out = dir.join("report");
    let o = run(&[
        "report",
        "--detector",
        detector().to_str().unwrap(),
        "--data",
        p.to_str().unwrap(),
        "--window",
        WINDOW,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_no_crash(&o, "report");
    if o.status.success() {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("diagnosis.json")).unwrap())
                .unwrap();
        assert_ne!(v["status"], "healthy");
        let html = std::fs::read_to_string(out.join("index.html")).unwrap();
        assert!(!html.contains(">Healthy<"), "the page calls it healthy");
    }
}

#[test]
fn a_record_of_another_rig_is_said_to_be_so() {
    let dir = scratch("other-rig");
    let rig = write(
        &dir,
        "other.toml",
        &default_rig().replace("speed_rpm = 3000.0", "speed_rpm = 3100.0"),
    );
    let p = dir.join("other.csv");
    let o = run(&[
        "simulate",
        "--config",
        &rig,
        "--duration",
        "1",
        "--out",
        p.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = detect(&p, true);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("note: the record's sidecar says it was simulated on rig")
            && err.contains("hash"),
        "{err}"
    );
    // With --config, the detector is checked against the rig file: another rig is an error.
    let o = run(&[
        "detect",
        "--detector",
        detector().to_str().unwrap(),
        "--data",
        p.to_str().unwrap(),
        "--config",
        &rig,
    ]);
    assert_user_error(&o, &["other.toml", "train a detector for this rig"]);
}

/// Hostile cells.
const CELLS: [&str; 12] = [
    "nan", "inf", "-inf", "1e308", "-1e308", "", "abc", "0x10", "1e-320", "1,2", "\"3\"", "--1",
];

/// Cells that make a channel non-finite or implausible wherever they are.
const BREAKING: [&str; 5] = ["nan", "inf", "-inf", "1e308", "-1e308"];

/// The channels the detector reads (those it has an expected RMS for).
fn read_channels() -> Vec<String> {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(detector()).unwrap()).unwrap();
    v["expected_rms"]
        .as_object()
        .expect("the detector's expected RMS")
        .keys()
        .cloned()
        .collect()
}

/// A record with one to three hostile edits, and whether an edit broke a channel the detector
/// reads (a breaking cell, or a whole column replaced).
fn generated_record(rng: &mut Rng, text: &str, read: &[String]) -> (String, bool) {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let labels: Vec<String> = lines[0].split(',').map(String::from).collect();
    let width = labels.len();
    let mut broken = false;
    for _ in 0..1 + rng.below(3) {
        let r = 1 + rng.below(lines.len() - 1);
        match rng.below(8) {
            0 | 1 => {
                let mut cells: Vec<String> = lines[r].split(',').map(String::from).collect();
                let c = 1 + rng.below(width - 1);
                let v = *rng.pick(&CELLS);
                if c < cells.len() {
                    broken |= BREAKING.contains(&v) && read.contains(&labels[c]);
                    cells[c] = v.to_string();
                }
                lines[r] = cells.join(",");
            }
            2 => {
                let l = lines[r].clone();
                lines[r] = l[..l.len() / 2].to_string();
            }
            3 => lines[r].push_str(",0"),
            4 => lines.insert(r, String::new()),
            5 => {
                let c = 1 + rng.below(width - 1);
                let v = rng.pick(&CELLS).to_string();
                let col = labels[c].clone();
                broken |= read.contains(&col);
                let t = edited(&lines.join("\n"), |l| l == col, |_, _| v.clone());
                lines = t.lines().map(String::from).collect();
            }
            6 => lines[0] = lines[0].replacen(",z1", ",z1,z1", 1),
            _ => lines.truncate(r.max(2)),
        }
    }
    (lines.join("\n") + "\n", broken)
}

#[test]
fn generated_records_never_crash_detect() {
    let dir = scratch("fuzz-records");
    let mut rng = Rng(0x5EED);
    let p = dir.join("g.csv");
    let read = read_channels();
    let (mut ok, mut broken_ok) = (0, 0);
    for case in 0..RECORD_CASES {
        let (text, broken) = generated_record(&mut rng, healthy(), &read);
        std::fs::write(&p, text).unwrap();
        let o = detect(&p, true);
        assert_no_crash(&o, &format!("record case {case}"));
        if o.status.success() {
            ok += 1;
            let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
            assert!(v["status"].is_string(), "case {case}");
            if broken {
                broken_ok += 1;
                assert_ne!(
                    v["status"], "healthy",
                    "case {case}: a broken record: {}",
                    v["text"]
                );
            }
        } else {
            assert_clean_message(&o, &format!("record case {case}"));
        }
    }
    eprintln!(
        "{RECORD_CASES} generated records: {ok} diagnosed ({broken_ok} of them broken, none healthy), {} refused",
        RECORD_CASES - ok
    );
    assert!(ok < RECORD_CASES, "every generated record was accepted");
    assert_no_temporaries(&dir);
}
