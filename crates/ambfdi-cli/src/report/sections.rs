//! The sections of the report page about the model: the rig, stability and modes (with the
//! critical speeds and their margins), signals, the detector and the study.

use std::fmt::Write;

use crate::plot::Figure;
use ambfdi::analysis::Whirl;
use ambfdi::bearing::Bearing;
use ambfdi::diagnosis::Detector;
use ambfdi::rig::Rig;
use ambfdi::study::{CaseResult, StudyResult, paper};

use super::ReportInput;
use super::figures::ModelData;
use super::html::{Cell, Page, code, escape, find, n, num, t};
use super::markdown::{row_label, status, title as table_title};
use super::record::caveats;

pub(super) fn rig_section(pg: &mut Page, input: &ReportInput) {
    let r = input.rig;
    pg.h2("rig", "The rig");
    pg.p(&format!(
        "{} (from {}): {} nodes, {} shaft elements, {} discs, {} bearings ({} AMB axes), total mass {} kg, length {} m.",
        r.name,
        input.rig_source,
        r.rotor.n_nodes(),
        r.rotor.elements.len(),
        r.rotor.discs.len(),
        r.bearings.len(),
        r.amb_axes().len(),
        num(r.rotor.total_mass(), 4),
        num(r.rotor.node_positions().last().copied().unwrap_or(0.0), 4)
    ));
    shaft_tables(pg, r);
    bearing_tables(pg, r);
    excitation_tables(pg, r);
}

/// Shaft elements, structural damping and discs.
fn shaft_tables(pg: &mut Page, r: &Rig) {
    let x = r.rotor.node_positions();
    pg.el("h3", "Shaft elements");
    let rows: Vec<Vec<Cell>> = r
        .rotor
        .elements
        .iter()
        .enumerate()
        .map(|(i, e)| {
            vec![
                t(format!("{} (nodes {}-{})", i + 1, i + 1, i + 2)),
                n(e.length, 4),
                n(e.area, 4),
                n(e.area_moment, 4),
                n(e.youngs_modulus, 4),
                n(e.density, 4),
                n(e.stiffness_factor, 3),
            ]
        })
        .collect();
    pg.table(
        &[
            "element",
            "length (m)",
            "area A (m\u{b2})",
            "area moment I (m\u{2074})",
            "Young's modulus E (Pa)",
            "density \u{3c1} (kg/m\u{b3})",
            "EI factor (-)",
        ],
        &rows,
    );
    pg.p(&format!(
        "Structural damping C = \u{3b2} K with \u{3b2} = {} s; shaft rotary inertia {}, shaft gyroscopics {}.",
        num(r.rotor.structural_beta, 4),
        if r.rotor.options.shaft_rotary_inertia { "on" } else { "off" },
        if r.rotor.options.shaft_gyroscopics { "on" } else { "off" }
    ));
    pg.el("h3", "Discs");
    let rows: Vec<Vec<Cell>> = r
        .rotor
        .discs
        .iter()
        .map(|d| {
            vec![
                t(format!("{}", d.node + 1)),
                n(x.get(d.node).copied().unwrap_or(f64::NAN), 4),
                n(d.mass, 4),
                n(d.diametral_inertia, 4),
                n(d.polar_inertia, 4),
            ]
        })
        .collect();
    pg.table(
        &[
            "node",
            "x (m)",
            "mass (kg)",
            "diametral inertia Id (kg m\u{b2})",
            "polar inertia Ip (kg m\u{b2})",
        ],
        &rows,
    );
}

/// AMB axes and linear bearings.
fn bearing_tables(pg: &mut Page, r: &Rig) {
    pg.el("h3", "Bearings");
    let mut amb = Vec::new();
    let mut lin = Vec::new();
    for (i, b) in r.bearings.iter().enumerate() {
        match b {
            Bearing::Magnetic(m) => {
                for (dir, p) in [("y", &m.y), ("z", &m.z)] {
                    amb.push(vec![
                        t(format!("{} ({dir}{})", i + 1, m.node + 1)),
                        t(format!("{}", m.node + 1)),
                        n(p.ki(), 4),
                        n(p.kz(), 5),
                        n(p.bias_current, 4),
                        n(p.air_gap, 4),
                        n(p.sensor_gain, 5),
                        n(p.amplifier_gain, 4),
                        t(format!(
                            "{} (order {})",
                            m.controller_kind,
                            m.controller.order()
                        )),
                    ]);
                }
            }
            Bearing::Linear(l) => lin.push(vec![
                t(format!("{}", i + 1)),
                t(format!("{}", l.node + 1)),
                n(l.kyy, 4),
                n(l.kzz, 4),
                n(l.cyy, 4),
                n(l.czz, 4),
            ]),
        }
    }
    if !amb.is_empty() {
        pg.table(
            &[
                "AMB axis",
                "node",
                "ki (N/A)",
                "kz (N/m)",
                "bias current ib (A)",
                "air gap (m)",
                "sensor gain ks (V/m)",
                "amplifier gain kp (A/V)",
                "controller",
            ],
            &amb,
        );
        pg.p("Force on the rotor f = kz x + ki i (kz > 0 destabilising), sensor v = ks x, amplifier i = kp u (docs/method.md section 2).");
    }
    if !lin.is_empty() {
        pg.table(
            &[
                "linear bearing",
                "node",
                "kyy (N/m)",
                "kzz (N/m)",
                "cyy (N s/m)",
                "czz (N s/m)",
            ],
            &lin,
        );
    }
}

/// Operating speed, noise and unbalances.
fn excitation_tables(pg: &mut Page, r: &Rig) {
    pg.el("h3", "Operation and excitation");
    let nz = &r.excitation.noise;
    pg.table(
        &["quantity", "value", "unit"],
        &[
            vec![t("operating speed"), n(r.speed_rpm(), 5), t("rpm")],
            vec![t("noise level"), n(nz.level_percent, 4), t("%")],
            vec![
                t("reference force (RMS per axis)"),
                n(nz.reference_force_rms, 5),
                t("N"),
            ],
            vec![t("noise hold time"), n(nz.correlation_time, 3), t("s")],
            vec![
                t("noise intensity W per translational DOF"),
                n(nz.intensity(), 4),
                t("N\u{b2} s"),
            ],
        ],
    );
    let rows: Vec<Vec<Cell>> = r
        .excitation
        .unbalances
        .iter()
        .map(|u| {
            vec![
                t(format!("{}", u.node + 1)),
                n(u.mass * 1e3, 4),
                n(u.radius * 1e3, 4),
                n(u.phase.to_degrees(), 4),
                n(u.amplitude(r.speed).norm(), 5),
            ]
        })
        .collect();
    if !rows.is_empty() {
        pg.table(
            &[
                "unbalance at node",
                "mass (g)",
                "radius (mm)",
                "phase (degrees)",
                "force amplitude at speed (N)",
            ],
            &rows,
        );
    }
}

pub(super) fn modes_section(pg: &mut Page, input: &ReportInput, data: &ModelData, figs: &[Figure]) {
    let m = &data.modal;
    pg.h2("stability", "Stability and modes");
    let worst = data
        .campbell
        .points
        .iter()
        .max_by(|a, b| a.max_real_part.total_cmp(&b.max_real_part));
    let all_stable = data.campbell.points.iter().all(|p| p.stable);
    let _ = writeln!(
        pg.o,
        "<p>Closed loop at {} rpm: {} DOF, {} states, <span class=\"{}\">{}</span>, largest real part of an eigenvalue {} 1/s.",
        num(m.speed_rpm, 5),
        m.n_dof,
        m.n_states,
        if m.stable { "ok" } else { "bad" },
        if m.stable { "stable" } else { "NOT STABLE" },
        num(m.max_real_part, 4)
    );
    if let Some(w) = worst {
        let _ = write!(
            pg.o,
            " Over 0-{} rpm ({} speeds): {}; the least stable speed is {} rpm (largest real part {} 1/s).",
            num(
                data.campbell
                    .points
                    .last()
                    .map(|p| p.speed_rpm)
                    .unwrap_or(0.0),
                5
            ),
            data.campbell.points.len(),
            if all_stable {
                "stable at every speed"
            } else {
                "unstable at some speeds"
            },
            num(w.speed_rpm, 5),
            num(w.max_real_part, 4)
        );
    }
    pg.raw("</p>\n");
    modal_table(pg, data);
    if let Some(f) = find(figs, "campbell") {
        pg.figure(f, &format!(
            "Damped frequencies Im(\u{3bb})/2\u{3c0} of the closed loop's oscillating rotor modes at {} speeds from 0 to {} rpm, each mode followed across speeds by eigenvalue continuity (forward whirl solid, backward dashed), the 1x and 2x lines, their crossings (circles, numbered as in the table below), the operating band (the detector's {}-{} rpm, shaded) and the operating speed. The right panel zooms on the crossings; the lower panel gives each mode's logarithmic decrement on a log scale, with API 617's minimum of 0.1 dashed.",
            data.campbell.points.len(),
            num(data.campbell.points.last().map(|p| p.speed_rpm).unwrap_or(0.0), 5),
            num(data.band_rpm[0], 5),
            num(data.band_rpm[1], 5)
        ));
    }
    crossing_table(pg, data);
    if let Some(f) = find(figs, "modes") {
        pg.figure(f, "The y and z displacements along the shaft of the lowest oscillating rotor modes at the operating speed (numbered as in the modal table), drawn as the finite-element solution: each element's cubic Hermite shape functions through the nodal displacements and slopes (dots and squares mark the nodes). y at the instant the largest amplitude peaks, z a quarter period later for forward whirl (earlier for backward), on a common scale, so that a circular whirl shows y and z alike. Triangles mark the bearings.");
    }
    if let Some(f) = find(figs, "unbalance") {
        pg.figure(f, &format!(
            "Steady response to the rig's unbalance at the bearing axes against speed (the closed loop rebuilt at each of {} speeds): the displacement's amplitude ({}) and its phase, x(t) = A cos(\u{3a9}t + \u{3c6}), against the reference of the unbalance force of phase 0, which points along +y at t = 0 (a keyphasor at +y); \u{3c6} < 0 lags. The z force lags the y force by 90 degrees (forward rotation), so z reads about 90 degrees behind y. z dashed; the first bearing's curves wide and pale beneath the others (on a symmetric rotor they coincide).",
            data.sweep.speeds_rpm.len(),
            input.settings.amplitude.name()
        ));
    }
}

/// Every rotor mode at the operating speed, overdamped ones included.
fn modal_table(pg: &mut Page, data: &ModelData) {
    let m = &data.modal;
    let o = &data.options;
    let rotor: Vec<(usize, &ambfdi::analysis::Mode)> = m
        .modes
        .iter()
        .enumerate()
        .filter(|(_, md)| o.is_rotor_mode(md))
        .collect();
    pg.p(&format!(
        "Rotor modes at {} rpm ({} of {} modes with an oscillating eigenvalue; controller modes, with less than {} % of the eigenvector in the rotor's states, and modes above {} Hz are left out; overdamped rotor modes are listed but not drawn):",
        num(m.speed_rpm, 5),
        rotor.len(),
        m.modes.len(),
        num(100.0 * o.min_mechanical_fraction, 2),
        num(o.max_frequency_hz, 4)
    ));
    let rows: Vec<Vec<Cell>> = rotor
        .iter()
        .enumerate()
        .map(|(i, (k, md))| {
            let dec = md.log_decrement();
            vec![
                t(format!("{}", i + 1)),
                n(md.natural_frequency_hz, 5),
                n(md.damped_frequency_hz, 5),
                n(100.0 * md.damping_ratio, 3),
                if dec.is_finite() { n(dec, 3) } else { t("-") },
                t(match md.whirl {
                    Whirl::Forward => "forward",
                    Whirl::Backward => "backward",
                }),
                t(data
                    .shape_kinds
                    .get(*k)
                    .copied()
                    .flatten()
                    .map(|s| s.to_string())
                    .unwrap_or_else(|| "-".into())),
                n(100.0 * md.mechanical_fraction, 3),
                t(if !o.shows(md) { "overdamped" } else { "" }),
            ]
        })
        .collect();
    pg.table(
        &[
            "mode",
            "natural frequency (Hz)",
            "damped frequency (Hz)",
            "damping ratio (%)",
            "log decrement (-)",
            "whirl",
            "shape",
            "rotor share (%)",
            "",
        ],
        &rows,
    );
}

/// The crossings of the Campbell diagram and their separation margins from the operating band.
fn crossing_table(pg: &mut Page, data: &ModelData) {
    if data.margins.is_empty() {
        pg.p("No tracked rotor mode crosses 1x or 2x in the speed range.");
        return;
    }
    let rows: Vec<Vec<Cell>> = data
        .margins
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let c = &s.crossing;
            vec![
                t(format!("{}", i + 1)),
                t(format!("{}x", num(c.order, 2))),
                t(match c.whirl {
                    Whirl::Forward => "forward",
                    Whirl::Backward => "backward",
                }),
                n(c.speed_rpm, 4),
                n(c.frequency_hz, 4),
                n(100.0 * c.damping_ratio, 3),
                n(s.amplification_factor, 3),
                if s.inside_band {
                    t("inside")
                } else {
                    n(s.margin_percent, 3)
                },
                s.required_percent
                    .map(|r| n(r, 3))
                    .unwrap_or_else(|| t("none (AF < 2.5)")),
                {
                    let driven = c.whirl == Whirl::Forward && (c.order - 1.0).abs() < 1e-9;
                    Cell {
                        hit: driven && !s.meets_requirement(),
                        ..t(match (s.meets_requirement(), driven) {
                            (true, _) => "meets",
                            (false, true) => "short",
                            (false, false) => "short (not driven by unbalance)",
                        })
                    }
                },
            ]
        })
        .collect();
    pg.p(&format!(
        "Critical speeds: where the tracked modes cross 1x and 2x, and their separation margin from the operating band {}-{} rpm (% of the nearer edge). Amplification factor AF = 1/(2\u{3b6}); API 617 asks no margin below AF 2.5 (critically damped), else 17 (1 - 1/(AF - 1.5)) % below the band and 10 + 17 (1 - 1/(AF - 1.5)) % (at most 26 %) above it. Only forward crossings of 1x are driven by unbalance; the others are listed for completeness.",
        num(data.band_rpm[0], 5),
        num(data.band_rpm[1], 5)
    ));
    pg.table(
        &[
            "no.",
            "order",
            "whirl",
            "speed (rpm)",
            "frequency (Hz)",
            "damping ratio (%)",
            "AF (-)",
            "margin (%)",
            "API 617 required (%)",
            "",
        ],
        &rows,
    );
}

pub(super) fn signals_section(
    pg: &mut Page,
    input: &ReportInput,
    data: &ModelData,
    figs: &[Figure],
) {
    if find(figs, "signals").is_none() {
        return;
    }
    pg.h2("signals", "Signals at the bearings");
    let s = &input.settings;
    let noise = s
        .noise_percent
        .unwrap_or(input.rig.excitation.noise.level_percent);
    let what = match (&data.demo_fault, &input.record) {
        (_, Some(r)) => format!("the healthy model beside the record {}", r.name),
        (Some(f), None) => format!(
            "the healthy model beside the same machine with the fault {f}. In one short record the fault's effect is small beside the noise; the orbits also show the unbalance response alone (no noise), which the fault changes"
        ),
        (None, None) => "the healthy model".into(),
    };
    pg.p(&format!(
        "The first {} s of the bearing displacements ({} view), simulated at {} Hz with {} % noise, each with seed {}: {}.",
        num(s.signal_seconds, 3),
        s.view.name(),
        num(input.detector.calibration.rate_hz, 5),
        num(noise, 3),
        s.seed,
        what
    ));
    if let Some(f) = find(figs, "signals") {
        pg.figure(
            f,
            "y and z displacement at each bearing against time; the records of a bearing share their scale.",
        );
    }
    if let Some(f) = find(figs, "orbits") {
        pg.figure(
            f,
            "z against y at each bearing, at equal scales on both axes and across the records of a bearing; the dot marks the first sample.",
        );
    }
    if input.record.is_none() {
        super::record::spectra_figure(pg, input, figs);
    }
}

pub(super) fn detector_section(pg: &mut Page, d: &Detector, figs: &[Figure]) {
    pg.h2("detector", "The detector");
    let tr = &d.training;
    pg.p(&format!(
        "{} networks trained on {} analytic samples of the healthy {} (speed {}, unbalance {}-{} g per disc, noise {}-{} %), seed {} (ambfdi {}). Measured signals: {}.",
        d.networks.len(),
        tr.samples,
        d.rig_name,
        match tr.speed_rpm {
            Some([a, b]) => format!("{}-{} rpm", num(a, 5), num(b, 5)),
            None => "within 10 % of the operating speed".into(),
        },
        num(tr.unbalance_mass[0] * 1e3, 3),
        num(tr.unbalance_mass[1] * 1e3, 3),
        num(tr.noise_percent[0], 3),
        num(tr.noise_percent[1], 3),
        tr.seed,
        d.tool_version,
        d.measured.join(", ")
    ));
    let rows: Vec<Vec<Cell>> = d
        .networks
        .iter()
        .map(|nw| {
            let r = &nw.report;
            vec![
                t(nw.spec.name.clone()),
                code(format!(
                    "{} -> {}",
                    nw.spec
                        .inputs
                        .iter()
                        .map(|c| c.to_string())
                        .collect::<Vec<_>>()
                        .join(" "),
                    nw.spec.output
                )),
                n(nw.spec.inputs.len() as f64, 3),
                n(r.mse, 3),
                n(r.iterations as f64, 6),
                t(format!("{:?}", r.termination)),
                n(r.validation_msd_percent, 3),
                n(r.linear_validation_msd_percent, 3),
                n(
                    d.calibration
                        .thresholds
                        .get(&nw.spec.name)
                        .copied()
                        .unwrap_or(f64::NAN),
                    3,
                ),
            ]
        })
        .collect();
    pg.table(
        &[
            "network",
            "inputs -> output",
            "inputs",
            "normalised MSE",
            "iterations",
            "termination",
            "held-out MSD (%)",
            "linear baseline held-out MSD (%)",
            "threshold (%)",
        ],
        &rows,
    );
    let c = &d.calibration;
    let mut levels: Vec<String> = c
        .records
        .iter()
        .map(|r| format!("{} %", num(r.noise_percent, 3)))
        .collect();
    levels.dedup();
    pg.p(&format!(
        "Thresholds: {} x the largest healthy MSD over {} simulated healthy records ({} windows of {} s at {} Hz; noise {}; nominal and random unbalance), at least {} %.",
        num(c.margin, 3),
        c.records.len(),
        c.windows,
        num(c.window_s, 3),
        num(c.rate_hz, 5),
        levels.join(", "),
        num(c.floor_percent, 3)
    ));
    for s in &d.signatures {
        let kinds: Vec<&str> = s.invisible_kinds().iter().map(|k| k.name()).collect();
        pg.p(&format!(
            "{} view: {} of {} candidate faults move at least one network beyond its threshold; kinds invisible at every location: {}.",
            s.view.name(),
            s.entries.iter().filter(|e| !e.responds.is_empty()).count(),
            s.entries.len(),
            if kinds.is_empty() { "none".to_string() } else { kinds.join(", ") }
        ));
    }
    if let Some(f) = find(figs, "signatures") {
        pg.figure(f, "For each candidate fault (kind and location at its test magnitude) and each network: the analytic MSD under the fault divided by the network's threshold, from the model (an infinitely long window). Above 1 (red, outlined) the network responds. Left: the true view (the rotor's displacements, as in the paper's study); right: the sensor view (displacements read through the sensors).");
    }
    if let Some(f) = find(figs, "active_signatures") {
        pg.figure(f, "Beside the passive signatures, the test signals' (method.md section 11): for each candidate fault at an injected axis at its test magnitude (rows), what noise-free active diagnosis of one calibration window concludes (columns: a fault kind at an axis), green where it finds the fault and orange where it cannot tell another kind from it; left the true view, right the sensor view. Where a row has a single green cell the test signal isolates and sizes that fault.");
    }
}

fn study_rows(
    pg: &mut Page,
    rows: &[CaseResult],
    thresholds: &std::collections::BTreeMap<String, f64>,
) {
    let mut head: Vec<String> = vec!["case".into()];
    for nw in paper::NETWORKS {
        head.push(format!("{nw} ours (%)"));
        head.push(format!("{nw} paper (%)"));
    }
    head.push("diagnosis".into());
    let head_ref: Vec<&str> = head.iter().map(String::as_str).collect();
    let body: Vec<Vec<Cell>> = rows
        .iter()
        .map(|r| {
            let mut v = vec![Cell {
                nowrap: true,
                ..code(if r.table == "table3" {
                    format!("{} ({} % noise)", r.case, num(r.noise_percent, 3))
                } else {
                    r.case.clone()
                })
            }];
            for nw in paper::NETWORKS {
                let ours = r.msd.get(nw).copied().unwrap_or(f64::NAN);
                let th = thresholds.get(nw).copied().unwrap_or(f64::INFINITY);
                v.push(Cell {
                    hit: ours > th,
                    ..n(ours, 3)
                });
                v.push(n(r.paper.get(nw).copied().unwrap_or(f64::NAN), 4));
            }
            v.push(t(status(r)));
            v
        })
        .collect();
    pg.table(&head_ref, &body);
}

pub(super) fn study_section(pg: &mut Page, s: &StudyResult, figs: &[Figure]) {
    pg.h2("study", "The study: Silva & Pederiva, Tables 3-5");
    pg.p(&format!(
        "Each case: {} windows of {} s, simulated with its own seed from the master seed {}, {} view. MSD above the network's threshold is highlighted.",
        s.settings.windows,
        num(s.settings.window_s, 3),
        s.settings.seed,
        s.settings.view.name()
    ));
    let th = &s.detector.calibration.thresholds;
    for (table, rows) in [
        ("table3", &s.table3),
        ("table4", &s.table4),
        ("table5", &s.table5),
    ] {
        pg.el("h3", table_title(table));
        study_rows(pg, rows, th);
    }
    if let Some(f) = find(figs, "study_msd") {
        pg.figure(f, "MSD (%) of the paper's four networks for every case: ours (solid) beside the published value (lighter), with each network's threshold as a black mark, on a log scale; values below the axis are drawn at it.");
    }
    if let Some(a) = &s.active {
        pg.el(
            "h3",
            "Tables 4 and 5 under active diagnosis (beyond the paper)",
        );
        pg.p(&format!(
            "Test signals (the shaped multisine of method.md section 11) added to the amplifier commands of {}; the plant, controller and amplifier rows at the test lines give the sensor gain, bias current and amplifier gain of each injected axis with 95 % intervals. The passive column is the paper's method on the same fault.",
            a.design
                .signals
                .iter()
                .enumerate()
                .map(|(i, x)| format!(
                    "{} (+{} um RMS on {} um, {} mV, {} mA)",
                    x.axis,
                    num(1e6 * a.design.added_rms_total[i], 3),
                    num(1e6 * a.design.unbalance_rms[i], 3),
                    num(1e3 * a.design.command_rms[i], 3),
                    num(1e3 * a.design.current_rms[i], 3)
                ))
                .collect::<Vec<_>>()
                .join(", ")
        ));
        let body: Vec<Vec<Cell>> = a
            .rows
            .iter()
            .map(|r| {
                vec![
                    Cell {
                        nowrap: true,
                        ..code(r.case.clone())
                    },
                    t(r.passive_status.name()),
                    t(r.diagnosis.status.name()),
                    t(crate::report::markdown::active_faults(&r.diagnosis)),
                ]
            })
            .collect();
        pg.table(
            &["case", "passive", "active", "estimates (95 % intervals)"],
            &body,
        );
    }
    pg.h2("account", "What reproduces, and why");
    pg.raw("<ul>\n");
    for a in &s.account {
        pg.el("li", a);
    }
    pg.raw("</ul>\n");
    pg.el("h3", "Diagnosis of each case");
    // The caveats every case shares are said once, above the list; each case keeps its own.
    let rows: Vec<&CaseResult> = s.rows().collect();
    let all: Vec<Vec<String>> = rows.iter().map(|r| caveats(&r.diagnosis)).collect();
    let shared: Vec<String> = all
        .first()
        .map(|c| {
            c.iter()
                .filter(|x| all.iter().all(|o| o.contains(x)))
                .cloned()
                .collect()
        })
        .unwrap_or_default();
    for c in &shared {
        let _ = writeln!(
            pg.o,
            "<p class=\"caveat\">For every case below: {}</p>",
            escape(c)
        );
    }
    pg.raw("<ul>\n");
    for (r, own) in rows.iter().zip(&all) {
        let mut words = vec![verdict_words(&r.diagnosis)];
        words.extend(own.iter().filter(|c| !shared.contains(c)).cloned());
        let _ = writeln!(
            pg.o,
            "<li><code>{}</code> ({}): {}</li>",
            escape(&r.case),
            escape(&row_label(r)),
            escape(&words.join(" "))
        );
    }
    pg.raw("</ul>\n");
}

/// A diagnosis's verdict and evidence in words, without its caveats (the library's prose of the
/// same diagnosis with its blind spots, data problems and notes left out).
fn verdict_words(d: &ambfdi::diagnosis::Diagnosis) -> String {
    let mut bare = d.clone();
    bare.blind_spots.clear();
    bare.notes.clear();
    if bare.status != ambfdi::diagnosis::Status::Unusable {
        bare.data_problems.clear();
    }
    bare.to_string()
}
