//! `monitor`: a stream in (standard input or a growing file), one line per window, alarms and
//! clears; JSON lines with `--json`.

use std::io::{BufRead, BufReader, Write};
use std::time::{Duration, Instant};

use ambfdi::diagnosis::EvidenceSettings;
use ambfdi::monitor::{
    BaselineSettings, CsvStream, Monitor, MonitorEvent, MonitorSettings, healthy_baseline,
};
use ambfdi::record::{Layout, SpeedSource, ToSi};
use ambfdi::simulation::{Derivation, DerivingSink, SampleSink, View};
use anyhow::{Context, Result, bail};

use super::args::MonitorArgs;
use super::detector::load_detector;
use super::options::{map_option, view_option, window_option};

pub fn monitor_cmd(a: MonitorArgs) -> Result<()> {
    if !(a.false_alarm_hours.is_finite() && a.false_alarm_hours > 0.0) {
        bail!(
            "--false-alarm-hours {}: expected a positive number of hours",
            a.false_alarm_hours
        );
    }
    if a.nats.is_some() {
        #[cfg(feature = "nats")]
        return super::fleet::monitor_nats(a);
        #[cfg(not(feature = "nats"))]
        return Err(super::no_nats());
    }
    let (Some(detector), Some(data)) = (&a.detector, &a.data) else {
        bail!("--detector and --data are needed (or --nats URL)");
    };
    let detector = load_detector(detector)?;
    let window_s = window_option(a.window)?.unwrap_or(detector.calibration.window_s);
    let name = data.display().to_string();
    let follow = a.follow.then_some(Duration::from_millis(100));
    let reader: Box<dyn BufRead> = if data.as_os_str() == "-" {
        Box::new(BufReader::new(std::io::stdin()))
    } else {
        let f =
            std::fs::File::open(data).with_context(|| format!("cannot read {}", data.display()))?;
        Box::new(BufReader::new(f))
    };
    let mut stream = CsvStream::new(&name, reader, follow)?;
    let map = map_option(&a.map)?;
    let layout = match &map {
        Some(m) => Layout::mapped(m, stream.columns())
            .with_context(|| format!("{name}: the channel map does not fit the stream"))?,
        None => Layout::native(stream.columns()).map_err(|m| anyhow::anyhow!("{name}: {m}"))?,
    };
    let view = view_option(&a.view)?.or(layout.view).unwrap_or(View::True);
    let started = Instant::now();
    let baseline = healthy_baseline(
        &detector,
        view,
        window_s,
        &BaselineSettings::for_detector(&detector),
    )
    .context("the healthy baseline of the detector")?;
    eprintln!(
        "healthy baseline: {} windows of {window_s} s simulated at {} noise levels and {} random unbalances in {:.1} s; {} charts, false alarms every {} h at most",
        baseline.windows.len(),
        baseline.settings.noise_percent.len(),
        baseline.settings.random_unbalance,
        started.elapsed().as_secs_f64(),
        baseline.residuals.len(),
        a.false_alarm_hours
    );
    let (t0, rate) = stream.start(layout.time)?;
    let inputs = layout.labels();
    let columns: Vec<usize> = layout.inputs.iter().map(|i| i.column).collect();
    let to_si: Vec<f64> = layout.inputs.iter().map(|i| i.to_si).collect();
    let cl = detector.rig.closed_loop()?;
    let available: Vec<String> = detector
        .record_channels()
        .into_iter()
        .filter(|c| Derivation::can_derive(&cl, &inputs, c, rate).is_ok())
        .collect();
    let settings = MonitorSettings {
        false_alarm_hours: a.false_alarm_hours,
        ..MonitorSettings::default()
    };
    let evidence = EvidenceSettings {
        view,
        window_s,
        rate_hz: rate,
        speed_rpm: match layout.speed {
            Some(SpeedSource::Rpm(r)) => Some(r),
            _ => None,
        },
    };
    let json = a.json;
    let out = std::io::stdout();
    let emit = Box::new(move |e: MonitorEvent| -> Result<(), String> {
        let mut o = out.lock();
        let line = if json {
            serde_json::to_string(&e).map_err(|x| x.to_string())?
        } else {
            text(&e)
        };
        writeln!(o, "{line}")
            .and_then(|_| o.flush())
            .map_err(|x| x.to_string())
    });
    let mut monitor = Monitor::new(
        &detector, &baseline, &available, evidence, settings, t0, emit,
    )
    .with_context(|| format!("{name}: the stream does not fit the detector"))?;
    let labels = monitor.labels().to_vec();
    let plan = Derivation::plan(&cl, &inputs, &labels, rate)
        .with_context(|| format!("{name}: the stream cannot give the detector's channels"))?;
    let result = if plan.is_identity() && to_si.iter().all(|f| *f == 1.0) {
        let select: Vec<usize> = labels
            .iter()
            .map(|l| columns[inputs.iter().position(|x| x == l).unwrap_or(0)])
            .collect();
        stream.feed(rate, &select, &mut monitor as &mut dyn SampleSink)
    } else {
        let mut deriving = DerivingSink::new(plan, &mut monitor);
        let mut scaled = ToSi::new(to_si, &mut deriving);
        stream.feed(rate, &columns, &mut scaled)
    };
    if let Some(e) = monitor.take_error() {
        return Err(e.into());
    }
    let samples = result?;
    eprintln!(
        "{name}: {samples} samples at {rate} Hz ({:.1} s of stream) in {:.1} s",
        samples as f64 / rate,
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// A line for a terminal.
fn text(e: &MonitorEvent) -> String {
    let faults = |f: &[ambfdi::diagnosis::DiagnosedFault]| {
        if f.is_empty() {
            String::new()
        } else {
            let v: Vec<String> = f.iter().map(|x| x.to_string()).collect();
            format!("  {}", v.join("; "))
        }
    };
    match e {
        MonitorEvent::Window(w) => {
            let msd: Vec<String> = w.msd.iter().map(|(n, v)| format!("{n} {v:.2}%")).collect();
            format!(
                "{:8.1}-{:8.1} s  {:<12} statistic {:6.3}{}  {}{}",
                w.t_start,
                w.t_end,
                w.status.name(),
                w.statistic,
                if w.alarm { " ALARM" } else { "" },
                msd.join(" "),
                faults(&w.faults)
            )
        }
        MonitorEvent::Alarm(a) => format!(
            "ALARM at {:.1} s ({} window(s) after the change; {}): {}{}",
            a.t,
            a.delay_windows,
            a.residuals.join(", "),
            a.status.name(),
            faults(&a.faults)
        ),
        MonitorEvent::Clear(c) => format!(
            "cleared at {:.1} s after {} window(s){}",
            c.t,
            c.windows,
            faults(&c.faults)
        ),
    }
}
