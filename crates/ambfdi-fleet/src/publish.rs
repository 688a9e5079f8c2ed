//! The publisher: a record of one machine as sample blocks on `<prefix>.<machine>.samples`.

use std::path::Path;
use std::time::{Duration, Instant};

use ambfdi::record::{
    ChannelMap, Flow, Layout, RecordSource, TimeBase, open_source, stream_samples,
};
use ambfdi::simulation::{SampleSink, SimulationError};
use async_nats::jetstream;
use tokio::sync::mpsc;

use crate::FleetError;
use crate::block::SampleBlock;
use crate::names::{Names, check_machine};
use crate::server::{ensure_samples_stream, last_block, publish_once};

/// How a record is published.
#[derive(Debug, Clone)]
pub struct PublishOptions {
    /// Rows per block (a block stays under the server's 1 MiB payload).
    pub rows_per_block: usize,
    /// Publish at the record's own pace (block `k` at `k * rows / rate` s after the start),
    /// as a live machine would; else as fast as the server takes them.
    pub realtime: bool,
}

impl Default for PublishOptions {
    fn default() -> Self {
        PublishOptions {
            rows_per_block: 1000,
            realtime: false,
        }
    }
}

/// What a publish did.
#[derive(Debug, Clone, PartialEq)]
pub struct PublishReport {
    /// Blocks sent.
    pub blocks: u64,
    /// Of them, blocks the server already had (same `Nats-Msg-Id`).
    pub duplicates: u64,
    /// Blocks skipped because the stream already held them (a publish resumed).
    pub skipped: u64,
    /// Samples in the record.
    pub samples: u64,
    /// Sample rate (Hz).
    pub rate_hz: f64,
}

/// Publish the record `path` (any format [`ambfdi::record`] reads; `map` names its time
/// column) of `machine`: every column but time, labelled with the file's names, in blocks
/// whose `Nats-Msg-Id` is `<machine>.<first sample>`. Blocks the stream already holds (the last
/// block on the subject, and the server's duplicate window) are not stored twice.
///
/// # Errors
/// [`FleetError`]: a bad machine name, an unreadable record, the server.
pub async fn publish_record(
    js: &jetstream::Context,
    names: &Names,
    machine: &str,
    path: &Path,
    map: Option<&ChannelMap>,
    options: &PublishOptions,
) -> Result<PublishReport, FleetError> {
    check_machine(machine)?;
    if options.rows_per_block == 0 {
        return Err(FleetError::Record(
            "rows per block must be at least 1".into(),
        ));
    }
    let stream = ensure_samples_stream(js, names).await?;
    let subject = names.samples(machine);
    let resume = last_block(&stream, &subject)
        .await?
        .map(|b| b.end_sample())
        .unwrap_or(0);
    let (tx, mut rx) = mpsc::channel::<Result<SampleBlock, FleetError>>(8);
    let reader = {
        let path = path.to_path_buf();
        let map = map.cloned();
        let rows = options.rows_per_block;
        std::thread::spawn(move || read_blocks(&path, map.as_ref(), rows, tx))
    };
    let mut report = PublishReport {
        blocks: 0,
        duplicates: 0,
        skipped: 0,
        samples: 0,
        rate_hz: 0.0,
    };
    let started = Instant::now();
    while let Some(b) = rx.recv().await {
        let b = b?;
        report.samples = b.end_sample();
        report.rate_hz = b.rate_hz;
        if b.end_sample() <= resume {
            report.skipped += 1;
            continue;
        }
        if options.realtime {
            let due = Duration::from_secs_f64(b.end_sample() as f64 / b.rate_hz);
            if let Some(wait) = due.checked_sub(started.elapsed()) {
                tokio::time::sleep(wait).await;
            }
        }
        let bytes = b
            .encode()
            .map_err(|e| FleetError::Record(format!("{}: {e}", path.display())))?;
        let id = format!("{machine}.{}", b.first_sample);
        let ack = publish_once(js, &subject, &id, bytes.into()).await?;
        report.blocks += 1;
        report.duplicates += u64::from(ack);
    }
    match reader.join() {
        Ok(r) => r?,
        Err(_) => return Err(FleetError::Record("the record reader panicked".into())),
    }
    Ok(report)
}

/// Read the record and send its blocks (on a thread: the record readers are blocking).
fn read_blocks(
    path: &Path,
    map: Option<&ChannelMap>,
    rows: usize,
    tx: mpsc::Sender<Result<SampleBlock, FleetError>>,
) -> Result<(), FleetError> {
    let name = path.display().to_string();
    let rec = |m: String| FleetError::Record(format!("{name}: {m}"));
    let mut src = open_source(path).map_err(|e| FleetError::Record(e.to_string()))?;
    let columns = src.columns().to_vec();
    let time = match map {
        Some(m) => Layout::mapped(m, &columns).map_err(|e| FleetError::Record(e.to_string()))?,
        None => Layout::native(&columns).map_err(rec)?,
    }
    .time;
    let (keep, t0) = match time {
        TimeBase::Column(c) => (
            (0..columns.len()).filter(|&i| i != c).collect::<Vec<_>>(),
            first_time(src.as_mut(), c).map_err(|e| FleetError::Record(e.to_string()))?,
        ),
        TimeBase::Rate(_) => ((0..columns.len()).collect(), 0.0),
    };
    let labels: Vec<String> = keep.iter().map(|&i| columns[i].clone()).collect();
    let mut sink = BlockSink {
        rows,
        labels,
        rate: 0.0,
        t0,
        next: 0,
        pending: Vec::new(),
        tx: &tx,
    };
    let r = stream_samples(src.as_mut(), time, &keep, &mut sink);
    match r {
        Ok(_) => sink.flush().map_err(|e| rec(e.to_string())),
        Err(e) => {
            let e = FleetError::Record(e.to_string());
            // The receiver may be gone (a publish error): then it has its own error.
            let _ = tx.blocking_send(Err(FleetError::Record(e.to_string())));
            Err(e)
        }
    }
}

/// The time of a record's first row.
fn first_time(src: &mut dyn RecordSource, col: usize) -> Result<f64, ambfdi::record::IoError> {
    let mut t0 = 0.0;
    src.stream(&[col], &mut |b| {
        if let Some(t) = b.values.first() {
            t0 = *t;
        }
        Ok(Flow::Stop)
    })?;
    Ok(t0)
}

/// Gathers streamed samples into blocks and sends them.
struct BlockSink<'a> {
    rows: usize,
    labels: Vec<String>,
    rate: f64,
    t0: f64,
    next: u64,
    pending: Vec<f64>,
    tx: &'a mpsc::Sender<Result<SampleBlock, FleetError>>,
}

impl BlockSink<'_> {
    fn flush(&mut self) -> Result<(), SimulationError> {
        let n = self.labels.len();
        if self.pending.is_empty() || n == 0 {
            return Ok(());
        }
        let b = SampleBlock {
            first_sample: self.next,
            rate_hz: self.rate,
            t0: self.t0,
            labels: Some(self.labels.clone()),
            columns: n,
            values: std::mem::take(&mut self.pending),
        };
        self.next = b.end_sample();
        self.tx
            .blocking_send(Ok(b))
            .map_err(|_| SimulationError::Settings("the publisher stopped".into()))
    }
}

impl SampleSink for BlockSink<'_> {
    fn accept(&mut self, k: u64, _t: f64, y: &[f64]) -> Result<(), SimulationError> {
        self.accept_block(k, self.rate, 1, y)
    }

    fn discontinuity(&mut self) -> Result<(), SimulationError> {
        // Samples missing: the next block starts one sample later, a break for the monitor.
        self.flush()?;
        self.next += 1;
        Ok(())
    }

    fn accept_block(
        &mut self,
        _k0: u64,
        rate: f64,
        b: usize,
        y: &[f64],
    ) -> Result<(), SimulationError> {
        self.rate = rate;
        let n = self.labels.len();
        for r in 0..b {
            for c in 0..n {
                self.pending.push(y[c * b + r]);
            }
            if self.pending.len() >= self.rows * n {
                self.flush()?;
            }
        }
        Ok(())
    }
}
