//! Literature case: the reference rig of method.md (sections 1-4), with stated tolerances.

use ambfdi::analysis::{
    ModalSettings, Whirl, campbell, modal_analysis, speed_range, undamped_frequencies,
};
use ambfdi::config::{DEFAULT_RIG, parse};
use ambfdi::rig::rpm_to_rad_s;

#[test]
fn free_free_non_rotating_frequencies() {
    // method.md section 1: 43.36, 120.87, 355.29, 435.04, 617.51, 757.56 Hz per plane.
    let rig = parse(DEFAULT_RIG, "default").unwrap().rig;
    let mats = rig.rotor.matrices();
    let f = undamped_frequencies(&mats.m, &mats.k).unwrap();
    let per_plane: Vec<f64> = f.iter().step_by(2).copied().collect();
    assert!(per_plane[0] < 1e-3 && per_plane[1] < 1e-3);
    let want = [43.36, 120.87, 355.29, 435.04, 617.51, 757.56];
    for (got, want) in per_plane[2..].iter().zip(want) {
        assert!((got - want).abs() < 0.01, "{got} Hz vs {want} Hz");
    }
}

#[test]
fn gyroscopic_splitting_forward_up_backward_down() {
    // Free-free rotor (no bearings) at 3000 rpm: the first bending pair splits around 43.36 Hz.
    let mut rig = parse(DEFAULT_RIG, "default").unwrap().rig;
    rig.bearings.clear();
    let cl = rig.closed_loop_at(rpm_to_rad_s(3000.0)).unwrap();
    let m = modal_analysis(&cl, &ModalSettings::default()).unwrap();
    let mut near: Vec<_> = m
        .modes
        .iter()
        .filter(|md| (md.natural_frequency_hz - 43.36).abs() < 5.0)
        .collect();
    near.sort_by(|a, b| a.natural_frequency_hz.total_cmp(&b.natural_frequency_hz));
    assert_eq!(near.len(), 2, "{near:?}");
    assert_eq!(near[0].whirl, Whirl::Backward);
    assert_eq!(near[1].whirl, Whirl::Forward);
    assert!(near[0].natural_frequency_hz < 43.36 - 0.01);
    assert!(near[1].natural_frequency_hz > 43.36 + 0.01);
    // Free-free: the rigid-body modes make the loop "not stable", reported without error.
    assert!(!m.stable);
}

#[test]
fn reference_rig_is_stable_from_0_to_3300_rpm() {
    let rig = parse(DEFAULT_RIG, "default").unwrap().rig;
    let speeds = speed_range(0.0, 3300.0, 300.0).unwrap();
    let c = campbell(&rig, &speeds, false).unwrap();
    for p in &c.points {
        assert!(
            p.stable,
            "unstable at {} rpm: max Re {}",
            p.speed_rpm, p.max_real_part
        );
    }
    let cl = rig.closed_loop().unwrap();
    assert_eq!(cl.n_states(), 56);
    assert!(cl.require_stable().is_ok());
}

#[test]
fn weak_controller_is_unstable_and_named() {
    let text = DEFAULT_RIG.replace(
        "controller = \"reference\"",
        "controller = { kind = \"pid\", kp = 650.0, kd = 4.0, ki = 1.0e4 }",
    );
    let rig = parse(&text, "weak").unwrap().rig;
    let cl = rig.closed_loop().unwrap();
    let err = cl.require_stable().unwrap_err().to_string();
    assert!(
        err.contains("unstable") && err.contains("eigenvalue"),
        "{err}"
    );
}

#[test]
fn state_labels_follow_method_md() {
    let rig = parse(DEFAULT_RIG, "default").unwrap().rig;
    let cl = rig.closed_loop().unwrap();
    assert_eq!(cl.state_labels()[0], "y1");
    assert_eq!(cl.state_labels()[8], "z1");
    assert_eq!(cl.state_labels()[16 + 8], "dz1");
    assert_eq!(cl.state_labels()[32], "xc1_y1");
    assert_eq!(cl.state_labels()[38], "xc1_y4");
    assert_eq!(cl.state_labels()[44 + 2], "xc3_z1");
    assert_eq!(cl.state_labels()[55], "xc6_z4");
}
