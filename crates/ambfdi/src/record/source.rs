//! A recorded file as columns of numbers: the one interface every record format implements, and
//! the time base that turns rows into samples at a rate.

use serde::{Deserialize, Serialize};

use super::IoError;
use crate::simulation::SampleSink;

/// Rows per block handed to a consumer.
pub const BLOCK_ROWS: usize = crate::simulation::BLOCK;

/// Whether a consumer wants more rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Go on.
    Continue,
    /// Stop reading (the rows so far are all that is wanted).
    Stop,
}

/// A block of consecutive rows of the selected columns, column-major: the value of selected
/// column `c` in row `first_row + r` is `values[c * rows + r]`.
#[derive(Debug, Clone, Copy)]
pub struct Block<'a> {
    /// Index of the block's first row (0-based, the file's first data row is 0).
    pub first_row: u64,
    /// Rows in the block.
    pub rows: usize,
    /// The values.
    pub values: &'a [f64],
}

/// A record file opened for reading.
pub trait RecordSource {
    /// The file's name, for messages.
    fn name(&self) -> &str;

    /// Column names, in the file's order.
    fn columns(&self) -> &[String];

    /// Where row `row` is, for messages (`line 12` of a CSV file, `row 10` of a table).
    fn locate(&self, row: u64) -> String {
        format!("row {}", row + 1)
    }

    /// Stream the columns `columns` (indices into [`RecordSource::columns`]) from the first row,
    /// in blocks of at most [`BLOCK_ROWS`] rows, until the end or until `f` returns
    /// [`Flow::Stop`]. Every value handed out is finite. Returns the rows read.
    ///
    /// # Errors
    /// [`IoError`] naming the file and place: unreadable, malformed, or a non-finite value;
    /// errors from `f`.
    fn stream(
        &mut self,
        columns: &[usize],
        f: &mut dyn FnMut(Block<'_>) -> Result<Flow, IoError>,
    ) -> Result<u64, IoError>;
}

/// How rows become samples in time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum TimeBase {
    /// A column of times (s), uniform within a small jitter.
    Column(usize),
    /// A fixed sample rate (Hz); rows are consecutive samples.
    Rate(f64),
}

/// A break in a record's time column: samples missing (or a jump in time).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gap {
    /// Time of the last sample before it (s).
    pub after_s: f64,
    /// Time missing (s).
    pub length_s: f64,
}

/// What a stream of samples held.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Timeline {
    /// Sample rate (Hz).
    pub rate_hz: f64,
    /// Samples streamed.
    pub samples: u64,
    /// Time of the first sample (s).
    pub t0: f64,
    /// Breaks in the time column (each ends the window it falls in).
    pub gaps: u64,
    /// The first few breaks.
    pub first_gaps: Vec<Gap>,
    /// The largest deviation of a sample's interval from the nominal one, relative to it.
    pub max_jitter: f64,
}

/// Intervals within this fraction of the nominal interval are jitter; longer ones are gaps.
pub const JITTER_TOLERANCE: f64 = 0.25;

/// A rate read from a time column, rounded to a whole number of Hz (or of mHz) when it is within
/// a millionth of it: times printed with a few digits give `1 / dt` off in the last places.
pub fn round_rate(rate: f64) -> f64 {
    for step in [1.0, 1e-3] {
        let r = (rate / step).round() * step;
        if r > 0.0 && ((rate - r) / r).abs() < 1e-6 {
            return r;
        }
    }
    rate
}

/// Find the sample rate of a source: the median of its first intervals (or the given rate).
///
/// # Errors
/// Fewer than two rows, or times that do not increase.
pub fn probe_rate(src: &mut dyn RecordSource, time: TimeBase) -> Result<f64, IoError> {
    let col = match time {
        TimeBase::Rate(r) => return Ok(r),
        TimeBase::Column(c) => c,
    };
    let mut times: Vec<f64> = Vec::new();
    src.stream(&[col], &mut |b| {
        let take = b.rows.min(17 - times.len());
        times.extend_from_slice(&b.values[..take]);
        Ok(if times.len() >= 17 {
            Flow::Stop
        } else {
            Flow::Continue
        })
    })?;
    let name = src.name().to_string();
    if times.len() < 2 {
        return Err(IoError::Content {
            path: name,
            message: format!(
                "{} sample(s): at least two are needed to know the rate",
                times.len()
            ),
        });
    }
    let mut dts: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    if let Some(i) = dts.iter().position(|d| !(*d > 0.0 && d.is_finite())) {
        return Err(IoError::Content {
            path: name,
            message: format!(
                "{}: time {} s does not increase from {} s",
                src.locate(i as u64 + 1),
                times[i + 1],
                times[i]
            ),
        });
    }
    dts.sort_by(f64::total_cmp);
    Ok(round_rate(1.0 / dts[dts.len() / 2]))
}

/// Stream the `channels` of a source into a sample sink as samples at a uniform rate. With a time
/// column, intervals within [`JITTER_TOLERANCE`] of the nominal one are accepted as jitter, and a
/// longer interval (a gap, a dropped sample) is a break: the sink's
/// [`SampleSink::discontinuity`] is called there.
///
/// # Errors
/// [`IoError`] from the source, a time that does not increase (or falls short of the nominal
/// interval by more than the tolerance), fewer than two samples, or an error of the sink.
pub fn stream_samples(
    src: &mut dyn RecordSource,
    time: TimeBase,
    channels: &[usize],
    sink: &mut dyn SampleSink,
) -> Result<Timeline, IoError> {
    let rate = probe_rate(src, time)?;
    let h = 1.0 / rate;
    let mut cols: Vec<usize> = channels.to_vec();
    let time_col = match time {
        TimeBase::Column(c) => {
            cols.push(c);
            Some(channels.len())
        }
        TimeBase::Rate(_) => None,
    };
    let n = channels.len();
    let mut line = Timeline {
        rate_hz: rate,
        samples: 0,
        t0: 0.0,
        gaps: 0,
        first_gaps: Vec::new(),
        max_jitter: 0.0,
    };
    let mut t_prev = f64::NAN;
    let mut out: Vec<f64> = Vec::new();
    let name = src.name().to_string();
    let mut bad: Option<(u64, String)> = None;
    let mut emitted: u64 = 0;
    // Emit rows `from..to` of the block, channel-major.
    let mut emit = |b: &Block<'_>, from: usize, to: usize, sink: &mut dyn SampleSink| {
        if to <= from {
            return Ok(());
        }
        out.clear();
        for c in 0..n {
            out.extend_from_slice(&b.values[c * b.rows + from..c * b.rows + to]);
        }
        let k0 = emitted;
        emitted += (to - from) as u64;
        sink.accept_block(k0, rate, to - from, &out)
            .map_err(|e| IoError::Sink(e.to_string()))
    };
    src.stream(&cols, &mut |b| {
        let Some(tc) = time_col else {
            emit(&b, 0, b.rows, sink)?;
            return Ok(Flow::Continue);
        };
        let times = &b.values[tc * b.rows..(tc + 1) * b.rows];
        let mut from = 0;
        for (r, &t) in times.iter().enumerate() {
            let row = b.first_row + r as u64;
            if row == 0 {
                line.t0 = t;
                t_prev = t;
                continue;
            }
            let dt = t - t_prev;
            let dev = (dt - h) / h;
            if dev.abs() <= JITTER_TOLERANCE {
                line.max_jitter = line.max_jitter.max(dev.abs());
            } else if dev > 0.0 {
                emit(&b, from, r, sink)?;
                from = r;
                sink.discontinuity()
                    .map_err(|e| IoError::Sink(e.to_string()))?;
                line.gaps += 1;
                if line.first_gaps.len() < 8 {
                    line.first_gaps.push(Gap {
                        after_s: t_prev,
                        length_s: dt - h,
                    });
                }
            } else {
                bad = Some((
                    row,
                    format!(
                        "time {t} s follows {t_prev} s by {dt:e} s, less than the sample interval {h:e} s allows"
                    ),
                ));
                return Ok(Flow::Stop);
            }
            t_prev = t;
        }
        emit(&b, from, b.rows, sink)?;
        Ok(Flow::Continue)
    })?;
    if let Some((row, message)) = bad {
        return Err(IoError::Content {
            path: name,
            message: format!("{}: {message}", src.locate(row)),
        });
    }
    line.samples = emitted;
    if emitted < 2 {
        return Err(IoError::Content {
            path: name,
            message: format!("{emitted} sample(s): at least two are needed to know the rate"),
        });
    }
    Ok(line)
}
