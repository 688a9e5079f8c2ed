//! One machine's monitor fed with sample blocks, stopping at every window boundary so that its
//! outputs can be published and its state checkpointed before it goes on.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::rc::Rc;
use std::sync::Arc;

use ambfdi::closed_loop::ClosedLoop;
use ambfdi::diagnosis::{Detector, EvidenceSettings};
use ambfdi::monitor::{
    Baseline, BaselineSettings, Monitor, MonitorEvent, MonitorSettings, MonitorState,
    healthy_baseline,
};
use ambfdi::record::{ChannelMap, Layout, SpeedSource, TimeSpec};
use ambfdi::simulation::{Derivation, SampleSink, View};
use serde::{Deserialize, Serialize};

use crate::FleetError;
use crate::block::SampleBlock;
use crate::config::{FleetConfig, MachineSetup};

/// What a machine's holder saves at a window boundary: the monitor's state and the stream
/// sequence of the block to read from to go on.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Checkpoint {
    /// The samples stream's sequence of the block holding the next sample (rows before
    /// `state.first_sample` are skipped).
    pub seq: u64,
    /// The monitor.
    pub state: MonitorState,
}

/// The healthy baselines of a fleet's detectors, simulated once per detector and view.
#[derive(Debug, Clone, Default)]
pub struct Baselines {
    done: BTreeMap<(String, bool), Arc<Baseline>>,
    loops: BTreeMap<String, Arc<ClosedLoop>>,
}

impl Baselines {
    /// The view of a machine's blocks: its map's, else the true displacements.
    pub fn view_of(setup: &MachineSetup) -> View {
        setup.map.as_ref().map(|m| m.view).unwrap_or(View::True)
    }

    /// The baseline of `setup` (simulated on first use).
    ///
    /// # Errors
    /// [`FleetError::Monitor`] when the healthy baseline cannot be simulated.
    pub fn get(&mut self, setup: &MachineSetup) -> Result<Arc<Baseline>, FleetError> {
        let view = Self::view_of(setup);
        let key = (
            setup.detector_path.display().to_string(),
            view == View::True,
        );
        if let Some(b) = self.done.get(&key) {
            return Ok(b.clone());
        }
        let d = &setup.detector;
        let b = healthy_baseline(
            d,
            view,
            d.calibration.window_s,
            &BaselineSettings::for_detector(d),
        )
        .map_err(|e| FleetError::Monitor {
            machine: format!("(baseline of {})", key.0),
            source: Box::new(e),
        })?;
        let b = Arc::new(b);
        self.done.insert(key, b.clone());
        Ok(b)
    }

    /// The closed loop of `setup`'s detector rig (built on first use: a machine's monitor is
    /// then built without blocking the instance's other machines for long).
    ///
    /// # Errors
    /// [`FleetError::Machine`] when the loop cannot be built.
    pub fn closed_loop(&mut self, setup: &MachineSetup) -> Result<Arc<ClosedLoop>, FleetError> {
        let key = setup.detector_path.display().to_string();
        if let Some(c) = self.loops.get(&key) {
            return Ok(c.clone());
        }
        let cl = setup
            .detector
            .rig
            .closed_loop()
            .map_err(|e| FleetError::Machine {
                machine: format!("(detector {key})"),
                message: e.to_string(),
            })?;
        let cl = Arc::new(cl);
        self.loops.insert(key, cl.clone());
        Ok(cl)
    }

    /// Simulate every baseline a fleet file needs, before any machine is taken.
    ///
    /// # Errors
    /// As [`Baselines::get`].
    pub fn prepare(&mut self, config: &FleetConfig) -> Result<(), FleetError> {
        for s in config.default.iter().chain(config.machines.values()) {
            self.get(s)?;
            self.closed_loop(s)?;
        }
        Ok(())
    }
}

/// Where feeding a block stopped.
#[derive(Debug)]
pub struct Step {
    /// Rows of the block consumed so far (all of them when no boundary was reached).
    pub rows_done: usize,
    /// At a window boundary: the events of the windows that closed and the state after them.
    pub boundary: Option<(Vec<MonitorEvent>, MonitorState)>,
}

/// The monitor of one machine over its sample blocks.
pub struct MachineMonitor {
    machine: String,
    setup: MachineSetup,
    baseline: Arc<Baseline>,
    cl: Option<Arc<ClosedLoop>>,
    settings: MonitorSettings,
    restore: Option<MonitorState>,
    running: Option<Running>,
}

struct Running {
    monitor: Monitor<'static>,
    events: Rc<RefCell<Vec<MonitorEvent>>>,
    labels: Vec<String>,
    rate: f64,
    /// Per monitor channel: the block column and the factor to SI.
    select: Vec<(usize, f64)>,
    next_sample: u64,
    buf: Vec<f64>,
}

impl MachineMonitor {
    /// A monitor of `machine`, resuming from `state` when one was saved.
    pub fn new(
        machine: &str,
        setup: MachineSetup,
        baseline: Arc<Baseline>,
        settings: MonitorSettings,
        state: Option<MonitorState>,
    ) -> Self {
        MachineMonitor {
            machine: machine.to_string(),
            setup,
            baseline,
            cl: None,
            settings,
            restore: state,
            running: None,
        }
    }

    /// Use this closed loop of the detector's rig (else it is built at the first block).
    pub fn with_closed_loop(mut self, cl: Arc<ClosedLoop>) -> Self {
        self.cl = Some(cl);
        self
    }

    /// The sample the monitor reads next (of the stream), once it has seen a block or a state.
    pub fn next_sample(&self) -> u64 {
        match (&self.running, &self.restore) {
            (Some(r), _) => r.next_sample,
            (None, Some(s)) => s.first_sample,
            (None, None) => 0,
        }
    }

    fn err(&self, message: String) -> FleetError {
        FleetError::Machine {
            machine: self.machine.clone(),
            message,
        }
    }

    /// Feed the rows of `block` from row `from` until the end of the block or the next window
    /// boundary, whichever comes first. Rows the monitor has already read (a block read again
    /// after a resume) are skipped; a block after missing samples is a break.
    ///
    /// # Errors
    /// [`FleetError::Machine`] for a block that does not fit the machine's detector or map (or
    /// changes its columns or rate), [`FleetError::Monitor`] when a window fails.
    pub fn feed(&mut self, block: &SampleBlock, from: usize) -> Result<Step, FleetError> {
        if self.running.is_none() {
            self.start(block)?;
        }
        let machine = self.machine.clone();
        let Some(r) = self.running.as_mut() else {
            return Err(self.err("monitor not started".into()));
        };
        if block.rate_hz != r.rate {
            return Err(FleetError::Machine {
                machine,
                message: format!(
                    "block at sample {}: rate {} Hz, the stream's is {} Hz",
                    block.first_sample, block.rate_hz, r.rate
                ),
            });
        }
        if let Some(l) = &block.labels
            && *l != r.labels
        {
            return Err(FleetError::Machine {
                machine,
                message: format!(
                    "block at sample {}: columns {l:?}, the stream's are {:?}",
                    block.first_sample, r.labels
                ),
            });
        }
        let rows = block.rows();
        let mut row = from;
        let at = block.first_sample + row as u64;
        if at > r.next_sample {
            // Samples missing: the window they fall in is dropped, the next starts here.
            r.monitor
                .discontinuity()
                .map_err(|e| monitor_error(&machine, &mut r.monitor, e))?;
            if let Some(mut s) = r.monitor.state() {
                s.first_sample = at;
                r.monitor.restore(s).map_err(|e| FleetError::Monitor {
                    machine: machine.clone(),
                    source: Box::new(e),
                })?;
            }
            r.next_sample = at;
        }
        if at < r.next_sample {
            row = ((r.next_sample - block.first_sample) as usize).min(rows);
        }
        if row >= rows {
            return Ok(Step {
                rows_done: rows,
                boundary: None,
            });
        }
        let n = (rows - row).min(r.monitor.to_boundary() as usize);
        let nch = r.select.len();
        r.buf.clear();
        r.buf.resize(nch * n, 0.0);
        for (j, (col, f)) in r.select.iter().enumerate() {
            for i in 0..n {
                r.buf[j * n + i] = block.values[(row + i) * block.columns + col] * f;
            }
        }
        r.monitor
            .accept_block(r.next_sample, r.rate, n, &r.buf)
            .map_err(|e| monitor_error(&machine, &mut r.monitor, e))?;
        if let Some(e) = r.monitor.take_error() {
            return Err(FleetError::Monitor {
                machine,
                source: Box::new(e),
            });
        }
        r.next_sample += n as u64;
        let boundary = r
            .monitor
            .state()
            .map(|s| (std::mem::take(&mut *r.events.borrow_mut()), s));
        Ok(Step {
            rows_done: row + n,
            boundary,
        })
    }

    /// Build the monitor from the first block's columns and rate.
    fn start(&mut self, block: &SampleBlock) -> Result<(), FleetError> {
        let labels = match (&block.labels, &self.setup.map) {
            (Some(l), _) => l.clone(),
            (None, Some(m)) => m.channels.iter().map(|c| c.column.clone()).collect(),
            (None, None) => {
                return Err(self.err(
                    "its blocks carry no column labels and the fleet file gives it no map".into(),
                ));
            }
        };
        if labels.len() != block.columns {
            return Err(self.err(format!(
                "{} columns in its blocks, {} named by its map",
                block.columns,
                labels.len()
            )));
        }
        let (layout, shift) = layout(&labels, self.setup.map.as_deref())
            .map_err(|m| self.err(format!("{m} (columns {labels:?})")))?;
        let d: &Detector = &self.setup.detector;
        let rate = block.rate_hz;
        let cl = match &self.cl {
            Some(c) => c.clone(),
            None => Arc::new(d.rig.closed_loop().map_err(|e| self.err(e.to_string()))?),
        };
        let inputs = layout.labels();
        let available: Vec<String> = d
            .record_channels()
            .into_iter()
            .filter(|c| Derivation::can_derive(&cl, &inputs, c, rate).is_ok())
            .collect();
        let evidence = EvidenceSettings {
            view: Baselines::view_of(&self.setup),
            window_s: d.calibration.window_s,
            rate_hz: rate,
            speed_rpm: match layout.speed {
                Some(SpeedSource::Rpm(r)) => Some(r),
                _ => None,
            },
        };
        let events = Rc::new(RefCell::new(Vec::new()));
        let sink = events.clone();
        let emit = Box::new(move |e: MonitorEvent| -> Result<(), String> {
            sink.borrow_mut().push(e);
            Ok(())
        });
        let machine = self.machine.clone();
        let mon_err = |e: ambfdi::monitor::MonitorError| FleetError::Monitor {
            machine: machine.clone(),
            source: Box::new(e),
        };
        let mut monitor = Monitor::new(
            d,
            &self.baseline,
            &available,
            evidence,
            self.settings,
            block.t0,
            emit,
        )
        .map_err(mon_err)?;
        let wanted = monitor.labels().to_vec();
        let plan = Derivation::plan(&cl, &inputs, &wanted, rate)
            .map_err(|e| self.err(format!("its columns cannot give the detector's: {e}")))?;
        let Some(per) = plan.per_sample() else {
            return Err(self.err(
                "the detector's channels need a derivation over time (velocities, replayed \
                 currents): a fleet machine's blocks must carry them (or their scaled sensors)"
                    .into(),
            ));
        };
        let select = per
            .into_iter()
            .map(|(i, f)| {
                let input = &layout.inputs[i];
                (input.column - shift, f * input.to_si)
            })
            .collect();
        let mut next_sample = block.first_sample;
        if let Some(s) = self.restore.take() {
            next_sample = s.first_sample;
            monitor.restore(s).map_err(mon_err)?;
        } else if block.first_sample != 0 {
            // A stream read from its middle: windows are counted from its first sample.
            let mut s = monitor
                .state()
                .ok_or_else(|| self.err("not at a boundary".into()))?;
            s.first_sample = block.first_sample;
            monitor.restore(s).map_err(mon_err)?;
        }
        self.running = Some(Running {
            monitor,
            events,
            labels,
            rate,
            select,
            next_sample,
            buf: Vec::new(),
        });
        Ok(())
    }
}

fn monitor_error(
    machine: &str,
    m: &mut Monitor<'_>,
    e: ambfdi::simulation::SimulationError,
) -> FleetError {
    FleetError::Monitor {
        machine: machine.to_string(),
        source: Box::new(m.take_error().unwrap_or(e.into())),
    }
}

/// The layout of a block's columns (which have no time column: time is the block's header), and
/// the offset of its column indices from the block's.
fn layout(labels: &[String], map: Option<&ChannelMap>) -> Result<(Layout, usize), String> {
    match map {
        None => {
            let mut cols = vec!["t".to_string()];
            cols.extend_from_slice(labels);
            Ok((Layout::native(&cols)?, 1))
        }
        Some(m) => {
            let mut cols = labels.to_vec();
            if let TimeSpec::Column(c) = &m.time
                && !cols.contains(c)
            {
                cols.push(c.clone());
            }
            let l = Layout::mapped(m, &cols).map_err(|e| e.to_string())?;
            if l.inputs.iter().any(|i| i.column >= labels.len()) {
                return Err("the map reads the time column as a channel".into());
            }
            Ok((l, 0))
        }
    }
}
