//! Commissioning (issue 12): a machine that differs from its model as every real one does (disc 1
//! mass +4 %, Young's modulus -3 %, structural damping x2; used only to simulate), diagnosed by the
//! nominal active detector commissioned on two of its own healthy 32 s records. Faults are then
//! changes from the commissioned state, in absolute units.

use std::sync::OnceLock;

use ambfdi::bearing::AxisId;
use ambfdi::config::{DEFAULT_RIG, parse};
use ambfdi::diagnosis::active::build_active;
use ambfdi::diagnosis::{
    CommissionSettings, Commissioning, Detector, Diagnosis, Evidence, RecordSettings, Status,
    commission, diagnose, simulate_evidence,
};
use ambfdi::excitation::InjectionSettings;
use ambfdi::fault::{FaultKind, apply, parse_fault};
use ambfdi::rig::Rig;
use ambfdi::simulation::View;

fn nominal() -> Rig {
    parse(DEFAULT_RIG, "default").unwrap().rig
}

/// The machine: the nominal rig with disc 1 mass +4 %, E -3 %, structural damping x2.
fn machine() -> Rig {
    let mut r = nominal();
    r.rotor.discs[0].mass *= 1.04;
    for e in r.rotor.elements.iter_mut() {
        e.youngs_modulus *= 0.97;
    }
    r.rotor.structural_beta *= 2.0;
    r
}

fn detector() -> &'static Detector {
    static D: OnceLock<Detector> = OnceLock::new();
    D.get_or_init(|| {
        let axes = vec![AxisId::parse("z1").unwrap(), AxisId::parse("z4").unwrap()];
        let ad =
            build_active(&nominal(), &InjectionSettings::multisine(axes), 1e4, 4.0, 1).unwrap();
        Detector::active_only(&nominal(), ad)
    })
}

/// A 32 s record (8 windows of 4 s) of the machine with `case` at 30 % noise.
fn record(case: &str, seed: u64) -> Evidence {
    let faults = if case.is_empty() {
        vec![]
    } else {
        parse_fault(case).unwrap()
    };
    let mut r = apply(&machine(), &faults).unwrap();
    r.excitation.noise = r.excitation.noise.at_level(30.0);
    let s = RecordSettings {
        rate_hz: 1e4,
        window_s: 4.0,
        windows: 8,
        seed,
        view: View::True,
    };
    simulate_evidence(detector(), &r, &s).unwrap()
}

fn commissioned() -> &'static Commissioning {
    static C: OnceLock<Commissioning> = OnceLock::new();
    C.get_or_init(|| {
        let recs = [record("", 1001), record("", 1002)];
        commission(detector(), &recs, &CommissionSettings::default()).unwrap()
    })
}

fn only_fault(d: &Diagnosis, kind: FaultKind, axis: &str, truth: f64, tol: f64) {
    assert_eq!(d.status, Status::Fault, "{d}");
    assert_eq!(d.faults.len(), 1, "{d}");
    let f = &d.faults[0];
    assert_eq!(f.kind, kind, "{d}");
    assert_eq!(f.location.to_string(), axis, "{d}");
    let e = f.estimate.unwrap();
    assert!(
        ((e.value - truth) / truth).abs() < tol,
        "estimate {} for {truth}: {d}",
        e.value
    );
    assert!(e.interval[0] <= e.value && e.value <= e.interval[1], "{d}");
}

#[test]
fn the_uncommissioned_detector_mistakes_the_model_error_for_a_fault() {
    // The premise: without commissioning, the mismatch reads as a bias-current change.
    let d = diagnose(detector(), &record("", 1003)).unwrap();
    assert_ne!(d.status, Status::Healthy, "{d}");
}

#[test]
fn commissioning_learns_a_baseline_and_raises_no_warning_on_healthy_records() {
    let c = commissioned();
    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
    let ib = c
        .baseline
        .iter()
        .find(|e| e.axis == "z1" && e.parameter == "bias_current")
        .unwrap();
    assert!(ib.interval[0] < ib.estimate && ib.estimate < ib.interval[1]);
    assert_eq!(ib.unit, "A");
    // The model error moves the fit by a few per cent, not more.
    assert!((ib.estimate / 0.307 - 1.0).abs() < 0.1, "{ib:?}");
    // It survives the detector file.
    let back = Detector::from_json(&c.detector.to_json()).unwrap();
    assert!(back.active.unwrap().baseline.is_some());
}

#[test]
fn the_commissioned_detector_finds_a_third_healthy_record_healthy() {
    let d = diagnose(&commissioned().detector, &record("", 1004)).unwrap();
    assert_eq!(d.status, Status::Healthy, "{d}");
    assert!(d.to_string().contains("commissioned"), "{d}");
}

#[test]
fn a_bias_current_fault_is_found_at_z1_only_and_sized_within_1_5_percent() {
    let d = diagnose(
        &commissioned().detector,
        &record("bias-current:z1=0.26", 1005),
    )
    .unwrap();
    only_fault(&d, FaultKind::BiasCurrent, "z1", 0.26, 0.015);
}

#[test]
fn a_sensor_gain_fault_is_found_at_z4_only_and_sized_within_1_5_percent() {
    let d = diagnose(
        &commissioned().detector,
        &record("sensor-gain:z4=16500", 1006),
    )
    .unwrap();
    only_fault(&d, FaultKind::SensorGain, "z4", 16500.0, 0.015);
}

#[test]
fn commissioning_on_a_faulty_record_warns_and_names_the_axis() {
    let recs = [record("bias-current:z4=0.25", 1007)];
    let c = commission(detector(), &recs, &CommissionSettings::default()).unwrap();
    assert!(!c.warnings.is_empty(), "no warning");
    assert!(
        c.warnings.iter().all(|w| w.axis == "z4"),
        "{:?}",
        c.warnings
    );
    assert!(c.warnings[0].to_string().contains("not healthy"));
}

#[test]
fn model_updating_recovers_the_machines_parameters_and_the_baseline_returns_to_nominal() {
    let recs = [record("", 1001), record("", 1002)];
    let rig = nominal();
    let settings = CommissionSettings {
        fit: ambfdi::diagnosis::FitParameter::parse_list(
            "youngs_modulus,disc_mass,structural_beta,kz",
            &rig,
        )
        .unwrap(),
        ..CommissionSettings::default()
    };
    let c = commission(detector(), &recs, &settings).unwrap();
    let u = c.update.as_ref().unwrap();
    assert!(u.chi2_after < u.chi2_before, "{u:?}");
    let truth = machine();
    for p in &u.parameters {
        let k = ambfdi::diagnosis::FitParameter::parse_list(&p.name, &rig).unwrap()[0];
        let want = k.value(&truth);
        // Within 3 of its own standard deviations of the machine's value.
        assert!(
            (p.value - want).abs() < 3.0 * p.sd,
            "{}: {} +- {} for {want}",
            p.name,
            p.value,
            p.sd
        );
    }
    let ib = c
        .baseline
        .iter()
        .find(|e| e.axis == "z1" && e.parameter == "bias_current")
        .unwrap();
    assert!((ib.estimate / 0.307 - 1.0).abs() < 0.005, "{ib:?}");
    let d = diagnose(&c.detector, &record("bias-current:z1=0.26", 1005)).unwrap();
    only_fault(&d, FaultKind::BiasCurrent, "z1", 0.26, 0.015);
    let text = ambfdi::config::updated_rig_file(ambfdi::config::DEFAULT_RIG, "default", u).unwrap();
    let back = parse(&text, "updated").unwrap().rig;
    assert!((back.rotor.discs[0].mass - u.parameters[1].value).abs() < 1e-12);
}
