//! Online monitoring through the binary: `simulate --fault-at T --out -` piped into
//! `monitor --data - --json`; no alarm before the fault, an alarm naming it soon after; and a
//! long healthy stream without alarms.

use crate::common::*;

use std::process::{Command, Stdio};

use serde_json::Value;

/// `simulate ARGS --out -` piped into `monitor --detector DET --data - --json`: the JSON lines.
fn monitor_stream(det: &str, simulate: &[&str]) -> Vec<Value> {
    let bin = env!("CARGO_BIN_EXE_ambfdi");
    let mut sim = Command::new(bin)
        .arg("simulate")
        .args(simulate)
        .args(["--out", "-"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("simulate runs");
    let out = Command::new(bin)
        .args(["monitor", "--detector", det, "--data", "-", "--json"])
        .stdin(sim.stdout.take().unwrap())
        .output()
        .expect("monitor runs");
    assert!(sim.wait().unwrap().success());
    assert!(out.status.success(), "{}", stderr(&out));
    stdout(&out)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect()
}

fn windows(lines: &[Value]) -> Vec<&Value> {
    lines
        .iter()
        .filter(|v| v.get("t_start").is_some())
        .collect()
}

fn alarms(lines: &[Value]) -> Vec<&Value> {
    lines
        .iter()
        .filter(|v| v.get("alarm") == Some(&Value::Bool(true)) && v.get("t_start").is_none())
        .collect()
}

/// The shared detectors (trained once per run): passive, or with test signals on z1 and z4.
fn detector(active: bool) -> &'static str {
    let t = if active {
        active_detector()
    } else {
        passive_detector()
    };
    t.path.to_str().unwrap()
}

/// The fault starts at 30 s: no window that ends by 30 s alarms, and an alarm naming `kind` at
/// `axis` comes within 3 windows (of 4 s) after 30 s.
fn check_onset(lines: &[Value], kind: &str, axis: &str) -> f64 {
    let w = windows(lines);
    assert_eq!(w.len(), 15, "60 s in windows of 4 s");
    for x in &w {
        if x["t_end"].as_f64().unwrap() <= 30.0 + 1e-9 {
            assert_eq!(
                x["alarm"],
                Value::Bool(false),
                "alarm before the fault: {x}"
            );
        }
    }
    let a = alarms(lines);
    assert_eq!(a.len(), 1, "one alarm for one fault: {a:?}");
    let t = a[0]["t"].as_f64().unwrap();
    assert!(t > 30.0 && t <= 30.0 + 3.0 * 4.0 + 1e-9, "alarm at {t} s");
    let f = &a[0]["faults"];
    assert!(
        f.as_array()
            .unwrap()
            .iter()
            .any(|x| x["kind"] == kind && x["axis"] == axis),
        "the alarm names {kind} at {axis}: {f}"
    );
    for key in ["estimate", "interval", "unit"] {
        assert!(f[0].get(key).is_some(), "{key} in {f}");
    }
    assert!(a[0]["delay_windows"].as_u64().unwrap() >= 1);
    // The windows after the change carry the fault's estimate.
    let last = w.last().unwrap();
    assert_eq!(last["status"], "fault", "{last}");
    last["faults"][0]["estimate"].as_f64().unwrap()
}

#[test]
fn a_sensor_fault_that_starts_at_30_s_alarms_within_three_windows() {
    let det = detector(false);
    let lines = monitor_stream(
        det,
        &[
            "--duration",
            "60",
            "--noise",
            "30",
            "--seed",
            "11",
            "--fault",
            "sensor-gain:z4=16000",
            "--fault-at",
            "30",
        ],
    );
    let ks = check_onset(&lines, "sensor-gain", "z4");
    assert!((ks - 16000.0).abs() < 100.0, "ks estimated as {ks}");
}

#[test]
fn a_bias_current_fault_seen_by_test_signals_alarms_within_three_windows() {
    let det = detector(true);
    let lines = monitor_stream(
        det,
        &[
            "--duration",
            "60",
            "--noise",
            "30",
            "--seed",
            "12",
            "--inject",
            "z1,z4",
            "--fault",
            "bias-current:z1=0.250",
            "--fault-at",
            "30",
        ],
    );
    let ib = check_onset(&lines, "bias-current", "z1");
    assert!((ib - 0.250).abs() < 0.005, "ib estimated as {ib}");
}

#[test]
fn ten_minutes_of_a_healthy_machine_at_30_percent_noise_raise_no_alarm() {
    let det = detector(false);
    let lines = monitor_stream(
        det,
        &[
            "--duration",
            "600",
            "--noise",
            "30",
            "--seed",
            "13",
            "--force",
        ],
    );
    let w = windows(&lines);
    assert_eq!(w.len(), 150);
    assert!(alarms(&lines).is_empty(), "{:?}", alarms(&lines));
    for x in &w {
        assert_eq!(x["status"], "healthy", "{x}");
        assert_eq!(x["alarm"], Value::Bool(false));
        assert!(x["statistic"].as_f64().unwrap() < 1.0);
    }
}

#[test]
fn bad_streams_are_errors_naming_the_line() {
    let dir = scratch("monitor-bad");
    let det = detector(false);
    let bad = write(&dir, "bad.csv", "t,z1\n0,1\n0.0001,x\n");
    let o = run(&["monitor", "--detector", det, "--data", &bad]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("line 3"), "{}", stderr(&o));
    let o = run(&[
        "monitor",
        "--detector",
        det,
        "--data",
        &bad,
        "--false-alarm-hours",
        "0",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--false-alarm-hours"), "{}", stderr(&o));
}

#[test]
fn a_growing_file_is_followed_and_each_window_reported_when_its_last_sample_arrives() {
    let dir = scratch("monitor-follow");
    let det = detector(false);
    let full = dir.join("full.csv");
    let o = run(&[
        "simulate",
        "--duration",
        "8",
        "--seed",
        "14",
        "--out",
        full.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read(&full).unwrap();
    // The first 5 s (whole lines), then the rest while the monitor follows.
    let cut = text
        .iter()
        .enumerate()
        .filter(|(_, c)| **c == b'\n')
        .nth(50_000)
        .map(|(i, _)| i + 1)
        .unwrap();
    let grow = dir.join("grow.csv");
    std::fs::write(&grow, &text[..cut]).unwrap();
    let out = dir.join("out.jsonl");
    let mut child = Command::new(env!("CARGO_BIN_EXE_ambfdi"))
        .args(["monitor", "--detector", det, "--follow", "--json", "--data"])
        .arg(&grow)
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let lines = |n: usize| {
        // A guard against a hang, not a speed figure: up to 2 minutes.
        for _ in 0..1200 {
            let t = std::fs::read_to_string(&out).unwrap_or_default();
            if t.lines().count() >= n {
                return t;
            }
            std::thread::sleep(std::time::Duration::from_millis(100));
        }
        std::fs::read_to_string(&out).unwrap_or_default()
    };
    let first = lines(1);
    assert_eq!(first.lines().count(), 1, "{first}");
    use std::io::Write;
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(&grow)
        .unwrap();
    f.write_all(&text[cut..]).unwrap();
    drop(f);
    let both = lines(2);
    child.kill().unwrap();
    child.wait().unwrap();
    let v: Vec<Value> = both
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(v.len(), 2, "{both}");
    assert_eq!(v[1]["t_end"].as_f64(), Some(8.0));
}

#[test]
fn a_logger_stream_is_read_through_its_channel_map() {
    let dir = scratch("monitor-map");
    let det = detector(true);
    let rec = dir.join("phys.csv");
    let o = run(&[
        "simulate",
        "--physical",
        "--duration",
        "12",
        "--inject",
        "z1,z4",
        "--fault",
        "bias-current:z1=0.25",
        "--out",
        rec.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let map = dir.join("phys.map.toml");
    let o = run(&[
        "monitor",
        "--detector",
        det,
        "--data",
        rec.to_str().unwrap(),
        "--map",
        map.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let lines: Vec<Value> = stdout(&o)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    // Volts, milliamps and micrometres through the map, the controller replayed: in the sensor
    // view the test signals see the fault at z1, and cannot tell its kind (method.md section 11).
    let a = alarms(&lines);
    assert_eq!(a.len(), 1, "{lines:?}");
    let res: Vec<&str> = a[0]["residuals"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_str().unwrap())
        .collect();
    assert!(res.iter().all(|r| r.starts_with("active:z1:")), "{res:?}");
    assert!(windows(&lines).iter().all(|w| w["status"] != "healthy"));
}
