//! Isolation does not depend on the training seed (issue 12): detectors trained with seeds 1-5
//! (their networks, candidates and calibration) give the same verdict, fault kinds and locations
//! on the Table-4 sensor-gain cases and on 5 % sensor-gain faults (19000 -> 18050 V/m, two
//! records each), true view, 30 % noise, 8 windows of 4 s.

use std::collections::BTreeSet;

use rayon::prelude::*;

use ambfdi::diagnosis::{Detector, RecordSettings, Status, diagnose, simulate_evidence};
use ambfdi::fault::{apply, parse_fault};
use ambfdi::simulation::View;

fn trained(seed: u64) -> Detector {
    let cfg = ambfdi::config::load(None).unwrap();
    let mut s = ambfdi::config::detector_settings(&cfg).unwrap();
    s.training.seed = seed;
    s.training.network.lm.seed = seed;
    ambfdi::diagnosis::train_detector(&cfg.rig, &s, &|_| {}).unwrap()
}

/// Status and the (kind, location) of every fault of every hypothesis.
fn verdict(det: &Detector, case: &str, seed: u64) -> (Status, BTreeSet<String>) {
    let cfg = ambfdi::config::load(None).unwrap();
    let rig = apply(&cfg.rig, &parse_fault(case).unwrap()).unwrap();
    let settings = RecordSettings {
        rate_hz: 1e4,
        window_s: 4.0,
        windows: 8,
        seed,
        view: View::True,
    };
    let evidence = simulate_evidence(det, &rig, &settings).unwrap();
    let d = diagnose(det, &evidence).unwrap();
    let faults = d
        .candidates()
        .iter()
        .map(|f| format!("{:?} {:?}", f.kind, f.location))
        .collect();
    (d.status, faults)
}

#[test]
fn seeds_one_to_five_isolate_alike() {
    let cases = [
        "sensor-gain:z1=16000",
        "sensor-gain:z4=16000",
        "sensor-gain:z1=16000,z4=16000",
        "sensor-gain:z1=13000",
        "sensor-gain:z4=13000",
        "sensor-gain:z1=13000,z4=13000",
        "sensor-gain:z1=18050",
        "sensor-gain:z4=18050",
    ];
    // Trained side by side (each detector is the same at any thread count).
    let detectors: Vec<Detector> = (1..=5u64).into_par_iter().map(trained).collect();
    // The small faults on two records each.
    let records = cases.iter().enumerate().flat_map(|(i, c)| {
        let n = if c.ends_with("18050") { 2 } else { 1 };
        (0..n).map(move |r| (*c, 100 + i as u64 + 100 * r))
    });
    for (case, record_seed) in records {
        let reference = verdict(&detectors[0], case, record_seed);
        assert_eq!(reference.0, Status::Fault, "{case}, seed 1: {reference:?}");
        let kinds = reference.1.len();
        let axes = case.matches('=').count();
        assert_eq!(kinds, axes, "{case}, seed 1: {reference:?}");
        for (s, det) in detectors.iter().enumerate().skip(1) {
            let v = verdict(det, case, record_seed);
            assert_eq!(v, reference, "{case}: seed {} against seed 1", s + 1);
        }
    }
}
