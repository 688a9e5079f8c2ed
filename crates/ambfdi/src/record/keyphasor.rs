//! The running speed of a record from its keyphasor (one pulse per revolution, method.md section
//! 12: the rising edge where the rotor angle is a multiple of 2 pi) or from a speed column.

use serde::{Deserialize, Serialize};

use super::IoError;
use super::source::{Flow, RecordSource, TimeBase};

/// A record's running speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpeedEstimate {
    /// Mean speed over the record (rpm).
    pub rpm: f64,
    /// Slowest revolution (rpm).
    pub min_rpm: f64,
    /// Fastest revolution (rpm).
    pub max_rpm: f64,
    /// Whole revolutions (keyphasor) or samples (speed column) it rests on.
    pub count: u64,
}

/// Stream one column with its time (from the time column, or `k / rate`), calling `f(t, v)`.
fn each(
    src: &mut dyn RecordSource,
    time: TimeBase,
    column: usize,
    f: &mut dyn FnMut(f64, f64),
) -> Result<(), IoError> {
    let cols: Vec<usize> = match time {
        TimeBase::Column(c) => vec![column, c],
        TimeBase::Rate(_) => vec![column],
    };
    src.stream(&cols, &mut |b| {
        for r in 0..b.rows {
            let v = b.values[r];
            let t = match time {
                TimeBase::Column(_) => b.values[b.rows + r],
                TimeBase::Rate(rate) => (b.first_row + r as u64) as f64 / rate,
            };
            f(t, v);
        }
        Ok(Flow::Continue)
    })?;
    Ok(())
}

/// The speed from a keyphasor column: rising edges through the middle of the column's range
/// (with a hysteresis of a fifth of the range), located by linear interpolation between samples.
///
/// # Errors
/// [`IoError::Content`] for a flat column or fewer than two pulses.
pub fn keyphasor_speed(
    src: &mut dyn RecordSource,
    time: TimeBase,
    column: usize,
) -> Result<SpeedEstimate, IoError> {
    let name = src.columns()[column].clone();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    each(src, time, column, &mut |_, v| {
        lo = lo.min(v);
        hi = hi.max(v);
    })?;
    let path = src.name().to_string();
    let bad = |m: String| IoError::Content {
        path: path.clone(),
        message: m,
    };
    if hi.is_nan() || hi <= lo {
        return Err(bad(format!(
            "the keyphasor column `{name}` is flat ({lo}): no pulse to take the speed from"
        )));
    }
    let mid = 0.5 * (lo + hi);
    let low = mid - 0.1 * (hi - lo);
    let mut armed = false;
    let mut prev: Option<(f64, f64)> = None;
    let mut last: Option<f64> = None;
    let mut first = f64::NAN;
    let mut n: u64 = 0;
    let (mut min_p, mut max_p) = (f64::INFINITY, 0.0_f64);
    each(src, time, column, &mut |t, v| {
        if let Some((tp, vp)) = prev
            && armed
            && vp < mid
            && v >= mid
        {
            let te = tp + (t - tp) * (mid - vp) / (v - vp);
            match last {
                Some(e) => {
                    min_p = min_p.min(te - e);
                    max_p = max_p.max(te - e);
                }
                None => first = te,
            }
            last = Some(te);
            n += 1;
            armed = false;
        }
        if v < low {
            armed = true;
        }
        prev = Some((t, v));
    })?;
    let (Some(last), true) = (last, n >= 2) else {
        return Err(bad(format!(
            "the keyphasor column `{name}` has {n} rising edge(s): at least two are needed for a speed"
        )));
    };
    let revolutions = n - 1;
    Ok(SpeedEstimate {
        rpm: 60.0 * revolutions as f64 / (last - first),
        min_rpm: 60.0 / max_p,
        max_rpm: 60.0 / min_p,
        count: revolutions,
    })
}

/// The speed from a column in rpm: its mean, with the range.
///
/// # Errors
/// [`IoError::Content`] for a speed that is not positive.
pub fn column_speed(
    src: &mut dyn RecordSource,
    time: TimeBase,
    column: usize,
) -> Result<SpeedEstimate, IoError> {
    let name = src.columns()[column].clone();
    let (mut sum, mut n, mut lo, mut hi) = (0.0, 0u64, f64::INFINITY, f64::NEG_INFINITY);
    each(src, time, column, &mut |_, v| {
        sum += v;
        n += 1;
        lo = lo.min(v);
        hi = hi.max(v);
    })?;
    let mean = sum / n.max(1) as f64;
    if !(mean > 0.0 && lo > 0.0) {
        return Err(IoError::Content {
            path: src.name().to_string(),
            message: format!(
                "the speed column `{name}` holds {lo} to {hi} rpm: a speed must be positive"
            ),
        });
    }
    Ok(SpeedEstimate {
        rpm: mean,
        min_rpm: lo,
        max_rpm: hi,
        count: n,
    })
}
