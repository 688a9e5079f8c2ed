//! A machine's monitor stopped at a window boundary and resumed from its checkpoint (on a new
//! monitor, reading the block it stopped in again) gives the same windows and alarms as one
//! that never stopped; and fleet files' errors name the file, the key and the value.

use std::sync::Arc;

use ambfdi::diagnosis::train_detector;
use ambfdi::fault::{apply, parse_fault};
use ambfdi::monitor::{BaselineSettings, MonitorEvent, MonitorSettings, healthy_baseline};
use ambfdi::simulation::{RunOptions, SimulationPlan, VecSink, View, run};
use ambfdi_fleet::block::SampleBlock;
use ambfdi_fleet::config::{ConfigError, FleetConfig, MachineSetup};
use ambfdi_fleet::machine::{Checkpoint, MachineMonitor};

fn json(e: &[MonitorEvent]) -> Vec<String> {
    e.iter()
        .map(|x| serde_json::to_string(x).unwrap())
        .collect()
}

#[test]
fn a_resumed_monitor_says_what_an_uninterrupted_one_says() {
    let cfg = ambfdi::config::load(None).unwrap();
    let mut settings = ambfdi::config::detector_settings(&cfg).unwrap();
    settings.training.samples = 60;
    settings.training.candidates = 1;
    let detector = train_detector(&cfg.rig, &settings, &|_| {}).unwrap();
    let baseline = Arc::new(
        healthy_baseline(
            &detector,
            View::True,
            detector.calibration.window_s,
            &BaselineSettings::for_detector(&detector),
        )
        .unwrap(),
    );
    let labels = detector.record_channels();
    let mut rig = cfg.rig.clone();
    rig.excitation.noise = rig.excitation.noise.at_level(30.0);
    let faulty = apply(&rig, &parse_fault("sensor-gain:z4=16000").unwrap()).unwrap();
    let plan = SimulationPlan::new(
        &faulty.closed_loop().unwrap(),
        &faulty.excitation,
        &labels,
        View::True,
        1e4,
    )
    .unwrap();
    let mut rec = VecSink::default();
    let options = RunOptions {
        seed: 3,
        n_samples: 200_000,
        stationary_start: true,
    };
    run(&plan, options, &mut rec, &mut |_| {}).unwrap();
    // Blocks of 1500 rows: window boundaries (every 40000) fall inside blocks.
    let blocks: Vec<SampleBlock> = rec
        .y
        .chunks(1500)
        .enumerate()
        .map(|(i, rows)| {
            let b = SampleBlock {
                first_sample: i as u64 * 1500,
                rate_hz: 1e4,
                t0: 0.0,
                labels: Some(labels.clone()),
                columns: labels.len(),
                values: rows.iter().flatten().copied().collect(),
            };
            SampleBlock::decode(&b.encode().unwrap()).unwrap()
        })
        .collect();
    let setup = MachineSetup {
        detector: Arc::new(detector),
        detector_path: "d.json".into(),
        map: None,
    };
    let new = |state| {
        MachineMonitor::new(
            "m",
            setup.clone(),
            baseline.clone(),
            MonitorSettings::default(),
            state,
        )
    };
    // Uninterrupted.
    let mut whole = Vec::new();
    let mut m = new(None);
    for b in &blocks {
        let mut from = 0;
        while from < b.rows() {
            let s = m.feed(b, from).unwrap();
            from = s.rows_done;
            if let Some((e, _)) = s.boundary {
                whole.extend(e);
            }
        }
    }
    let windows = whole
        .iter()
        .filter(|e| matches!(e, MonitorEvent::Window(_)))
        .count();
    assert_eq!(windows, 5);
    assert!(
        whole.iter().any(|e| matches!(e, MonitorEvent::Alarm(_))),
        "the fault alarms"
    );
    // Stopped at the second boundary: the checkpoint (through its JSON) and a new monitor.
    let mut first = Vec::new();
    let mut m = new(None);
    let mut checkpoint = None;
    'outer: for (seq, b) in blocks.iter().enumerate() {
        let mut from = 0;
        while from < b.rows() {
            let s = m.feed(b, from).unwrap();
            from = s.rows_done;
            if let Some((e, state)) = s.boundary {
                first.extend(e);
                if state.window == 2 {
                    checkpoint = Some(Checkpoint {
                        seq: seq as u64,
                        state,
                    });
                    break 'outer;
                }
            }
        }
    }
    let c: Checkpoint =
        serde_json::from_str(&serde_json::to_string(&checkpoint.unwrap()).unwrap()).unwrap();
    let mut m = new(Some(c.state));
    assert_eq!(m.next_sample(), 80_000);
    for b in &blocks[c.seq as usize..] {
        let mut from = 0;
        while from < b.rows() {
            let s = m.feed(b, from).unwrap();
            from = s.rows_done;
            if let Some((e, _)) = s.boundary {
                first.extend(e);
            }
        }
    }
    assert_eq!(json(&first), json(&whole));
}

#[test]
fn fleet_file_errors_name_the_file_the_key_and_the_value() {
    let dir = std::env::temp_dir().join(format!("ambfdi-fleet-config-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let p = write("a.toml", "[machine.m1]\ndetector = \"nowhere.json\"\n");
    let e = FleetConfig::load(&p).unwrap_err();
    assert!(matches!(e, ConfigError::Invalid { .. }), "{e}");
    let t = e.to_string();
    assert!(
        t.contains("a.toml") && t.contains("machine.m1.detector") && t.contains("nowhere.json"),
        "{t}"
    );
    let p = write("b.toml", "default_detector = \"d.json\"\ncolour = 3\n");
    let t = FleetConfig::load(&p).unwrap_err().to_string();
    assert!(t.contains("b.toml") && t.contains("colour"), "{t}");
    let p = write("c.toml", "false_alarm_hours = -1\n[machine.m1]\n");
    let t = FleetConfig::load(&p).unwrap_err().to_string();
    assert!(
        t.contains("c.toml") && t.contains("false_alarm_hours") && t.contains("-1"),
        "{t}"
    );
    let p = write("d.toml", "[machine.\"pump 1\"]\ndetector = \"x.json\"\n");
    let t = FleetConfig::load(&p).unwrap_err().to_string();
    assert!(t.contains("d.toml") && t.contains("pump 1"), "{t}");
    let p = write("e.toml", "");
    let t = FleetConfig::load(&p).unwrap_err().to_string();
    assert!(
        t.contains("e.toml") && t.contains("default_detector"),
        "{t}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
