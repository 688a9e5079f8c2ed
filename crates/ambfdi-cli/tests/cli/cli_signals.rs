//! `covariance`, `simulate` and `correlate` through the real binary.

use crate::common::*;

fn weak_rig(dir: &std::path::Path) -> String {
    let text = default_rig().replace(
        "controller = \"reference\"",
        "controller = { kind = \"pid\", kp = 650.0, kd = 4.0, ki = 1.0e4 }",
    );
    write(dir, "weak.toml", &text)
}

#[test]
fn covariance_json_contract() {
    let v = run_json(&["covariance", "--json", "--noise", "20", "--speed", "2800"]);
    let n = v["state_labels"].as_array().unwrap().len();
    assert_eq!(n, 56);
    for key in ["P", "P_noise", "P_harmonic", "A", "Q"] {
        let m = v[key].as_array().unwrap();
        assert_eq!(m.len(), n, "{key}");
        assert_eq!(m[0].as_array().unwrap().len(), n, "{key}");
    }
    let res = v["lyapunov_residual"].as_f64().unwrap();
    assert!(res < 1e-6, "residual {res}");
    // P = P_noise + P_harmonic, entry by entry.
    for i in [0usize, 8, 24, 50] {
        let p = v["P"][i][i].as_f64().unwrap();
        let s = v["P_noise"][i][i].as_f64().unwrap() + v["P_harmonic"][i][i].as_f64().unwrap();
        assert!((p - s).abs() <= 1e-12 * p.abs());
    }
}

#[test]
fn simulate_writes_csv_and_sidecar_and_is_reproducible() {
    let dir = scratch("sim");
    let a = dir.join("a.csv");
    let b = dir.join("b.csv");
    let c = dir.join("c.csv");
    for (path, seed) in [(&a, "5"), (&b, "5"), (&c, "6")] {
        let o = run(&[
            "simulate",
            "--duration",
            "0.2",
            "--seed",
            seed,
            "--out",
            path.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let (ta, tb, tc) = (
        std::fs::read(&a).unwrap(),
        std::fs::read(&b).unwrap(),
        std::fs::read(&c).unwrap(),
    );
    assert_eq!(ta, tb, "same seed, same bytes");
    assert_ne!(ta, tc, "different seeds, different data");
    let text = String::from_utf8(ta).unwrap();
    let header = text.lines().next().unwrap();
    assert!(
        header.starts_with("t,y1,y2,y3,y4,z1,z2,z3,z4,dy1,dy4,dz1,dz4,xc1_y1"),
        "{header}"
    );
    assert_eq!(text.lines().count(), 2001);
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("a.meta.json")).unwrap()).unwrap();
    assert_eq!(meta["rate_hz"], 10000.0);
    assert_eq!(meta["seed"], 5);
    assert_eq!(meta["samples"], 2000);
    assert!(meta["rig"]["hash"].as_str().unwrap().len() == 16);
    assert!(meta["excitation"]["noise"]["level_percent"].is_number());
    let all = dir.join("all.csv");
    let o = run(&[
        "simulate",
        "--duration",
        "0.01",
        "--channels",
        "all",
        "--out",
        all.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let h = std::fs::read_to_string(&all).unwrap();
    assert_eq!(h.lines().next().unwrap().split(',').count(), 57);
}

#[test]
fn correlate_reads_what_simulate_wrote() {
    let dir = scratch("corr");
    let a = dir.join("a.csv");
    let o = run(&[
        "simulate",
        "--duration",
        "2.05",
        "--channels",
        "z1,dz1,xc1_z1",
        "--out",
        a.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = run_json(&[
        "correlate",
        "--data",
        a.to_str().unwrap(),
        "--window",
        "1",
        "--json",
    ]);
    assert_eq!(v["labels"].as_array().unwrap().len(), 3);
    let w = v["windows"].as_array().unwrap();
    assert_eq!(w.len(), 2);
    assert_eq!(v["leftover_samples"], 500);
    let r = w[0]["R"].as_array().unwrap();
    let z1z1 = r[0][0].as_f64().unwrap();
    // Within a few percent of the analytic 2.4037e-11 m^2 (1 s windows scatter about 2 %).
    assert!((z1z1 / 2.4037e-11 - 1.0).abs() < 0.1, "R(z1,z1) = {z1z1:e}");
    assert_eq!(r[0][1], r[1][0]);
    let v = run_json(&[
        "correlate",
        "--data",
        a.to_str().unwrap(),
        "--window",
        "1",
        "--max-lag",
        "0.001",
        "--pairs",
        "z1:z1",
        "--json",
    ]);
    let lag = v["windows"][0]["lagged"][0]["R"].as_array().unwrap();
    assert_eq!(lag.len(), 11);
    assert!((lag[0].as_f64().unwrap() - z1z1).abs() < 1e-6 * z1z1);
}

#[test]
fn bad_simulation_requests_are_errors_without_output() {
    let dir = scratch("badsim");
    let out = dir.join("x.csv");
    let weak = weak_rig(&dir);
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (vec!["--duration", "0"], vec!["--duration"]),
        (vec!["--duration", "-1"], vec!["--duration"]),
        (vec!["--rate", "-10"], vec!["--rate"]),
        (vec!["--rate", "0"], vec!["--rate"]),
        (vec!["--config", &weak], vec!["unstable", "eigenvalue"]),
        (vec!["--channels", "z1,nope"], vec!["nope"]),
        (vec!["--view", "both"], vec!["--view"]),
        (vec!["--noise", "-5"], vec!["--noise"]),
    ];
    for (extra, needles) in cases {
        let mut args = vec!["simulate", "--out", out.to_str().unwrap()];
        args.extend(extra.iter().copied());
        let o = run(&args);
        assert_user_error(&o, &needles);
        assert!(!out.exists(), "{args:?} left an output file");
        assert!(!dir.join("x.meta.json").exists());
        assert!(!dir.join(".x.csv.partial").exists());
    }
    let o = run(&["covariance", "--config", &weak]);
    assert_user_error(&o, &["unstable", "eigenvalue"]);
}

#[test]
fn correlate_rejects_bad_data() {
    let dir = scratch("baddata");
    let good = "t,z1,z4\n0,1e-6,2e-6\n0.0001,1.1e-6,2.1e-6\n0.0002,1.2e-6,2.2e-6\n";
    let cases = [
        (
            "nan.csv",
            good.replace("1.1e-6", "NaN"),
            vec!["line 3", "z1"],
        ),
        (
            "inf.csv",
            good.replace("2.2e-6", "inf"),
            vec!["line 4", "z4"],
        ),
        (
            "short.csv",
            good.replace(",2.1e-6", ""),
            vec!["line 3", "fields"],
        ),
        (
            "word.csv",
            good.replace("1.2e-6", "abc"),
            vec!["line 4", "abc"],
        ),
        (
            "notime.csv",
            good.replacen("t,", "time,", 1),
            vec!["line 1", "`t`"],
        ),
        (
            "back.csv",
            good.replace("0.0002,", "0.00005,"),
            vec!["line 4", "increase"],
        ),
    ];
    for (name, text, needles) in cases {
        let p = write(&dir, name, &text);
        let o = run(&["correlate", "--data", &p, "--window", "0.0001"]);
        assert_user_error(&o, &needles);
    }
    let p = write(&dir, "good.csv", good);
    let o = run(&["correlate", "--data", &p, "--window", "1"]);
    assert_user_error(&o, &["less than one window"]);
    let o = run(&["correlate", "--data", &p, "--channels", "z1,z9"]);
    assert_user_error(&o, &["z9"]);
}
