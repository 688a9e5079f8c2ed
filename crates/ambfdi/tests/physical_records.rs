//! Records as a real machine logs them (method.md section 12), from an independent generator in
//! this file: the closed loop's matrices come from the library, but the time response is computed
//! here (its own exact discretisation, its own random numbers, the unbalance response solved
//! here), and written with a logger's column names and units (mV, um, mA), a keyphasor and a time
//! column. The records are read through a channel map and diagnosed: the sensor view, derived
//! controller states and velocities, any rate, units, broken channels.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use nalgebra::{Complex, DMatrix, DVector};

use ambfdi::config::{DEFAULT_RIG, detector_settings, parse};
use ambfdi::diagnosis::{DataProblem, Detector, Diagnosis, Status, diagnose, train_detector};
use ambfdi::excitation::InjectionSettings;
use ambfdi::fault::{FaultKind, apply, parse_fault};
use ambfdi::linalg::expm;
use ambfdi::record::{ChannelMap, ReadOptions, Record, RecordError};
use ambfdi::rig::Rig;

fn rig() -> Rig {
    parse(DEFAULT_RIG, "default").unwrap().rig
}

fn passive() -> &'static Detector {
    static D: OnceLock<Detector> = OnceLock::new();
    D.get_or_init(|| {
        let cfg = parse(DEFAULT_RIG, "default").unwrap();
        train_detector(&cfg.rig, &detector_settings(&cfg).unwrap(), &|_| {}).unwrap()
    })
}

fn active() -> &'static Detector {
    static D: OnceLock<Detector> = OnceLock::new();
    D.get_or_init(|| {
        let cfg = parse(DEFAULT_RIG, "default").unwrap();
        let mut s = detector_settings(&cfg).unwrap();
        let z = |a: &str| ambfdi::bearing::AxisId::parse(a).unwrap();
        s.injection = Some(InjectionSettings::multisine(vec![z("z1"), z("z4")]));
        train_detector(&cfg.rig, &s, &|_| {}).unwrap()
    })
}

/// SplitMix64 and Box-Muller: this file's own normal numbers.
struct Normal(u64);

impl Normal {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn sample(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// How a generated record is written.
#[derive(Clone)]
struct Logger {
    /// Keep every `decimate`-th sample (10 kHz / decimate).
    decimate: usize,
    /// Probes in um (false: in m).
    probes_um: bool,
}

impl Default for Logger {
    fn default() -> Self {
        Logger {
            decimate: 1,
            probes_um: true,
        }
    }
}

const RATE: f64 = 1e4;

/// A generated record in SI units: per row the time, the keyphasor, per AMB axis the sensor
/// output (V) and coil current (A), the probes y3, z3 (m), the test signals (V).
struct Generated {
    axes: Vec<ambfdi::bearing::AxisId>,
    tests: Vec<ambfdi::bearing::AxisId>,
    rows: Vec<Vec<f64>>,
}

/// Generate `seconds` of the (possibly faulty) machine at 30 % noise, with the active detector's
/// test signals when `inject`, and write it as `log` says with its map. Returns (record, map).
fn generate(
    name: &str,
    faults: &str,
    seconds: f64,
    seed: u64,
    inject: bool,
    log: &Logger,
) -> (PathBuf, PathBuf) {
    write(&simulate(faults, seconds, seed, inject), name, log)
}

fn simulate(faults: &str, seconds: f64, seed: u64, inject: bool) -> Generated {
    let mut r = rig();
    if !faults.is_empty() {
        r = apply(&r, &parse_fault(faults).unwrap()).unwrap();
    }
    r.excitation.noise = r.excitation.noise.at_level(30.0);
    let cl = r.closed_loop().unwrap();
    let a = cl.a().clone();
    let b = cl.b().clone();
    let n = a.nrows();
    let h = 1.0 / RATE;
    // Exact discretisation: Phi, the held-input integral, and Van Loan's noise covariance.
    let phi = expm(&(&a * h)).unwrap();
    let mut aug = DMatrix::zeros(2 * n, 2 * n);
    aug.view_mut((0, 0), (n, n)).copy_from(&(&a * h));
    aug.view_mut((0, n), (n, n))
        .copy_from(&DMatrix::identity(n, n));
    let e = expm(&aug).unwrap();
    let hold = e.view((0, n), (n, n)).into_owned() * h; // int_0^h e^{As} ds
    let w = r.excitation.noise.intensity();
    let mut q = DMatrix::zeros(n, n);
    let labels = cl.state_labels().to_vec();
    let idx = |l: &str| labels.iter().position(|x| x == l).unwrap();
    let n_nodes = cl.n_dof() / 4;
    let force_dofs: Vec<usize> = (1..=n_nodes)
        .flat_map(|i| [idx(&format!("y{i}")), idx(&format!("z{i}"))])
        .collect();
    for &d in &force_dofs {
        let col = b.column(d);
        q += col * col.transpose() * w;
    }
    let mut vl = DMatrix::zeros(2 * n, 2 * n);
    vl.view_mut((0, 0), (n, n)).copy_from(&(-&a * h));
    vl.view_mut((0, n), (n, n)).copy_from(&(&q * h));
    vl.view_mut((n, n), (n, n)).copy_from(&(a.transpose() * h));
    let f = expm(&vl).unwrap();
    let qd = f.view((n, n), (n, n)).transpose() * f.view((0, n), (n, n));
    let qd = (&qd + qd.transpose()) * 0.5;
    // A square root of Qd from its eigen-decomposition, keeping the directions that carry noise.
    let eig = qd.symmetric_eigen();
    let top = eig.eigenvalues.max();
    let keep: Vec<usize> = (0..n)
        .filter(|&i| eig.eigenvalues[i] > 1e-14 * top)
        .collect();
    let l = DMatrix::from_fn(n, keep.len(), |i, j| {
        eig.eigenvectors[(i, keep[j])] * eig.eigenvalues[keep[j]].sqrt()
    });
    // The unbalance response, solved here: X = (j W I - A)^-1 b F.
    let omega = r.speed;
    let mut force = DVector::<Complex<f64>>::zeros(cl.n_dof());
    for u in &r.excitation.unbalances {
        let amp = Complex::from_polar(u.mass * u.radius * omega * omega, u.phase);
        force[idx(&format!("y{}", u.node + 1))] += amp;
        force[idx(&format!("z{}", u.node + 1))] += Complex::new(0.0, -1.0) * amp;
    }
    let bc = b.map(|v| Complex::new(v, 0.0));
    let m = DMatrix::<Complex<f64>>::identity(n, n) * Complex::new(0.0, omega)
        - a.map(|v| Complex::new(v, 0.0));
    let x_harm = m.lu().solve(&(&bc * &force)).unwrap();
    // Test signals: the detector's waveforms, held over each sample, into the amplifier command.
    let det = active();
    let signals = if inject {
        det.active.as_ref().unwrap().design.signals.clone()
    } else {
        vec![]
    };
    let inj: Vec<(usize, DVector<f64>, Vec<f64>)> = signals
        .iter()
        .map(|s| {
            let ax = cl.axes().iter().find(|x| x.id == s.axis).unwrap();
            let g = &hold * b.column(ax.dof) * (ax.params.ki() * ax.params.amplifier_gain);
            (ax.dof, g, s.waveform.clone())
        })
        .collect();
    let axes: Vec<_> = cl.axes().to_vec();
    let mut rows: Vec<Vec<f64>> = Vec::with_capacity((seconds * RATE) as usize);
    let mut rng = Normal(seed.wrapping_mul(0x2545_F491_4F6C_DD1D) ^ 0xA5A5);
    let mut x = DVector::<f64>::zeros(n);
    let burn = (2.0 * RATE) as u64; // 2 s: a whole number of test-signal periods
    let total = burn + (seconds * RATE) as u64;
    let mut xi = DVector::<f64>::zeros(l.ncols());
    for k in 0..total {
        let t = k as f64 * h;
        let d_now: Vec<f64> = inj
            .iter()
            .map(|(_, _, wf)| wf[(k as usize) % wf.len()])
            .collect();
        if k >= burn {
            let rot = x_harm.map(|c| (c * Complex::from_polar(1.0, omega * t)).re);
            let s = &x + rot;
            let angle = (omega * t).rem_euclid(std::f64::consts::TAU);
            let key = if angle < 0.25 { 1.0 } else { 0.0 };
            let mut row = vec![t, key];
            for ax in &axes {
                let v = ax.params.sensor_gain * s[ax.dof];
                let u: f64 = (0..ax.controller.order())
                    .map(|j| ax.controller.c[j] * s[ax.state_offset + j])
                    .sum();
                let d = signals
                    .iter()
                    .position(|g| g.axis == ax.id)
                    .map(|i| d_now[i])
                    .unwrap_or(0.0);
                row.push(v);
                row.push(ax.params.amplifier_gain * (u + d));
            }
            for p in ["y3", "z3"] {
                row.push(s[idx(p)]);
            }
            row.extend_from_slice(&d_now);
            rows.push(row);
        }
        for v in xi.iter_mut() {
            *v = rng.sample();
        }
        let mut next = &phi * &x + &l * &xi;
        for ((_, g, _), d) in inj.iter().zip(d_now.iter()) {
            next.axpy(*d, g, 1.0);
        }
        x = next;
    }
    Generated {
        axes: axes.iter().map(|a| a.id).collect(),
        tests: signals.iter().map(|s| s.axis).collect(),
        rows,
    }
}

/// Write a generated record with a logger's column names and units, and its channel map.
fn write(g: &Generated, name: &str, log: &Logger) -> (PathBuf, PathBuf) {
    // Cargo's scratch folder for integration tests (in `target/`): each run rewrites the same files.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("physical-records");
    std::fs::create_dir_all(&dir).unwrap();
    let up = |a: &ambfdi::bearing::AxisId| a.label()[..1].to_uppercase();
    let mut header = vec!["Time_s".to_string(), "KEYPHASOR".to_string()];
    for ax in &g.axes {
        header.push(format!("AMB{}_{}_mV", ax.node + 1, up(ax)));
        header.push(format!("COIL{}_{}_mA", ax.node + 1, up(ax)));
    }
    let probe_unit = if log.probes_um { "um" } else { "m" };
    for p in ["Y", "Z"] {
        header.push(format!("PROBE3_{p}_{probe_unit}"));
    }
    for a in &g.tests {
        header.push(format!("TEST{}_{}_V", a.node + 1, up(a)));
    }
    let probe = if log.probes_um { 1e6 } else { 1.0 };
    let mut out = String::with_capacity(200 * g.rows.len() / log.decimate);
    out.push_str(&header.join(","));
    out.push('\n');
    for row in g.rows.iter().step_by(log.decimate) {
        let mut f = vec![format!("{:.6}", row[0]), format!("{}", row[1])];
        let na = g.axes.len();
        for i in 0..na {
            f.push(format!("{:e}", 1e3 * row[2 + 2 * i]));
            f.push(format!("{:e}", 1e3 * row[3 + 2 * i]));
        }
        for j in 0..2 {
            f.push(format!("{:e}", probe * row[2 + 2 * na + j]));
        }
        for v in &row[4 + 2 * na..] {
            f.push(format!("{v:e}"));
        }
        out.push_str(&f.join(","));
        out.push('\n');
    }
    let path = dir.join(format!("{name}.csv"));
    std::fs::write(&path, out).unwrap();
    let map = dir.join(format!("{name}.map.toml"));
    let mut m = String::from("time = \"Time_s\"\n\n[speed]\nkeyphasor = \"KEYPHASOR\"\n");
    for ax in &g.axes {
        let (d, node) = (up(ax), ax.node + 1);
        m.push_str(&format!(
            "\n[[channel]]\ncolumn = \"AMB{node}_{d}_mV\"\nsignal = \"sensor:{ax}\"\nunit = \"mV\"\n\n[[channel]]\ncolumn = \"COIL{node}_{d}_mA\"\nsignal = \"current:{ax}\"\nunit = \"mA\"\n"
        ));
    }
    for p in ["y3", "z3"] {
        m.push_str(&format!(
            "\n[[channel]]\ncolumn = \"PROBE3_{}_{probe_unit}\"\nsignal = \"displacement:{p}\"\nunit = \"{probe_unit}\"\n",
            p[..1].to_uppercase()
        ));
    }
    for a in &g.tests {
        m.push_str(&format!(
            "\n[[channel]]\ncolumn = \"TEST{}_{}_V\"\nsignal = \"test:{a}\"\nunit = \"V\"\n",
            a.node + 1,
            up(a)
        ));
    }
    std::fs::write(&map, m).unwrap();
    (path, map)
}

fn read(det: &Detector, rec: &Path, map: &Path) -> Result<Diagnosis, RecordError> {
    let options = ReadOptions {
        map: Some(ChannelMap::load(map).unwrap()),
        ..ReadOptions::default()
    };
    let r = Record::read(rec, det, &options)?;
    Ok(diagnose(det, &r).unwrap())
}

/// The verdict and the candidate faults as `kind:location`.
fn summary(d: &Diagnosis) -> (Status, Vec<String>) {
    let mut c: Vec<String> = d.candidates().iter().map(|f| f.key()).collect();
    c.sort();
    (d.status, c)
}

fn check_found(d: &Diagnosis, kind: FaultKind, axis: &str, truth: f64) {
    let c = d.candidates();
    assert!(!c.is_empty(), "{d}");
    assert!(
        c.iter().all(|f| f.location.to_string() == axis),
        "found elsewhere than {axis}: {d}"
    );
    let f = c
        .iter()
        .find(|f| f.kind == kind)
        .unwrap_or_else(|| panic!("{kind} not among the hypotheses: {d}"));
    let e = f.estimate.unwrap().value;
    assert!(
        ((e - truth) / truth).abs() < 0.01,
        "{kind} at {axis}: estimate {e}, truth {truth}: {d}"
    );
}

#[test]
fn a_passive_detector_on_physical_records_never_calls_a_sensor_fault_healthy() {
    let (rec, map) = generate("passive-healthy", "", 32.0, 1, false, &Logger::default());
    let d = read(passive(), &rec, &map).unwrap();
    assert!(
        !matches!(d.status, Status::Fault | Status::Ambiguous),
        "healthy record: {d}"
    );
    let (rec, map) = generate(
        "passive-ks",
        "sensor-gain:z4=16000",
        32.0,
        2,
        false,
        &Logger::default(),
    );
    let d = read(passive(), &rec, &map).unwrap();
    assert_ne!(d.status, Status::Healthy, "{d}");
    assert_eq!(d.record.view, ambfdi::simulation::View::Sensor);
}

#[test]
fn an_active_detector_finds_and_sizes_faults_in_physical_records() {
    let (rec, map) = generate("active-healthy", "", 32.0, 11, true, &Logger::default());
    let d = read(active(), &rec, &map).unwrap();
    assert_eq!(d.status, Status::Healthy, "{d}");
    // The keyphasor gave the speed.
    assert!(
        (d.record.speed_rpm - 3000.0).abs() < 0.5,
        "{}",
        d.record.speed_rpm
    );

    let (rec, map) = generate(
        "active-ib",
        "bias-current:z1=0.25",
        32.0,
        12,
        true,
        &Logger::default(),
    );
    let ib = read(active(), &rec, &map).unwrap();
    check_found(&ib, FaultKind::BiasCurrent, "z1", 0.25);

    let (rec, map) = generate(
        "active-ks",
        "sensor-gain:z4=16000",
        32.0,
        13,
        true,
        &Logger::default(),
    );
    let ks = read(active(), &rec, &map).unwrap();
    check_found(&ks, FaultKind::SensorGain, "z4", 16000.0);

    // In the sensor view the model says the two kinds cannot be told apart: both are listed.
    let table = active()
        .active
        .as_ref()
        .unwrap()
        .signature(ambfdi::simulation::View::Sensor)
        .unwrap();
    for (d, axis) in [(&ib, "z1"), (&ks, "z4")] {
        let entry = table
            .entries
            .iter()
            .find(|e| e.kind == FaultKind::SensorGain && e.axis.label() == axis)
            .unwrap();
        if entry
            .indistinguishable_from
            .iter()
            .any(|f| f.kind == FaultKind::BiasCurrent)
        {
            assert_eq!(d.status, Status::Ambiguous, "{d}");
            let kinds: Vec<FaultKind> = d.candidates().iter().map(|f| f.kind).collect();
            assert!(
                kinds.contains(&FaultKind::SensorGain) && kinds.contains(&FaultKind::BiasCurrent),
                "{d}"
            );
        }
    }
}

#[test]
fn a_lower_rate_and_other_units_give_the_same_verdicts() {
    for (name, faults, seed) in [
        ("units-healthy", "", 21),
        ("units-ib", "bias-current:z1=0.25", 22),
    ] {
        let g = simulate(faults, 32.0, seed, true);
        let (rec, map) = write(&g, name, &Logger::default());
        let base = summary(&read(active(), &rec, &map).unwrap());
        let slow = Logger {
            decimate: 2,
            ..Logger::default()
        };
        let (rec5, map5) = write(&g, &format!("{name}-5k"), &slow);
        let d5 = read(active(), &rec5, &map5).unwrap();
        assert_eq!(d5.record.rate_hz, 5000.0);
        assert_eq!(summary(&d5), base, "5 kHz: {d5}");
        let metres = Logger {
            probes_um: false,
            ..Logger::default()
        };
        let (recm, mapm) = write(&g, &format!("{name}-m"), &metres);
        assert_eq!(summary(&read(active(), &recm, &mapm).unwrap()), base);
        if faults.contains("bias") {
            check_found(&d5, FaultKind::BiasCurrent, "z1", 0.25);
        }
    }
}

/// Rewrite a column of a record.
fn edit_column(rec: &Path, to: &Path, column: &str, f: &dyn Fn(usize, &str) -> String) {
    let text = std::fs::read_to_string(rec).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let c = header.split(',').position(|h| h == column).unwrap();
    let mut out = format!("{header}\n");
    for (i, l) in lines.enumerate() {
        let mut fields: Vec<String> = l.split(',').map(String::from).collect();
        fields[c] = f(i, &fields[c]);
        out.push_str(&fields.join(","));
        out.push('\n');
    }
    std::fs::write(to, out).unwrap();
}

#[test]
fn broken_channels_and_unit_mistakes_are_never_healthy() {
    let (rec, map) = generate("broken", "", 8.0, 31, false, &Logger::default());
    let dir = rec.parent().unwrap();
    // A dead sensor: unusable, naming the channel derived from it.
    let dead = dir.join("broken-dead.csv");
    edit_column(&rec, &dead, "AMB4_Z_mV", &|_, _| "0".into());
    let d = read(passive(), &dead, &map).unwrap();
    assert_eq!(d.status, Status::Unusable, "{d}");
    assert!(
        d.data_problems
            .iter()
            .any(|p| matches!(p, DataProblem::Dead { channel, .. } if channel == "z4")),
        "{d}"
    );
    // A NaN: an error naming the file and the line.
    let nan = dir.join("broken-nan.csv");
    edit_column(&rec, &nan, "AMB1_Z_mV", &|i, v| {
        if i == 500 { "NaN".into() } else { v.into() }
    });
    let e = read(passive(), &nan, &map).unwrap_err().to_string();
    assert!(
        e.contains("broken-nan.csv") && e.contains("line 502"),
        "{e}"
    );
    // Probes in um declared as m: a million times the model's RMS, not a healthy machine.
    let text = std::fs::read_to_string(&map).unwrap();
    let wrong = dir.join("broken-units.map.toml");
    std::fs::write(&wrong, text.replace("unit = \"um\"", "unit = \"m\"")).unwrap();
    let d = read(passive(), &rec, &wrong).unwrap();
    assert_eq!(d.status, Status::Unusable, "{d}");
    assert!(
        d.data_problems
            .iter()
            .any(|p| matches!(p, DataProblem::Implausible { channel, .. } if channel == "z3")),
        "{d}"
    );
    // Sensors in mV declared as V: beyond the air gap.
    let wrong = dir.join("broken-volts.map.toml");
    std::fs::write(&wrong, text.replace("unit = \"mV\"", "unit = \"V\"")).unwrap();
    let d = read(passive(), &rec, &wrong).unwrap();
    assert_eq!(d.status, Status::Unusable, "{d}");
    // A gap of dropped samples ends a window there and is reported.
    let gap = dir.join("broken-gap.csv");
    let text = std::fs::read_to_string(&rec).unwrap();
    let kept: Vec<&str> = text
        .lines()
        .enumerate()
        .filter(|(i, _)| !(30_000..30_050).contains(i))
        .map(|(_, l)| l)
        .collect();
    std::fs::write(&gap, kept.join("\n") + "\n").unwrap();
    let options = ReadOptions {
        map: Some(ChannelMap::load(&map).unwrap()),
        ..ReadOptions::default()
    };
    let r = Record::read(&gap, passive(), &options).unwrap();
    assert_eq!(r.evidence.breaks, 1);
    assert_eq!(
        r.evidence.windows.rows.len(),
        1,
        "the window holding the gap is dropped"
    );
    // Outside the detector's speed band: out of envelope, never a fault.
    let options = ReadOptions {
        speed_rpm: Some(4000.0),
        map: Some(ChannelMap::load(&map).unwrap()),
        ..ReadOptions::default()
    };
    let r = Record::read(&rec, passive(), &options).unwrap();
    assert_eq!(
        diagnose(passive(), &r).unwrap().status,
        Status::OutOfEnvelope
    );
}
