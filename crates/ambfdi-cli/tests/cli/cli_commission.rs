//! `commission` through the binary: the baseline as JSON, the commissioned detector read by
//! `detect`, the updated rig file, and the errors of misused flags.

use crate::common::*;

fn simulate(dir: &std::path::Path, name: &str, seed: &str, extra: &[&str]) -> String {
    let out = dir.join(name);
    let mut args = vec![
        "simulate",
        "--duration",
        "8",
        "--inject",
        "z1,z4",
        "--seed",
        seed,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    out.to_str().unwrap().to_string()
}

#[test]
fn commission_prints_the_baseline_and_detect_reads_the_commissioned_detector() {
    let dir = scratch("commission");
    let det = dir.join("d.json");
    let o = run(&[
        "train",
        "--inject",
        "z1,z4",
        "--samples",
        "60",
        "--out",
        det.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let h1 = simulate(&dir, "h1.csv", "1", &[]);
    let h2 = simulate(&dir, "h2.csv", "2", &[]);
    let d2 = dir.join("d2.json");
    let rig = dir.join("rig.toml");
    std::fs::write(&rig, ambfdi::config::DEFAULT_RIG).unwrap();
    let updated = dir.join("updated.toml");
    let v = run_json(&[
        "commission",
        "--detector",
        det.to_str().unwrap(),
        "--data",
        &h1,
        "--data",
        &h2,
        "--fit",
        "youngs_modulus,structural_beta",
        "--config",
        rig.to_str().unwrap(),
        "--rig-out",
        updated.to_str().unwrap(),
        "--out",
        d2.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(v["records"], 2, "{v}");
    let ib = v["baseline"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["axis"] == "z1" && e["parameter"] == "bias_current")
        .unwrap();
    assert_eq!(ib["unit"], "A");
    let e = ib["estimate"].as_f64().unwrap();
    assert!((e / 0.307 - 1.0).abs() < 0.02, "{ib}");
    assert_eq!(v["rig"]["parameters"][0]["name"], "youngs_modulus", "{v}");
    assert!(v["warnings"].as_array().unwrap().is_empty(), "{v}");
    assert!(v["thresholds"]["A1"].as_f64().unwrap() > 0.0);
    let text = std::fs::read_to_string(&updated).unwrap();
    assert!(ambfdi::config::parse(&text, "updated").is_ok(), "{text}");
    let h3 = simulate(&dir, "h3.csv", "3", &[]);
    let d = run_json(&[
        "detect",
        "--detector",
        d2.to_str().unwrap(),
        "--data",
        &h3,
        "--json",
    ]);
    assert_eq!(d["status"], "healthy", "{d}");
    assert!(d["text"].as_str().unwrap().contains("commissioned"), "{d}");
    // A faulty record warns, on stderr, naming the axis.
    let f = simulate(&dir, "f.csv", "4", &["--fault", "bias-current:z4=0.25"]);
    let d3 = dir.join("d3.json");
    let o = run(&[
        "commission",
        "--detector",
        det.to_str().unwrap(),
        "--data",
        &f,
        "--out",
        d3.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("WARNING at z4"), "{}", stderr(&o));
    // --rig-out without --fit, an unknown parameter: errors, exit 2.
    for bad in [
        vec!["--rig-out", updated.to_str().unwrap()],
        vec!["--fit", "density"],
    ] {
        let mut args = vec![
            "commission",
            "--detector",
            det.to_str().unwrap(),
            "--data",
            &h1,
            "--out",
            d3.to_str().unwrap(),
        ];
        args.extend(bad.iter().copied());
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    }
}
