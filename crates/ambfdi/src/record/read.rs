//! A record read for a detector: its columns resolved (the native layout or a channel map), its
//! rate and speed found, the detector's channels derived from what it holds (controller replay,
//! velocities), and everything streamed through the detector's evidence sink, so that
//! [`crate::diagnosis::diagnose`] can take it directly.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::keyphasor::{SpeedEstimate, column_speed, keyphasor_speed};
use super::layout::{Layout, SpeedSource};
use super::map::ChannelMap;
use super::open::open_source;
use super::sidecar::Sidecar;
use super::source::{Gap, RecordSource, probe_rate, stream_samples};
use super::{IoError, RecordError};
use crate::diagnosis::{Detector, Evidence, EvidenceSettings, EvidenceSink};
use crate::simulation::{Derivation, DerivingSink, SampleSink, SimulationError, View};

/// How to read a record.
///
/// | name | default | unit | range |
/// |---|---|---|---|
/// | `view` | the map's (sensor), else the sidecar's, else `true` | - | true, sensor |
/// | `window_s` | the detector's calibration window | s | >= 2 samples |
/// | `speed_rpm` | the map's keyphasor or speed, else the sidecar's, else the detector rig's | rpm | > 0 |
/// | `map` | none: the native layout (`t`, signal labels in SI) | - | - |
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ReadOptions {
    /// The view the displacements are in (overrides the map and the sidecar).
    pub view: Option<View>,
    /// Window (s).
    pub window_s: Option<f64>,
    /// Running speed of the record (rpm), overriding the map's and the sidecar's.
    pub speed_rpm: Option<f64>,
    /// A channel map: which column is which physical signal, in which unit.
    pub map: Option<ChannelMap>,
}

/// Where a record's speed came from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SpeedOrigin {
    /// Given by the user (`--speed`).
    Given,
    /// The keyphasor column.
    Keyphasor,
    /// A speed column.
    Column,
    /// The map's fixed speed.
    Map,
    /// The record's sidecar.
    Sidecar,
}

/// A remark on how a record was read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "note", rename_all = "kebab-case")]
pub enum ReadNote {
    /// The sidecar names another view than the one used.
    ViewOverridden {
        /// The sidecar's view.
        sidecar: View,
        /// The view used.
        used: View,
    },
    /// The record was simulated on another rig than the detector's (or the same rig changed).
    OtherRig {
        /// The record's rig name.
        record_rig: String,
        /// Its fingerprint.
        record_hash: String,
        /// The detector's rig name.
        detector_rig: String,
        /// Its fingerprint.
        detector_hash: String,
    },
    /// Channels derived from the recorded signals rather than read.
    Derived {
        /// The channels derived.
        channels: Vec<String>,
        /// Samples dropped at the start (and after each break) for the replay's transient.
        discarded: usize,
    },
    /// The running speed and where it came from.
    Speed {
        /// Mean speed (rpm).
        rpm: f64,
        /// Slowest and fastest revolution (rpm), when known.
        range: Option<[f64; 2]>,
        /// Its origin.
        origin: SpeedOrigin,
    },
    /// Breaks in the time column (gaps, dropped samples): each ended the window it fell in.
    Breaks {
        /// How many.
        count: u64,
        /// The first few.
        first: Vec<Gap>,
    },
}

impl std::fmt::Display for ReadNote {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReadNote::ViewOverridden { sidecar, used } => write!(
                f,
                "the record's sidecar says it is in the {} view; it is diagnosed in the {} view as asked",
                sidecar.name(),
                used.name()
            ),
            ReadNote::OtherRig {
                record_rig,
                record_hash,
                detector_rig,
                detector_hash,
            } => write!(
                f,
                "the record's sidecar says it was simulated on rig `{record_rig}` (hash {record_hash}), the detector was trained for `{detector_rig}` (hash {detector_hash}): the diagnosis treats the difference as the machine's"
            ),
            ReadNote::Derived {
                channels,
                discarded,
            } => {
                let mut parts = Vec::new();
                let pick = |f: &dyn Fn(&str) -> Option<String>| {
                    let mut v: Vec<String> = Vec::new();
                    for c in channels {
                        if let Some(x) = f(c)
                            && !v.contains(&x)
                        {
                            v.push(x);
                        }
                    }
                    v
                };
                let states = pick(&|c| {
                    c.strip_prefix("xc")
                        .and_then(|r| r.split_once('_'))
                        .map(|(_, a)| a.to_string())
                });
                let velocities =
                    pick(&|c| (c.starts_with('d') && !c.starts_with("d_")).then(|| c.to_string()));
                let commands = pick(&|c| c.strip_prefix("u_").map(String::from));
                let velocity = |c: &str| c.starts_with('d') && !c.starts_with("d_");
                let others = pick(&|c| {
                    (!c.starts_with("xc") && !c.starts_with("u_") && !velocity(c))
                        .then(|| c.to_string())
                });
                if !others.is_empty() {
                    parts.push(format!(
                        "the displacements {} (sensor outputs over the nominal sensor gains)",
                        others.join(", ")
                    ));
                }
                if !states.is_empty() {
                    parts.push(format!(
                        "the controller states of {} (the controller replayed on the sensor outputs)",
                        states.join(", ")
                    ));
                }
                if !commands.is_empty() {
                    parts.push(format!("the amplifier commands of {}", commands.join(", ")));
                }
                if !velocities.is_empty() {
                    parts.push(format!(
                        "the velocities {} (five-point difference)",
                        velocities.join(", ")
                    ));
                }
                write!(
                    f,
                    "derived from the recorded signals: {}; the first {discarded} samples dropped",
                    parts.join("; ")
                )
            }
            ReadNote::Speed { rpm, range, origin } => {
                write!(f, "speed {rpm:.1} rpm")?;
                if let Some([a, b]) = range {
                    write!(f, " ({a:.1}-{b:.1} rpm)")?;
                }
                let from = match origin {
                    SpeedOrigin::Given => "as given",
                    SpeedOrigin::Keyphasor => "from the keyphasor",
                    SpeedOrigin::Column => "from the speed column",
                    SpeedOrigin::Map => "from the channel map",
                    SpeedOrigin::Sidecar => "from the record's sidecar",
                };
                write!(f, " {from}")
            }
            ReadNote::Breaks { count, first } => {
                write!(f, "{count} break(s) in the time column")?;
                if let Some(g) = first.first() {
                    write!(
                        f,
                        ", the first after {:.4} s ({:.4} s missing)",
                        g.after_s, g.length_s
                    )?;
                }
                write!(f, "; each ends the window it falls in")
            }
        }
    }
}

/// A record read for a detector.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Record {
    /// The file (or the name of an in-memory source).
    pub path: PathBuf,
    /// Every column the file holds.
    pub labels: Vec<String>,
    /// What its sidecar says.
    pub sidecar: Option<Sidecar>,
    /// Remarks on how it was read.
    pub notes: Vec<ReadNote>,
    /// What the detector takes from it.
    pub evidence: Evidence,
}

impl AsRef<Evidence> for Record {
    fn as_ref(&self) -> &Evidence {
        &self.evidence
    }
}

/// Multiplies each input by its factor to SI on the way to the next sink.
pub struct ToSi<'a> {
    factors: Vec<f64>,
    inner: &'a mut dyn SampleSink,
    buf: Vec<f64>,
}

impl<'a> ToSi<'a> {
    /// Scale by `factors` into `inner`.
    pub fn new(factors: Vec<f64>, inner: &'a mut dyn SampleSink) -> Self {
        ToSi {
            factors,
            inner,
            buf: Vec::new(),
        }
    }
}

impl SampleSink for ToSi<'_> {
    fn accept(&mut self, k: u64, t: f64, y: &[f64]) -> Result<(), SimulationError> {
        self.buf.clear();
        self.buf
            .extend(y.iter().zip(self.factors.iter()).map(|(v, f)| v * f));
        self.inner.accept(k, t, &self.buf)
    }

    fn accept_block(
        &mut self,
        k0: u64,
        rate: f64,
        b: usize,
        y: &[f64],
    ) -> Result<(), SimulationError> {
        self.buf.clear();
        for (c, f) in self.factors.iter().enumerate() {
            self.buf.extend(y[c * b..(c + 1) * b].iter().map(|v| v * f));
        }
        self.inner.accept_block(k0, rate, b, &self.buf)
    }

    fn discontinuity(&mut self) -> Result<(), SimulationError> {
        self.inner.discontinuity()
    }
}

impl Record {
    /// Read a record file for a detector (its format by extension): the channels its networks
    /// and test-signal rows read, taken as they are from a native record (`t`, then signal
    /// labels) or derived from the physical signals a channel map names, windowed at the
    /// detector's calibration window (or `options.window_s`), at the file's own rate.
    ///
    /// ```
    /// use ambfdi::diagnosis::{Status, diagnose, train_detector};
    /// use ambfdi::record::{CsvWriter, ReadOptions, Record};
    /// use ambfdi::simulation::{RunOptions, SimulationPlan, View, run};
    /// let cfg = ambfdi::config::load(None)?;
    /// let mut settings = ambfdi::config::detector_settings(&cfg)?;
    /// settings.training.samples = 60;
    /// settings.training.candidates = 1;
    /// let detector = train_detector(&cfg.rig, &settings, &|_| {})?;
    /// // Write 8 s of the healthy machine as a CSV file, then read it back for the detector.
    /// let path = std::env::temp_dir().join(format!("ambfdi-doc-{}.csv", std::process::id()));
    /// let labels = detector.channels();
    /// let plan = SimulationPlan::new(&cfg.rig.closed_loop()?, &cfg.rig.excitation, &labels, View::True, 1e4)?;
    /// let mut csv = CsvWriter::create(&path, &labels)?;
    /// run(&plan, RunOptions { seed: 3, n_samples: 80_000, stationary_start: true }, &mut csv, &mut |_| {})?;
    /// csv.finish()?;
    /// let record = Record::read(&path, &detector, &ReadOptions::default())?;
    /// assert_eq!(record.evidence.windows.rows.len(), 2);
    /// assert_eq!(diagnose(&detector, &record)?.status, Status::Healthy);
    /// # std::fs::remove_file(&path)?;
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    ///
    /// # Errors
    /// [`RecordError`] naming the file (and the map): unreadable, malformed, a channel the
    /// detector needs that the record cannot give, a rate below the detector's minimum, or too
    /// short for one window.
    pub fn read(
        path: &Path,
        detector: &Detector,
        options: &ReadOptions,
    ) -> Result<Record, RecordError> {
        let mut src = open_source(path)?;
        Record::from_source(src.as_mut(), Sidecar::of(path), detector, options).map(|mut r| {
            r.path = path.to_path_buf();
            r
        })
    }

    /// As [`Record::read`], from any source (an in-memory table, a stream).
    ///
    /// # Errors
    /// As [`Record::read`].
    pub fn from_source(
        src: &mut dyn RecordSource,
        sidecar: Option<Sidecar>,
        detector: &Detector,
        options: &ReadOptions,
    ) -> Result<Record, RecordError> {
        let name = src.name().to_string();
        let content = |message: String| RecordError::Content {
            path: name.clone(),
            message,
        };
        let layout = match &options.map {
            Some(map) => Layout::mapped(map, src.columns())?,
            None => Layout::native(src.columns()).map_err(|m| IoError::Format {
                path: name.clone(),
                line: 1,
                message: m,
            })?,
        };
        let (view, mut notes) = view_and_notes(sidecar.as_ref(), &layout, detector, options);
        let rate = probe_rate(src, layout.time)?;
        let min_rate = detector.min_rate_hz();
        if rate < min_rate {
            return Err(content(format!(
                "sample rate {rate} Hz is below the {min_rate} Hz this detector needs to resolve its signals"
            )));
        }
        let speed = record_speed(src, &layout, options, sidecar.as_ref())?;
        if let Some((est, origin)) = speed {
            notes.push(ReadNote::Speed {
                rpm: est.rpm,
                range: (est.count > 1).then_some([est.min_rpm, est.max_rpm]),
                origin,
            });
        }
        let inputs = layout.labels();
        let cl = detector
            .rig
            .closed_loop()
            .map_err(|e| content(e.to_string()))?;
        let derivable =
            derivable_channels(detector, &cl, &layout, &inputs, rate).map_err(content)?;
        let window_s = options.window_s.unwrap_or(detector.calibration.window_s);
        let settings = EvidenceSettings {
            view,
            window_s,
            rate_hz: rate,
            speed_rpm: speed.map(|s| s.0.rpm),
        };
        let mut sink = EvidenceSink::new(detector, &derivable, settings)
            .map_err(|e| content(e.to_string()))?;
        let plan = Derivation::plan(&cl, &inputs, sink.labels(), rate)
            .map_err(|e| content(e.to_string()))?;
        let timeline = stream_through(src, &layout, plan, &mut sink, &mut notes)?;
        if timeline.gaps > 0 {
            notes.push(ReadNote::Breaks {
                count: timeline.gaps,
                first: timeline.first_gaps.clone(),
            });
        }
        let evidence = sink.finish();
        if evidence.windows.rows.is_empty() {
            return Err(content(format!(
                "{} samples ({:.3} s) are too little data for one window of {} s",
                timeline.samples,
                timeline.samples as f64 / rate,
                window_s
            )));
        }
        Ok(Record {
            path: PathBuf::from(&name),
            labels: src.columns().to_vec(),
            sidecar,
            notes,
            evidence,
        })
    }
}

/// The view to read in (the option, the map's, the sidecar's, else true) and the notes on the
/// sidecar (another rig, another view).
fn view_and_notes(
    sidecar: Option<&Sidecar>,
    layout: &Layout,
    detector: &Detector,
    options: &ReadOptions,
) -> (View, Vec<ReadNote>) {
    let mut notes = Vec::new();
    if let Some(h) = sidecar.and_then(|s| s.rig_hash.as_ref())
        && *h != detector.rig_hash
    {
        notes.push(ReadNote::OtherRig {
            record_rig: sidecar.and_then(|s| s.rig.clone()).unwrap_or_default(),
            record_hash: h.clone(),
            detector_rig: detector.rig_name.clone(),
            detector_hash: detector.rig_hash.clone(),
        });
    }
    let sidecar_view = sidecar.and_then(|s| s.view);
    let view = options
        .view
        .or(layout.view)
        .or(sidecar_view)
        .unwrap_or(View::True);
    if let Some(sv) = sidecar_view.filter(|v| *v != view) {
        notes.push(ReadNote::ViewOverridden {
            sidecar: sv,
            used: view,
        });
    }
    (view, notes)
}

/// The detector's channels the record's inputs give; a message naming what is missing when a
/// channel it cannot do without is among them.
fn derivable_channels(
    detector: &Detector,
    cl: &crate::closed_loop::ClosedLoop,
    layout: &Layout,
    inputs: &[String],
    rate: f64,
) -> Result<Vec<String>, String> {
    let derivable: Vec<String> = detector
        .record_channels()
        .into_iter()
        .filter(|c| Derivation::can_derive(cl, inputs, c, rate).is_ok())
        .collect();
    let missing: Vec<(String, String)> = required_channels(detector)
        .iter()
        .filter(|c| !derivable.contains(c))
        .filter_map(|c| match Derivation::can_derive(cl, inputs, c, rate) {
            Err(SimulationError::CannotDerive { needs, .. }) => Some((c.clone(), needs)),
            Err(e) => Some((c.clone(), e.to_string())),
            Ok(()) => None,
        })
        .collect();
    if let Some(ad) = &detector.active {
        let tests: Vec<String> = ad
            .required_channels()
            .into_iter()
            .filter(|c| c.starts_with("d_") && !derivable.contains(c))
            .collect();
        if !tests.is_empty() {
            return Err(format!(
                "the detector was trained with test signals on {} (its networks expect them), but the record lacks {}; record with the test signals on (ambfdi simulate --inject ..., or map the test-signal columns as test:<axis>) or train a detector without them",
                ad.design
                    .signals
                    .iter()
                    .map(|s| s.axis.label())
                    .collect::<Vec<_>>()
                    .join(", "),
                tests.join(", ")
            ));
        }
    }
    if !missing.is_empty() {
        return Err(missing_message(layout, inputs, &missing));
    }
    Ok(derivable)
}

/// Stream the record's inputs into the evidence sink: as they are when nothing is derived, else
/// converted to SI and through the derivation (noted).
fn stream_through(
    src: &mut dyn RecordSource,
    layout: &Layout,
    plan: Derivation,
    sink: &mut EvidenceSink,
    notes: &mut Vec<ReadNote>,
) -> Result<super::source::Timeline, IoError> {
    let inputs = layout.labels();
    let factors: Vec<f64> = layout.inputs.iter().map(|i| i.to_si).collect();
    let columns: Vec<usize> = layout.inputs.iter().map(|i| i.column).collect();
    if plan.is_identity() && factors.iter().all(|f| *f == 1.0) {
        // The native layout with every channel recorded: the channels as they are.
        let order: Vec<usize> = sink
            .labels()
            .iter()
            .map(|l| columns[inputs.iter().position(|x| x == l).unwrap_or(0)])
            .collect();
        return stream_samples(src, layout.time, &order, sink);
    }
    let derived: Vec<String> = sink
        .labels()
        .iter()
        .filter(|l| !inputs.contains(l))
        .cloned()
        .collect();
    if !derived.is_empty() {
        notes.push(ReadNote::Derived {
            channels: derived,
            discarded: plan.discard() + 4,
        });
    }
    let mut deriving = DerivingSink::new(plan, sink);
    let timeline = {
        let mut to_si = ToSi::new(factors, &mut deriving);
        stream_samples(src, layout.time, &columns, &mut to_si)?
    };
    deriving.finish().map_err(|e| IoError::Content {
        path: src.name().to_string(),
        message: e.to_string(),
    })?;
    Ok(timeline)
}

/// What a record lacks: for a native record the columns; through a map what each group of
/// channels needs.
fn missing_message(layout: &Layout, inputs: &[String], missing: &[(String, String)]) -> String {
    let names = |v: &[&String]| {
        v.iter()
            .map(|s| format!("`{s}`"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    if !layout.mapped {
        let m: Vec<&String> = missing.iter().map(|(c, _)| c).collect();
        return format!(
            "the data lack the channel(s) {} that the detector reads (they have: {})",
            names(&m),
            inputs.join(", ")
        );
    }
    let mut groups: Vec<(&str, Vec<&String>)> = Vec::new();
    for (c, needs) in missing {
        match groups.iter_mut().find(|(n, _)| n == needs) {
            Some((_, v)) => v.push(c),
            None => groups.push((needs, vec![c])),
        }
    }
    format!(
        "the record cannot give what the detector reads: {}",
        groups
            .iter()
            .map(|(needs, chans)| format!("{} need {needs}", names(chans)))
            .collect::<Vec<_>>()
            .join("; ")
    )
}

/// The channels without which the detector cannot diagnose: its networks' and the test-signal
/// rows' (the coil currents are optional).
fn required_channels(detector: &Detector) -> Vec<String> {
    let mut v = detector.channels();
    if let Some(a) = &detector.active {
        for c in a.required_channels() {
            if !v.contains(&c) {
                v.push(c);
            }
        }
    }
    v
}

/// The record's running speed and where it came from: `--speed`, the map's keyphasor, speed
/// column or fixed speed, or the sidecar.
fn record_speed(
    src: &mut dyn RecordSource,
    layout: &Layout,
    options: &ReadOptions,
    sidecar: Option<&Sidecar>,
) -> Result<Option<(SpeedEstimate, SpeedOrigin)>, IoError> {
    let fixed = |rpm: f64| SpeedEstimate {
        rpm,
        min_rpm: rpm,
        max_rpm: rpm,
        count: 0,
    };
    if let Some(r) = options.speed_rpm {
        return Ok(Some((fixed(r), SpeedOrigin::Given)));
    }
    Ok(match layout.speed {
        Some(SpeedSource::Keyphasor(c)) => Some((
            keyphasor_speed(src, layout.time, c)?,
            SpeedOrigin::Keyphasor,
        )),
        Some(SpeedSource::Column(c)) => {
            Some((column_speed(src, layout.time, c)?, SpeedOrigin::Column))
        }
        Some(SpeedSource::Rpm(r)) => Some((fixed(r), SpeedOrigin::Map)),
        None => sidecar
            .and_then(|s| s.speed_rpm)
            .map(|r| (fixed(r), SpeedOrigin::Sidecar)),
    })
}

impl From<IoError> for RecordError {
    fn from(e: IoError) -> Self {
        RecordError::Io(e)
    }
}

impl From<super::map::MapError> for RecordError {
    fn from(e: super::map::MapError) -> Self {
        RecordError::Map(e)
    }
}
