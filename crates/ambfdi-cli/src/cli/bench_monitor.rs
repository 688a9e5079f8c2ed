//! `bench`, online monitoring: machines per core in real time, false alarms over 100 hours of
//! healthy stream (the fast path), and the detection delay of the paper's Table 4 and 5 faults
//! at 30 % noise (simulated streams, the fault starting at a window boundary).

use std::cell::RefCell;
use std::time::Instant;

use anyhow::Result;

use super::{Bench, Better, cpu_seconds, secs};
use ambfdi::diagnosis::{Detector, EvidenceSettings};
use ambfdi::monitor::{
    Baseline, BaselineSettings, HealthyDraw, Monitor, MonitorEvent, MonitorSettings, false_alarms,
    healthy_baseline,
};
use ambfdi::rig::Rig;
use ambfdi::simulation::{RunOptions, SimulationPlan, View, run, run_switched};
use ambfdi::study::paper::{TABLE4, TABLE5};

/// Events of a monitor run over a simulated stream.
fn monitor_run(
    detector: &Detector,
    baseline: &Baseline,
    rig: &Rig,
    fault: Option<(&str, u64)>,
    samples: u64,
    seed: u64,
) -> Result<Vec<MonitorEvent>> {
    let events = RefCell::new(Vec::new());
    let evidence = EvidenceSettings::for_detector(detector, View::True);
    let labels = detector.record_channels();
    let mut m = Monitor::new(
        detector,
        baseline,
        &labels,
        evidence,
        MonitorSettings::default(),
        0.0,
        Box::new(|e| {
            events.borrow_mut().push(e);
            Ok(())
        }),
    )?;
    let signals = detector
        .active
        .as_ref()
        .map(|a| a.design.signals.clone())
        .unwrap_or_default();
    let labels = m.labels().to_vec();
    let plan = |r: &Rig| -> Result<SimulationPlan> {
        Ok(SimulationPlan::with_injection(
            &r.closed_loop()?,
            &r.excitation,
            &labels,
            View::True,
            evidence.rate_hz,
            &signals,
        )?)
    };
    let healthy = plan(rig)?;
    let options = RunOptions {
        seed,
        n_samples: samples,
        stationary_start: true,
    };
    match fault {
        None => run(&healthy, options, &mut m, &mut |_| {})?,
        Some((f, at)) => {
            let faulty = ambfdi::fault::apply(rig, &ambfdi::fault::parse_fault(f)?)?;
            run_switched(&healthy, &plan(&faulty)?, at, options, &mut m, &mut |_| {})?
        }
    }
    drop(m);
    Ok(events.into_inner())
}

pub(super) fn bench_monitor(b: &mut Bench, rig: &Rig, detector: &Detector) -> Result<()> {
    b.section("Online monitoring (windows of 4 s at 10 kHz, CUSUM, --false-alarm-hours 1000)");
    let t0 = Instant::now();
    let mut rig30 = rig.clone();
    rig30.excitation.noise = rig30.excitation.noise.at_level(30.0);
    let baseline = healthy_baseline(
        detector,
        View::True,
        detector.calibration.window_s,
        &BaselineSettings::for_detector(detector),
    )?;
    let t = secs(t0);
    b.figure(
        &format!(
            "healthy baseline: {} windows simulated (4 noise levels, 4 unbalances)",
            baseline.windows.len()
        ),
        t,
        "s",
        format!("{t:.2} s"),
        None,
        Better::Lower,
        "",
    );
    throughput(b, detector, &baseline, &rig30)?;
    // False alarms: 100 hours of healthy windows by the fast path.
    let hours = if b.quick { 20.0 } else { 100.0 };
    let windows = (hours * 3600.0 / baseline.window_s) as u64;
    for (h, draw) in [
        (1000.0, HealthyDraw::Normal),
        (10.0, HealthyDraw::Normal),
        (1.0, HealthyDraw::Normal),
        (1000.0, HealthyDraw::Resampled),
        (1.0, HealthyDraw::Resampled),
    ] {
        let s = MonitorSettings {
            false_alarm_hours: h,
            ..MonitorSettings::default()
        };
        let fa = false_alarms(&baseline, &s, windows, draw, 9);
        b.figure(
            &format!(
                "false alarms in {hours:.0} h of healthy windows ({}), target {h} h",
                match draw {
                    HealthyDraw::Normal => "normal draws",
                    HealthyDraw::Resampled => "resampled simulated windows",
                }
            ),
            fa.alarms as f64,
            "alarms",
            format!("{}", fa.alarms),
            Some(fa.allowed.max(1.0)),
            Better::Lower,
            &format!("(the target allows {:.1} on average)", fa.allowed),
        );
    }
    if !b.quick {
        // The 1000 h target itself needs more than 1000 h to count against: 10 000 h.
        let s = MonitorSettings::default();
        let w = (10_000.0 * 3600.0 / baseline.window_s) as u64;
        let fa = false_alarms(&baseline, &s, w, HealthyDraw::Normal, 10);
        b.figure(
            "false alarms in 10000 h of healthy windows (normal draws), target 1000 h",
            fa.alarms as f64,
            "alarms",
            format!("{}", fa.alarms),
            Some(fa.allowed),
            Better::Lower,
            &format!("(the target allows {:.1} on average)", fa.allowed),
        );
    }
    delays(b, detector, &baseline, rig, &rig30)?;
    Ok(())
}

/// Machines per core: the monitor alone on samples in memory.
fn throughput(b: &mut Bench, detector: &Detector, baseline: &Baseline, rig30: &Rig) -> Result<()> {
    // Throughput: the monitor alone (samples in memory), CPU time per second of stream.
    let seconds = if b.quick { 8.0 } else { 20.0 };
    let n = (seconds * 1e4) as u64;
    // The samples simulated first and kept in blocks; then only the monitor is timed (its
    // set-up, plans and thresholds, before the clock starts).
    let labels = detector.record_channels();
    let events = RefCell::new(0usize);
    let mut m = Monitor::new(
        detector,
        baseline,
        &labels,
        EvidenceSettings::for_detector(detector, View::True),
        MonitorSettings::default(),
        0.0,
        Box::new(|_| {
            *events.borrow_mut() += 1;
            Ok(())
        }),
    )?;
    let plan = SimulationPlan::new(
        &rig30.closed_loop()?,
        &rig30.excitation,
        m.labels(),
        View::True,
        1e4,
    )?;
    let mut blocks = Blocks(Vec::new());
    let options = RunOptions {
        seed: 3,
        n_samples: n,
        stationary_start: true,
    };
    run(&plan, options, &mut blocks, &mut |_| {})?;
    let c = cpu_seconds();
    for (k0, bl, y) in &blocks.0 {
        ambfdi::simulation::SampleSink::accept_block(&mut m, *k0, 1e4, *bl, y)?;
    }
    let per = cpu_seconds() - c;
    drop(m);
    let windows_done = events.into_inner();
    let machines = seconds / per;
    b.figure(
        "machines monitored in real time per core at 10 kHz (samples in memory)",
        machines,
        "machines",
        format!("{machines:.0}"),
        None,
        Better::Higher,
        &format!(
            "({:.3} s CPU per {seconds} s of stream, {windows_done} windows; simulation and set-up excluded; CSV parsing not included)",
            per
        ),
    );
    Ok(())
}

/// The detection delay of the paper's Table 4 and 5 faults at 30 % noise.
fn delays(
    b: &mut Bench,
    detector: &Detector,
    baseline: &Baseline,
    rig: &Rig,
    rig30: &Rig,
) -> Result<()> {
    // Detection delay of the paper's faults, the fault from the start of window 3 (8 s).
    let at = (2.0 * baseline.window_s * 1e4) as u64;
    let total = at + (4.0 * baseline.window_s * 1e4) as u64;
    let active = active_detector(rig)?;
    let active_baseline = healthy_baseline(
        &active,
        View::True,
        active.calibration.window_s,
        &BaselineSettings::for_detector(&active),
    )?;
    let cases: Vec<(&str, bool)> = TABLE4
        .iter()
        .map(|c| (c.0, false))
        .chain(TABLE5.iter().map(|c| (c.0, false)))
        .chain(TABLE5.iter().map(|c| (c.0, true)))
        .collect();
    for (i, (fault, use_active)) in cases.into_iter().enumerate() {
        if b.quick && i % 3 != 0 {
            continue;
        }
        let (det, base) = if use_active {
            (&active, &active_baseline)
        } else {
            (detector, baseline)
        };
        let ev = monitor_run(det, base, rig30, Some((fault, at)), total, 20 + i as u64)?;
        let alarm = ev.iter().find_map(|e| match e {
            MonitorEvent::Alarm(a) => Some(a.clone()),
            _ => None,
        });
        let what = format!(
            "detection delay, {fault} ({})",
            if use_active {
                "test signals"
            } else {
                "passive networks"
            }
        );
        match alarm {
            Some(a) => {
                let delay = a.t - at as f64 / 1e4;
                let named: Vec<String> = a.faults.iter().map(|f| f.key()).collect();
                b.figure(
                    &what,
                    delay,
                    "s",
                    format!("{delay:.0} s"),
                    None,
                    Better::Lower,
                    &format!("(names {})", named.join(" + ")),
                );
            }
            None => b.figure(
                &what,
                f64::INFINITY,
                "s",
                "no alarm".into(),
                None,
                Better::Lower,
                "(16 s of fault)",
            ),
        }
    }
    Ok(())
}

/// A detector with test signals on z1 and z4 only (method.md section 11).
fn active_detector(rig: &Rig) -> Result<Detector> {
    let axes: Vec<ambfdi::bearing::AxisId> = rig
        .amb_axes()
        .into_iter()
        .filter(|a| a.direction == ambfdi::rotor::Direction::Z)
        .collect();
    let ad = ambfdi::diagnosis::active::build_active(
        rig,
        &ambfdi::excitation::InjectionSettings::multisine(axes),
        1e4,
        4.0,
        1,
    )?;
    Ok(Detector::active_only(rig, ad))
}

/// Keeps the blocks of a simulation: (first sample, samples, channel-major values).
struct Blocks(Vec<(u64, usize, Vec<f64>)>);

impl ambfdi::simulation::SampleSink for Blocks {
    fn accept(
        &mut self,
        k: u64,
        _: f64,
        y: &[f64],
    ) -> Result<(), ambfdi::simulation::SimulationError> {
        self.0.push((k, 1, y.to_vec()));
        Ok(())
    }

    fn accept_block(
        &mut self,
        k0: u64,
        _: f64,
        b: usize,
        y: &[f64],
    ) -> Result<(), ambfdi::simulation::SimulationError> {
        self.0.push((k0, b, y.to_vec()));
        Ok(())
    }
}
