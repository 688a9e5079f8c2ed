//! The fleet on a local NATS JetStream server (`nats-server -js`): 6 simulated machines (2
//! faulty) published in real time, 2 `monitor --nats` instances, one SIGKILLed mid-way: every
//! window of every machine is in the output exactly once, and alarms name the faulty machines
//! only. Skipped (with a message) when `nats-server` is not installed, unless
//! `AMBFDI_REQUIRE_NATS=1`.

#[path = "cli/common.rs"]
mod common;
use common::*;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serde_json::Value;

const SECONDS: &str = "20";
const WINDOWS: u64 = 5; // 20 s in windows of 4 s
const FAULTY: [&str; 2] = ["m1", "m4"];
const FAULT_AT_M4: f64 = 8.0;

fn nats_server() -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .map(|d| d.join("nats-server"))
        .find(|p| p.is_file())
}

fn free_port() -> u16 {
    let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    l.local_addr().unwrap().port()
}

/// A child killed when dropped (the server, an instance left over by a failed assertion).
struct Killed(Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// An instance whose stderr lines are gathered.
fn instance(bin: &str, url: &str, det: &str) -> (Killed, Arc<Mutex<Vec<String>>>) {
    let mut c = Command::new(bin)
        .args([
            "monitor",
            "--nats",
            url,
            "--prefix",
            "fleet",
            "--detector",
            det,
        ])
        .args(["--lease-ttl", "3"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("monitor --nats runs");
    let lines = Arc::new(Mutex::new(Vec::new()));
    let err = c.stderr.take().unwrap();
    let l = lines.clone();
    std::thread::spawn(move || {
        for line in BufReader::new(err).lines().map_while(Result::ok) {
            l.lock().unwrap().push(line);
        }
    });
    (Killed(c), lines)
}

fn has(lines: &Arc<Mutex<Vec<String>>>, needle: &str) -> bool {
    lines.lock().unwrap().iter().any(|l| l.contains(needle))
}

fn wait_for(what: &str, limit: Duration, mut ok: impl FnMut() -> bool) {
    let t = Instant::now();
    while !ok() {
        assert!(t.elapsed() < limit, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// The fleet's outputs: (subject, JSON) of the windows and alarms streams.
fn outputs(url: &str) -> (Vec<Value>, Vec<Value>) {
    let rt = ambfdi_fleet::runtime().unwrap();
    rt.block_on(async {
        let js = ambfdi_fleet::server::connect(url, "test").await.unwrap();
        let read = |s: &'static str, f: &'static str| {
            let js = js.clone();
            async move {
                ambfdi_fleet::server::read_all(&js, s, f)
                    .await
                    .unwrap_or_default()
                    .into_iter()
                    .map(|(_, p)| serde_json::from_slice::<Value>(&p).unwrap())
                    .collect::<Vec<_>>()
            }
        };
        (
            read("FLEET_WINDOWS", "fleet.*.windows").await,
            read("FLEET_ALARMS", "fleet.*.alarms").await,
        )
    })
}

fn simulate(bin: &str, dir: &Path, m: &str, seed: u64) -> Child {
    let out = dir.join(format!("{m}.bin"));
    let mut c = Command::new(bin);
    c.args(["simulate", "--duration", SECONDS, "--noise", "30"])
        .args(["--seed", &seed.to_string()])
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    match m {
        "m1" => {
            c.args(["--fault", "sensor-gain:z4=16000"]);
        }
        "m4" => {
            c.args(["--fault", "sensor-gain:z4=16000", "--fault-at"])
                .arg(FAULT_AT_M4.to_string());
        }
        _ => {}
    }
    c.spawn().expect("simulate runs")
}

#[test]
fn six_machines_two_instances_one_killed_every_window_once() {
    let Some(server) = nats_server() else {
        if std::env::var("AMBFDI_REQUIRE_NATS").as_deref() == Ok("1") {
            panic!("nats-server is not on PATH and AMBFDI_REQUIRE_NATS=1");
        }
        eprintln!("skipped: nats-server is not on PATH (apt-get install nats-server)");
        return;
    };
    let started = Instant::now();
    let bin = env!("CARGO_BIN_EXE_ambfdi");
    let dir = scratch("fleet");
    let machines: Vec<String> = (0..6).map(|i| format!("m{i}")).collect();
    let det = dir.join("d.json").to_string_lossy().into_owned();
    let mut train = Command::new(bin)
        .args(["train", "--out", &det])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let sims: Vec<Child> = machines
        .iter()
        .enumerate()
        .map(|(i, m)| simulate(bin, &dir, m, 100 + i as u64))
        .collect();
    let port = free_port();
    let url = format!("nats://127.0.0.1:{port}");
    let _server = Killed(
        Command::new(server)
            .args(["-js", "-a", "127.0.0.1", "-p", &port.to_string(), "-sd"])
            .arg(dir.join("js"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("nats-server starts"),
    );
    for mut s in sims {
        assert!(s.wait().unwrap().success());
    }
    assert!(train.wait().unwrap().success());
    wait_for("the server", Duration::from_secs(10), || {
        std::net::TcpStream::connect(("127.0.0.1", port)).is_ok()
    });
    let (mut a, a_log) = instance(bin, &url, &det);
    let (mut b, b_log) = instance(bin, &url, &det);
    wait_for("the instances", Duration::from_secs(30), || {
        has(&a_log, "baselines simulated") && has(&b_log, "baselines simulated")
    });
    let publishers: Vec<Child> = machines
        .iter()
        .map(|m| {
            Command::new(bin)
                .args([
                    "publish",
                    "--nats",
                    &url,
                    "--prefix",
                    "fleet",
                    "--machine",
                    m,
                ])
                .arg("--data")
                .arg(dir.join(format!("{m}.bin")))
                .arg("--realtime")
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .unwrap()
        })
        .collect();
    // Mid-way: both instances hold machines and windows are out; kill the first.
    wait_for(
        "windows from both instances",
        Duration::from_secs(30),
        || has(&a_log, "taken") && has(&b_log, "taken") && outputs(&url).0.len() as u64 >= 6,
    );
    a.0.kill().unwrap();
    a.0.wait().unwrap();
    let killed_at = outputs(&url).0.len();
    for mut p in publishers {
        assert!(p.wait().unwrap().success());
    }
    let all = machines.len() as u64 * WINDOWS;
    wait_for("every window", Duration::from_secs(30), || {
        outputs(&url).0.len() as u64 >= all
    });
    // A clean stop: SIGTERM releases the leases.
    // SAFETY: signalling our own child by its pid.
    unsafe {
        libc::kill(b.0.id() as i32, libc::SIGTERM);
    }
    let status = b.0.wait().unwrap();
    let b_text = b_log.lock().unwrap().join("\n");
    let a_text = a_log.lock().unwrap().join("\n");
    assert!(status.success(), "instance B: {status}\n{b_text}");
    assert!(b_text.contains("released"), "{b_text}");
    assert!(
        b_text.contains("resuming at window"),
        "B took a machine of A over from its checkpoint:\nA:\n{a_text}\nB:\n{b_text}"
    );
    std::thread::sleep(Duration::from_millis(500));
    let (windows, alarms) = outputs(&url);
    for m in &machines {
        let mut seen: Vec<u64> = windows
            .iter()
            .filter(|w| w["machine"] == m.as_str())
            .map(|w| w["window"].as_u64().unwrap())
            .collect();
        seen.sort_unstable();
        assert_eq!(
            seen,
            (0..WINDOWS).collect::<Vec<_>>(),
            "{m}: every window exactly once (A killed after {killed_at} windows)\nA:\n{a_text}\nB:\n{b_text}"
        );
    }
    assert_eq!(windows.len() as u64, all);
    let raised: Vec<&Value> = alarms.iter().filter(|a| a["alarm"] == true).collect();
    let mut named: Vec<&str> = raised
        .iter()
        .map(|a| a["machine"].as_str().unwrap())
        .collect();
    named.sort_unstable();
    named.dedup();
    assert_eq!(
        named, FAULTY,
        "alarms on the faulty machines only: {raised:?}"
    );
    for a in &raised {
        let f = a["faults"].to_string();
        assert!(f.contains("sensor-gain") && f.contains("z4"), "{a}");
        if a["machine"] == "m4" {
            assert!(a["t"].as_f64().unwrap() > FAULT_AT_M4, "{a}");
        }
    }
    eprintln!(
        "fleet test: {} windows of {} machines, A killed after {killed_at}, in {:.1} s",
        windows.len(),
        machines.len(),
        started.elapsed().as_secs_f64()
    );
}
