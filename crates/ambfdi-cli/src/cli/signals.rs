//! `covariance`, `simulate` and `correlate`.

use std::path::Path;

use anyhow::{Context, Result, bail};
use serde_json::json;

use super::args::{CorrelateArgs, CovarianceArgs, SimulateArgs};
use super::guard;
use super::model::{load, speed_arg};
use super::options::view_arg;
use super::output::{json_f64, json_text, rows};
use super::progress::bar;
use super::rig_check::{check_tables, faulty_rig, simulation_labels, stable_loop};
use ambfdi::analysis::{InjectionDesign, covariance};
use ambfdi::config::RigConfig;
use ambfdi::correlation::{LaggedWindows, WindowedCorrelation};
use ambfdi::record::{
    PhysicalLayout, RecordFormat, SampleInfo, create_writer, is_stdout, metadata_path, read_header,
    read_samples, write_atomic,
};
use ambfdi::rig::Rig;
use ambfdi::simulation::{FanOut, RunOptions, SimulationPlan, View, run_pipelined, run_switched};

/// Apply `--speed` and `--noise` to the rig.
pub fn overridden_rig(cfg: &RigConfig, speed: Option<f64>, noise: Option<f64>) -> Result<Rig> {
    let mut rig = cfg.rig.with_speed(speed_arg(speed, cfg.rig.speed)?);
    if let Some(p) = noise {
        if !(p.is_finite() && p >= 0.0) {
            bail!("--noise {p}: the noise level must be a finite percentage >= 0");
        }
        rig.excitation.noise = rig.excitation.noise.at_level(p);
    }
    Ok(rig)
}

pub fn covariance_cmd(a: CovarianceArgs) -> Result<()> {
    let cfg = load(&a.config)?;
    let rig = overridden_rig(&cfg, a.speed, a.noise)?;
    let cl = stable_loop(&cfg, &rig, "")?;
    let c = covariance(&cl, &rig.excitation).with_context(|| cfg.source_name.clone())?;
    if a.json {
        let v = json!({
            "speed_rpm": rig.speed_rpm(),
            "noise_percent": rig.excitation.noise.level_percent,
            "noise_intensity": rig.excitation.noise.intensity(),
            "state_labels": c.state_labels,
            "P": rows(&c.p),
            "P_noise": rows(&c.p_noise),
            "P_harmonic": rows(&c.p_harmonic),
            "lyapunov_residual": c.lyapunov_residual,
            "lyapunov_residual_balanced": c.lyapunov_residual_balanced,
            "A": rows(cl.a()),
            "Q": rows(&c.q),
        });
        print!("{}", json_text(&v));
        return Ok(());
    }
    println!(
        "{}: stationary correlations at {:.1} rpm, noise {} % (W = {:.4e} N^2 s per translational DOF)",
        rig.name,
        rig.speed_rpm(),
        rig.excitation.noise.level_percent,
        rig.excitation.noise.intensity()
    );
    println!(
        "  Lyapunov relative residual {:.3e} (balanced coordinates {:.3e})",
        c.lyapunov_residual, c.lyapunov_residual_balanced
    );
    println!(
        "  {:<10} {:>14} {:>14} {:>14}",
        "R(x, x)", "total", "noise", "unbalance"
    );
    for (i, l) in c.state_labels.iter().enumerate() {
        println!(
            "  {:<10} {:>14.6e} {:>14.6e} {:>14.6e}",
            l,
            c.p[(i, i)],
            c.p_noise[(i, i)],
            c.p_harmonic[(i, i)]
        );
    }
    Ok(())
}

/// Check `--duration` and `--rate` and return the number of samples.
pub fn sample_count(duration: f64, rate: f64) -> Result<u64> {
    if !(rate.is_finite() && rate > 0.0) {
        bail!("--rate {rate}: the sample rate must be finite and positive (Hz)");
    }
    if !(duration.is_finite() && duration > 0.0) {
        bail!("--duration {duration}: the duration must be finite and positive (s)");
    }
    let n = (duration * rate).round();
    if n < 2.0 {
        bail!("--duration {duration} s at {rate} Hz gives {n} samples; at least 2 are needed");
    }
    if n > 1e11 {
        bail!("--duration {duration} s at {rate} Hz is {n:e} samples: too many");
    }
    Ok(n as u64)
}

pub fn simulate_cmd(a: SimulateArgs) -> Result<()> {
    let inputs = guard::config_inputs(&a.config);
    let stream = is_stdout(&a.out);
    guard::output_file("--out", &a.out, true, &inputs)?;
    if !stream {
        guard::output_file(
            "--out (its sidecar)",
            &metadata_path(&a.out),
            false,
            &inputs,
        )?;
    }
    let cfg = load(&a.config)?;
    check_tables(&cfg)?;
    let sim = ambfdi::config::simulation_defaults(&cfg)?;
    let (rate, seed) = (a.rate.unwrap_or(sim.rate_hz), a.seed.unwrap_or(sim.seed));
    let n = sample_count(a.duration.unwrap_or(sim.duration_s), rate)?;
    let base = overridden_rig(&cfg, a.speed, a.noise)?;
    let (faults, rig) = faulty_rig(&cfg, &base, &a.faults)?;
    let view = view_arg(&a.view)?;
    let changed = a.speed.is_some() || a.noise.is_some();
    let what = match (faults.is_empty(), changed) {
        (true, false) => "",
        (true, true) => "at the --speed and --noise given",
        (false, _) => "with its faults (and any --speed, --noise)",
    };
    let cl = stable_loop(&cfg, &rig, what)?;
    let injection =
        ambfdi::config::injection_settings(&cfg, &a.inject.inject, a.inject.inject_level)?;
    // The test signals are fixed hardware: designed on the healthy loop, injected into the rig as it is.
    let design = match &injection {
        Some(s) => Some(
            ambfdi::analysis::design_injection(
                &stable_loop(
                    &cfg,
                    &base,
                    if changed {
                        "at the --speed and --noise given"
                    } else {
                        ""
                    },
                )?,
                &base.excitation,
                s,
                rate,
            )
            .with_context(|| format!("{}: [injection] at --rate {rate} Hz", cfg.source_name))?,
        ),
        None => None,
    };
    let labels = simulation_labels(a.channels.as_deref(), &cl, design.as_ref());
    guard::output_size(n, labels.len(), rate, a.force)?;
    let signals = design
        .as_ref()
        .map(|d| d.signals.clone())
        .unwrap_or_default();
    let plan = SimulationPlan::with_injection(&cl, &rig.excitation, &labels, view, rate, &signals)?;
    if let Some(d) = &design {
        print_injection(d);
    }
    let switch = fault_switch(&a, &cfg, &base, &faults, &labels, view, rate, &signals, n)?;
    if a.physical {
        if switch.is_some() {
            bail!("--fault-at applies to a record of the states, not with --physical");
        }
        if stream {
            bail!(
                "--physical writes a channel map and a sidecar beside the record; give --out a file"
            );
        }
        let at = Sampling { rate, seed, n };
        return simulate_physical(&a, &cfg, &rig, &base, design.as_ref(), at, &faults);
    }
    if a.map.is_some() {
        bail!("--map applies with --physical (it names where the channel map is written)");
    }
    let format = match a.format.as_deref() {
        None => None,
        Some(f) => Some(RecordFormat::parse(f).with_context(|| {
            format!("--format {f}: expected csv, bin, mat, mat73, h5 or parquet")
        })?),
    };
    let mut out = create_writer(&a.out, &labels, rate, format)?;
    let pb = bar(n, "simulate");
    let options = RunOptions {
        seed,
        n_samples: n,
        stationary_start: true,
    };
    match &switch {
        Some((healthy, at)) => {
            run_switched(healthy, &plan, *at, options, out.as_mut(), &mut |k| {
                pb.set_position(k)
            })?
        }
        None => run_pipelined(&plan, options, out.as_mut(), &mut |k| pb.set_position(k))?,
    }
    pb.finish_and_clear();
    out.finish()?;
    if stream {
        eprintln!(
            "wrote {n} samples at {rate} Hz, {} channels, seed {seed} to standard output (no sidecar)",
            labels.len()
        );
        return Ok(());
    }
    let meta = json!({
        "tool": "ambfdi",
        "version": env!("CARGO_PKG_VERSION"),
        "data": a.out.file_name().map(|f| f.to_string_lossy().into_owned()),
        "rate_hz": rate,
        "samples": n,
        "duration_s": n as f64 / rate,
        "seed": seed,
        "generator": "Xoshiro256++ (rand seed_from_u64), standard normals by ziggurat (rand_distr)",
        "view": view.name(),
        "channels": labels,
        "rig": {
            "name": rig.name,
            "source": cfg.source_name,
            "hash": base.hash(),
            "speed_rpm": rig.speed_rpm(),
            "toml": cfg.text,
        },
        "excitation": rig.excitation,
        "faults": faults.iter().map(|f| f.to_grammar()).collect::<Vec<_>>(),
        "fault_at_s": switch.as_ref().map(|(_, k)| *k as f64 / rate),
        "injection": design.as_ref().map(|d| json!({
            "settings": d.settings,
            "period_samples": d.period,
            "axes": d.signals.iter().map(|s| s.axis.label()).collect::<Vec<_>>(),
            "added_rms_m": d.added_rms_total,
            "unbalance_rms_m": d.unbalance_rms,
            "command_rms_v": d.command_rms,
            "current_rms_a": d.current_rms,
        })),
        "plan": plan.info,
    });
    write_atomic(&metadata_path(&a.out), json_text(&meta).as_bytes())?;
    eprintln!(
        "wrote {} ({} samples at {} Hz, {} channels, seed {}) and {}",
        a.out.display(),
        n,
        rate,
        labels.len(),
        seed,
        metadata_path(&a.out).display()
    );
    Ok(())
}

/// `--fault-at T`: the healthy loop's plan and the sample where the faulty loop takes over,
/// `round(T * rate)`.
#[allow(clippy::too_many_arguments)]
fn fault_switch(
    a: &SimulateArgs,
    cfg: &RigConfig,
    base: &Rig,
    faults: &[ambfdi::fault::Fault],
    labels: &[String],
    view: View,
    rate: f64,
    signals: &[ambfdi::excitation::TestSignal],
    n: u64,
) -> Result<Option<(SimulationPlan, u64)>> {
    let Some(t) = a.fault_at else {
        return Ok(None);
    };
    if !(t.is_finite() && t >= 0.0) {
        bail!("--fault-at {t}: expected a time in s, >= 0");
    }
    if faults.is_empty() {
        bail!("--fault-at {t}: there is no fault to start (give --fault or a [[fault]] table)");
    }
    let at = (t * rate).round();
    if at > n as f64 {
        bail!(
            "--fault-at {t} s is after the end of the record ({} s)",
            n as f64 / rate
        );
    }
    let cl = stable_loop(cfg, base, "")?;
    let plan = SimulationPlan::with_injection(&cl, &base.excitation, labels, view, rate, signals)?;
    Ok(Some((plan, at as u64)))
}

/// The rate, seed and sample count of a simulation.
#[derive(Clone, Copy)]
struct Sampling {
    rate: f64,
    seed: u64,
    n: u64,
}

/// `simulate --physical`: the record as a logger writes it, its channel map and its sidecar.
fn simulate_physical(
    a: &SimulateArgs,
    cfg: &RigConfig,
    rig: &Rig,
    base: &Rig,
    design: Option<&ambfdi::analysis::InjectionDesign>,
    at: Sampling,
    faults: &[ambfdi::fault::Fault],
) -> Result<()> {
    let Sampling { rate, seed, n } = at;
    if a.channels.is_some() {
        bail!("--channels does not apply with --physical (it writes what a machine logs)");
    }
    let cl = rig.closed_loop()?;
    let injected: Vec<ambfdi::bearing::AxisId> = design
        .map(|d| d.signals.iter().map(|s| s.axis).collect())
        .unwrap_or_default();
    let probes = ambfdi::config::detector_settings(cfg)?.measured_extra;
    let layout = PhysicalLayout::of(&cl, &injected, &probes);
    let signals = design.map(|d| d.signals.clone()).unwrap_or_default();
    let plan = SimulationPlan::with_injection(
        &cl,
        &rig.excitation,
        &layout.signals(),
        View::Sensor,
        rate,
        &signals,
    )?;
    let map_path = a.map.clone().unwrap_or_else(|| {
        let stem = a
            .out
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "record".into());
        a.out.with_file_name(format!("{stem}.map.toml"))
    });
    guard::output_file("--map", &map_path, false, &guard::config_inputs(&a.config))?;
    let mut w = layout.writer(&a.out, rig.speed)?;
    let pb = bar(n, "simulate");
    run_pipelined(
        &plan,
        RunOptions {
            seed,
            n_samples: n,
            stationary_start: true,
        },
        &mut w,
        &mut |k| pb.set_position(k),
    )?;
    pb.finish_and_clear();
    w.finish()?;
    write_atomic(&map_path, layout.map_text().as_bytes())?;
    let mut columns: Vec<String> = layout.columns.iter().map(|c| c.column.clone()).collect();
    columns.push(layout.keyphasor.clone());
    let meta = json!({
        "tool": "ambfdi",
        "version": env!("CARGO_PKG_VERSION"),
        "data": a.out.file_name().map(|f| f.to_string_lossy().into_owned()),
        "map": map_path.file_name().map(|f| f.to_string_lossy().into_owned()),
        "rate_hz": rate,
        "samples": n,
        "duration_s": n as f64 / rate,
        "seed": seed,
        "view": "sensor",
        "channels": columns,
        "rig": {
            "name": rig.name,
            "source": cfg.source_name,
            "hash": base.hash(),
            "speed_rpm": rig.speed_rpm(),
        },
        "faults": faults.iter().map(|f| f.to_grammar()).collect::<Vec<_>>(),
        "plan": plan.info,
    });
    write_atomic(&metadata_path(&a.out), json_text(&meta).as_bytes())?;
    eprintln!(
        "wrote {} ({} samples at {} Hz, {} columns as a logger writes them, seed {}), its channel map {} and {}",
        a.out.display(),
        n,
        rate,
        columns.len() + 1,
        seed,
        map_path.display(),
        metadata_path(&a.out).display()
    );
    Ok(())
}

/// The test signals' sizes, on stderr.
fn print_injection(d: &InjectionDesign) {
    for (i, s) in d.signals.iter().enumerate() {
        eprintln!(
            "injection {}: {:?} on {} lines, +{:.3} um RMS on {:.3} um of unbalance vibration ({} %), command {:.1} mV RMS, coil current {:.1} mA RMS",
            s.axis,
            d.settings.signal,
            s.bins.len(),
            1e6 * d.added_rms_total[i],
            1e6 * d.unbalance_rms[i],
            d.settings.level_percent,
            1e3 * d.command_rms[i],
            1e3 * d.current_rms[i]
        );
    }
}

pub fn correlate_cmd(a: CorrelateArgs) -> Result<()> {
    guard::no_config(
        "correlate",
        a.config.as_deref(),
        "it reads only the record's columns, and no rig is involved",
    )?;
    let path: &Path = &a.data;
    let map = super::options::map_option(&a.map)?;
    let head = read_header(path, map.as_ref())?;
    let header = head.labels.clone();
    let labels: Vec<String> = match a.channels.as_deref() {
        None => header.clone(),
        Some(list) => list.split(',').map(|s| s.trim().to_string()).collect(),
    };
    if !(a.window.is_finite() && a.window > 0.0) {
        bail!(
            "--window {}: the window must be a positive duration (s)",
            a.window
        );
    }
    let pairs = WindowedCorrelation::all_pairs(labels.len());
    let rate = head.rate_hz;
    let window = (a.window * rate).round() as u64;
    if window < 1 {
        bail!(
            "--window {} s is shorter than one sample at {rate} Hz",
            a.window
        );
    }
    let mut acc = WindowedCorrelation::new(labels.clone(), pairs.clone(), window)?;
    let lag_pairs = lag_pairs(a.pairs.as_deref(), &labels)?;
    // Lagged correlations (printed with --json) window by window: one window in memory.
    let mut lagged = a
        .max_lag
        .filter(|s| a.json && s.is_finite() && *s >= 0.0)
        .map(|s| {
            LaggedWindows::new(
                lag_pairs.clone(),
                window as usize,
                (s * rate).round() as usize,
            )
        });
    let info = if let Some(l) = lagged.as_mut() {
        let mut fan = FanOut(vec![&mut acc, l]);
        read_samples(path, map.as_ref(), Some(&labels), &mut fan)?
    } else {
        read_samples(path, map.as_ref(), Some(&labels), &mut acc)?
    };
    acc.finish();
    if acc.windows.is_empty() {
        bail!(
            "{}: {} samples ({:.4} s) are less than one window of {} s",
            path.display(),
            info.samples,
            info.samples as f64 / info.rate_hz,
            a.window
        );
    }
    let max_lag = match a.max_lag {
        Some(s) if !(s.is_finite() && s >= 0.0) => bail!("--max-lag {s}: must be >= 0 s"),
        Some(s) => Some((s * info.rate_hz).round() as usize),
        None => None,
    };
    let c = Correlated {
        labels,
        pairs,
        info,
        window,
        acc,
        lagged,
    };
    if a.json {
        print!("{}", json_text(&c.json(&a, &lag_pairs, max_lag)));
    } else {
        c.print(&a);
    }
    Ok(())
}

/// `--pairs a:b,...` as channel indices; every channel with itself without it.
fn lag_pairs(spec: Option<&str>, labels: &[String]) -> Result<Vec<(usize, usize)>> {
    let Some(spec) = spec else {
        return Ok((0..labels.len()).map(|i| (i, i)).collect());
    };
    let mut v = Vec::new();
    for p in spec.split(',') {
        let (x, y) = p
            .split_once(':')
            .with_context(|| format!("--pairs: `{p}` is not of the form a:b"))?;
        let find = |l: &str| {
            labels
                .iter()
                .position(|s| s == l.trim())
                .with_context(|| format!("--pairs: no channel `{l}` among the selected channels"))
        };
        v.push((find(x)?, find(y)?));
    }
    Ok(v)
}

/// The windowed correlations of a record (and its windows' samples for lagged correlations).
struct Correlated {
    labels: Vec<String>,
    pairs: Vec<(usize, usize)>,
    info: SampleInfo,
    window: u64,
    acc: WindowedCorrelation,
    lagged: Option<LaggedWindows>,
}

impl Correlated {
    /// The symmetric correlation matrix of a window's pair values.
    fn matrix(&self, vals: &[f64]) -> nalgebra::DMatrix<f64> {
        let nch = self.labels.len();
        let mut m = nalgebra::DMatrix::zeros(nch, nch);
        for (p, &(i, j)) in self.pairs.iter().enumerate() {
            m[(i, j)] = vals[p];
            m[(j, i)] = vals[p];
        }
        m
    }

    /// Every window's matrix, and the lagged correlations of `lag_pairs` up to `max_lag` samples.
    fn json(
        &self,
        a: &CorrelateArgs,
        lag_pairs: &[(usize, usize)],
        max_lag: Option<usize>,
    ) -> serde_json::Value {
        let (labels, info) = (&self.labels, &self.info);
        let windows: Vec<serde_json::Value> = self
            .acc
            .windows
            .iter()
            .enumerate()
            .map(|(w, win)| {
                let mut v = json!({
                    "start_s": win.start_sample as f64 / info.rate_hz,
                    "samples": win.samples,
                    "R": rows(&self.matrix(&win.values)),
                });
                let done = self.lagged.as_ref().and_then(|l| l.windows.get(w));
                if let (Some(_), Some(data)) = (max_lag, done) {
                    let lagged: Vec<serde_json::Value> = lag_pairs
                        .iter()
                        .zip(data.iter())
                        .map(|(&(i, j), r)| {
                            json!({
                                "a": labels[i], "b": labels[j],
                                "R": r.iter().copied().map(json_f64).collect::<Vec<_>>(),
                            })
                        })
                        .collect();
                    v["lagged"] = serde_json::Value::Array(lagged);
                }
                v
            })
            .collect();
        json!({
            "labels": labels,
            "rate_hz": info.rate_hz,
            "window_s": a.window,
            "window_samples": self.window,
            "leftover_samples": self.acc.leftover,
            "lag_step_s": 1.0 / info.rate_hz,
            "windows": windows,
        })
    }

    /// Every window's matrix (the mean squares only beyond 8 channels).
    fn print(&self, a: &CorrelateArgs) {
        let (labels, info, acc) = (&self.labels, &self.info, &self.acc);
        let nch = labels.len();
        println!(
            "{}: {} samples at {} Hz, {} windows of {} s ({} samples left over)",
            a.data.display(),
            info.samples,
            info.rate_hz,
            acc.windows.len(),
            a.window,
            acc.leftover
        );
        for (w, win) in acc.windows.iter().enumerate() {
            println!(
                "window {} (from {} s):",
                w + 1,
                win.start_sample as f64 / info.rate_hz
            );
            let m = self.matrix(&win.values);
            if nch <= 8 {
                print!("  {:>12}", "");
                for l in labels {
                    print!(" {l:>12}");
                }
                println!();
                for i in 0..nch {
                    print!("  {:>12}", labels[i]);
                    for j in 0..nch {
                        print!(" {:>12.4e}", m[(i, j)]);
                    }
                    println!();
                }
            } else {
                for i in 0..nch {
                    println!("  R({0},{0}) = {1:.6e}", labels[i], m[(i, i)]);
                }
                println!(
                    "  (more than 8 channels: the mean squares only; --json gives every pair)"
                );
            }
        }
    }
}
