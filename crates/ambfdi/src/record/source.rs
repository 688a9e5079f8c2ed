//! A recorded file as columns of numbers: the one interface every record format implements, and
//! the time base that turns rows into samples at a rate.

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
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeBase {
    /// A column of times (s), uniform within a small jitter.
    Column(usize),
    /// A fixed sample rate (Hz); rows are consecutive samples.
    Rate(f64),
}

/// What a stream of samples held.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timeline {
    /// Sample rate (Hz).
    pub rate_hz: f64,
    /// Samples streamed.
    pub samples: u64,
    /// Time of the first sample (s).
    pub t0: f64,
}

/// Find the sample rate of a source from its first two rows.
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
        times.extend_from_slice(&b.values[..b.rows.min(2 - times.len().min(2))]);
        Ok(if times.len() >= 2 {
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
    let dt = times[1] - times[0];
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(IoError::Content {
            path: name,
            message: format!(
                "{}: time {} s does not increase from {} s",
                src.locate(1),
                times[1],
                times[0]
            ),
        });
    }
    Ok(1.0 / dt)
}

/// Stream the `channels` of a source into a sample sink as samples at a uniform rate, checking
/// the time column when there is one.
///
/// # Errors
/// [`IoError`] from the source, a time that breaks the uniform interval, fewer than two samples,
/// or an error of the sink.
pub fn stream_samples(
    src: &mut dyn RecordSource,
    time: TimeBase,
    channels: &[usize],
    sink: &mut dyn SampleSink,
) -> Result<Timeline, IoError> {
    let mut cols: Vec<usize> = channels.to_vec();
    let time_col = match time {
        TimeBase::Column(c) => {
            cols.push(c);
            Some(channels.len())
        }
        TimeBase::Rate(_) => None,
    };
    let mut rate = match time {
        TimeBase::Rate(r) => r,
        TimeBase::Column(_) => 0.0,
    };
    let mut t0 = 0.0;
    let mut k: u64 = 0;
    let n = channels.len();
    let mut out: Vec<f64> = Vec::new();
    let name = src.name().to_string();
    // Locations of problems found inside the closure (the source is borrowed there).
    let mut bad: Option<(u64, String)> = None;
    let res = src.stream(&cols, &mut |b| {
        if let Some(tc) = time_col {
            let times = &b.values[tc * b.rows..(tc + 1) * b.rows];
            for (r, &t) in times.iter().enumerate() {
                let kk = b.first_row + r as u64;
                if kk == 0 {
                    t0 = t;
                } else if kk == 1 {
                    let dt = t - t0;
                    if dt.is_nan() || dt <= 0.0 {
                        bad = Some((kk, format!("time {t} s does not increase from {t0} s")));
                        return Ok(Flow::Stop);
                    }
                    rate = 1.0 / dt;
                } else {
                    let expect = t0 + kk as f64 / rate;
                    if (t - expect).abs() > 1e-3 / rate {
                        bad = Some((
                            kk,
                            format!(
                                "time {t} s breaks the uniform sample interval {:e} s (expected {expect} s)",
                                1.0 / rate
                            ),
                        ));
                        return Ok(Flow::Stop);
                    }
                }
            }
        }
        k = b.first_row + b.rows as u64;
        out.clear();
        out.extend_from_slice(&b.values[..n * b.rows]);
        sink.accept_block(b.first_row, rate, b.rows, &out)
            .map_err(|e| IoError::Sink(e.to_string()))?;
        Ok(Flow::Continue)
    });
    res?;
    if let Some((row, message)) = bad {
        return Err(IoError::Content {
            path: name,
            message: format!("{}: {message}", src.locate(row)),
        });
    }
    if k < 2 {
        return Err(IoError::Content {
            path: name,
            message: format!("{k} sample(s): at least two are needed to know the rate"),
        });
    }
    Ok(Timeline {
        rate_hz: rate,
        samples: k,
        t0: match time {
            TimeBase::Column(_) => t0,
            TimeBase::Rate(_) => 0.0,
        },
    })
}
