//! Errors a caller can act on are typed variants with fields, and read as before.

use ambfdi::bearing::AxisId;
use ambfdi::closed_loop::ClosedLoopError;
use ambfdi::config::{DEFAULT_RIG, parse};
use ambfdi::excitation::{ExcitationError, InjectionSettings};
use ambfdi::fault::{FaultError, apply, parse_fault};
use ambfdi::residual::{CorrRef, ResidualError};
use ambfdi::simulation::{ChannelKind, SimulationError, View, build_channels};

fn reference() -> ambfdi::rig::Rig {
    parse(DEFAULT_RIG, "default").unwrap().rig
}

fn axis(s: &str) -> AxisId {
    AxisId::parse(s).unwrap()
}

#[test]
fn unknown_and_missing_channels() {
    let cl = reference().closed_loop().unwrap();
    let build = |l: &[&str]| {
        let labels: Vec<String> = l.iter().map(|s| s.to_string()).collect();
        build_channels(&cl, &labels, View::True).unwrap_err()
    };
    let e = build(&["z1", "z1"]);
    assert_eq!(e, SimulationError::DuplicateChannel("z1".into()));
    assert_eq!(e.to_string(), "channel: channel `z1` is listed twice");
    let d = ChannelKind::TestSignal.label(axis("z1"));
    match build(&[&d]) {
        e @ SimulationError::NoTestSignal { .. } => assert_eq!(
            e.to_string(),
            "channel: `d_z1`: no test signal is injected into `z1` (injected: none)"
        ),
        e => panic!("{e:?}"),
    }
    match build(&["u_x9"]) {
        SimulationError::NoSuchAxis { label, axis } => {
            assert_eq!((&*label, &*axis), ("u_x9", "x9"))
        }
        e => panic!("{e:?}"),
    }
    match build(&["q7"]) {
        e @ SimulationError::NotAState { .. } => {
            assert!(
                e.to_string()
                    .starts_with("channel: `q7` is not a state of this rig (e.g. ")
            )
        }
        e => panic!("{e:?}"),
    }
}

#[test]
fn an_unstable_loop_names_its_eigenvalue() {
    let mut rig = reference();
    // Reverse every sensor: positive feedback.
    for ax in rig.amb_axes() {
        let f = parse_fault(&format!("sensor-gain:{ax}=-38000")).unwrap();
        rig = apply(&rig, &f).unwrap();
    }
    match rig.closed_loop().unwrap().require_stable().unwrap_err() {
        e @ ClosedLoopError::Unstable {
            re,
            n_unstable,
            n_states,
            ..
        } => {
            assert!(re >= 0.0 && n_unstable > 0 && n_unstable <= n_states, "{e}");
            assert!(
                e.to_string().ends_with(&format!(
                    "has a non-negative real part ({n_unstable} of {n_states} eigenvalues are not in the open left half-plane)"
                )),
                "{e}"
            );
        }
        e => panic!("{e:?}"),
    }
}

#[test]
fn faults_off_the_rig() {
    let rig = reference();
    let f = parse_fault("sensor-gain:y2=16000").unwrap();
    match apply(&rig, &f).unwrap_err() {
        e @ FaultError::NotAnAmbAxis { .. } => assert_eq!(
            e.to_string(),
            "fault sensor-gain:y2=16000: `y2` is not an AMB axis of this rig (AMB axes: y1, y4, z1, z4)"
        ),
        e => panic!("{e:?}"),
    }
    let f = parse_fault("shaft-stiffness:9=0.5").unwrap();
    assert!(matches!(
        apply(&rig, &f).unwrap_err(),
        FaultError::NoSuchElement {
            element: 9,
            n_elements: 3,
            ..
        }
    ));
}

#[test]
fn injection_and_correlation_errors() {
    let s = InjectionSettings::multisine(vec![axis("z1"), axis("z1")]);
    let e = s.validate().unwrap_err();
    assert_eq!(e, ExcitationError::DuplicateInjectionAxis(axis("z1")));
    assert_eq!(e.to_string(), "injection: axis z1 is listed twice");
    let e = InjectionSettings::multisine(vec![axis("z1")])
        .period_samples(1234.5)
        .unwrap_err();
    assert!(matches!(e, ExcitationError::PeriodNotWhole { .. }), "{e}");

    let cl = reference().closed_loop().unwrap();
    let c = CorrRef::parse("R(z1,q7)").unwrap();
    match c.indices(&cl).unwrap_err() {
        e @ ResidualError::UnknownSignal { .. } => {
            assert_eq!(e.to_string(), "R(z1,q7): `q7` is not a state of this rig")
        }
        e => panic!("{e:?}"),
    }
}
