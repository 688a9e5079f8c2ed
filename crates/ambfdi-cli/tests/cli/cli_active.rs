//! Test-signal injection through the binary: `simulate --inject`, `train --inject`, `detect`.

use crate::common::*;

#[test]
fn injected_records_carry_the_signals_and_detect_reports_estimates() {
    let dir = scratch("active");
    let det = &active_detector().path;
    let faulty = dir.join("f.csv");
    let o = run(&[
        "simulate",
        "--duration",
        "16",
        "--inject",
        "z1,z4",
        "--fault",
        "bias-current:z4=0.25",
        "--seed",
        "8",
        "--out",
        faulty.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("injection z1") && stderr(&o).contains("um RMS"),
        "{}",
        stderr(&o)
    );
    let header = std::fs::read_to_string(&faulty)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string();
    for c in ["d_z1", "d_z4", "u_z1", "i_z4"] {
        assert!(
            header.split(',').any(|h| h == c),
            "{c} missing from {header}"
        );
    }
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("f.meta.json")).unwrap()).unwrap();
    assert_eq!(meta["injection"]["axes"][1], "z4");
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
    assert_eq!(f["kind"], "bias-current");
    assert_eq!(f["axis"], "z4");
    assert_eq!(f["unit"], "A");
    let e = f["estimate"].as_f64().unwrap();
    assert!((e - 0.25).abs() < 0.0025, "estimate {e}");
    let i = f["interval"].as_array().unwrap();
    assert!(i[0].as_f64().unwrap() < e && e < i[1].as_f64().unwrap());
    // `report` diagnoses the same files through the same path: the same document.
    let rep = dir.join("rep");
    let o = run(&[
        "report",
        "--detector",
        det.to_str().unwrap(),
        "--data",
        faulty.to_str().unwrap(),
        "--out",
        rep.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut from_report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(rep.join("diagnosis.json")).unwrap())
            .unwrap();
    // The report adds the per-window values (here the active blocks); the rest is detect's.
    let per_window = from_report
        .as_object_mut()
        .unwrap()
        .remove("per_window")
        .expect("the report's diagnosis.json carries per_window");
    assert!(!per_window["active_blocks"].as_array().unwrap().is_empty());
    assert_eq!(from_report, v, "report and detect disagree");
    let page = std::fs::read_to_string(rep.join("index.html")).unwrap();
    assert!(page.contains("bias current z4"), "the page names the fault");
    assert!(
        page.contains("test-signal finding"),
        "the page shows the test-signal rows"
    );
    // A passive record does not fit a detector trained with the signals on.
    let passive = dir.join("p.csv");
    assert!(
        run(&[
            "simulate",
            "--duration",
            "5",
            "--out",
            passive.to_str().unwrap()
        ])
        .status
        .success()
    );
    let o = run(&[
        "detect",
        "--detector",
        det.to_str().unwrap(),
        "--data",
        passive.to_str().unwrap(),
    ]);
    assert_user_error(&o, &["trained with test signals", "d_z1"]);
}

#[test]
fn bad_injection_requests_are_errors() {
    let dir = scratch("badinject");
    let out = dir.join("x.csv");
    for (args, needles) in [
        (vec!["--inject", "z2"], vec!["z2", "not an AMB axis"]),
        (vec!["--inject", "q1"], vec!["q1"]),
        (
            vec!["--inject", "z1", "--inject-level", "-3"],
            vec!["level_percent"],
        ),
        (vec!["--inject", "z1,z1"], vec!["twice"]),
        (
            vec!["--inject", "z1", "--rate", "3333"],
            vec!["whole number"],
        ),
    ] {
        let mut a = vec![
            "simulate",
            "--duration",
            "1",
            "--out",
            out.to_str().unwrap(),
        ];
        a.extend(args.iter().copied());
        assert_user_error(&run(&a), &needles);
        assert!(!out.exists());
    }
}
