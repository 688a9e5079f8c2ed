//! The speed band (issue 12): active diagnosis at the record's running speed. The line model is
//! evaluated at the record's speed and the test lines near its 1x, 2x and 3x are dropped, so a
//! healthy machine anywhere in the detector's band (+-10 % of 3000 rpm) raises no alarm at 0-60 %
//! noise and 0.05-0.3 g unbalance per disc at any phases, and a bias-current fault off the rig's
//! speed is found and sized.

use std::sync::OnceLock;

use ambfdi::bearing::AxisId;
use ambfdi::config::{DEFAULT_RIG, parse};
use ambfdi::diagnosis::active::{ActiveDetector, build_active};
use ambfdi::diagnosis::{Detector, Diagnosis, RecordSettings, Status, simulate_evidence};
use ambfdi::excitation::{InjectionSettings, Unbalance};
use ambfdi::fault::{FaultKind, apply, parse_fault};
use ambfdi::rig::{Rig, rpm_to_rad_s};
use ambfdi::simulation::View;

fn rig() -> Rig {
    parse(DEFAULT_RIG, "default").unwrap().rig
}

fn active() -> &'static ActiveDetector {
    static A: OnceLock<ActiveDetector> = OnceLock::new();
    A.get_or_init(|| {
        let axes = vec![AxisId::parse("z1").unwrap(), AxisId::parse("z4").unwrap()];
        build_active(&rig(), &InjectionSettings::multisine(axes), 1e4, 4.0, 1).unwrap()
    })
}

fn detector() -> &'static Detector {
    static D: OnceLock<Detector> = OnceLock::new();
    D.get_or_init(|| Detector::active_only(&rig(), active().clone()))
}

/// The paper's passive networks, trained with the default settings (band calibration included).
fn passive() -> &'static Detector {
    static D: OnceLock<Detector> = OnceLock::new();
    D.get_or_init(|| {
        let cfg = ambfdi::config::load(None).unwrap();
        let s = ambfdi::config::detector_settings(&cfg).unwrap();
        ambfdi::diagnosis::train_detector(&cfg.rig, &s, &|_| {}).unwrap()
    })
}

/// Unbalance per disc: (mass kg, phase rad).
type Discs = [(f64, f64); 4];

/// A record of 8 windows of 4 s at `rpm`, `noise` %, unbalance `(mass kg, phase rad)` per disc.
fn diagnose(
    case: &str,
    rpm: f64,
    noise: f64,
    unbalance: Option<Discs>,
    seed: u64,
    view: View,
) -> Diagnosis {
    diagnose_with(detector(), case, rpm, noise, unbalance, seed, view)
}

/// As [`diagnose`] with a given detector.
fn diagnose_with(
    det: &Detector,
    case: &str,
    rpm: f64,
    noise: f64,
    unbalance: Option<Discs>,
    seed: u64,
    view: View,
) -> Diagnosis {
    let faults = if case.is_empty() {
        vec![]
    } else {
        parse_fault(case).unwrap()
    };
    let mut r = apply(&rig(), &faults)
        .unwrap()
        .with_speed(rpm_to_rad_s(rpm));
    r.excitation.noise = r.excitation.noise.at_level(noise);
    if let Some(u) = unbalance {
        r.excitation.unbalances = (0..4)
            .map(|i| Unbalance {
                node: i,
                mass: u[i].0,
                radius: 0.025,
                phase: u[i].1,
            })
            .collect();
    }
    let settings = RecordSettings {
        rate_hz: 1e4,
        window_s: 4.0,
        windows: 8,
        seed,
        view,
    };
    let evidence = simulate_evidence(det, &r, &settings).unwrap();
    ambfdi::diagnosis::diagnose(det, &evidence).unwrap()
}

#[test]
fn healthy_records_across_the_band_raise_no_alarm() {
    let mut seed = 10;
    for rpm in [2700.0, 2750.0, 2850.0, 3150.0, 3250.0, 3300.0] {
        for view in [View::True, View::Sensor] {
            seed += 1;
            let d = diagnose("", rpm, 30.0, None, seed, view);
            assert_eq!(d.status, Status::Healthy, "{rpm} rpm {view:?}: {d}");
            let a = d.active.as_ref().unwrap();
            assert!((a.speed_rpm - rpm).abs() < 1e-6, "{a}");
            // 1x, 2x, 3x within 1.5 Hz of a line drop it; the interval grows, and says so.
            assert!(a.interval_growth >= 1.0, "{a}");
            if !a.dropped_lines_hz.is_empty() {
                assert!(a.to_string().contains("dropped"), "{a}");
            }
        }
    }
}

#[test]
fn the_running_speed_on_a_test_line_drops_that_line() {
    // 2700 rpm: 1x = 45 Hz, 2x = 90 Hz, 3x = 135 Hz, each a test line.
    let d = diagnose("", 2700.0, 30.0, None, 31, View::True);
    let a = d.active.as_ref().unwrap();
    assert_eq!(a.dropped_lines_hz, vec![45.0, 90.0, 135.0], "{a}");
    assert!(a.interval_growth > 1.0 && a.interval_growth < 1.2, "{a}");
}

#[test]
fn no_false_alarm_at_the_band_corners_from_noise_and_unbalance() {
    // Masses in kg: 0.05 g = 0.05e-3 kg, 0.3 g = 0.3e-3 kg.
    let cases: [(f64, f64, Discs); 6] = [
        (2700.0, 0.0, [(0.05e-3, 0.0); 4]),
        (
            2700.0,
            60.0,
            [(0.3e-3, 0.0), (0.3e-3, 2.0), (0.3e-3, 4.0), (0.3e-3, 1.0)],
        ),
        (3300.0, 60.0, [(0.3e-3, 0.0); 4]),
        (
            3300.0,
            0.0,
            [(0.05e-3, 3.0), (0.3e-3, 0.5), (0.05e-3, 5.0), (0.3e-3, 2.5)],
        ),
        (
            2850.0,
            60.0,
            [(0.05e-3, 0.0), (0.3e-3, 3.1), (0.3e-3, 0.0), (0.05e-3, 3.1)],
        ),
        (
            3150.0,
            30.0,
            [(0.3e-3, 1.5), (0.3e-3, -1.5), (0.3e-3, 1.5), (0.3e-3, -1.5)],
        ),
    ];
    for (i, (rpm, noise, u)) in cases.iter().enumerate() {
        for view in [View::True, View::Sensor] {
            let d = diagnose("", *rpm, *noise, Some(*u), 40 + i as u64, view);
            assert_eq!(
                d.status,
                Status::Healthy,
                "{rpm} rpm {noise} % {u:?} {view:?}: {d}"
            );
        }
    }
}

#[test]
fn a_bias_current_fault_off_the_rigs_speed_is_found_and_sized_within_1_percent() {
    for (rpm, seed) in [(3300.0, 51), (3200.0, 52), (2700.0, 53)] {
        let d = diagnose("bias-current:z1=0.25", rpm, 30.0, None, seed, View::True);
        assert_eq!(d.status, Status::Fault, "{rpm} rpm: {d}");
        assert_eq!(d.faults.len(), 1, "{rpm} rpm: {d}");
        let f = &d.faults[0];
        assert_eq!(f.kind, FaultKind::BiasCurrent, "{d}");
        assert_eq!(f.location.to_string(), "z1", "{d}");
        let e = f.estimate.unwrap();
        assert!(
            ((e.value - 0.25) / 0.25).abs() < 0.01,
            "{rpm} rpm: estimate {}",
            e.value
        );
        assert!(e.interval[0] <= e.value && e.value <= e.interval[1]);
    }
}

#[test]
fn passive_networks_raise_no_alarm_across_the_band_and_at_its_corners() {
    let mut seed = 60;
    for rpm in [2700.0, 2750.0, 2850.0, 3150.0, 3250.0, 3300.0] {
        for view in [View::True, View::Sensor] {
            seed += 1;
            let d = diagnose_with(passive(), "", rpm, 30.0, None, seed, view);
            // In the sensor view the paper's networks see no fault kind at all: inconclusive,
            // which is no alarm.
            let quiet = match view {
                View::True => d.status == Status::Healthy,
                View::Sensor => d.status == Status::Inconclusive,
            };
            assert!(quiet, "{rpm} rpm {view:?}: {d}");
        }
    }
    for (i, (rpm, noise, u)) in [
        (2700.0, 0.0, [(0.05e-3, 0.0); 4]),
        (
            2740.0,
            60.0,
            [(0.3e-3, 0.0), (0.3e-3, 2.0), (0.3e-3, 4.0), (0.3e-3, 1.0)],
        ),
        (
            3300.0,
            60.0,
            [(0.05e-3, 3.0), (0.3e-3, 0.5), (0.05e-3, 5.0), (0.3e-3, 2.5)],
        ),
        (
            2810.0,
            60.0,
            [(0.05e-3, 0.0), (0.3e-3, 3.1), (0.3e-3, 0.0), (0.05e-3, 3.1)],
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let d = diagnose_with(
            passive(),
            "",
            rpm,
            noise,
            Some(u),
            80 + i as u64,
            View::True,
        );
        if noise == 0.0 {
            // Noise-free at 0.05 g the derivative-filter states carry almost nothing and the
            // plausibility check (RMS within 30x of the model's at 30 % noise) calls the record
            // unusable: no fault alarm, but no verdict either (a known limit, README).
            assert!(
                matches!(d.status, Status::Healthy | Status::Unusable),
                "{rpm} rpm {noise} % {u:?}: {d}"
            );
        } else {
            assert_eq!(d.status, Status::Healthy, "{rpm} rpm {noise} % {u:?}: {d}");
        }
    }
    // The controller networks keep their sensitivity at the band's low end.
    let d = diagnose_with(
        passive(),
        "sensor-gain:z4=16000",
        2700.0,
        30.0,
        None,
        90,
        View::True,
    );
    assert_ne!(d.status, Status::Healthy, "{d}");
}
