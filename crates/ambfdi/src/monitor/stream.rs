//! The monitor of one machine: samples in, windows diagnosed, a two-sided CUSUM per residual
//! over the windows, alarm and clear events out.

use std::collections::{BTreeMap, VecDeque};

use serde::{Deserialize, Serialize};

use super::MonitorError;
use super::baseline::Baseline;
use super::cusum::{Cusum, normal_threshold};
use super::window::{WindowDone, WindowEvaluator};
use crate::diagnosis::{
    DiagnosedFault, Diagnosis, Estimate, Evidence, EvidenceSettings, Status, WindowValues, diagnose,
};
use crate::fault::{FaultKind, Location};
use crate::residual::NetworkKind;
use crate::simulation::{SampleSink, SimulationError};

/// Settings of the sequential decision.
///
/// | name | default | unit | range |
/// |---|---|---|---|
/// | `false_alarm_hours` | 1000 | h | > 0 |
/// | `pool_windows` | 8 | windows | >= 1 |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MonitorSettings {
    /// Target mean time between false alarms (h) of the whole monitor (every chart together).
    pub false_alarm_hours: f64,
    /// At most this many windows since the change are pooled for an alarm's diagnosis.
    pub pool_windows: usize,
}

impl Default for MonitorSettings {
    fn default() -> Self {
        MonitorSettings {
            false_alarm_hours: 1000.0,
            pool_windows: 8,
        }
    }
}

/// One window's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WindowReport {
    /// Window index (0-based over the stream).
    pub window: u64,
    /// Time of its first sample (s).
    pub t_start: f64,
    /// Time just after its last sample (s).
    pub t_end: f64,
    /// MSD (%) per network in this window.
    pub msd: BTreeMap<String, f64>,
    /// The largest chart's sum over its threshold (an alarm at 1 or more).
    pub statistic: f64,
    /// The diagnosis of this window alone.
    pub status: Status,
    /// The faults of this window's diagnosis.
    pub faults: Vec<DiagnosedFault>,
    /// Whether an alarm stands after this window.
    pub alarm: bool,
}

/// An alarm: a chart crossed its threshold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AlarmReport {
    /// Always true.
    pub alarm: bool,
    /// Time of the end of the window that raised it (s).
    pub t: f64,
    /// The window that raised it.
    pub window: u64,
    /// The diagnosis of the windows since the estimated change (at most `pool_windows`).
    pub faults: Vec<DiagnosedFault>,
    /// Its status.
    pub status: Status,
    /// Windows from the estimated change to the alarm, both counted.
    pub delay_windows: u64,
    /// The charts over their thresholds.
    pub residuals: Vec<String>,
}

/// An alarm cleared: every chart back at rest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClearReport {
    /// Always false.
    pub alarm: bool,
    /// Always true.
    pub cleared: bool,
    /// Time of the end of the window that cleared it (s).
    pub t: f64,
    /// That window.
    pub window: u64,
    /// The faults the alarm named.
    pub faults: Vec<DiagnosedFault>,
    /// Windows the alarm stood.
    pub windows: u64,
}

/// What the monitor says.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum MonitorEvent {
    /// A window's result.
    Window(WindowReport),
    /// An alarm.
    Alarm(AlarmReport),
    /// An alarm cleared.
    Clear(ClearReport),
}

/// A chart over one residual.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Chart {
    /// The residual.
    pub name: String,
    /// Its healthy mean.
    pub mean: f64,
    /// Its healthy standard deviation.
    pub sd: f64,
    /// The CUSUM.
    pub cusum: Cusum,
}

/// The charts of a baseline, every threshold from the target false-alarm time: with `m`
/// two-sided charts over windows of `T` s, each side's ARL0 is `2 m * 3600 H / T` windows so
/// that the monitor's is at least `H` hours (a union bound; the charts are correlated, which
/// only lengthens it), and `h` is the threshold of that ARL for normal increments
/// ([`normal_threshold`], Brook & Evans) with `k = shift / (2 sd)`.
pub fn charts(baseline: &Baseline, settings: &MonitorSettings) -> Vec<Chart> {
    let m = baseline.residuals.len().max(1) as f64;
    let arl = 2.0 * m * settings.false_alarm_hours * 3600.0 / baseline.window_s;
    baseline
        .residuals
        .iter()
        .map(|r| {
            let sd = r.sd.max(1e-12);
            let k = (r.shift / (2.0 * sd)).max(0.0);
            let k = if k.is_finite() { k } else { 0.5 };
            Chart {
                name: r.name.clone(),
                mean: r.mean,
                sd,
                cusum: Cusum::new(k, normal_threshold(k, arl)),
            }
        })
        .collect()
}

/// A standing alarm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Standing {
    /// The faults it named.
    pub faults: Vec<DiagnosedFault>,
    /// The window that raised it.
    pub since: u64,
}

/// The monitor's state at a window boundary, all a resumed monitor needs to go on exactly as
/// the first would have (method.md section 14.1): the next window and its first sample, the
/// charts' sums, the windows pooled for an alarm's diagnosis and the standing alarm.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MonitorState {
    /// The next window's index.
    pub window: u64,
    /// Its first sample (of the stream).
    pub first_sample: u64,
    /// The charts.
    pub charts: Vec<Chart>,
    /// The evidence of the last usable windows (at most `pool_windows`).
    pub recent: Vec<Evidence>,
    /// The standing alarm.
    pub standing: Option<Standing>,
}

/// The monitor of one machine. Feed it samples of [`Monitor::labels`] (a [`SampleSink`]); each
/// finished window yields a [`MonitorEvent::Window`], and alarms and clears follow it, handed to
/// the callback in order. Memory is bounded (one window's sums, at most `pool_windows`
/// windows' correlations kept for an alarm's diagnosis) and the work per window is constant.
pub struct Monitor<'a> {
    evaluator: WindowEvaluator,
    detector: crate::diagnosis::Detector,
    charts: Vec<Chart>,
    settings: MonitorSettings,
    t0: f64,
    rate: f64,
    recent: VecDeque<Evidence>,
    standing: Option<Standing>,
    emit: Box<dyn FnMut(MonitorEvent) -> Result<(), String> + 'a>,
    error: Option<MonitorError>,
}

impl<'a> Monitor<'a> {
    /// A monitor of a stream whose channels are `available`, starting at time `t0` (s), with the
    /// charts of `baseline`.
    ///
    /// # Errors
    /// As [`WindowEvaluator::new`].
    pub fn new(
        detector: &crate::diagnosis::Detector,
        baseline: &Baseline,
        available: &[String],
        evidence: EvidenceSettings,
        settings: MonitorSettings,
        t0: f64,
        emit: Box<dyn FnMut(MonitorEvent) -> Result<(), String> + 'a>,
    ) -> Result<Self, MonitorError> {
        if !(settings.false_alarm_hours.is_finite() && settings.false_alarm_hours > 0.0) {
            return Err(MonitorError::Settings(format!(
                "false_alarm_hours = {} must be positive",
                settings.false_alarm_hours
            )));
        }
        Ok(Monitor {
            evaluator: WindowEvaluator::new(detector, available, evidence)?,
            detector: detector.clone(),
            charts: charts(baseline, &settings),
            settings,
            t0,
            rate: evidence.rate_hz,
            recent: VecDeque::new(),
            standing: None,
            emit,
            error: None,
        })
    }

    /// The channels to feed, in order.
    pub fn labels(&self) -> &[String] {
        self.evaluator.labels()
    }

    /// The charts (their thresholds and current sums).
    pub fn charts(&self) -> &[Chart] {
        &self.charts
    }

    /// Samples still to come before the current window closes (feed at most this many to stop
    /// at a boundary).
    pub fn to_boundary(&self) -> u64 {
        self.evaluator.to_boundary()
    }

    /// The state at a window boundary; `None` inside a window.
    pub fn state(&self) -> Option<MonitorState> {
        let (window, first_sample) = self.evaluator.position()?;
        Some(MonitorState {
            window,
            first_sample,
            charts: self.charts.clone(),
            recent: self.recent.iter().cloned().collect(),
            standing: self.standing.clone(),
        })
    }

    /// Go on from `state` (taken by [`Monitor::state`] of a monitor of the same detector and
    /// settings): the next sample fed is the state's first sample.
    ///
    /// # Errors
    /// [`MonitorError::Settings`] when the state's charts are not this monitor's (another
    /// detector or false-alarm target), or this monitor is inside a window.
    pub fn restore(&mut self, state: MonitorState) -> Result<(), MonitorError> {
        let same =
            state.charts.len() == self.charts.len()
                && state.charts.iter().zip(&self.charts).all(|(a, b)| {
                    a.name == b.name && a.cusum.k == b.cusum.k && a.cusum.h == b.cusum.h
                });
        if !same {
            let names = |c: &[Chart]| c.iter().map(|x| x.name.clone()).collect::<Vec<_>>();
            return Err(MonitorError::Settings(format!(
                "the saved state's charts ({:?}) are not this monitor's ({:?}): another detector or false-alarm target",
                names(&state.charts),
                names(&self.charts)
            )));
        }
        self.evaluator.resume_at(state.window, state.first_sample)?;
        self.charts = state.charts;
        self.recent = state.recent.into();
        self.standing = state.standing;
        Ok(())
    }

    /// The first error of a callback or a window's diagnosis, if any (the sink's own error
    /// carries only its message).
    pub fn take_error(&mut self) -> Option<MonitorError> {
        self.error.take()
    }

    fn after_samples(&mut self) -> Result<(), MonitorError> {
        for w in self.evaluator.take()? {
            self.window(w)?;
        }
        Ok(())
    }

    fn send(&mut self, e: MonitorEvent) -> Result<(), MonitorError> {
        (self.emit)(e).map_err(MonitorError::Output)
    }

    /// One window through the charts.
    fn window(&mut self, w: WindowDone) -> Result<(), MonitorError> {
        let t_start = self.t0 + w.first_sample as f64 / self.rate;
        let t_end = self.t0 + (w.first_sample + w.samples) as f64 / self.rate;
        let usable = matches!(
            w.diagnosis.status,
            Status::Healthy | Status::Fault | Status::Ambiguous | Status::Inconclusive
        ) && w.residuals.iter().all(|(_, v)| v.is_finite());
        let mut crossed = Vec::new();
        if usable {
            for c in self.charts.iter_mut() {
                if let Some((_, x)) = w.residuals.iter().find(|(n, _)| *n == c.name)
                    && c.cusum.update((x - c.mean) / c.sd)
                {
                    crossed.push(c.name.clone());
                }
            }
            self.recent.push_back(w.evidence.clone());
            while self.recent.len() > self.settings.pool_windows {
                self.recent.pop_front();
            }
        }
        let statistic = self
            .charts
            .iter()
            .map(|c| c.cusum.level())
            .fold(0.0, f64::max);
        let mut events = Vec::new();
        match &self.standing {
            None if !crossed.is_empty() => {
                let run = self
                    .charts
                    .iter()
                    .filter(|c| crossed.contains(&c.name))
                    .map(|c| c.cusum.run)
                    .max()
                    .unwrap_or(1)
                    .max(1);
                let d = self.pooled(run as usize)?;
                events.push(MonitorEvent::Alarm(AlarmReport {
                    alarm: true,
                    t: t_end,
                    window: w.index,
                    faults: d.faults.clone(),
                    status: d.status,
                    delay_windows: run,
                    residuals: crossed.clone(),
                }));
                self.standing = Some(Standing {
                    faults: d.faults,
                    since: w.index,
                });
            }
            Some(s) if usable && self.charts.iter().all(|c| c.cusum.at_rest()) => {
                events.push(MonitorEvent::Clear(ClearReport {
                    alarm: false,
                    cleared: true,
                    t: t_end,
                    window: w.index,
                    faults: s.faults.clone(),
                    windows: w.index - s.since,
                }));
                self.standing = None;
            }
            _ => {}
        }
        if self.standing.is_some() {
            self.charts.iter_mut().for_each(|c| c.cusum.cap());
        }
        let mut faults = w.diagnosis.faults;
        for f in faults.iter_mut() {
            self.fill_interval(f);
        }
        let report = WindowReport {
            window: w.index,
            t_start,
            t_end,
            msd: w.msd,
            statistic,
            status: w.diagnosis.status,
            faults,
            alarm: self.standing.is_some(),
        };
        self.send(MonitorEvent::Window(report))?;
        for e in events {
            self.send(e)?;
        }
        Ok(())
    }

    /// The diagnosis of the last `n` usable windows pooled (at most `pool_windows`), with a
    /// sensor-gain interval from the healthy spread when one window gives none.
    fn pooled(&self, n: usize) -> Result<Diagnosis, MonitorError> {
        let n = n.clamp(1, self.recent.len().max(1));
        let last: Vec<&Evidence> = self.recent.iter().skip(self.recent.len() - n).collect();
        let Some(&first) = last.first() else {
            return Err(MonitorError::Baseline("no window to diagnose".into()));
        };
        let mut pooled = Evidence {
            settings: first.settings,
            samples: last.iter().map(|e| e.samples).sum(),
            leftover_samples: 0,
            breaks: 0,
            windows: WindowValues {
                correlations: first.windows.correlations.clone(),
                rows: last.iter().flat_map(|e| e.windows.rows.clone()).collect(),
            },
            spectra: first.spectra.clone(),
            channels: last[last.len() - 1].channels.clone(),
        };
        if let Some(s) = pooled.spectra.as_mut() {
            s.periods = last
                .iter()
                .filter_map(|e| e.spectra.as_ref())
                .flat_map(|x| x.periods.clone())
                .collect();
        }
        let mut d = diagnose(&self.detector, &pooled)?;
        for f in d.faults.iter_mut() {
            self.fill_interval(f);
        }
        Ok(d)
    }

    /// A passive sensor-gain estimate of one window has no interval of its own: take
    /// `+-1.96` healthy standard deviations of the axis's controller network's residual.
    fn fill_interval(&self, f: &mut DiagnosedFault) {
        let (FaultKind::SensorGain, Location::Axis(axis), Some(e)) =
            (f.kind, f.location, f.estimate.as_mut())
        else {
            return;
        };
        if e.interval.iter().all(|v| v.is_finite()) {
            return;
        }
        let net = self
            .detector
            .networks
            .iter()
            .find(|n| n.spec.kind == NetworkKind::Controller && n.spec.axis == Some(axis));
        let nominal = self.detector.axes.iter().find(|a| a.axis == axis.label());
        if let (Some(net), Some(nom)) = (net, nominal)
            && let Some(c) = self.charts.iter().find(|c| c.name == net.spec.name)
        {
            let half = 1.96 * c.sd * nom.sensor_gain;
            *e = Estimate {
                interval: [e.value - half, e.value + half],
                ..*e
            };
        }
    }

    fn record(&mut self, r: Result<(), MonitorError>) -> Result<(), SimulationError> {
        if let Err(e) = r {
            let msg = e.to_string();
            self.error.get_or_insert(e);
            return Err(SimulationError::Settings(msg));
        }
        Ok(())
    }
}

impl SampleSink for Monitor<'_> {
    fn accept(&mut self, k: u64, t: f64, y: &[f64]) -> Result<(), SimulationError> {
        self.evaluator.accept(k, t, y)?;
        let r = self.after_samples();
        self.record(r)
    }

    fn discontinuity(&mut self) -> Result<(), SimulationError> {
        self.evaluator.discontinuity()
    }

    fn accept_block(
        &mut self,
        k0: u64,
        rate: f64,
        b: usize,
        y: &[f64],
    ) -> Result<(), SimulationError> {
        self.evaluator.accept_block(k0, rate, b, y)?;
        let r = self.after_samples();
        self.record(r)
    }
}
