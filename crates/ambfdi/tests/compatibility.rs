//! Compatibility equations (paper Eq. 13, method.md section 7) derived from the closed-loop
//! structure, checked against the analytic correlations of the reference rig.

use ambfdi::analysis::covariance;
use ambfdi::bearing::AxisId;
use ambfdi::config::{DEFAULT_RIG, parse};
use ambfdi::fault::{apply, parse_fault};
use ambfdi::residual::{
    AxisEquations, CorrRef, MeasurementSet, Quantity, Status, correlation_set, paper_networks,
};
use ambfdi::rig::{Rig, rpm_to_rad_s};

fn reference() -> Rig {
    parse(DEFAULT_RIG, "default").unwrap().rig
}

fn measured(cl: &ambfdi::closed_loop::ClosedLoop) -> MeasurementSet {
    MeasurementSet::default_for(cl, &["y3".into(), "z3".into()])
}

#[test]
fn every_equation_holds_on_analytic_correlations() {
    let base = reference();
    for (rpm, noise) in [
        (3000.0, 30.0),
        (3000.0, 0.0),
        (2700.0, 10.0),
        (3300.0, 40.0),
        (1500.0, 20.0),
    ] {
        let mut rig = base.with_speed(rpm_to_rad_s(rpm));
        rig.excitation.noise = rig.excitation.noise.at_level(noise);
        let cl = rig.closed_loop().unwrap();
        let cov = covariance(&cl, &rig.excitation).unwrap();
        let set = correlation_set(&cl, &cov, &rig.excitation.unbalances);
        let ms = measured(&cl);
        for axis in rig.amb_axes() {
            let eqs = AxisEquations::derive(&cl, axis, &ms).unwrap();
            for eq in eqs.all() {
                let r = eq.evaluate(&set);
                assert!(r.scale > 0.0);
                assert!(
                    r.relative.abs() < 1e-9,
                    "{} at {rpm} rpm, {noise} % noise: relative residual {:e}",
                    eq.name,
                    r.relative
                );
            }
        }
    }
}

#[test]
fn vanishing_terms_are_detected_not_listed() {
    let rig = reference();
    let cl = rig.closed_loop().unwrap();
    let z1 = AxisId::parse("z1").unwrap();
    let eqs = AxisEquations::derive(&cl, z1, &measured(&cl)).unwrap();
    let idx = |l: &str| cl.state_index(l).unwrap();
    let status = |a: &str, b: &str| {
        let q = Quantity::corr(idx(a), idx(b));
        eqs.all()
            .flat_map(|e| e.terms.iter())
            .find(|t| t.quantity == q)
            .map(|t| t.status)
    };
    assert_eq!(status("z1", "dz1"), Some(Status::Vanishes));
    assert_eq!(status("xc6_z1", "z1"), Some(Status::Vanishes));
    assert_eq!(status("z1", "z1"), Some(Status::Measured));
    assert_eq!(status("z1", "z2"), Some(Status::Unmeasured));
    // The unbalance cross-term E[f_z1 z1] is in the mechanical row and unmeasured.
    let f = eqs
        .mechanical
        .terms
        .iter()
        .find(|t| matches!(t.quantity, Quantity::Input(m, l) if m == cl.axis(z1).unwrap().dof && l == idx("z1")))
        .unwrap();
    assert_eq!(f.status, Status::Unmeasured);
    // Neither row holds the noise intensity.
    assert!(
        eqs.all()
            .all(|e| e.terms.iter().all(|t| t.quantity != Quantity::Noise))
    );
}

fn coefficients(rig: &Rig, row: usize) -> Vec<(Quantity, f64)> {
    let cl = rig.closed_loop().unwrap();
    let eqs = AxisEquations::derive(&cl, AxisId::parse("z1").unwrap(), &measured(&cl)).unwrap();
    let eq = if row == 0 {
        &eqs.mechanical
    } else {
        &eqs.controller[row - 1]
    };
    eq.terms
        .iter()
        .map(|t| (t.quantity, t.coefficient))
        .collect()
}

#[test]
fn controller_rows_hold_the_sensor_gain_mechanical_row_the_bearing_constants() {
    let base = reference();
    let sensor = apply(&base, &parse_fault("sensor-gain:z1=15000").unwrap()).unwrap();
    let bias = apply(&base, &parse_fault("bias-current:z1=0.25").unwrap()).unwrap();
    let amp = apply(&base, &parse_fault("amplifier-gain:z1=-0.2").unwrap()).unwrap();
    // Mechanical row: changes with ib (ki, kz) and kp, not with ks.
    assert_eq!(coefficients(&base, 0), coefficients(&sensor, 0));
    assert_ne!(coefficients(&base, 0), coefficients(&bias, 0));
    assert_ne!(coefficients(&base, 0), coefficients(&amp, 0));
    // Controller rows with a sensor input (Bc != 0): change with ks only.
    for k in [2, 4, 5, 6] {
        assert_ne!(
            coefficients(&base, k),
            coefficients(&sensor, k),
            "row xc{k}"
        );
        assert_eq!(coefficients(&base, k), coefficients(&bias, k), "row xc{k}");
        assert_eq!(coefficients(&base, k), coefficients(&amp, k), "row xc{k}");
    }
}

#[test]
fn paper_networks_are_table_1() {
    let rig = reference();
    let cl = rig.closed_loop().unwrap();
    let ms = measured(&cl);
    let text = |v: &[CorrRef]| {
        v.iter()
            .map(|c| c.to_string())
            .collect::<Vec<_>>()
            .join(" ")
    };
    let mut got = std::collections::BTreeMap::new();
    for axis in rig.amb_axes() {
        let eqs = AxisEquations::derive(&cl, axis, &ms).unwrap();
        for n in paper_networks(&eqs, &cl) {
            n.validate(&cl, &ms.labels).unwrap();
            got.insert(n.name.clone(), (text(&n.inputs), n.output.to_string()));
        }
    }
    // method.md section 7 (paper Table 1 without the terms that vanish at zero lag).
    assert_eq!(
        got["A1"].0,
        "R(dz1,dz1) R(xc1_z1,z1) R(xc2_z1,z1) R(xc3_z1,z1) R(xc4_z1,z1)"
    );
    assert_eq!(
        got["A4"].0,
        "R(z3,z4) R(dz4,dz4) R(xc1_z4,z4) R(xc2_z4,z4) R(xc3_z4,z4) R(xc4_z4,z4)"
    );
    assert_eq!(
        got["A1c"].0,
        "R(xc1_z1,z1) R(xc2_z1,z1) R(xc3_z1,z1) R(xc4_z1,z1) R(xc5_z1,z1)"
    );
    assert_eq!(
        got["A4c"].0,
        "R(xc1_z4,z4) R(xc2_z4,z4) R(xc3_z4,z4) R(xc4_z4,z4) R(xc5_z4,z4)"
    );
    assert_eq!(got["A1"].1, "R(z1,z1)");
    assert_eq!(got["A4c"].1, "R(z4,z4)");
    // y-axis twins.
    assert_eq!(
        got["A1cy"].0,
        "R(xc1_y1,y1) R(xc2_y1,y1) R(xc3_y1,y1) R(xc4_y1,y1) R(xc5_y1,y1)"
    );
    assert_eq!(got.len(), 8);
}

#[test]
fn unmeasured_or_vanishing_network_inputs_are_refused() {
    let rig = reference();
    let cl = rig.closed_loop().unwrap();
    let ms = measured(&cl);
    let mut spec = ambfdi::residual::NetworkSpec {
        name: "bad".into(),
        inputs: vec![CorrRef::new("z2", "z1")],
        output: CorrRef::new("z1", "z1"),
        axis: None,
        kind: ambfdi::residual::NetworkKind::User,
    };
    let e = spec.validate(&cl, &ms.labels).unwrap_err().to_string();
    assert!(e.contains("z2") && e.contains("not measured"), "{e}");
    spec.inputs = vec![CorrRef::new("xc6_z1", "z1")];
    let e = spec.validate(&cl, &ms.labels).unwrap_err().to_string();
    assert!(e.contains("identically zero"), "{e}");
    assert!(CorrRef::parse("R(z1 z1)").is_err());
    assert_eq!(
        CorrRef::parse(" R( z1 , xc1_z1 ) ").unwrap(),
        CorrRef::new("z1", "xc1_z1")
    );
}
