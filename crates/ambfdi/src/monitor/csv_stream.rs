//! A CSV stream read as it arrives (a pipe, standard input, a file that grows): a header of
//! column names, then rows of numbers; one pass, never rewound, so the rate comes from the
//! first interval of the time column and a longer interval is a break.

use std::io::BufRead;
use std::time::Duration;

use super::MonitorError;
use crate::record::{JITTER_TOLERANCE, round_rate};
use crate::simulation::{BLOCK, SampleSink};

/// One row of a stream: its time and values (the columns after the time column).
#[derive(Debug, Clone, PartialEq)]
pub struct StreamRow {
    /// Time (s): the time column's value (NaN without a time column).
    pub t: f64,
    /// Values of every column, in the order of [`CsvStream::columns`].
    pub values: Vec<f64>,
}

/// A CSV stream: a header of column names, then rows of numbers.
pub struct CsvStream<R: BufRead> {
    name: String,
    reader: R,
    columns: Vec<String>,
    line: u64,
    follow: Option<Duration>,
    buf: String,
    /// The last whole line read (its end trimmed); kept to reuse its allocation.
    cur: String,
    /// The fields of the last row parsed by [`CsvStream::feed`] (reused).
    values: Vec<f64>,
    pending: Vec<StreamRow>,
    /// The time column, when there is one (set by [`CsvStream::start`]).
    time: Option<usize>,
}

impl<R: BufRead> CsvStream<R> {
    /// Read the header of a stream. With `follow`, the end of the input is waited at (polling
    /// every `follow`) rather than taken as the end of the stream.
    ///
    /// # Errors
    /// [`MonitorError::Stream`] for an empty stream or a header that names a column twice.
    pub fn new(name: &str, reader: R, follow: Option<Duration>) -> Result<Self, MonitorError> {
        let mut s = CsvStream {
            name: name.to_string(),
            reader,
            columns: Vec::new(),
            line: 0,
            follow,
            buf: String::new(),
            cur: String::new(),
            values: Vec::new(),
            pending: Vec::new(),
            time: None,
        };
        if !s.next_line()? {
            return Err(s.bad(
                1,
                "the stream is empty (expected a header `t,<channels>`)".into(),
            ));
        }
        let columns: Vec<String> = s.cur.split(',').map(|c| c.trim().to_string()).collect();
        for (i, c) in columns.iter().enumerate() {
            if c.is_empty() || columns[..i].contains(c) {
                return Err(s.bad(1, format!("column {} `{c}` is empty or repeated", i + 1)));
            }
        }
        s.columns = columns;
        Ok(s)
    }

    /// Column names.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    fn bad(&self, line: u64, message: String) -> MonitorError {
        MonitorError::Stream {
            name: self.name.clone(),
            line,
            message,
        }
    }

    /// The next whole line (without its end) into `cur`, waiting for it with `follow`;
    /// `false` at the end.
    fn next_line(&mut self) -> Result<bool, MonitorError> {
        loop {
            if let Some(l) = self.try_line()? {
                return Ok(l);
            }
        }
    }

    /// The next whole line into `cur`: `Ok(Some(true))`; `Ok(None)` when following and none
    /// has arrived yet (after one poll interval); `Ok(Some(false))` at the end.
    fn try_line(&mut self) -> Result<Option<bool>, MonitorError> {
        loop {
            let n = self
                .reader
                .read_line(&mut self.buf)
                .map_err(|e| MonitorError::Io {
                    name: self.name.clone(),
                    message: e.to_string(),
                })?;
            let whole = self.buf.ends_with('\n');
            if !whole && n == 0 {
                match self.follow {
                    Some(d) => {
                        std::thread::sleep(d);
                        return Ok(None);
                    }
                    None if self.buf.trim().is_empty() => return Ok(Some(false)),
                    None => {}
                }
            }
            if whole || n == 0 {
                self.line += 1;
                self.cur.clear();
                self.cur.push_str(self.buf.trim_end());
                self.buf.clear();
                if self.cur.is_empty() && whole {
                    continue;
                }
                return Ok(Some(true));
            }
        }
    }

    /// The next row; `None` at the end of the stream.
    ///
    /// # Errors
    /// [`MonitorError::Stream`] naming the line: a field that is not a finite number, or a row
    /// of another length than the header.
    pub fn next_row(&mut self) -> Result<Option<StreamRow>, MonitorError> {
        if !self.next_line()? {
            return Ok(None);
        }
        let mut values = Vec::with_capacity(self.columns.len());
        let t = self.parse(&mut values)?;
        Ok(Some(StreamRow { t, values }))
    }

    /// The fields of the line in `cur` into `values`; returns the row's time (NaN without a
    /// time column).
    fn parse(&mut self, values: &mut Vec<f64>) -> Result<f64, MonitorError> {
        values.clear();
        for (i, f) in self.cur.split(',').enumerate() {
            let f = f.trim();
            let Ok(v) = fast_float2::parse::<f64, _>(f) else {
                return Err(self.bad(self.line, format!("field {} `{f}` is not a number", i + 1)));
            };
            if !v.is_finite() {
                let col = self.columns.get(i).cloned().unwrap_or_default();
                return Err(self.bad(self.line, format!("`{col}` = {v} is not finite")));
            }
            values.push(v);
        }
        if values.len() != self.columns.len() {
            return Err(self.bad(
                self.line,
                format!(
                    "{} fields, the header has {}",
                    values.len(),
                    self.columns.len()
                ),
            ));
        }
        Ok(self.time.map(|c| values[c]).unwrap_or(f64::NAN))
    }

    /// Read the first two rows: the stream's first time (s) and its rate (Hz), from the first
    /// interval of the time column (rounded as a record's rate is), or the given rate from 0 s.
    ///
    /// # Errors
    /// A malformed row, fewer than two rows, or a time that does not increase.
    pub fn start(&mut self, time: crate::record::TimeBase) -> Result<(f64, f64), MonitorError> {
        self.time = match time {
            crate::record::TimeBase::Column(c) => Some(c),
            crate::record::TimeBase::Rate(r) => {
                self.pending = vec![];
                if !(r.is_finite() && r > 0.0) {
                    return Err(self.bad(1, format!("a rate of {r} Hz")));
                }
                return Ok((0.0, r));
            }
        };
        let (Some(a), Some(b)) = (self.next_row()?, self.next_row()?) else {
            return Err(self.bad(
                self.line,
                "fewer than two samples: the rate is not known".into(),
            ));
        };
        let dt = b.t - a.t;
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(self.bad(
                self.line,
                format!("time {} s does not increase from {} s", b.t, a.t),
            ));
        }
        let (t0, rate) = (a.t, round_rate(1.0 / dt));
        self.pending = vec![b, a];
        Ok((t0, rate))
    }

    /// Feed the stream (after [`CsvStream::start`]) into `sink`: the channels `select`
    /// (indices into [`CsvStream::columns`]) in blocks of at most [`BLOCK`] samples at the rate
    /// of the first interval; an interval longer than the nominal one by more than
    /// [`JITTER_TOLERANCE`] is a break ([`SampleSink::discontinuity`]). Returns the samples fed.
    ///
    /// # Errors
    /// A malformed row, a time that falls short of the sample interval, or a sink error.
    pub fn feed(
        &mut self,
        rate: f64,
        select: &[usize],
        sink: &mut dyn SampleSink,
    ) -> Result<u64, MonitorError> {
        let h = 1.0 / rate;
        let n = select.len();
        let mut y: Vec<f64> = vec![0.0; n * BLOCK];
        let (mut b, mut k, mut k0) = (0usize, 0u64, 0u64);
        let mut t_prev = f64::NAN;
        let sink_err = |e: crate::simulation::SimulationError| MonitorError::Output(e.to_string());
        let mut values = std::mem::take(&mut self.values);
        let result = loop {
            let t = match self.pending.pop() {
                Some(r) => {
                    values = r.values;
                    r.t
                }
                None => match self.try_line() {
                    Ok(Some(true)) => match self.parse(&mut values) {
                        Ok(t) => t,
                        Err(e) => break Err(e),
                    },
                    Ok(Some(false)) => break Ok(()),
                    Err(e) => break Err(e),
                    Ok(None) => {
                        // Nothing new yet: hand on what is there, so a window closes as soon
                        // as its last sample has arrived.
                        if b > 0 {
                            sink.accept_block(k0, rate, b, &compact(&y, b, n))
                                .map_err(sink_err)?;
                            (k0, b) = (k0 + b as u64, 0);
                        }
                        continue;
                    }
                },
            };
            if k > 0 {
                let dev = (t - t_prev - h) / h;
                if dev > JITTER_TOLERANCE {
                    if b > 0 {
                        sink.accept_block(k0, rate, b, &compact(&y, b, n))
                            .map_err(sink_err)?;
                        (k0, b) = (k0 + b as u64, 0);
                    }
                    sink.discontinuity().map_err(sink_err)?;
                } else if dev < -JITTER_TOLERANCE {
                    break Err(self.bad(
                        self.line,
                        format!(
                            "time {t} s follows {t_prev} s by less than the sample interval {h:e} s allows"
                        ),
                    ));
                }
            }
            t_prev = t;
            for (c, &i) in select.iter().enumerate() {
                y[c * BLOCK + b] = values[i];
            }
            b += 1;
            k += 1;
            if b == BLOCK {
                sink.accept_block(k0, rate, b, &y).map_err(sink_err)?;
                (k0, b) = (k0 + b as u64, 0);
            }
        };
        self.values = values;
        result?;
        if b > 0 {
            sink.accept_block(k0, rate, b, &compact(&y, b, n))
                .map_err(sink_err)?;
        }
        Ok(k)
    }
}

/// The first `b` samples of each of `n` channels of a block laid out `BLOCK` apart.
fn compact(y: &[f64], b: usize, n: usize) -> Vec<f64> {
    (0..n)
        .flat_map(|c| y[c * BLOCK..c * BLOCK + b].iter().copied())
        .collect()
}
