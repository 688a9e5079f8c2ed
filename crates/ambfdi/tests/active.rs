//! Active diagnosis by test-signal injection (beyond the paper; method.md section 11): detection,
//! location, classification and sizing of actuator and sensor faults, false alarms, the test
//! signal itself, and which faults each view cannot tell apart.

use std::sync::OnceLock;

use ambfdi::bearing::AxisId;
use ambfdi::config::{DEFAULT_RIG, parse};
use ambfdi::diagnosis::active::{ActiveDetector, build_active};
use ambfdi::diagnosis::{Detector, Diagnosis, Note, RecordSettings, Status, simulate_evidence};
use ambfdi::excitation::InjectionSettings;
use ambfdi::fault::{FaultKind, apply, parse_fault};
use ambfdi::rig::Rig;
use ambfdi::simulation::{RunOptions, SimulationPlan, VecSink, View, run};

fn rig() -> Rig {
    parse(DEFAULT_RIG, "default").unwrap().rig
}

fn z_axes() -> Vec<AxisId> {
    vec![AxisId::parse("z1").unwrap(), AxisId::parse("z4").unwrap()]
}

fn active() -> &'static ActiveDetector {
    static A: OnceLock<ActiveDetector> = OnceLock::new();
    A.get_or_init(|| {
        build_active(&rig(), &InjectionSettings::multisine(z_axes()), 1e4, 4.0, 1).unwrap()
    })
}

/// A detector with the test signals only.
fn detector() -> &'static Detector {
    static D: OnceLock<Detector> = OnceLock::new();
    D.get_or_init(|| Detector::active_only(&rig(), active().clone()))
}

/// 8 windows of 4 s at `noise` %, the study's record, diagnosed through the library's one path.
fn diagnose(case: &str, noise: f64, seed: u64, view: View) -> Diagnosis {
    let faults = if case.is_empty() {
        vec![]
    } else {
        parse_fault(case).unwrap()
    };
    let mut r = apply(&rig(), &faults).unwrap();
    r.excitation.noise = r.excitation.noise.at_level(noise);
    let settings = RecordSettings {
        rate_hz: 1e4,
        window_s: 4.0,
        windows: 8,
        seed,
        view,
    };
    let evidence = simulate_evidence(detector(), &r, &settings).unwrap();
    ambfdi::diagnosis::diagnose(detector(), &evidence).unwrap()
}

fn check_found(case: &str, kind: FaultKind, d: &Diagnosis, tolerance: f64) {
    let faults = parse_fault(case).unwrap();
    assert_eq!(d.status, Status::Fault, "{case}: {d}");
    assert_eq!(d.faults.len(), faults.len(), "{case}: {d}");
    for f in &faults {
        let got = d
            .faults
            .iter()
            .find(|x| x.location == f.location)
            .unwrap_or_else(|| panic!("{case}: nothing at {}: {d}", f.location));
        assert_eq!(got.kind, kind, "{case}: {d}");
        let e = got.estimate.unwrap();
        assert!(
            ((e.value - f.value) / f.value).abs() < tolerance,
            "{case}: estimate {}, truth {}",
            e.value,
            f.value
        );
        assert!(e.interval[0] <= e.value && e.value <= e.interval[1]);
        assert_eq!(e.unit, kind.unit());
    }
}

#[test]
fn bias_current_faults_are_found_located_and_sized_within_1_percent() {
    for (i, case) in [
        "bias-current:z1=0.25",
        "bias-current:z4=0.25",
        "bias-current:z1=0.25,z4=0.25",
        "bias-current:z1=0.204",
        "bias-current:z4=0.204",
        "bias-current:z1=0.204,z4=0.204",
    ]
    .iter()
    .enumerate()
    {
        let d = diagnose(case, 30.0, 100 + i as u64, View::True);
        check_found(case, FaultKind::BiasCurrent, &d, 0.01);
    }
}

#[test]
fn sensor_gain_faults_keep_their_diagnosis_with_ks_within_1_percent() {
    for (i, case) in [
        "sensor-gain:z1=16000",
        "sensor-gain:z4=13000",
        "sensor-gain:z1=13000,z4=16000",
    ]
    .iter()
    .enumerate()
    {
        let d = diagnose(case, 30.0, 200 + i as u64, View::True);
        check_found(case, FaultKind::SensorGain, &d, 0.01);
    }
}

#[test]
fn amplifier_gain_faults_are_told_apart_from_bias_current_faults() {
    let d = diagnose("amplifier-gain:z1=-0.2", 30.0, 301, View::True);
    check_found("amplifier-gain:z1=-0.2", FaultKind::AmplifierGain, &d, 0.01);
    // The sensor view as well: the coil current separates the amplifier from the actuator.
    let d = diagnose("amplifier-gain:z4=-0.2", 30.0, 302, View::Sensor);
    check_found("amplifier-gain:z4=-0.2", FaultKind::AmplifierGain, &d, 0.01);
}

#[test]
fn the_sensor_view_cannot_tell_sensor_from_bias_faults_and_says_so() {
    // What the model computes ...
    let table = active().signature(View::Sensor).unwrap();
    let entry = table
        .entries
        .iter()
        .find(|e| e.test_fault.to_grammar().starts_with("sensor-gain:z1"))
        .unwrap();
    let partners: Vec<String> = entry
        .indistinguishable_from
        .iter()
        .map(|f| f.key())
        .collect();
    assert_eq!(partners, vec!["bias-current:z1".to_string()]);
    let truth = active().signature(View::True).unwrap();
    assert!(
        truth
            .entries
            .iter()
            .all(|e| e.indistinguishable_from.is_empty()),
        "{truth:?}"
    );
    // ... is what the tool reports on a record: located, kind ambiguous.
    let d = diagnose("sensor-gain:z1=16000", 30.0, 401, View::Sensor);
    assert_eq!(d.status, Status::Ambiguous, "{d}");
    assert_eq!(d.hypotheses.len(), 2, "{d}");
    let candidates = d.candidates();
    assert!(
        candidates.iter().all(|f| f.location.to_string() == "z1"),
        "{d}"
    );
    let kinds: Vec<FaultKind> = candidates.iter().map(|f| f.kind).collect();
    assert!(kinds.contains(&FaultKind::SensorGain) && kinds.contains(&FaultKind::BiasCurrent));
    assert!(
        d.notes
            .iter()
            .any(|n| matches!(n, Note::Indistinguishable { .. })),
        "{d}"
    );
    assert!(d.to_string().contains("cannot tell apart"), "{d}");
    let sensor = candidates
        .iter()
        .find(|f| f.kind == FaultKind::SensorGain)
        .unwrap();
    assert!((sensor.estimate.unwrap().value - 16000.0).abs() < 160.0);
}

#[test]
fn no_false_alarm_from_noise_or_unbalance() {
    for (case, noise, seed) in [
        ("", 0.0, 1),
        ("", 10.0, 2),
        ("", 30.0, 3),
        ("", 30.0, 4),
        ("", 60.0, 5),
        ("unbalance:2=0.0002@90", 30.0, 6),
        ("unbalance:1=0.0002@120,4=0.0002@-60", 30.0, 7),
    ] {
        for view in [View::True, View::Sensor] {
            let d = diagnose(case, noise, seed, view);
            assert_eq!(
                d.status,
                Status::Healthy,
                "[{case}] {noise} % {view:?}: {d}"
            );
        }
    }
}

#[test]
fn the_test_signal_has_the_configured_level_and_band() {
    let ad = active();
    let design = &ad.design;
    // Lines: z1 on odd, z4 on even multiples of 5 Hz up to 500 Hz, 50 Hz left out.
    let (s1, s4) = (&design.signals[0], &design.signals[1]);
    assert_eq!(s1.period(), 2000);
    assert!(s1.bins.iter().all(|m| m % 2 == 1) && s4.bins.iter().all(|m| m % 2 == 0));
    assert!(!s4.bins.contains(&10) && *s4.bins.last().unwrap() == 100);
    for s in [s1, s4] {
        let total: f64 = s.waveform.iter().map(|v| v * v).sum::<f64>() / s.period() as f64;
        let inband: f64 = s
            .bins
            .iter()
            .map(|m| s.bin_amplitude(*m).norm_sqr() / 2.0)
            .sum();
        assert!(
            (inband / total - 1.0).abs() < 1e-9,
            "power outside the lines"
        );
        assert!(s.bin_amplitude(10).norm() < 1e-12 * s.rms());
    }
    // Level: the displacement it adds at each axis is 10 % of the unbalance vibration there,
    // measured on simulations with and without it (same seed: the difference is its response).
    let r = rig();
    let cl = r.closed_loop().unwrap();
    let labels: Vec<String> = vec!["z1".into(), "z4".into()];
    let go = |signals: &[ambfdi::excitation::TestSignal]| {
        let plan =
            SimulationPlan::with_injection(&cl, &r.excitation, &labels, View::True, 1e4, signals)
                .unwrap();
        let mut s = VecSink::default();
        run(
            &plan,
            RunOptions {
                seed: 9,
                n_samples: 20_000,
                stationary_start: true,
            },
            &mut s,
            &mut |_| {},
        )
        .unwrap();
        s.y
    };
    let (with, without) = (go(&design.signals), go(&[]));
    for ch in 0..2 {
        let rms = (with
            .iter()
            .zip(without.iter())
            .map(|(a, b)| (a[ch] - b[ch]).powi(2))
            .sum::<f64>()
            / with.len() as f64)
            .sqrt();
        let want = design.added_rms_total[ch];
        // The design uses the continuous response with the hold's factor Z(w); the simulation is
        // the exact sampled response; they differ by the aliased images of the held signal.
        assert!(
            (rms / want - 1.0).abs() < 1e-4,
            "added RMS {rms:e} vs design {want:e}"
        );
        let own = design.added_rms[ch] / design.unbalance_rms[ch];
        assert!((own - 0.10).abs() < 1e-12, "own level {own}");
        assert!(rms / design.unbalance_rms[ch] > 0.1 && rms / design.unbalance_rms[ch] < 0.105);
    }
    assert!(
        design.current_rms.iter().all(|i| *i > 0.01 && *i < 0.03),
        "{:?}",
        design.current_rms
    );
}
