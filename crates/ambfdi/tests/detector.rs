//! Detector: training (deterministic, accurate on held-out healthy samples), saved files, and the
//! diagnosis of simulated healthy and faulty records (method.md sections 8-10).

use std::sync::OnceLock;

use ambfdi::config::{DEFAULT_RIG, detector_settings, parse};
use ambfdi::diagnosis::{
    Detector, DetectorError, Diagnosis, HealthyJob, RecordSettings, Status, band_jobs, calibrate,
    diagnose, healthy_jobs, simulate_evidence, simulate_healthy, train_detector,
};
use ambfdi::fault::{FaultKind, apply, parse_fault};
use ambfdi::rig::Rig;
use ambfdi::simulation::View;

fn rig() -> Rig {
    parse(DEFAULT_RIG, "default").unwrap().rig
}

fn detector() -> &'static Detector {
    static D: OnceLock<Detector> = OnceLock::new();
    D.get_or_init(|| {
        let cfg = parse(DEFAULT_RIG, "default").unwrap();
        let s = detector_settings(&cfg).unwrap();
        train_detector(&cfg.rig, &s, &|_| {}).unwrap()
    })
}

fn record(faults: &str, noise: f64, seed: u64, view: View) -> Diagnosis {
    let d = detector();
    let f = if faults.is_empty() {
        vec![]
    } else {
        parse_fault(faults).unwrap()
    };
    let mut r = apply(&rig(), &f).unwrap();
    r.excitation.noise = r.excitation.noise.at_level(noise);
    let v = simulate_evidence(
        d,
        &r,
        &RecordSettings {
            seed,
            view,
            ..Default::default()
        },
    )
    .unwrap();
    diagnose(d, &v).unwrap()
}

#[test]
fn networks_predict_held_out_healthy_samples_within_0_05_percent() {
    for n in &detector().networks {
        let r = &n.report;
        assert!(
            r.validation_msd_percent < 0.05,
            "{}: held-out MSD {} % (mse {:e}, {:?})",
            n.spec.name,
            r.validation_msd_percent,
            r.mse,
            r.termination
        );
    }
}

#[test]
fn training_is_deterministic_for_a_seed() {
    let cfg = parse(DEFAULT_RIG, "default").unwrap();
    let mut s = detector_settings(&cfg).unwrap();
    s.training.samples = 60;
    s.training.validation_samples = 10;
    s.calibration.noise_percent = vec![30.0];
    s.calibration.random_unbalance_records = 0;
    s.calibration.windows = 2;
    s.calibration.window_s = 0.5;
    let a = train_detector(&cfg.rig, &s, &|_| {}).unwrap();
    let b = train_detector(&cfg.rig, &s, &|_| {}).unwrap();
    for (x, y) in a.networks.iter().zip(b.networks.iter()) {
        let px: Vec<u64> = x.model.mlp.params().iter().map(|v| v.to_bits()).collect();
        let py: Vec<u64> = y.model.mlp.params().iter().map(|v| v.to_bits()).collect();
        assert_eq!(px, py, "{}", x.spec.name);
    }
    assert_eq!(a.calibration.thresholds, b.calibration.thresholds);
    s.training.seed = 99;
    s.training.network.lm.seed = 99;
    let c = train_detector(&cfg.rig, &s, &|_| {}).unwrap();
    assert_ne!(
        a.networks[0].model.mlp.params(),
        c.networks[0].model.mlp.params()
    );
}

#[test]
fn detector_file_round_trips_and_refuses_damage() {
    let d = detector();
    let text = d.to_json();
    let back = Detector::from_json(&text).unwrap();
    assert_eq!(back.to_json(), text, "round trip");
    for n in &d.networks {
        let b = back.network(&n.spec.name).unwrap();
        let x: Vec<f64> = (0..n.spec.inputs.len())
            .map(|i| 1e-8 * (1.0 + i as f64))
            .collect();
        assert_eq!(n.predict(&x).to_bits(), b.predict(&x).to_bits());
    }
    let truncated = &text[..text.len() / 2];
    assert!(matches!(
        Detector::from_json(truncated),
        Err(DetectorError::Corrupt(_))
    ));
    let edited = text.replacen("\"error_goal\": 1e-7", "\"error_goal\": 1e-5", 1);
    assert_ne!(edited, text);
    let e = Detector::from_json(&edited).unwrap_err();
    assert!(matches!(e, DetectorError::Checksum { .. }), "{e}");
    assert!(e.to_string().contains("edited"));
    let other = text.replacen("ambfdi-detector", "something-else", 1);
    assert!(matches!(
        Detector::from_json(&other),
        Err(DetectorError::Format(_))
    ));
    assert!(matches!(
        Detector::from_json("not json"),
        Err(DetectorError::Corrupt(_))
    ));
}

#[test]
fn healthy_records_raise_no_alarm() {
    for (noise, seed) in [(10.0, 11), (20.0, 12), (30.0, 13), (30.0, 14), (20.0, 15)] {
        let det = record("", noise, seed, View::True);
        assert_eq!(det.status, Status::Healthy, "{noise} % seed {seed}: {det}");
    }
}

#[test]
fn sensor_gain_faults_are_found_where_they_are() {
    let d = detector();
    for (case, axes) in [
        ("sensor-gain:z1=16000", vec!["z1"]),
        ("sensor-gain:z4=16000", vec!["z4"]),
        ("sensor-gain:z1=13000,z4=13000", vec!["z1", "z4"]),
    ] {
        let det = record(case, 30.0, 21, View::True);
        let p = det.passive.as_ref().unwrap();
        for (axis, net) in [("z1", "A1c"), ("z4", "A4c")] {
            let over = p.msd[net] > p.thresholds[net];
            assert_eq!(
                over,
                axes.contains(&axis),
                "{case}: {net} {} vs {}",
                p.msd[net],
                p.thresholds[net]
            );
        }
        assert_eq!(det.status, Status::Fault, "{case}: {det}");
        let mut got: Vec<String> = det.faults.iter().map(|f| f.location.to_string()).collect();
        got.sort();
        assert_eq!(got, axes, "{case}");
        let faults = parse_fault(case).unwrap();
        for f in &det.faults {
            assert_eq!(f.kind, FaultKind::SensorGain);
            let truth = faults
                .iter()
                .find(|x| x.location == f.location)
                .unwrap()
                .value;
            let est = f.estimate.unwrap().value;
            assert!(
                (est - truth).abs() < 0.01 * truth,
                "{case}: ks estimated {est}, true {truth}"
            );
        }
    }
    // Without faults, the y networks stay quiet too.
    assert!(d.networks.iter().any(|n| n.spec.name == "A1cy"));
}

#[test]
fn unbalance_change_is_not_a_sensor_or_bearing_fault() {
    for case in [
        "unbalance:3=0.0002@90",
        "unbalance:1=0.0002@120",
        "unbalance:4=0.0002@-90",
    ] {
        let det = record(case, 30.0, 31, View::True);
        assert!(
            det.candidates().iter().all(|f| !f.kind.is_electrical()),
            "{case}: {det}"
        );
        assert_ne!(det.status, Status::Fault, "{case}: {det}");
    }
}

#[test]
fn bias_current_faults_are_reported_as_invisible() {
    let det = record("bias-current:z1=0.25", 30.0, 41, View::True);
    assert_eq!(det.status, Status::Healthy);
    let blind = det
        .blind_spots
        .iter()
        .find(|b| b.kind == FaultKind::BiasCurrent)
        .expect("bias current is a blind spot");
    assert_eq!(blind.remedy, ambfdi::diagnosis::Remedy::InjectTestSignals);
    assert!(det.to_string().contains("cannot see"), "{det}");
    // In the sensor view the passive networks see nothing: inconclusive, never healthy.
    let det = record("sensor-gain:z4=16000", 30.0, 42, View::Sensor);
    assert_eq!(det.status, Status::Inconclusive, "{det}");
    // And the sensor view: the signature table computed from the model says what is blind there.
    let table = detector().signature(View::Sensor).unwrap();
    assert!(table.invisible_kinds().contains(&FaultKind::SensorGain));
    let table = detector().signature(View::True).unwrap();
    assert!(!table.invisible_kinds().contains(&FaultKind::SensorGain));
}

/// Training simulates its healthy records (selection, calibration, the band's speeds) in one
/// parallel batch beside the networks; the calibration's own entry point, one batch for its own
/// records, gives the same records (their MSD to the bit, not only the thresholds, which may sit
/// at the floor) and thresholds.
#[test]
fn one_batch_of_healthy_records_gives_the_calibration_of_one_batch_per_purpose() {
    let d = detector();
    assert!(
        d.active.is_none(),
        "the default rig trains a passive detector"
    );
    let cfg = parse(DEFAULT_RIG, "default").unwrap();
    let s = detector_settings(&cfg).unwrap();
    let cal = calibrate(
        &cfg.rig,
        &d.networks,
        &d.correlations(),
        &s.calibration,
        s.training.unbalance_mass,
        &[],
    )
    .unwrap();
    assert_eq!(cal.records.len(), d.calibration.records.len());
    for (a, b) in cal.records.iter().zip(&d.calibration.records) {
        assert_eq!(a.seed, b.seed);
        assert_eq!(a.msd.len(), b.msd.len());
        for (name, m) in &a.msd {
            assert!(
                *m > 0.0,
                "{name}: a healthy MSD of exactly 0 would prove nothing"
            );
            assert_eq!(
                m.to_bits(),
                b.msd[name].to_bits(),
                "{name}, seed {}",
                a.seed
            );
        }
    }
    for (name, t) in &cal.thresholds {
        assert_eq!(
            t.to_bits(),
            d.calibration.thresholds[name].to_bits(),
            "{name}"
        );
    }
}

/// Healthy records of several purposes and speeds simulated in one batch have, window by window,
/// the bits they have when each purpose is simulated on its own.
#[test]
fn healthy_records_do_not_depend_on_the_batch_they_are_simulated_in() {
    let d = detector();
    let cfg = parse(DEFAULT_RIG, "default").unwrap();
    let mut s = detector_settings(&cfg).unwrap().calibration;
    (s.windows, s.window_s) = (2, 0.25);
    let corrs = d.correlations();
    let mass = [0.05e-3, 0.3e-3];
    let a = healthy_jobs(&cfg.rig, &s, &[30.0], 1, mass, 0x5E1E);
    let b = band_jobs(&cfg.rig, &s, &[2700.0, 3000.0, 3300.0], mass);
    assert_eq!(b[1].len(), 0, "none at the rig's own speed");
    let all: Vec<HealthyJob> = a.iter().chain(b.iter().flatten()).cloned().collect();
    let together = simulate_healthy(&all, &corrs, &s, &[]).unwrap();
    let mut apart = simulate_healthy(&a, &corrs, &s, &[]).unwrap();
    for speed in &b {
        apart.extend(simulate_healthy(speed, &corrs, &s, &[]).unwrap());
    }
    assert_eq!(together.len(), 2 + 2 * 5);
    assert_eq!(together.len(), apart.len());
    for (x, y) in together.iter().zip(&apart) {
        assert_eq!((x.seed, &x.unbalance), (y.seed, &y.unbalance));
        for (rx, ry) in x.values.rows.iter().zip(&y.values.rows) {
            for (u, v) in rx.iter().zip(ry) {
                assert_eq!(u.to_bits(), v.to_bits(), "seed {}", x.seed);
            }
        }
    }
}
