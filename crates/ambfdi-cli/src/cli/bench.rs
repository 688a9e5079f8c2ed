//! `bench`: the speed figures the issues ask for, measured on this machine (a benchmark, not a test).

use std::time::Instant;

use anyhow::Result;

use super::args::BenchArgs;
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
use ambfdi::simulation::{RunOptions, SimulationPlan, View, run};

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

fn row(what: &str, value: String, aim: &str) {
    println!("  {what:<58} {value:>16}   {aim}");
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

pub fn bench_cmd(a: BenchArgs) -> Result<()> {
    super::guard::no_config(
        "bench",
        a.config.as_deref(),
        "it measures fixed workloads on the embedded reference rig, so that its figures compare across machines; time your rig with `model`, `train` or `simulate` instead",
    )?;
    let reference = config::parse(DEFAULT_RIG, "reference")?;
    let rig = reference.rig.clone();
    println!(
        "ambfdi {} bench ({} threads; best of repeated runs; {})",
        env!("CARGO_PKG_VERSION"),
        rayon::current_num_threads(),
        if a.quick { "quick" } else { "full" }
    );
    println!("\nModel and modes");
    let t = best(5, || {
        let cl = rig.closed_loop()?;
        modal_analysis(&cl, &ModalSettings::default())?;
        Ok(())
    })?;
    row(
        "reference rig: build + all 28 modes (56 states)",
        format!("{:.2} ms", 1e3 * t),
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
    row(
        &format!("200 elements ({n_states} states): build + 12 lowest modes"),
        format!("{:.1} ms", 1e3 * t),
        "aim < 500 ms",
    );
    if !a.quick {
        let t = best(1, || {
            let cl = long.closed_loop()?;
            modal_analysis(&cl, &ModalSettings::default())?;
            Ok(())
        })?;
        row(
            "200 elements: build + all modes (dense)",
            format!("{t:.2} s"),
            "aim < 9.5 s (LAPACK via Python)",
        );
    }
    println!("\nLyapunov A P + P A^T + Q = 0 (Bartels-Stewart on the balanced loop)");
    for per in [1usize, 16, 41] {
        let text = if per == 1 {
            DEFAULT_RIG.to_string()
        } else {
            refined(per)
        };
        let r = config::parse(&text, "refined")?.rig;
        let cl = r.closed_loop()?;
        if a.quick && cl.n_states() > 500 {
            continue;
        }
        let q = noise_input(&cl, 1.0);
        let mut res = 0.0;
        let t = best(if cl.n_states() > 500 { 1 } else { 3 }, || {
            let s = lyapunov_solver(&cl)?;
            res = s.solve(&q)?.backward_error;
            Ok(())
        })?;
        let aim = if cl.n_states() == 416 {
            "aim: no slower than scipy (150 ms 1 thread, 213 ms 2 threads on this matrix here)"
        } else {
            ""
        };
        row(
            &format!("n = {} (backward error {res:.1e})", cl.n_states()),
            format!("{:.1} ms", 1e3 * t),
            aim,
        );
    }
    println!("\nSimulation (reference loop, 10 kHz)");
    let cl = rig.closed_loop()?;
    let t = best(5, || {
        SimulationPlan::new(&cl, &rig.excitation, &["z1".to_string()], View::True, 1e4)?;
        Ok(())
    })?;
    row(
        "discretisation + modal form + noise factor (plan)",
        format!("{:.1} ms", 1e3 * t),
        "",
    );
    let corrs = detector_correlations(&rig)?;
    let labels = channel_labels(&corrs);
    let pairs = channel_pairs(&labels, &corrs)?;
    let plan = SimulationPlan::new(&cl, &rig.excitation, &labels, View::True, 1e4)?;
    let n: u64 = if a.quick { 4_000_000 } else { 36_000_000 };
    let mut acc = WindowedCorrelation::new(labels.clone(), pairs.clone(), 40_000)?;
    let t0 = Instant::now();
    run(
        &plan,
        RunOptions {
            seed: 1,
            n_samples: n,
            stationary_start: true,
        },
        &mut acc,
        &mut |_| {},
    )?;
    let dt = secs(t0);
    row(
        &format!(
            "steps/s, {} channels, {} correlations accumulated, noise rank {}",
            labels.len(),
            pairs.len(),
            plan.info.noise_rank
        ),
        format!("{:.2} M/s", n as f64 / dt / 1e6),
        "aim >= 5 M/s",
    );
    row(
        "one hour of 10 kHz data (simulated + correlated)",
        format!("{:.1} s", 36e6 * dt / n as f64),
        "aim < 8 s",
    );
    let dir = std::env::temp_dir().join(format!("ambfdi-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let csv = dir.join("rec.csv");
    let secs_rec = if a.quick { 10.0 } else { 60.0 };
    let mut w = ambfdi::record::CsvWriter::create(&csv, &labels)?;
    run(
        &plan,
        RunOptions {
            seed: 2,
            n_samples: (secs_rec * 1e4) as u64,
            stationary_start: true,
        },
        &mut w,
        &mut |_| {},
    )?;
    w.finish()?;
    let size = std::fs::metadata(&csv)?.len();
    let mut acc = WindowedCorrelation::new(labels.clone(), pairs, 40_000)?;
    let t0 = Instant::now();
    ambfdi::record::read_samples(&csv, None, Some(&labels), &mut acc)?;
    let dt = secs(t0);
    let _ = std::fs::remove_dir_all(&dir);
    row(
        &format!(
            "correlate recorded CSV ({secs_rec} s, {:.0} MB): rows/s",
            size as f64 / 1e6
        ),
        format!("{:.2} M/s", secs_rec * 1e4 / dt / 1e6),
        "",
    );
    row(
        "  one hour of recorded data, extrapolated",
        format!("{:.0} s", 3600.0 * dt / secs_rec),
        "(CSV parsing bound)",
    );
    println!("\nDetector");
    let cfg = config::parse(DEFAULT_RIG, "reference")?;
    let ds = config::detector_settings(&cfg)?;
    let t = best(3, || {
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
        let train = generate_training_set(&rig, &c, &ds.training, 0, 400, &|| {}, &[])?;
        let val = generate_training_set(&rig, &c, &ds.training, 400, 0, &|| {}, &[])?;
        train_networks(&specs, &train, &val, &ds.training)?;
        Ok(())
    })?;
    row(
        "4 networks (A1, A4, A1c, A4c), N = 400, with data generation",
        format!("{:.2} s", t),
        "aim < 1 s on 2 cores",
    );
    let t = best(1, || {
        train_detector(&rig, &ds, &|_| {})?;
        Ok(())
    })?;
    row(
        "whole detector: 8 networks x 4 candidates, calibration, signatures",
        format!("{t:.2} s"),
        "",
    );
    let t = best(1, || {
        ambfdi::study::run_study(&rig, &ds, &ambfdi::study::StudySettings::default(), &|_| {})?;
        Ok(())
    })?;
    row(
        "reproduce (training, Tables 3-5 and their active diagnosis)",
        format!("{t:.2} s"),
        "aim < 10 s",
    );
    println!("\nActive diagnosis (multisine on z1, z4, 10 %, 30 % noise)");
    use ambfdi::diagnosis::active::build_active;
    use ambfdi::diagnosis::{Detector, RecordSettings, diagnose, simulate_evidence};
    let axes: Vec<ambfdi::bearing::AxisId> = rig
        .amb_axes()
        .into_iter()
        .filter(|a| a.direction == ambfdi::rotor::Direction::Z)
        .collect();
    let ad = build_active(
        &rig,
        &ambfdi::excitation::InjectionSettings::multisine(axes),
        1e4,
        4.0,
        1,
    )?;
    let detector = Detector::active_only(&rig, ad);
    let faulty = ambfdi::fault::apply(&rig, &ambfdi::fault::parse_fault("bias-current:z1=0.25")?)?;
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
    row(
        "diagnosis of a 4 s window (evidence given), per injected axis",
        format!("{:.2} ms", 1e3 * t / 2.0),
        "",
    );
    let seeds: u64 = if a.quick { 5 } else { 20 };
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
    row(
        &format!(
            "shortest window with the bias current (ki) within 1 % in {seeds} of {seeds} records"
        ),
        match shortest {
            Some((w, e)) => format!("{w} s ({:.2} %)", 100.0 * e),
            None => "> 4 s".into(),
        },
        "",
    );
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
