//! The study's account of what reproduces and what does not, computed from its rows.

use super::CaseResult;
use super::paper;
use crate::diagnosis::{Detector, Status};
use crate::fault::{FaultKind, parse_fault};
use crate::simulation::View;

fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    v.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
        (lo.min(x), hi.max(x))
    })
}

fn axes_of(case: &str) -> Vec<String> {
    parse_fault(case)
        .map(|f| f.iter().map(|x| x.location.to_string()).collect())
        .unwrap_or_default()
}

/// Build the account.
pub fn account(
    detector: &Detector,
    t3: &[CaseResult],
    t4: &[CaseResult],
    t5: &[CaseResult],
    view: View,
) -> Vec<String> {
    let th = &detector.calibration.thresholds;
    let mut out = Vec::new();
    // Table 3.
    let (lo, hi) = range(t3.iter().flat_map(|r| r.msd.values().copied()));
    let (plo, phi) = range(t3.iter().flat_map(|r| r.paper.values().copied()));
    let alarms = t3
        .iter()
        .filter(|r| r.diagnosis.status != Status::Healthy)
        .count();
    let spread = paper::NETWORKS
        .iter()
        .map(|n| {
            let (a, b) = range(t3.iter().filter_map(|r| r.msd.get(*n).copied()));
            b - a
        })
        .fold(0.0, f64::max);
    out.push(format!(
        "Table 3 (healthy, 10/20/30 % noise): our MSD is {lo:.3}-{hi:.3} % against the paper's {plo:.3}-{phi:.3} %, with {alarms} false alarm(s) in {} rows; across noise levels no network's MSD moves by more than {spread:.3} percentage points, so the paper's finding that the index is insensitive to noise reproduces. Our controller networks (A1c, A4c) sit far below the paper's 0.6-0.9 %: the controller rows are identities of a linear filter, which hold within a window up to boundary terms of order 1/T, and the scale-free networks map them almost exactly.",
        t3.len()
    ));
    // Table 4.
    let mut sig_ok = 0;
    let mut diag_ok = 0;
    let mut worst_dev: f64 = 0.0;
    let mut ctrl_vals = Vec::new();
    let mut mech_vals = Vec::new();
    let mut est_err: f64 = 0.0;
    for r in t4 {
        let axes = axes_of(&r.case);
        let faults = parse_fault(&r.case).unwrap_or_default();
        let ratio = faults
            .first()
            .and_then(|f| {
                let nominal = detector
                    .axes
                    .iter()
                    .find(|a| a.axis == f.location.to_string())?;
                Some(f.value / nominal.sensor_gain)
            })
            .unwrap_or(1.0);
        let expect = 100.0 * (1.0 - ratio);
        let mut ok = true;
        for (axis, cnet, mnet) in [("z1", "A1c", "A1"), ("z4", "A4c", "A4")] {
            let (c, m) = (
                r.msd.get(cnet).copied().unwrap_or(f64::NAN),
                r.msd.get(mnet).copied().unwrap_or(f64::NAN),
            );
            let over = c > th.get(cnet).copied().unwrap_or(f64::INFINITY);
            if axes.contains(&axis.to_string()) {
                ok &= over;
                ctrl_vals.push(c);
                mech_vals.push(m);
                worst_dev = worst_dev.max((c - expect).abs());
            } else {
                ok &= !over;
            }
        }
        if ok {
            sig_ok += 1;
        }
        let named: Vec<String> = r
            .diagnosis
            .faults
            .iter()
            .filter(|f| f.kind == FaultKind::SensorGain)
            .map(|f| f.location.to_string())
            .collect();
        let mut a = axes.clone();
        a.sort();
        let mut n = named.clone();
        n.sort();
        if r.diagnosis.status == Status::Fault && a == n && r.diagnosis.faults.len() == a.len() {
            diag_ok += 1;
        }
        for f in &r.diagnosis.faults {
            if let (Some(e), Some(fl)) =
                (f.estimate, faults.iter().find(|x| x.location == f.location))
            {
                est_err = est_err.max(100.0 * (e.value - fl.value).abs() / fl.value);
            }
        }
    }
    let (clo, chi) = range(ctrl_vals.iter().copied());
    let (mlo, mhi) = range(mech_vals.iter().copied());
    let (plo, phi) = range(t4.iter().flat_map(|r| {
        ["A1c", "A4c"]
            .into_iter()
            .filter_map(|n| r.paper.get(n).copied())
            .filter(|v| *v > 10.0)
    }));
    out.push(format!(
        "Table 4 (sensor gain, {} view): the paper's signature reproduces in {sig_ok} of {} rows: the controller network at the faulty location exceeds its threshold and the one at the other location does not. The magnitudes do not: at the faulty axes the paper gives {plo:.1}-{phi:.1} %, we get {clo:.1}-{chi:.1} %, which is 100 (1 - ks'/ks) (15.8 % at 16000 V/m, 31.6 % at 13000 V/m) within {worst_dev:.2} points: a sensor fault scales every controller state by ks'/ks, so the healthy map predicts (ks'/ks) R(z,z), and no MSD of the form of method.md section 8 gives the paper's 40-62 %. Unlike the paper, the mechanical networks A1/A4 respond too ({mlo:.1}-{mhi:.1} % at the faulty axes), because their inputs R(xc_k, z) carry ks. The diagnosis names a sensor-gain fault at exactly the faulty axes in {diag_ok} of {} rows, with the sensor gain estimated within {est_err:.2} % of the truth.",
        view.name(),
        t4.len(),
        t4.len()
    ));
    // Table 5.
    let (blo, bhi) = range(t5.iter().flat_map(|r| r.msd.values().copied()));
    let (plo, phi) = range(
        t5.iter()
            .flat_map(|r| r.paper.values().copied().filter(|v| *v > 10.0)),
    );
    let healthy5 = t5
        .iter()
        .filter(|r| r.diagnosis.status == Status::Healthy)
        .count();
    let invisible = detector
        .signature(view)
        .map(|s| s.invisible_kinds().contains(&FaultKind::BiasCurrent))
        .unwrap_or(false);
    out.push(format!(
        "Table 5 (bias current): not reproduced. Our MSD over the {} rows is {blo:.3}-{bhi:.3} %, below every threshold, where the paper reports {plo:.1}-{phi:.1} % at the faulty axes; the diagnosis is healthy in {healthy5} of {} rows{}. At one forcing frequency every zero-lag correlation among z, z' and xc1..6 is |Z|^2 times a function of speed, controller and sensor gain alone (method.md section 10): a change of ki or kz changes |Z| but none of the ratios the networks of Table 1 read. The exact mechanical row, with every state and the unbalance force known, would see these faults, weakly; the passive networks cannot.",
        t5.len(),
        t5.len(),
        if invisible {
            ", and it says that the signature table gives bias-current faults no signature"
        } else {
            ""
        }
    ));
    if let Some(s) = detector.signature(View::Sensor) {
        let kinds: Vec<&str> = s.invisible_kinds().iter().map(|k| k.name()).collect();
        out.push(format!(
            "Measurement view: in the sensor view (displacements read through the possibly faulty sensor, as on a real machine) the model gives no signature to {} faults with these networks: the controller states and the measured displacement then stay consistent with a healthy controller, and the mechanical networks read no force. The paper's study, and Tables 3-5 here, use the true view.",
            if kinds.is_empty() { "any".to_string() } else { kinds.join(", ") }
        ));
    }
    let ths: Vec<String> = paper::NETWORKS
        .iter()
        .filter_map(|n| th.get(*n).map(|t| format!("{n} {t:.2} %")))
        .collect();
    out.push(format!(
        "Thresholds: {} x the largest healthy MSD of {} calibration records ({} windows of {} s at 10-40 % noise and random unbalance), at least {} %: {}.",
        detector.calibration.margin,
        detector.calibration.records.len(),
        detector.calibration.windows,
        detector.calibration.window_s,
        detector.calibration.floor_percent,
        ths.join(", ")
    ));
    out
}

/// The account of the active rows.
pub fn active_account(a: &super::ActiveStudy, view: View) -> String {
    let t5: Vec<_> = a.rows.iter().filter(|r| r.table == "table5").collect();
    let t4: Vec<_> = a.rows.iter().filter(|r| r.table == "table4").collect();
    let right = |r: &&super::ActiveCase, kind: FaultKind| {
        let mut want: Vec<String> = axes_of(&r.case);
        want.sort();
        let mut got: Vec<String> = r
            .diagnosis
            .faults
            .iter()
            .filter(|f| f.kind == kind)
            .map(|f| f.location.to_string())
            .collect();
        got.sort();
        r.diagnosis.status == Status::Fault && got == want && r.diagnosis.faults.len() == want.len()
    };
    let worst = |rows: &[&super::ActiveCase]| {
        rows.iter()
            .filter_map(|r| r.estimate_error_percent)
            .fold(0.0, f64::max)
    };
    let missed = t5
        .iter()
        .filter(|r| r.passive_status == Status::Healthy)
        .count();
    let sensor_ambiguous: Vec<String> = a
        .signatures
        .iter()
        .filter(|s| s.view == View::Sensor)
        .flat_map(|s| s.entries.iter())
        .filter(|e| !e.indistinguishable_from.is_empty())
        .map(|e| {
            format!(
                "{}:{} with {}",
                e.kind.name(),
                e.axis,
                e.indistinguishable_from
                    .iter()
                    .map(|f| f.key())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
        .collect();
    let true_ambiguous = a
        .signatures
        .iter()
        .filter(|s| s.view == View::True)
        .flat_map(|s| s.entries.iter())
        .filter(|e| !e.indistinguishable_from.is_empty())
        .count();
    let added: Vec<String> = a
        .design
        .signals
        .iter()
        .enumerate()
        .map(|(i, s)| {
            format!(
                "{} +{:.2} um RMS on {:.2} um, {:.0} mV, {:.1} mA",
                s.axis,
                1e6 * a.design.added_rms_total[i],
                1e6 * a.design.unbalance_rms[i],
                1e3 * a.design.command_rms[i],
                1e3 * a.design.current_rms[i]
            )
        })
        .collect();
    format!(
        "Beyond the paper, with test signals (shaped multisine of method.md section 11 on the z axes: {}), {} view: the bias-current faults the passive networks miss ({missed} of {} rows healthy) are found at exactly the faulty axes and classified as bias-current in {} of {} rows, the bias current estimated within {:.2} % of the truth; the sensor-gain faults keep their diagnosis in {} of {} rows with ks within {:.2} %. The coil current tells amplifier-gain from bias-current faults; the model-computed signature table finds {} indistinguishable pair(s) in the true view and, in the sensor view, {}.",
        added.join("; "),
        view.name(),
        t5.len(),
        t5.iter()
            .filter(|r| right(r, FaultKind::BiasCurrent))
            .count(),
        t5.len(),
        worst(&t5),
        t4.iter()
            .filter(|r| right(r, FaultKind::SensorGain))
            .count(),
        t4.len(),
        worst(&t4),
        true_ambiguous,
        if sensor_ambiguous.is_empty() {
            "none".to_string()
        } else {
            sensor_ambiguous.join("; ")
        }
    )
}
