//! `bench`: the speed figures the issues ask for, measured on this machine (a benchmark, not a test).

use std::time::Instant;

use anyhow::Result;

use super::args::BenchArgs;

#[path = "bench_monitor.rs"]
mod monitor_bench;
#[path = "bench_records.rs"]
mod records_bench;
use ambfdi::analysis::{
    LowestModesSettings, ModalSettings, lowest_modes, lyapunov_solver, modal_analysis, noise_input,
};
use ambfdi::closed_loop::{ClosedLoop, LoopStructure};
use ambfdi::config::{self, DEFAULT_RIG};
use ambfdi::correlation::WindowedCorrelation;
use ambfdi::diagnosis::{channel_labels, channel_pairs, train_detector};
use ambfdi::residual::{
    AxisEquations, CorrRef, MeasurementSet, generate_training_set, paper_networks, train_networks,
};
use ambfdi::rig::Rig;
use ambfdi::simulation::{RunOptions, SimulationPlan, View, run, run_pipelined};
use records_bench::bench_records;
use serde::Serialize;

/// A long shaft for scaling figures: `n` tube elements over 0.45 m, a disc every 10 elements
/// (masses scaled to the reference rig's total), AMBs at both ends.
pub fn long_rig(n: usize) -> String {
    let discs = n / 10 + 1;
    let m = 0.352 / discs as f64;
    let mut t = String::from(
        "[rig]\nname = \"benchmark shaft\"\n[material]\nyoungs_modulus = 2.1e11\ndensity = 7850.0\n",
    );
    t += &format!(
        "[[shaft]]\nlength = {}\narea = 1.57e-5\narea_moment = 5.10e-11\nrepeat = {n}\n",
        0.45 / n as f64
    );
    for k in 0..discs {
        t += &format!(
            "[[disc]]\nnode = {}\nmass = {m}\ndiametral_inertia = {}\npolar_inertia = {}\n",
            10 * k + 1,
            3.1e-5 * m / 0.088,
            6.02e-5 * m / 0.088
        );
    }
    t += "[damping]\nstructural_beta = 3.67e-5\n";
    for node in [1, n + 1] {
        t += &format!(
            "[[bearing]]\nnode = {node}\nkind = \"amb\"\nki = 8.0\nbias_current = 0.307\nair_gap = 1.0e-3\nsensor_gain = 19000.0\namplifier_gain = -0.25\ncontroller = \"reference\"\n"
        );
    }
    t += "[operation]\nspeed_rpm = 3000.0\n";
    t
}

fn secs(t: Instant) -> f64 {
    t.elapsed().as_secs_f64()
}

fn best<F: FnMut() -> Result<()>>(reps: usize, mut f: F) -> Result<f64> {
    let mut b = f64::INFINITY;
    for _ in 0..reps.max(1) {
        let t = Instant::now();
        f()?;
        b = b.min(secs(t));
    }
    Ok(b)
}

/// Whether a figure is better high (a rate) or low (a time).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
enum Better {
    Higher,
    Lower,
}

/// One measured figure, with its aim when it has one.
#[derive(Debug, Clone, Serialize)]
struct Figure {
    section: String,
    what: String,
    value: f64,
    unit: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    aim: Option<f64>,
    better: Better,
    #[serde(skip_serializing_if = "Option::is_none")]
    met: Option<bool>,
    #[serde(skip_serializing_if = "String::is_empty")]
    note: String,
}

/// Load averages and CPU time of the process (`/proc/loadavg`, `getrusage`).
fn load_average() -> [f64; 3] {
    let text = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let v: Vec<f64> = text
        .split_whitespace()
        .take(3)
        .filter_map(|x| x.parse().ok())
        .collect();
    [0, 1, 2].map(|i| v.get(i).copied().unwrap_or(f64::NAN))
}

fn cpu_seconds() -> f64 {
    // SAFETY: getrusage writes the struct it is given and nothing else.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) } != 0 {
        return f64::NAN;
    }
    let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
    t(u.ru_utime) + t(u.ru_stime)
}

/// The figures of a run, printed as they come (text) or at the end (JSON).
struct Bench {
    json: bool,
    quick: bool,
    section: String,
    figures: Vec<Figure>,
}

impl Bench {
    fn section(&mut self, name: &str) {
        self.section = name.to_string();
        if !self.json {
            println!("\n{name}");
        }
    }

    /// Record a figure; `shown` is its text form.
    #[allow(clippy::too_many_arguments)]
    fn figure(
        &mut self,
        what: &str,
        value: f64,
        unit: &str,
        shown: String,
        aim: Option<f64>,
        better: Better,
        note: &str,
    ) {
        let met = aim.map(|a| match better {
            Better::Higher => value >= a,
            Better::Lower => value <= a,
        });
        if !self.json {
            let aim_text = match (aim, met) {
                (Some(a), Some(m)) => format!(
                    "aim {} {} {unit}: {}",
                    if better == Better::Higher { ">=" } else { "<=" },
                    a,
                    if m { "met" } else { "NOT met" }
                ),
                _ => String::new(),
            };
            println!("  {what:<62} {shown:>14}   {aim_text} {note}");
        }
        self.figures.push(Figure {
            section: self.section.clone(),
            what: what.to_string(),
            value,
            unit: unit.to_string(),
            aim,
            better,
            met,
            note: note.to_string(),
        });
    }
}

pub fn bench_cmd(a: BenchArgs) -> Result<()> {
    super::guard::no_config(
        "bench",
        a.config.as_deref(),
        "it measures fixed workloads on the embedded reference rig, so that its figures compare across machines; time your rig with `model`, `train` or `simulate` instead",
    )?;
    let threads = rayon::current_num_threads();
    let load_before = load_average();
    let (wall0, cpu0) = (Instant::now(), cpu_seconds());
    if !a.json {
        println!(
            "ambfdi {} bench ({threads} threads; best of repeated runs; {}; load average {:.2} {:.2} {:.2} before)",
            env!("CARGO_PKG_VERSION"),
            if a.quick { "quick" } else { "full" },
            load_before[0],
            load_before[1],
            load_before[2]
        );
    }
    let mut b = Bench {
        json: a.json,
        quick: a.quick,
        section: String::new(),
        figures: Vec::new(),
    };
    let reference = config::parse(DEFAULT_RIG, "reference")?;
    let rig = reference.rig.clone();
    if a.monitor {
        let ds = config::detector_settings(&reference)?;
        let detector = train_detector(&rig, &ds, &|_| {})?;
        monitor_bench::bench_monitor(&mut b, &rig, &detector)?;
    } else {
        bench_modes(&mut b, &rig)?;
        bench_lyapunov(&mut b)?;
        bench_simulation(&mut b, &rig)?;
        let detector = bench_detector(&mut b, &rig)?;
        bench_records(&mut b, &rig, &detector)?;
        bench_active(&mut b, &rig)?;
        bench_commission(&mut b, &rig)?;
        monitor_bench::bench_monitor(&mut b, &rig, &detector)?;
    }
    let load_after = load_average();
    let (wall, cpu) = (secs(wall0), cpu_seconds() - cpu0);
    if a.json {
        let v = serde_json::json!({
            "tool": "ambfdi",
            "version": env!("CARGO_PKG_VERSION"),
            "mode": if a.quick { "quick" } else { "full" },
            "threads": threads,
            "cores": std::thread::available_parallelism().map(|n| n.get()).unwrap_or(0),
            "load_average_before": load_before,
            "load_average_after": load_after,
            "wall_s": wall,
            "cpu_s": cpu,
            "figures": b.figures,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "\n{wall:.1} s wall, {cpu:.1} s CPU; load average {:.2} {:.2} {:.2} after (other work on the machine slows every figure)",
            load_after[0], load_after[1], load_after[2]
        );
    }
    Ok(())
}

fn bench_modes(b: &mut Bench, rig: &Rig) -> Result<()> {
    b.section("Model and modes");
    let t = best(5, || {
        let cl = rig.closed_loop()?;
        modal_analysis(&cl, &ModalSettings::default())?;
        Ok(())
    })?;
    let ms = 1e3 * t;
    b.figure(
        "reference rig: build + all 28 modes (56 states)",
        ms,
        "ms",
        format!("{ms:.2} ms"),
        None,
        Better::Lower,
        "",
    );
    let long = config::parse(&long_rig(200), "long")?.rig;
    let mut n_states = 0;
    let t = best(3, || {
        let s = LoopStructure::new(&long.rotor, &long.bearings, long.speed)?;
        n_states = s.n_states();
        lowest_modes(&s, &LowestModesSettings::default())?;
        Ok(())
    })?;
    let ms = 1e3 * t;
    b.figure(
        &format!("200 elements ({n_states} states): build + 12 lowest modes"),
        ms,
        "ms",
        format!("{ms:.1} ms"),
        Some(50.0),
        Better::Lower,
        "",
    );
    if !b.quick {
        let cl = long.closed_loop()?;
        let t = best(1, || {
            let cl = long.closed_loop()?;
            modal_analysis(&cl, &ModalSettings::default())?;
            Ok(())
        })?;
        b.figure(
            "200 elements: build + all modes (dense)",
            t,
            "s",
            format!("{t:.2} s"),
            Some(2.0),
            Better::Lower,
            "",
        );
        let t = best(1, || {
            ambfdi::linalg::eigen(cl.a(), true).map_err(anyhow::Error::msg)?;
            Ok(())
        })?;
        b.figure(
            "  the dense eigen-decomposition of the unbalanced A alone (linalg::eigen)",
            t,
            "s",
            format!("{t:.2} s"),
            None,
            Better::Lower,
            "",
        );
    }
    Ok(())
}

fn bench_lyapunov(b: &mut Bench) -> Result<()> {
    b.section("Lyapunov A P + P A^T + Q = 0 (Bartels-Stewart on the balanced loop)");
    for per in [1usize, 16, 41] {
        let text = if per == 1 {
            DEFAULT_RIG.to_string()
        } else {
            refined(per)
        };
        let r = config::parse(&text, "refined")?.rig;
        let cl = r.closed_loop()?;
        if b.quick && cl.n_states() > 500 {
            continue;
        }
        let q = noise_input(&cl, 1.0);
        let mut res = 0.0;
        let t = best(if cl.n_states() > 500 { 1 } else { 3 }, || {
            let s = lyapunov_solver(&cl)?;
            res = s.solve(&q)?.backward_error;
            Ok(())
        })?;
        let (aim, note) = if cl.n_states() == 416 {
            (
                Some(150.0),
                "(scipy: 150 ms 1 thread, 213 ms 2 threads on this matrix here)",
            )
        } else {
            (None, "")
        };
        let ms = 1e3 * t;
        b.figure(
            &format!("n = {} (backward error {res:.1e})", cl.n_states()),
            ms,
            "ms",
            format!("{ms:.1} ms"),
            aim,
            Better::Lower,
            note,
        );
    }
    Ok(())
}

fn bench_simulation(b: &mut Bench, rig: &Rig) -> Result<()> {
    b.section("Simulation (reference loop, 10 kHz)");
    let cl = rig.closed_loop()?;
    let t = best(5, || {
        SimulationPlan::new(&cl, &rig.excitation, &["z1".to_string()], View::True, 1e4)?;
        Ok(())
    })?;
    let ms = 1e3 * t;
    b.figure(
        "discretisation + modal form + noise factor (plan)",
        ms,
        "ms",
        format!("{ms:.1} ms"),
        None,
        Better::Lower,
        "",
    );
    let corrs = detector_correlations(rig)?;
    let labels = channel_labels(&corrs);
    let pairs = channel_pairs(&labels, &corrs)?;
    let plan = SimulationPlan::new(&cl, &rig.excitation, &labels, View::True, 1e4)?;
    let n: u64 = if b.quick { 4_000_000 } else { 36_000_000 };
    let options = RunOptions {
        seed: 1,
        n_samples: n / 4,
        stationary_start: true,
    };
    let mut acc = WindowedCorrelation::new(labels.clone(), pairs.clone(), 40_000)?;
    let (t0, c0) = (Instant::now(), cpu_seconds());
    run(&plan, options, &mut acc, &mut |_| {})?;
    let (dt, dc) = (secs(t0), cpu_seconds() - c0);
    let rate = options.n_samples as f64 / dt / 1e6;
    b.figure(
        &format!(
            "steps/s on one thread ({} channels, {} correlations, noise rank {})",
            labels.len(),
            pairs.len(),
            plan.info.noise_rank
        ),
        rate,
        "M/s",
        format!("{rate:.2} M/s"),
        Some(5.0),
        Better::Higher,
        &format!(
            "({:.2} M/s per CPU second)",
            options.n_samples as f64 / dc / 1e6
        ),
    );
    let mut acc = WindowedCorrelation::new(labels.clone(), pairs.clone(), 40_000)?;
    let (t0, c0) = (Instant::now(), cpu_seconds());
    run_pipelined(
        &plan,
        RunOptions {
            n_samples: n,
            ..options
        },
        &mut acc,
        &mut |_| {},
    )?;
    let (dt, dc) = (secs(t0), cpu_seconds() - c0);
    let hour = 36e6 * dt / n as f64;
    let note = format!(
        "({:.2} M steps/s; {:.1} s of CPU per hour)",
        n as f64 / dt / 1e6,
        36e6 * dc / n as f64
    );
    b.figure(
        "one hour of 10 kHz data simulated + correlated (normals on a 2nd thread)",
        hour,
        "s",
        format!("{hour:.1} s"),
        Some(8.0),
        Better::Lower,
        &note,
    );
    Ok(())
}

fn bench_detector(b: &mut Bench, rig: &Rig) -> Result<ambfdi::diagnosis::Detector> {
    b.section("Detector");
    let cfg = config::parse(DEFAULT_RIG, "reference")?;
    let ds = config::detector_settings(&cfg)?;
    let t = best(if b.quick { 1 } else { 3 }, || {
        let cl = rig.closed_loop()?;
        let ms = MeasurementSet::default_for(&cl, &ds.measured_extra);
        let mut specs = Vec::new();
        for axis in rig
            .amb_axes()
            .into_iter()
            .filter(|a| a.direction == ambfdi::rotor::Direction::Z)
        {
            specs.extend(paper_networks(&AxisEquations::derive(&cl, axis, &ms)?, &cl));
        }
        let mut c: Vec<CorrRef> = Vec::new();
        for s in &specs {
            for x in s.correlations() {
                if !c.contains(&x) {
                    c.push(x);
                }
            }
        }
        let train = generate_training_set(rig, &c, &ds.training, 0, 400, &|| {}, &[])?;
        let val = generate_training_set(rig, &c, &ds.training, 400, 0, &|| {}, &[])?;
        train_networks(&specs, &train, &val, &ds.training)?;
        Ok(())
    })?;
    b.figure(
        "4 networks (A1, A4, A1c, A4c), N = 400, with data generation",
        t,
        "s",
        format!("{t:.2} s"),
        Some(1.0),
        Better::Lower,
        "",
    );
    let mut detector = None;
    let t = best(1, || {
        detector = Some(train_detector(rig, &ds, &|_| {})?);
        Ok(())
    })?;
    b.figure(
        "whole detector: 8 networks x 4 candidates, calibration, signatures",
        t,
        "s",
        format!("{t:.2} s"),
        None,
        Better::Lower,
        "",
    );
    let c0 = cpu_seconds();
    let t = best(1, || {
        ambfdi::study::run_study(rig, &ds, &ambfdi::study::StudySettings::default(), &|_| {})?;
        Ok(())
    })?;
    let cpu = cpu_seconds() - c0;
    b.figure(
        "reproduce (training, Tables 3-5 and their active diagnosis)",
        t,
        "s",
        format!("{t:.2} s"),
        Some(2.0),
        Better::Lower,
        &format!("({cpu:.1} s CPU)"),
    );
    detector.ok_or_else(|| anyhow::anyhow!("no detector"))
}

fn bench_active(b: &mut Bench, rig: &Rig) -> Result<()> {
    b.section("Active diagnosis (multisine on z1, z4, 10 %, 30 % noise)");
    use ambfdi::diagnosis::active::build_active;
    use ambfdi::diagnosis::{Detector, RecordSettings, diagnose, simulate_evidence};
    let axes: Vec<ambfdi::bearing::AxisId> = rig
        .amb_axes()
        .into_iter()
        .filter(|a| a.direction == ambfdi::rotor::Direction::Z)
        .collect();
    let ad = build_active(
        rig,
        &ambfdi::excitation::InjectionSettings::multisine(axes),
        1e4,
        4.0,
        1,
    )?;
    let detector = Detector::active_only(rig, ad);
    let faulty = ambfdi::fault::apply(rig, &ambfdi::fault::parse_fault("bias-current:z1=0.25")?)?;
    let record = |window_s: f64, seed: u64| RecordSettings {
        rate_hz: 1e4,
        window_s,
        windows: 1,
        seed,
        view: View::True,
    };
    let evidence = simulate_evidence(&detector, &faulty, &record(4.0, 3))?;
    let t = best(5, || {
        diagnose(&detector, &evidence)?;
        Ok(())
    })?;
    let ms = 1e3 * t / 2.0;
    b.figure(
        "diagnosis of a 4 s window (evidence given), per injected axis",
        ms,
        "ms",
        format!("{ms:.2} ms"),
        None,
        Better::Lower,
        "",
    );
    let seeds: u64 = if b.quick { 5 } else { 20 };
    let mut shortest = None;
    for w in [0.6, 0.8, 1.0, 1.2, 1.6, 2.0, 3.0, 4.0] {
        let mut worst: f64 = 0.0;
        for seed in 0..seeds {
            let evidence = simulate_evidence(&detector, &faulty, &record(w, 100 + seed))?;
            let d = diagnose(&detector, &evidence)?;
            let e = d
                .active
                .as_ref()
                .and_then(|a| a.axes.iter().find(|x| x.axis.label() == "z1"))
                .map(|x| x.fit.bias_current.value)
                .unwrap_or(f64::NAN);
            worst = worst.max((e / 0.25 - 1.0).abs());
        }
        if worst < 0.01 {
            shortest = Some((w, worst));
            break;
        }
    }
    let (value, shown) = match shortest {
        Some((w, e)) => (w, format!("{w} s ({:.2} %)", 100.0 * e)),
        None => (f64::INFINITY, "> 4 s".into()),
    };
    b.figure(
        &format!("shortest window with the bias current within 1 % in {seeds} of {seeds} records"),
        value,
        "s",
        shown,
        None,
        Better::Lower,
        "",
    );
    Ok(())
}

/// `commission` on two healthy 32 s records of a machine a few per cent off its model (disc 1
/// mass +4 %, E -3 %, structural damping x2), evidence given, with and without model updating.
fn bench_commission(b: &mut Bench, rig: &Rig) -> Result<()> {
    b.section("Commissioning (two healthy 32 s records, multisine on z1, z4, 30 % noise)");
    use ambfdi::diagnosis::active::build_active;
    use ambfdi::diagnosis::{
        CommissionSettings, Detector, FitParameter, RecordSettings, commission, simulate_evidence,
    };
    let axes: Vec<ambfdi::bearing::AxisId> = rig
        .amb_axes()
        .into_iter()
        .filter(|a| a.direction == ambfdi::rotor::Direction::Z)
        .collect();
    let inj = ambfdi::excitation::InjectionSettings::multisine(axes);
    let detector = Detector::active_only(rig, build_active(rig, &inj, 1e4, 4.0, 1)?);
    let mut machine = rig.clone();
    machine.rotor.discs[0].mass *= 1.04;
    machine
        .rotor
        .elements
        .iter_mut()
        .for_each(|e| e.youngs_modulus *= 0.97);
    machine.rotor.structural_beta *= 2.0;
    machine.excitation.noise = machine.excitation.noise.at_level(30.0);
    let mut records = Vec::new();
    for seed in [1001, 1002] {
        let s = RecordSettings {
            rate_hz: 1e4,
            window_s: 4.0,
            windows: 8,
            seed,
            view: View::True,
        };
        records.push(simulate_evidence(&detector, &machine, &s)?);
    }
    let plain = CommissionSettings::default();
    let fit = CommissionSettings {
        fit: FitParameter::parse_list("youngs_modulus,disc_mass,structural_beta,kz", rig)?,
        ..CommissionSettings::default()
    };
    for (what, settings) in [
        ("baseline only", &plain),
        ("with --fit (7 parameters)", &fit),
    ] {
        let t = best(3, || {
            commission(&detector, &records, settings)?;
            Ok(())
        })?;
        b.figure(
            &format!("commission, evidence given, {what}"),
            1e3 * t,
            "ms",
            format!("{:.1} ms", 1e3 * t),
            None,
            Better::Lower,
            "",
        );
    }
    Ok(())
}

fn detector_correlations(rig: &Rig) -> Result<Vec<CorrRef>> {
    let cl: ClosedLoop = rig.closed_loop()?;
    let ms = MeasurementSet::default_for(&cl, &["y3".into(), "z3".into()]);
    let mut c: Vec<CorrRef> = Vec::new();
    for axis in rig.amb_axes() {
        for s in paper_networks(&AxisEquations::derive(&cl, axis, &ms)?, &cl) {
            for x in s.correlations() {
                if !c.contains(&x) {
                    c.push(x);
                }
            }
        }
    }
    Ok(c)
}

/// The reference rig with each element split into `per`.
fn refined(per: usize) -> String {
    let mut out = String::new();
    let mut in_nodes = false;
    for line in DEFAULT_RIG.lines() {
        let t = line.trim_start();
        if t.starts_with("[[") {
            in_nodes = t.starts_with("[[disc]]")
                || t.starts_with("[[bearing]]")
                || t.starts_with("[[unbalance]]");
        } else if t.starts_with('[') {
            in_nodes = false;
        }
        let node = t
            .strip_prefix("node = ")
            .and_then(|r| r.split_whitespace().next())
            .and_then(|s| s.parse::<usize>().ok());
        if let (true, Some(n)) = (in_nodes, node) {
            out.push_str(&format!("node = {}\n", (n - 1) * per + 1));
            continue;
        }
        if t.starts_with("length = 0.15") {
            out.push_str(&format!("length = {}\n", 0.15 / per as f64));
            continue;
        }
        if t.starts_with("repeat = 3") {
            out.push_str(&format!("repeat = {}\n", 3 * per));
            continue;
        }
        if t.starts_with("extra = ") {
            out.push_str(&format!("extra = [\"y{0}\", \"z{0}\"]\n", 2 * per + 1));
            continue;
        }
        out.push_str(line);
        out.push('\n');
    }
    out
}
