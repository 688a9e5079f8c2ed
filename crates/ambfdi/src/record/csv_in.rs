//! Reading the time-series CSV format, streaming: checks the header, every value (finite), the
//! row lengths and a uniform sample interval, and feeds blocks of samples to a sink.

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::IoError;
use crate::simulation::{BLOCK, SampleSink};

/// What a CSV file held.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CsvInfo {
    /// Channel labels (without `t`).
    pub labels: Vec<String>,
    /// Sample rate from the time column (Hz).
    pub rate_hz: f64,
    /// Number of samples.
    pub samples: u64,
}

fn open(path: &Path) -> Result<BufReader<File>, IoError> {
    let f = File::open(path).map_err(|source| IoError::Os {
        path: path.display().to_string(),
        source,
    })?;
    Ok(BufReader::with_capacity(1 << 20, f))
}

fn parse_header(path: &Path, line: &str) -> Result<Vec<String>, IoError> {
    let fmt = |m: String| IoError::Format {
        path: path.display().to_string(),
        line: 1,
        message: m,
    };
    let cols: Vec<String> = line
        .trim_end()
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    if cols.first().map(String::as_str) != Some("t") {
        return Err(fmt(format!(
            "the header must start with the time column `t`, found `{}`",
            cols.first().cloned().unwrap_or_default()
        )));
    }
    let labels = cols[1..].to_vec();
    if labels.is_empty() {
        return Err(fmt("the header names no channel after `t`".into()));
    }
    for (i, l) in labels.iter().enumerate() {
        if l.is_empty() {
            return Err(fmt(format!("column {} has an empty name", i + 2)));
        }
        if labels[..i].contains(l) {
            return Err(fmt(format!("column `{l}` appears twice")));
        }
    }
    Ok(labels)
}

/// The channel labels of a CSV file (its first line).
///
/// # Errors
/// [`IoError`] for a missing file or a bad header.
pub fn read_csv_header(path: &Path) -> Result<Vec<String>, IoError> {
    let mut r = open(path)?;
    let mut line = String::new();
    r.read_line(&mut line).map_err(|source| IoError::Os {
        path: path.display().to_string(),
        source,
    })?;
    parse_header(path, &line)
}

/// The header and sample rate of a CSV file, from its first lines.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CsvProbe {
    /// Channel labels (without `t`).
    pub labels: Vec<String>,
    /// Sample rate from the first two time stamps (Hz).
    pub rate_hz: f64,
}

/// Read the header and the first two rows' time stamps of a CSV file.
///
/// # Errors
/// [`IoError`] for a missing file, a bad header, or fewer than two increasing time stamps.
pub fn probe_csv(path: &Path) -> Result<CsvProbe, IoError> {
    let mut r = open(path)?;
    let os = |source| IoError::Os {
        path: path.display().to_string(),
        source,
    };
    let fmt = |line: u64, message: String| IoError::Format {
        path: path.display().to_string(),
        line,
        message,
    };
    let mut line = String::new();
    if r.read_line(&mut line).map_err(os)? == 0 {
        return Err(fmt(
            1,
            "the file is empty (expected a header `t,<channels>`)".into(),
        ));
    }
    let labels = parse_header(path, &line)?;
    let mut times = Vec::new();
    let mut lineno = 1;
    while times.len() < 2 {
        line.clear();
        if r.read_line(&mut line).map_err(os)? == 0 {
            return Err(fmt(
                lineno,
                format!(
                    "{} sample(s): at least two are needed to know the rate",
                    times.len()
                ),
            ));
        }
        lineno += 1;
        let text = line.trim();
        if text.is_empty() {
            continue;
        }
        let field = text.split(',').next().unwrap_or("").trim();
        let t: f64 = field
            .parse()
            .map_err(|_| fmt(lineno, format!("column `t`: `{field}` is not a number")))?;
        times.push(t);
    }
    let dt = times[1] - times[0];
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(fmt(
            lineno,
            format!("time {} s does not increase from {} s", times[1], times[0]),
        ));
    }
    Ok(CsvProbe {
        labels,
        rate_hz: 1.0 / dt,
    })
}

/// Stream a CSV file into `sink`, selecting `columns` (all when `None`) in the given order.
///
/// # Errors
/// [`IoError::Format`] naming the line for a missing column, a bad or non-finite number, a short
/// row, fewer than two samples, or a non-uniform time column; sink errors.
pub fn read_csv(
    path: &Path,
    columns: Option<&[String]>,
    sink: &mut dyn SampleSink,
) -> Result<CsvInfo, IoError> {
    let p = path.display().to_string();
    let fmt = |line: u64, message: String| IoError::Format {
        path: p.clone(),
        line,
        message,
    };
    let mut r = open(path)?;
    let mut line = String::new();
    let read = |r: &mut BufReader<File>, line: &mut String| {
        line.clear();
        r.read_line(line).map_err(|source| IoError::Os {
            path: path.display().to_string(),
            source,
        })
    };
    if read(&mut r, &mut line)? == 0 {
        return Err(fmt(
            1,
            "the file is empty (expected a header `t,<channels>`)".into(),
        ));
    }
    let labels = parse_header(path, &line)?;
    let selected: Vec<usize> = match columns {
        None => (0..labels.len()).collect(),
        Some(want) => {
            let missing: Vec<&String> = want.iter().filter(|w| !labels.contains(w)).collect();
            if !missing.is_empty() {
                return Err(fmt(
                    1,
                    format!(
                        "the data lack the column(s) {} (they have: {})",
                        missing
                            .iter()
                            .map(|s| format!("`{s}`"))
                            .collect::<Vec<_>>()
                            .join(", "),
                        labels.join(", ")
                    ),
                ));
            }
            want.iter()
                .map(|w| labels.iter().position(|l| l == w).unwrap_or(0))
                .collect()
        }
    };
    let out_labels: Vec<String> = selected.iter().map(|&i| labels[i].clone()).collect();
    let nsel = selected.len();
    let ncols = labels.len() + 1;
    let mut values = vec![0.0; ncols];
    let mut block = vec![0.0; nsel * BLOCK];
    let mut filled = 0usize;
    let mut k: u64 = 0;
    let mut k0: u64 = 0;
    let mut t0 = 0.0;
    let mut rate = 0.0;
    let mut pending: Vec<Vec<f64>> = Vec::new();
    let mut lineno: u64 = 1;
    loop {
        if read(&mut r, &mut line)? == 0 {
            break;
        }
        lineno += 1;
        let text = line.trim_end();
        if text.is_empty() {
            continue;
        }
        let mut n = 0;
        for (i, field) in text.split(',').enumerate() {
            if i >= ncols {
                return Err(fmt(
                    lineno,
                    format!("{} fields, the header has {ncols}", text.split(',').count()),
                ));
            }
            let name = if i == 0 { "t" } else { labels[i - 1].as_str() };
            let v: f64 = field.trim().parse().map_err(|_| {
                fmt(
                    lineno,
                    format!("column `{name}`: `{}` is not a number", field.trim()),
                )
            })?;
            if !v.is_finite() {
                return Err(fmt(
                    lineno,
                    format!("column `{name}` holds {v}, not a finite number"),
                ));
            }
            values[i] = v;
            n += 1;
        }
        if n != ncols {
            return Err(fmt(lineno, format!("{n} fields, the header has {ncols}")));
        }
        let t = values[0];
        if k == 0 {
            t0 = t;
        } else if k == 1 {
            let dt = t - t0;
            if dt <= 0.0 {
                return Err(fmt(
                    lineno,
                    format!("time {t} s does not increase from {t0} s"),
                ));
            }
            rate = 1.0 / dt;
        } else {
            let expect = t0 + k as f64 / rate;
            if (t - expect).abs() > 1e-3 / rate {
                return Err(fmt(
                    lineno,
                    format!(
                        "time {t} s breaks the uniform sample interval {:e} s (expected {expect} s)",
                        1.0 / rate
                    ),
                ));
            }
        }
        let sample: Vec<f64> = selected.iter().map(|&i| values[i + 1]).collect();
        if k < 2 {
            pending.push(sample);
        } else {
            if !pending.is_empty() {
                for s in pending.drain(..) {
                    for (ch, v) in s.iter().enumerate() {
                        block[ch * BLOCK + filled] = *v;
                    }
                    filled += 1;
                }
            }
            for (ch, v) in sample.iter().enumerate() {
                block[ch * BLOCK + filled] = *v;
            }
            filled += 1;
        }
        k += 1;
        if filled == BLOCK {
            flush(sink, &mut block, nsel, filled, k0, rate)?;
            k0 += filled as u64;
            filled = 0;
        }
    }
    if k < 2 {
        return Err(fmt(
            lineno,
            format!("{k} sample(s): at least two are needed to know the rate"),
        ));
    }
    for s in pending.drain(..) {
        for (ch, v) in s.iter().enumerate() {
            block[ch * BLOCK + filled] = *v;
        }
        filled += 1;
    }
    if filled > 0 {
        flush(sink, &mut block, nsel, filled, k0, rate)?;
    }
    Ok(CsvInfo {
        labels: out_labels,
        rate_hz: rate,
        samples: k,
    })
}

fn flush(
    sink: &mut dyn SampleSink,
    block: &mut [f64],
    nsel: usize,
    filled: usize,
    k0: u64,
    rate: f64,
) -> Result<(), IoError> {
    // Compact the channel-major block to `filled` samples per channel.
    let mut compact = vec![0.0; nsel * filled];
    for ch in 0..nsel {
        compact[ch * filled..(ch + 1) * filled]
            .copy_from_slice(&block[ch * BLOCK..ch * BLOCK + filled]);
    }
    sink.accept_block(k0, rate, filled, &compact)
        .map_err(|e| IoError::Sink(e.to_string()))
}
