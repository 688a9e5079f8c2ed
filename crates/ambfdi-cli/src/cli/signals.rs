//! `covariance`, `simulate` and `correlate`.

use std::path::Path;

use anyhow::{Context, Result, bail};
use serde_json::json;

use super::args::{CorrelateArgs, CovarianceArgs, SimulateArgs};
use super::model::{load, speed_arg};
use super::output::{json_f64, json_text, rows};
use super::progress::bar;
use ambfdi::analysis::covariance;
use ambfdi::config::RigConfig;
use ambfdi::correlation::{WindowedCorrelation, lagged_correlation};
use ambfdi::record::{
    RecordFormat, SampleInfo, create_writer, metadata_path, read_header, read_samples, write_atomic,
};
use ambfdi::rig::Rig;
use ambfdi::simulation::{
    ChannelKind, FanOut, RunOptions, SampleSink, SimulationError, SimulationPlan, VecSink, View,
    default_channel_labels, run,
};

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

/// Parse `--view`.
pub fn view_arg(s: &str) -> Result<View> {
    View::parse(s).with_context(|| format!("--view {s}: expected `true` or `sensor`"))
}

pub fn covariance_cmd(a: CovarianceArgs) -> Result<()> {
    let cfg = load(&a.config)?;
    let rig = overridden_rig(&cfg, a.speed, a.noise)?;
    let cl = rig.closed_loop()?;
    let c = covariance(&cl, &rig.excitation)?;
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

/// Resolve `--channels`.
pub fn channel_labels(spec: Option<&str>, cl: &ambfdi::closed_loop::ClosedLoop) -> Vec<String> {
    match spec {
        None => default_channel_labels(cl),
        Some("all") => cl.state_labels().to_vec(),
        Some(list) => list
            .split(',')
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .collect(),
    }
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
    let cfg = load(&a.config)?;
    let base = overridden_rig(&cfg, a.speed, a.noise)?;
    let mut faults = ambfdi::config::faults(&cfg)?;
    for f in &a.faults {
        faults.extend(ambfdi::fault::parse_fault(f)?);
    }
    let rig = ambfdi::fault::apply(&base, &faults)?;
    let view = view_arg(&a.view)?;
    let n = sample_count(a.duration, a.rate)?;
    let cl = rig.closed_loop()?;
    let injection =
        ambfdi::config::injection_settings(&cfg, &a.inject.inject, a.inject.inject_level)?;
    // The test signals are fixed hardware: designed on the healthy loop, injected into the rig as it is.
    let design = match &injection {
        Some(s) => Some(ambfdi::analysis::design_injection(
            &base.closed_loop()?,
            &base.excitation,
            s,
            a.rate,
        )?),
        None => None,
    };
    let mut labels = channel_labels(a.channels.as_deref(), &cl);
    if let (Some(d), None) = (&design, a.channels.as_deref()) {
        for ax in cl.axes() {
            labels.push(ChannelKind::Command.label(ax.id));
            labels.push(ChannelKind::CoilCurrent.label(ax.id));
        }
        for s in &d.signals {
            labels.push(ChannelKind::TestSignal.label(s.axis));
        }
    }
    let signals = design
        .as_ref()
        .map(|d| d.signals.clone())
        .unwrap_or_default();
    let plan =
        SimulationPlan::with_injection(&cl, &rig.excitation, &labels, view, a.rate, &signals)?;
    if let Some(d) = &design {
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
    let format =
        match a.format.as_deref() {
            None => None,
            Some(f) => Some(RecordFormat::parse(f).with_context(|| {
                format!("--format {f}: expected csv, mat, mat73, h5 or parquet")
            })?),
        };
    let mut out = create_writer(&a.out, &labels, format)?;
    let pb = bar(n, "simulate");
    run(
        &plan,
        RunOptions {
            seed: a.seed,
            n_samples: n,
            stationary_start: true,
        },
        out.as_mut(),
        &mut |k| pb.set_position(k),
    )?;
    pb.finish_and_clear();
    out.finish()?;
    let meta = json!({
        "tool": "ambfdi",
        "version": env!("CARGO_PKG_VERSION"),
        "data": a.out.file_name().map(|f| f.to_string_lossy().into_owned()),
        "rate_hz": a.rate,
        "samples": n,
        "duration_s": n as f64 / a.rate,
        "seed": a.seed,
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
        a.rate,
        labels.len(),
        a.seed,
        metadata_path(&a.out).display()
    );
    Ok(())
}

/// Keeps the selected channels of every sample of a window for lagged correlations.
struct WindowBuffer {
    window: u64,
    current: VecSink,
    done: Vec<VecSink>,
}

impl SampleSink for WindowBuffer {
    fn accept(&mut self, k: u64, t: f64, y: &[f64]) -> Result<(), SimulationError> {
        self.current.accept(k, t, y)?;
        if self.current.t.len() as u64 == self.window {
            self.done.push(std::mem::take(&mut self.current));
        }
        Ok(())
    }
}

pub fn correlate_cmd(a: CorrelateArgs) -> Result<()> {
    let path: &Path = &a.data;
    let probe = read_header(path)?;
    let header = probe.labels;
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
    let rate = probe.rate_hz;
    let window = (a.window * rate).round() as u64;
    if window < 1 {
        bail!(
            "--window {} s is shorter than one sample at {rate} Hz",
            a.window
        );
    }
    let mut acc = WindowedCorrelation::new(labels.clone(), pairs.clone(), window)?;
    let lag_pairs = lag_pairs(a.pairs.as_deref(), &labels)?;
    let mut buf = WindowBuffer {
        window,
        current: VecSink::default(),
        done: Vec::new(),
    };
    let info = if a.max_lag.is_some() {
        let mut fan = FanOut(vec![&mut acc, &mut buf]);
        read_samples(path, Some(&labels), &mut fan)?
    } else {
        read_samples(path, Some(&labels), &mut acc)?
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
        buf,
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
    buf: WindowBuffer,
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
                if let (Some(m), Some(data)) = (max_lag, self.buf.done.get(w)) {
                    let lagged: Vec<serde_json::Value> = lag_pairs
                        .iter()
                        .map(|&(i, j)| {
                            let xa: Vec<f64> = data.y.iter().map(|r| r[i]).collect();
                            let xb: Vec<f64> = data.y.iter().map(|r| r[j]).collect();
                            json!({
                                "a": labels[i], "b": labels[j],
                                "R": lagged_correlation(&xa, &xb, m).into_iter().map(json_f64).collect::<Vec<_>>(),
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
