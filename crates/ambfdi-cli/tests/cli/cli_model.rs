//! The `rig`, `model` and `campbell` subcommands, driven through the real binary.

use crate::common::*;

#[test]
fn rig_default_prints_a_commented_rig_with_units() {
    let text = default_rig();
    assert!(text.contains("[material]") && text.contains("# Pa"));
    assert!(text.contains("sensor_gain = 19000.0"));
}

#[test]
fn model_json_contract() {
    let v = run_json(&["model", "--json"]);
    assert_eq!(v["n_dof"], 16);
    assert_eq!(v["n_states"], 56);
    assert_eq!(v["stable"], true);
    assert!(v["max_real_part"].as_f64().unwrap() < 0.0);
    assert_eq!(v["eigenvalues"].as_array().unwrap().len(), 56);
    let modes = v["modes"].as_array().unwrap();
    assert!(!modes.is_empty());
    let mut last = -1.0;
    for m in modes {
        let f = m["damped_frequency_hz"].as_f64().unwrap();
        assert!(f >= last);
        last = f;
        assert!(m["natural_frequency_hz"].as_f64().unwrap() >= f - 1e-9);
        assert!(["forward", "backward"].contains(&m["whirl"].as_str().unwrap()));
        assert!(m["damping_ratio"].is_number());
    }
}

#[test]
fn model_export_matrices() {
    let dir = scratch("export");
    let path = dir.join("m.json");
    let o = run(&[
        "model",
        "--export",
        path.to_str().unwrap(),
        "--speed",
        "3000",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(v["dof_labels"].as_array().unwrap().len(), 16);
    assert_eq!(v["state_labels"].as_array().unwrap().len(), 56);
    let k = v["K"].as_array().unwrap();
    // K[z1, z1] includes -kz = -2456 N/m.
    let shaft_only = {
        let e = 2.1e11 * 5.10e-11 / 0.15f64.powi(3);
        12.0 * e
    };
    let kz1 = k[8][8].as_f64().unwrap();
    assert!(
        (kz1 - (shaft_only - 2456.0)).abs() < 0.1,
        "K[z1,z1] = {kz1}"
    );
    let g = v["G"].as_array().unwrap();
    let ip_omega = 6.02e-5 * 3000.0 * std::f64::consts::PI / 30.0;
    assert!((g[4][12].as_f64().unwrap() - ip_omega).abs() < 1e-12);
    assert_eq!(v["B"].as_array().unwrap().len(), 56);
    assert_eq!(v["B"][0].as_array().unwrap().len(), 16);
}

#[test]
fn free_free_rig_reports_rigid_body_modes_as_not_stable() {
    let dir = scratch("freefree");
    let rig = default_rig();
    let cut = rig.find("[[bearing]]").unwrap();
    let end = rig.find("[operation]").unwrap();
    let text = format!("{}{}", &rig[..cut], &rig[end..]);
    let path = write(&dir, "ff.toml", &text);
    let v = run_json(&["model", "--config", &path, "--json"]);
    assert_eq!(v["stable"], false);
    assert_eq!(v["n_states"], 32);
}

#[test]
fn campbell_json_lists_each_speed() {
    let v = run_json(&["campbell", "--speeds", "0:3000:1000", "--json"]);
    let pts = v["points"].as_array().unwrap();
    assert_eq!(pts.len(), 4);
    assert_eq!(pts[3]["speed_rpm"], 3000.0);
    assert!(pts.iter().all(|p| p["stable"] == true));
}

#[test]
fn unstable_rig_is_reported_by_model_with_its_eigenvalue() {
    let dir = scratch("unstable");
    let text = default_rig().replace(
        "controller = \"reference\"",
        "controller = { kind = \"pid\", kp = 650.0, kd = 4.0, ki = 1.0e4 }",
    );
    let path = write(&dir, "weak.toml", &text);
    let o = run(&["model", "--config", &path]);
    assert!(o.status.success());
    let out = stdout(&o);
    assert!(
        out.contains("NOT STABLE") && out.contains("eigenvalue"),
        "{out}"
    );
}

#[test]
fn bad_configs_are_clear_errors() {
    let dir = scratch("badcfg");
    let rig = default_rig();
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "neglen.toml",
            rig.replacen("length = 0.15", "length = -0.15", 1),
            vec!["[[shaft]] entry 1", "length = -0.15"],
        ),
        (
            "nodisc.toml",
            rig.replacen("[[disc]]\nnode = 1 ", "[[disc]]\nnode = 9 ", 1),
            vec!["[[disc]] entry 1", "node = 9"],
        ),
        (
            "unknown.toml",
            rig.replacen("[operation]\n", "[operation]\nspeeed_rpm = 1.0\n", 1),
            vec!["speeed_rpm", "[operation]", "line"],
        ),
        (
            "malformed.toml",
            rig.replacen("density = 7850.0", "density = 78x50.0", 1),
            vec!["line", "[material]"],
        ),
        (
            "negmass.toml",
            rig.replacen("mass = 0.088                 # kg", "mass = -0.088", 1),
            vec!["[[disc]] entry 1", "mass = -0.088"],
        ),
        (
            "kind.toml",
            rig.replacen("kind = \"amb\"", "kind = \"hydro\"", 1),
            vec!["[[bearing]] entry 1", "hydro"],
        ),
    ];
    for (name, text, needles) in cases {
        let path = write(&dir, name, &text);
        let o = run(&["model", "--config", &path]);
        assert_user_error(&o, &needles);
    }
    let o = run(&[
        "model",
        "--config",
        dir.join("missing.toml").to_str().unwrap(),
    ]);
    assert_user_error(&o, &["missing.toml"]);
}

#[test]
fn failed_export_leaves_no_file() {
    let dir = scratch("noexport");
    let text = default_rig().replacen("length = 0.15", "length = -0.15", 1);
    let path = write(&dir, "bad.toml", &text);
    let out = dir.join("m.json");
    let o = run(&[
        "model",
        "--config",
        &path,
        "--export",
        out.to_str().unwrap(),
    ]);
    assert_user_error(&o, &["length"]);
    assert!(!out.exists());
}
