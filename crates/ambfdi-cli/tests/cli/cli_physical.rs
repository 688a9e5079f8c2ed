//! Records as a machine logs them, through the binary: `simulate --physical` writes sensor volts,
//! coil currents, test signals, probes and a keyphasor with its channel map; `detect --map` reads
//! them in the sensor view; `--exit-status` gives the verdict to a monitoring system; bad maps
//! are clear errors.

use crate::common::*;

use std::path::{Path, PathBuf};

fn simulate(dir: &Path, name: &str, extra: &[&str]) -> (PathBuf, PathBuf) {
    let out = dir.join(format!("{name}.csv"));
    let map = dir.join(format!("{name}.map.toml"));
    let mut args = vec![
        "simulate",
        "--physical",
        "--duration",
        "32",
        "--noise",
        "30",
        "--out",
        out.to_str().unwrap(),
        "--map",
        map.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    (out, map)
}

fn detect(det: &Path, rec: &Path, map: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "detect",
        "--detector",
        det.to_str().unwrap(),
        "--data",
        rec.to_str().unwrap(),
        "--map",
        map.to_str().unwrap(),
        "--exit-status",
    ];
    args.extend_from_slice(extra);
    run(&args)
}

#[test]
fn physical_records_with_an_active_detector_are_found_and_sized() {
    let dir = scratch("physical-active");
    let det = &active_detector().path;
    let (rec, map) = simulate(&dir, "healthy", &["--inject", "z1,z4", "--seed", "3"]);
    let header = std::fs::read_to_string(&rec)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string();
    for c in [
        "TIME_s",
        "SENSOR_Z1_V",
        "COIL_Z4_mA",
        "TEST_Z1_V",
        "PROBE_Y3_um",
        "KEYPHASOR_V",
    ] {
        assert!(
            header.split(',').any(|h| h == c),
            "{c} missing from {header}"
        );
    }
    assert!(
        !header.contains("xc1"),
        "a logger records no controller state: {header}"
    );
    let o = detect(det, &rec, &map, &[]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    assert!(stderr(&o).contains("from the keyphasor"), "{}", stderr(&o));
    for (fault, kind, axis, truth) in [
        ("bias-current:z1=0.25", "bias-current", "z1", 0.25),
        ("sensor-gain:z4=16000", "sensor-gain", "z4", 16000.0),
    ] {
        let (rec, map) = simulate(&dir, kind, &["--inject", "z1,z4", "--fault", fault]);
        let o = detect(det, &rec, &map, &["--json"]);
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        // Sensor view: sensor gain and bias current cannot be told apart; both are hypotheses.
        assert_eq!(o.status.code(), Some(3), "{v}");
        assert_eq!(v["status"], "ambiguous", "{v}");
        let hyps = v["hypotheses"].as_array().unwrap();
        assert_eq!(hyps.len(), 2, "{v}");
        let mut found = false;
        for h in hyps {
            for f in h["faults"].as_array().unwrap() {
                assert_eq!(f["axis"], axis, "{v}");
                if f["kind"] == kind {
                    let e = f["estimate"].as_f64().unwrap();
                    assert!(((e - truth) / truth).abs() < 0.01, "{kind}: {e}");
                    found = true;
                }
            }
        }
        assert!(found, "{kind} not among the hypotheses: {v}");
    }
}

#[test]
fn exit_statuses_and_map_errors() {
    let dir = scratch("physical-passive");
    let det = dir.join("d.json");
    let o = run(&["train", "--samples", "120", "--out", det.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (rec, map) = simulate(&dir, "h", &[]);
    // A passive detector in the sensor view sees no fault kind: inconclusive, exit 4.
    let o = detect(&det, &rec, &map, &[]);
    assert_eq!(o.status.code(), Some(4), "{}", stdout(&o));
    assert!(
        stdout(&o)
            .to_lowercase()
            .contains("train with test signals"),
        "{}",
        stdout(&o)
    );
    // Outside the detector's speed band: exit 5.
    assert_eq!(
        detect(&det, &rec, &map, &["--speed", "4000"]).status.code(),
        Some(5)
    );
    // A dead channel: unusable, exit 6, naming it.
    let text = std::fs::read_to_string(&rec).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let c = header.iter().position(|h| *h == "SENSOR_Z4_V").unwrap();
    let dead: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 {
                return format!("{l}\n");
            }
            let mut f: Vec<&str> = l.split(',').collect();
            f[c] = "0";
            format!("{}\n", f.join(","))
        })
        .collect();
    let dead_path = dir.join("dead.csv");
    std::fs::write(&dead_path, dead).unwrap();
    let o = detect(&det, &dead_path, &map, &[]);
    assert_eq!(o.status.code(), Some(6), "{}", stdout(&o));
    assert!(stdout(&o).contains("z4 is dead"), "{}", stdout(&o));
    // correlate reads the record through the map, in SI units.
    let v = run_json(&[
        "correlate",
        "--data",
        rec.to_str().unwrap(),
        "--map",
        map.to_str().unwrap(),
        "--channels",
        "sensor:z1,y3",
        "--json",
    ]);
    assert!(v.to_string().contains("sensor:z1"), "{v}");
    // Bad maps: exit 2, naming the map and the key.
    let good = std::fs::read_to_string(&map).unwrap();
    for (name, text, needles) in [
        (
            "unknown-key",
            good.replacen("unit = \"V\"", "unit = \"V\"\ngain = 2.0", 1),
            vec!["unknown key", "gain"],
        ),
        (
            "bad-signal",
            good.replacen("signal = \"sensor:z1\"", "signal = \"pressure:z1\"", 1),
            vec!["pressure:z1", "[[channel]]"],
        ),
        (
            "no-column",
            good.replacen("column = \"SENSOR_Z1_V\"", "column = \"NOPE\"", 1),
            vec!["NOPE", "no column"],
        ),
        (
            "twice",
            good.replacen("signal = \"sensor:z4\"", "signal = \"sensor:z1\"", 1),
            vec!["sensor:z1", "already"],
        ),
        (
            "bad-unit",
            good.replacen("unit = \"um\"", "unit = \"furlong\"", 1),
            vec!["furlong", "unit"],
        ),
    ] {
        let p = dir.join(format!("{name}.map.toml"));
        std::fs::write(&p, text).unwrap();
        let o = detect(&det, &rec, &p, &[]);
        assert_eq!(o.status.code(), Some(2), "{name}: {}", stderr(&o));
        let mut needles = needles.clone();
        let shown = p.display().to_string();
        needles.push(&shown);
        assert_user_error(&o, &needles);
    }
}
