//! `train`, `equations`, `detect` and `reproduce` through the real binary.

use crate::common::*;

use std::path::PathBuf;
use std::sync::OnceLock;

fn detector_file() -> &'static PathBuf {
    static P: OnceLock<PathBuf> = OnceLock::new();
    P.get_or_init(|| {
        let t = passive_detector();
        let out = &t.stdout;
        assert!(out.contains("A1c") && out.contains("ErrorGoal"), "{out}");
        t.path.clone()
    })
}

#[test]
fn equations_are_readable_and_json() {
    let o = run(&["equations", "--axis", "z1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    for needle in [
        "mechanical z1",
        "controller xc6 z1",
        "R(z1, z1)",
        "E[f_z1 z1]",
        "zero at zero lag",
        "unmeasured",
        "A1c",
    ] {
        assert!(out.contains(needle), "missing {needle}: {out}");
    }
    let o = run(&["equations", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v.as_array().unwrap().len(), 4);
    let o = run(&["equations", "--axis", "z2"]);
    assert_user_error(&o, &["z2", "not an AMB axis"]);
}

#[test]
fn detect_finds_a_fault_that_simulate_wrote() {
    let det = detector_file();
    let dir = scratch("detect");
    let healthy = dir.join("healthy.csv");
    let faulty = dir.join("faulty.csv");
    let o = run(&[
        "simulate",
        "--duration",
        "16",
        "--seed",
        "3",
        "--out",
        healthy.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&[
        "simulate",
        "--duration",
        "16",
        "--seed",
        "4",
        "--fault",
        "sensor-gain:z4=16000",
        "--out",
        faulty.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("faulty.meta.json")).unwrap())
            .unwrap();
    assert_eq!(meta["faults"][0], "sensor-gain:z4=16000");
    let v = run_json(&[
        "detect",
        "--detector",
        det.to_str().unwrap(),
        "--data",
        healthy.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(v["status"], "healthy", "{v}");
    let v = run_json(&[
        "detect",
        "--detector",
        det.to_str().unwrap(),
        "--data",
        faulty.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(v["status"], "fault", "{v}");
    let f = &v["faults"][0];
    assert_eq!(f["kind"], "sensor-gain");
    assert_eq!(f["axis"], "z4");
    let p = &v["passive"];
    assert!(p["msd"]["A4c"].as_f64().unwrap() > p["thresholds"]["A4c"].as_f64().unwrap());
    assert!(
        v["text"].as_str().unwrap().contains("sensor gain z4"),
        "{v}"
    );
    let o = run(&[
        "detect",
        "--detector",
        det.to_str().unwrap(),
        "--data",
        faulty.to_str().unwrap(),
    ]);
    assert!(stdout(&o).contains("EXCEEDED"));
}

#[test]
fn detect_refuses_bad_data_and_bad_detectors() {
    let det = detector_file();
    let d = det.to_str().unwrap();
    let dir = scratch("detectbad");
    let few = dir.join("few.csv");
    let o = run(&[
        "simulate",
        "--duration",
        "1",
        "--channels",
        "z1,z4",
        "--out",
        few.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert_user_error(
        &run(&["detect", "--detector", d, "--data", few.to_str().unwrap()]),
        &["lack", "xc1_z1"],
    );
    let short = dir.join("short.csv");
    let o = run(&[
        "simulate",
        "--duration",
        "1",
        "--out",
        short.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert_user_error(
        &run(&["detect", "--detector", d, "--data", short.to_str().unwrap()]),
        &["too little data"],
    );
    let slow = dir.join("slow.csv");
    let o = run(&[
        "simulate",
        "--duration",
        "5",
        "--rate",
        "1000",
        "--out",
        slow.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert_user_error(
        &run(&["detect", "--detector", d, "--data", slow.to_str().unwrap()]),
        &["sample rate 1000 Hz", "below", "2000 Hz"],
    );
    let text = std::fs::read_to_string(&short).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut fields: Vec<String> = lines[10].split(',').map(String::from).collect();
    fields[5] = "NaN".into();
    lines[10] = fields.join(",");
    let nan = write(&dir, "nan.csv", &(lines.join("\n") + "\n"));
    assert_user_error(
        &run(&["detect", "--detector", d, "--data", &nan]),
        &["line 11", "NaN"],
    );
    let dtext = std::fs::read_to_string(det).unwrap();
    let cut = write(&dir, "cut.json", &dtext[..dtext.len() / 3]);
    assert_user_error(
        &run(&[
            "detect",
            "--detector",
            &cut,
            "--data",
            short.to_str().unwrap(),
        ]),
        &["corrupt or truncated"],
    );
    let edited = write(
        &dir,
        "edited.json",
        &dtext.replacen("\"margin\": 3.0", "\"margin\": 2.0", 1),
    );
    assert_user_error(
        &run(&[
            "detect",
            "--detector",
            &edited,
            "--data",
            short.to_str().unwrap(),
        ]),
        &["edited"],
    );
    let other_rig = write(
        &dir,
        "other.toml",
        &default_rig().replacen("mass = 0.088 ", "mass = 0.090 ", 1),
    );
    assert_user_error(
        &run(&[
            "detect",
            "--detector",
            d,
            "--data",
            short.to_str().unwrap(),
            "--config",
            &other_rig,
        ]),
        &["trained for rig"],
    );
    assert_user_error(
        &run(&[
            "simulate",
            "--fault",
            "sensor-gain:q9=1",
            "--out",
            dir.join("x.csv").to_str().unwrap(),
        ]),
        &["q9"],
    );
    assert_user_error(
        &run(&[
            "simulate",
            "--fault",
            "sensor-gain:z2=1",
            "--out",
            dir.join("x.csv").to_str().unwrap(),
        ]),
        &["z2", "not an AMB axis"],
    );
    assert!(!dir.join("x.csv").exists());
}

#[test]
fn reproduce_json_holds_every_row() {
    let dir = scratch("repro");
    let v = run_json(&["reproduce", "--json", "--out", dir.to_str().unwrap()]);
    let t = &v["tables"];
    assert_eq!(t["table3"].as_array().unwrap().len(), 3);
    assert_eq!(t["table4"].as_array().unwrap().len(), 6);
    assert_eq!(t["table5"].as_array().unwrap().len(), 6);
    for row in t["table3"].as_array().unwrap() {
        assert!(row["noise_percent"].is_number());
        for n in ["A1", "A4", "A1c", "A4c"] {
            assert!(row["msd"][n].is_number(), "{row}");
        }
    }
    let cases: Vec<&str> = t["table4"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["case"].as_str().unwrap())
        .collect();
    assert!(cases.contains(&"sensor-gain:z1=16000"));
    assert!(cases.contains(&"sensor-gain:z1=13000,z4=13000"));
    let cases5: Vec<&str> = t["table5"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["case"].as_str().unwrap())
        .collect();
    assert!(cases5.contains(&"bias-current:z1=0.25,z4=0.25"));
    assert!(cases5.contains(&"bias-current:z4=0.204"));
    for row in t["table4"]
        .as_array()
        .unwrap()
        .iter()
        .chain(t["table5"].as_array().unwrap())
    {
        assert!(row["diagnosis"]["status"].is_string());
        assert!(row["diagnosis"]["text"].is_string());
    }
    assert!(dir.join("reproduce.md").exists() && dir.join("reproduce.json").exists());
    let md = std::fs::read_to_string(dir.join("reproduce.md")).unwrap();
    assert!(md.contains("Table 5") && md.contains("not reproduced"));
}
