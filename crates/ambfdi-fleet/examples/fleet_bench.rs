//! Fleet throughput: `cargo run --release -p ambfdi-fleet --example fleet_bench [MACHINES]`.
//!
//! Starts `nats-server -js` on a free port in a temporary directory, trains the embedded rig's
//! detector, simulates one 20 s healthy record at 10 kHz, publishes it as MACHINES machines
//! (default 12) under one prefix per run, and times 1 and then 2 instances (each on its own
//! thread, one core each) from the first window result to the last: windows per second,
//! samples per second and machines at 10 kHz in real time.

use std::collections::BTreeMap;
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use ambfdi::diagnosis::train_detector;
use ambfdi::monitor::MonitorSettings;
use ambfdi::simulation::{RunOptions, SimulationPlan, VecSink, View, run};
use ambfdi_fleet::block::SampleBlock;
use ambfdi_fleet::config::{FleetConfig, MachineSetup};
use ambfdi_fleet::instance::{InstanceSettings, Shutdown, run_instance_with};
use ambfdi_fleet::machine::Baselines;
use ambfdi_fleet::names::Names;
use ambfdi_fleet::server::{connect, ensure_samples_stream, publish_once};

const SECONDS: f64 = 20.0;
const RATE: f64 = 1e4;

type Result<T> = std::result::Result<T, Box<dyn std::error::Error>>;

fn main() -> Result<()> {
    let machines: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(12);
    let dir = std::env::temp_dir().join(format!("ambfdi-fleet-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let port = std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port();
    let mut server = Command::new("nats-server")
        .args(["-js", "-a", "127.0.0.1", "-p", &port.to_string(), "-sd"])
        .arg(dir.join("js"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .map_err(|e| format!("nats-server: {e} (apt-get install nats-server)"))?;
    let url = format!("nats://127.0.0.1:{port}");
    let r = bench(&url, machines);
    let _ = server.kill();
    let _ = server.wait();
    let _ = std::fs::remove_dir_all(&dir);
    r
}

fn bench(url: &str, machines: usize) -> Result<()> {
    let cfg = ambfdi::config::load(None)?;
    let settings = ambfdi::config::detector_settings(&cfg)?;
    let t = Instant::now();
    let detector = train_detector(&cfg.rig, &settings, &|_| {})?;
    eprintln!("detector trained in {:.1} s", t.elapsed().as_secs_f64());
    let labels = detector.record_channels();
    let mut rig = cfg.rig.clone();
    rig.excitation.noise = rig.excitation.noise.at_level(30.0);
    let plan = SimulationPlan::new(
        &rig.closed_loop()?,
        &rig.excitation,
        &labels,
        View::True,
        RATE,
    )?;
    let mut rec = VecSink::default();
    let n = (SECONDS * RATE) as u64;
    let options = RunOptions {
        seed: 7,
        n_samples: n,
        stationary_start: true,
    };
    run(&plan, options, &mut rec, &mut |_| {})?;
    let blocks: Vec<SampleBlock> = rec
        .y
        .chunks(1000)
        .enumerate()
        .map(|(i, rows)| SampleBlock {
            first_sample: i as u64 * 1000,
            rate_hz: RATE,
            t0: 0.0,
            labels: Some(labels.clone()),
            columns: labels.len(),
            values: rows.iter().flatten().copied().collect(),
        })
        .collect();
    let config = FleetConfig {
        default: Some(MachineSetup {
            detector: Arc::new(detector),
            detector_path: "bench-detector".into(),
            map: None,
        }),
        machines: BTreeMap::new(),
        false_alarm_hours: 1000.0,
    };
    let mut baselines = Baselines::default();
    baselines.prepare(&config)?;
    let window_samples = (config
        .default
        .as_ref()
        .map(|s| s.detector.calibration.window_s))
    .unwrap_or(4.0)
        * RATE;
    let windows_per_machine = (n as f64 / window_samples).floor() as u64;
    for instances in [1usize, 2] {
        let prefix = format!("bench{instances}");
        let rt = ambfdi_fleet::runtime()?;
        let names = Names::new(&prefix)?;
        rt.block_on(async {
            let js = connect(url, "bench publisher").await?;
            ensure_samples_stream(&js, &names).await?;
            for m in 0..machines {
                let machine = format!("m{m}");
                for b in &blocks {
                    let id = format!("{machine}.{}", b.first_sample);
                    publish_once(&js, &names.samples(&machine), &id, b.encode()?.into()).await?;
                }
            }
            Ok::<_, Box<dyn std::error::Error>>(())
        })?;
        eprintln!("published {machines} machines under {prefix}");
        let all = windows_per_machine * machines as u64;
        let (secs, cpu) = run_fleet(url, &names, &config, &baselines, instances, all)?;
        let samples = all as f64 * window_samples;
        println!(
            "{instances} instance(s), {machines} machines x {SECONDS} s at 10 kHz: {all} windows in {secs:.2} s: {:.1} windows/s, {:.2e} samples/s, {:.0} machines in real time (CPU {cpu:.1} s)",
            all as f64 / secs,
            samples / secs,
            samples / secs / RATE
        );
    }
    Ok(())
}

/// Run `instances` instances until the windows stream holds `all` windows: the seconds from the
/// first window to the last, and the process CPU seconds over that span.
fn run_fleet(
    url: &str,
    names: &Names,
    config: &FleetConfig,
    baselines: &Baselines,
    instances: usize,
    all: u64,
) -> Result<(f64, f64)> {
    let (shutdown, rx) = Shutdown::new();
    let threads: Vec<_> = (0..instances)
        .map(|i| {
            let (url, names, config, rx) =
                (url.to_string(), names.clone(), config.clone(), rx.clone());
            let baselines = baselines.clone();
            std::thread::spawn(move || {
                let mut s = InstanceSettings::new(MonitorSettings::default());
                s.id = format!("bench-{i}");
                s.lease_ttl = Duration::from_secs(5);
                s.poll = Duration::from_millis(200);
                let log = Box::new(move |m: String| eprintln!("instance {i}: {m}"));
                run_instance_with(&url, names, config, baselines, s, rx, log)
            })
        })
        .collect();
    let rt = ambfdi_fleet::runtime()?;
    let stream = names.windows_stream();
    let (secs, cpu) = rt.block_on(async {
        let js = connect(url, "bench reader").await?;
        let mut first: Option<(Instant, f64)> = None;
        let limit = Instant::now() + Duration::from_secs(600);
        loop {
            let count = match js.get_stream(&stream).await {
                Ok(mut s) => s.info().await.map(|i| i.state.messages).unwrap_or(0),
                Err(_) => 0,
            };
            if count > 0 && first.is_none() {
                first = Some((Instant::now(), cpu_seconds()));
            }
            if count >= all {
                let (t, c) = first.unwrap_or((Instant::now(), cpu_seconds()));
                return Ok::<_, Box<dyn std::error::Error>>((
                    t.elapsed().as_secs_f64(),
                    cpu_seconds() - c,
                ));
            }
            if Instant::now() > limit {
                return Err(format!("{count} of {all} windows after 600 s").into());
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    })?;
    shutdown.trigger();
    for t in threads {
        t.join().map_err(|_| "an instance panicked")??;
    }
    Ok((secs, cpu))
}

/// CPU seconds of this process (user + system), from `/proc/self/stat`.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let fields: Vec<&str> = stat
        .rsplit(')')
        .next()
        .unwrap_or("")
        .split_whitespace()
        .collect();
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    (ticks(11) + ticks(12)) / 100.0
}
