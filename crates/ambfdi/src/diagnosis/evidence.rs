//! What a detector takes from a record: windowed zero-lag correlations for the networks, line
//! spectra for the test-signal rows, and per-channel statistics for the data checks. One sink
//! builds all three from a stream of samples, whether the samples come from a file, a simulation
//! or a live stream, so that every path to a diagnosis reads a record the same way.

use serde::{Deserialize, Serialize};

use super::DiagnosisError;
use super::detector::Detector;
use super::msd::WindowValues;
use crate::correlation::{LineSpectra, LineSpectrumSink, WindowedCorrelation};
use crate::residual::CorrRef;
use crate::simulation::{SampleSink, SimulationError, View};

/// The channel labels of a list of correlations, in first-use order.
pub fn channel_labels(correlations: &[CorrRef]) -> Vec<String> {
    let mut labels: Vec<String> = Vec::new();
    for c in correlations {
        for l in [&c.a, &c.b] {
            if !labels.contains(l) {
                labels.push(l.clone());
            }
        }
    }
    labels
}

/// Channel-index pairs of correlations over `labels`.
///
/// # Errors
/// [`DiagnosisError::Data`] naming a missing channel.
pub fn channel_pairs(
    labels: &[String],
    correlations: &[CorrRef],
) -> Result<Vec<(usize, usize)>, DiagnosisError> {
    let find = |l: &str| {
        labels
            .iter()
            .position(|x| x == l)
            .ok_or_else(|| DiagnosisError::Data(format!("the data lack the channel `{l}`")))
    };
    correlations
        .iter()
        .map(|c| Ok((find(&c.a)?, find(&c.b)?)))
        .collect()
}

/// How a record is read for a detector.
///
/// | name | default | unit | range |
/// |---|---|---|---|
/// | `view` | true | - | true, sensor |
/// | `window_s` | the detector's calibration window | s | >= 2 samples |
/// | `rate_hz` | the record's | Hz | the detector's calibration rate |
/// | `speed_rpm` | the detector rig's | rpm | > 0 |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EvidenceSettings {
    /// The view the record's displacements are in.
    pub view: View,
    /// Window (s).
    pub window_s: f64,
    /// Sample rate of the record (Hz).
    pub rate_hz: f64,
    /// Running speed of the record (rpm), when known.
    pub speed_rpm: Option<f64>,
}

impl EvidenceSettings {
    /// The detector's own window and rate, in `view`.
    pub fn for_detector(detector: &Detector, view: View) -> Self {
        EvidenceSettings {
            view,
            window_s: detector.calibration.window_s,
            rate_hz: detector.calibration.rate_hz,
            speed_rpm: None,
        }
    }
}

/// Statistics of one channel over the whole record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChannelSummary {
    /// The channel's label.
    pub label: String,
    /// Samples seen.
    pub samples: u64,
    /// Mean.
    pub mean: f64,
    /// Root mean square (mean not removed).
    pub rms: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Fraction of samples equal to the minimum or the maximum.
    pub at_extremes: f64,
}

/// Running statistics of one channel.
#[derive(Debug, Clone, Copy)]
struct Running {
    n: u64,
    sum: f64,
    sumsq: f64,
    min: f64,
    max: f64,
    at_min: u64,
    at_max: u64,
}

impl Running {
    fn new() -> Self {
        Running {
            n: 0,
            sum: 0.0,
            sumsq: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            at_min: 0,
            at_max: 0,
        }
    }

    fn push(&mut self, v: f64) {
        self.n += 1;
        self.sum += v;
        self.sumsq += v * v;
        if v < self.min {
            self.min = v;
            self.at_min = 1;
        } else if v == self.min {
            self.at_min += 1;
        }
        if v > self.max {
            self.max = v;
            self.at_max = 1;
        } else if v == self.max {
            self.at_max += 1;
        }
    }

    /// Take the extremes of a run of values: the same state as pushing them one by one (the
    /// count at an extreme is the count of values equal to the extreme, -0 equal to +0, the
    /// first one seen kept).
    fn extremes(&mut self, v: &[f64]) {
        let (Some(&first), n) = (v.first(), v.len() as u64) else {
            return;
        };
        // Eight lanes: a minimum is one value whatever the order, except for the sign of a
        // zero, which the first-seen rule decides in a scan of its own.
        let mut lo8 = [first; 8];
        let mut hi8 = [first; 8];
        let mut chunks = v.chunks_exact(8);
        for c in &mut chunks {
            for l in 0..8 {
                lo8[l] = if c[l] < lo8[l] { c[l] } else { lo8[l] };
                hi8[l] = if c[l] > hi8[l] { c[l] } else { hi8[l] };
            }
        }
        let first_seen = |better: fn(f64, f64) -> bool| {
            v.iter()
                .fold(first, |m, &x| if better(x, m) { x } else { m })
        };
        let reduce = |init: [f64; 8], better: fn(f64, f64) -> bool| {
            let m = chunks
                .remainder()
                .iter()
                .chain(init.iter())
                .fold(first, |m, &x| if better(x, m) { x } else { m });
            if m == 0.0 { first_seen(better) } else { m }
        };
        let lo = reduce(lo8, |x, m| x < m);
        let hi = reduce(hi8, |x, m| x > m);
        let at_lo = v.iter().filter(|&&x| x == lo).count() as u64;
        let at_hi = v.iter().filter(|&&x| x == hi).count() as u64;
        if lo < self.min {
            (self.min, self.at_min) = (lo, at_lo);
        } else if lo == self.min {
            self.at_min += at_lo;
        }
        if hi > self.max {
            (self.max, self.at_max) = (hi, at_hi);
        } else if hi == self.max {
            self.at_max += at_hi;
        }
        self.n += n;
    }

    fn summary(&self, label: &str) -> ChannelSummary {
        let n = self.n.max(1) as f64;
        let at = if self.min == self.max {
            self.at_min
        } else {
            self.at_min + self.at_max
        };
        ChannelSummary {
            label: label.to_string(),
            samples: self.n,
            mean: self.sum / n,
            rms: (self.sumsq / n).sqrt(),
            min: self.min,
            max: self.max,
            at_extremes: at as f64 / n,
        }
    }
}

/// Push the channel-major block `y` (`b` samples per channel) into the channels' statistics:
/// the same bits as [`Running::push`] value by value. The sums of four channels run side by side
/// (each in sample order), the extremes in a pass of their own.
#[allow(clippy::needless_range_loop)]
fn push_rows(stats: &mut [Running], y: &[f64], b: usize) {
    let row = |c: usize| &y[c * b..(c + 1) * b];
    let mut c0 = 0;
    for chunk in stats.chunks_mut(4) {
        let m = chunk.len();
        let mut sum = [0.0; 4];
        let mut sq = [0.0; 4];
        for l in 0..m {
            (sum[l], sq[l]) = (chunk[l].sum, chunk[l].sumsq);
        }
        if m == 4 {
            let rows: [&[f64]; 4] = std::array::from_fn(|l| row(c0 + l));
            for i in 0..b {
                for l in 0..4 {
                    let v = rows[l][i];
                    sum[l] += v;
                    sq[l] += v * v;
                }
            }
        } else {
            for l in 0..m {
                for &v in row(c0 + l) {
                    sum[l] += v;
                    sq[l] += v * v;
                }
            }
        }
        for l in 0..m {
            (chunk[l].sum, chunk[l].sumsq) = (sum[l], sq[l]);
            chunk[l].extremes(row(c0 + l));
        }
        c0 += m;
    }
}

/// The reduced form of a record, all a detector reads.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Evidence {
    /// How it was read.
    pub settings: EvidenceSettings,
    /// Samples read.
    pub samples: u64,
    /// Samples after the last whole window, or before a break, that no window used.
    pub leftover_samples: u64,
    /// Breaks in the record (gaps, dropped samples): each ended the window it fell in.
    pub breaks: u64,
    /// Windowed correlations of the networks' signals.
    pub windows: WindowValues,
    /// Line spectra for the test-signal rows, when the detector has them.
    pub spectra: Option<LineSpectra>,
    /// Per-channel statistics.
    pub channels: Vec<ChannelSummary>,
}

impl AsRef<Evidence> for Evidence {
    fn as_ref(&self) -> &Evidence {
        self
    }
}

/// A sample sink that reduces a record to its [`Evidence`] for a detector. Feed it samples of
/// the channels [`EvidenceSink::labels`] names, in that order.
pub struct EvidenceSink {
    settings: EvidenceSettings,
    labels: Vec<String>,
    correlation: WindowedCorrelation,
    spectra: Option<LineSpectrumSink>,
    stats: Vec<Running>,
    samples: u64,
    breaks: u64,
    correlations: Vec<crate::residual::CorrRef>,
}

impl EvidenceSink {
    /// A sink for `detector` on a record whose channels are `available`.
    ///
    /// # Errors
    /// [`DiagnosisError::Data`] for a window shorter than two samples, or a record that lacks a
    /// channel of the networks.
    pub fn new(
        detector: &Detector,
        available: &[String],
        settings: EvidenceSettings,
    ) -> Result<Self, DiagnosisError> {
        let corrs = detector.correlations();
        let mut labels = channel_labels(&corrs);
        let window = (settings.window_s * settings.rate_hz).round() as u64;
        if !(settings.window_s.is_finite() && window >= 2) {
            return Err(DiagnosisError::Data(format!(
                "a window of {} s is shorter than two samples at {} Hz",
                settings.window_s, settings.rate_hz
            )));
        }
        let missing: Vec<&String> = labels.iter().filter(|l| !available.contains(l)).collect();
        if !missing.is_empty() {
            return Err(DiagnosisError::Data(format!(
                "the record lacks the channel{} {} that the detector's networks read",
                if missing.len() > 1 { "s" } else { "" },
                missing
                    .iter()
                    .map(|s| format!("`{s}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        if let Some(ad) = &detector.active {
            let missing: Vec<String> = ad
                .required_channels()
                .into_iter()
                .filter(|c| !available.contains(c))
                .collect();
            if !missing.is_empty() {
                return Err(DiagnosisError::Data(format!(
                    "the detector was trained with test signals on {} (its networks expect them), but the record lacks {}; record with the test signals on (ambfdi simulate --inject ...) or train a detector without them",
                    ad.design
                        .signals
                        .iter()
                        .map(|s| s.axis.label())
                        .collect::<Vec<_>>()
                        .join(", "),
                    missing.join(", ")
                )));
            }
            for c in ad.channels() {
                if available.contains(&c) && !labels.contains(&c) {
                    labels.push(c);
                }
            }
        }
        let pairs = channel_pairs(&labels, &corrs)?;
        let correlation = WindowedCorrelation::new(labels.clone(), pairs, window)
            .map_err(|e| DiagnosisError::Data(e.to_string()))?;
        let speed = settings
            .speed_rpm
            .map(crate::rig::rpm_to_rad_s)
            .unwrap_or(detector.rig.speed);
        let spectra = match &detector.active {
            Some(ad) => Some(ad.sink(labels.clone(), settings.rate_hz, speed)?),
            None => None,
        };
        Ok(EvidenceSink {
            settings,
            stats: vec![Running::new(); labels.len()],
            labels,
            correlation,
            spectra,
            samples: 0,
            breaks: 0,
            correlations: corrs,
        })
    }

    /// The channels to feed, in order.
    pub fn labels(&self) -> &[String] {
        &self.labels
    }

    /// Windows completed so far.
    pub fn windows_done(&self) -> usize {
        self.correlation.windows.len()
    }

    /// The evidence of everything fed.
    pub fn finish(mut self) -> Evidence {
        self.correlation.finish();
        Evidence {
            settings: self.settings,
            samples: self.samples,
            breaks: self.breaks,
            leftover_samples: self.correlation.leftover,
            windows: WindowValues {
                correlations: self.correlations,
                rows: self
                    .correlation
                    .windows
                    .iter()
                    .map(|w| w.values.clone())
                    .collect(),
            },
            spectra: self.spectra.map(|s| s.finish()),
            channels: self
                .labels
                .iter()
                .zip(self.stats.iter())
                .map(|(l, s)| s.summary(l))
                .collect(),
        }
    }
}

impl SampleSink for EvidenceSink {
    fn discontinuity(&mut self) -> Result<(), SimulationError> {
        self.breaks += 1;
        self.correlation.discontinuity()?;
        if let Some(s) = self.spectra.as_mut() {
            s.discontinuity()?;
        }
        Ok(())
    }

    fn accept(&mut self, k: u64, t: f64, y: &[f64]) -> Result<(), SimulationError> {
        for (s, v) in self.stats.iter_mut().zip(y.iter()) {
            s.push(*v);
        }
        self.samples += 1;
        self.correlation.accept(k, t, y)?;
        if let Some(s) = self.spectra.as_mut() {
            s.accept(k, t, y)?;
        }
        Ok(())
    }

    fn accept_block(
        &mut self,
        k0: u64,
        rate: f64,
        b: usize,
        y: &[f64],
    ) -> Result<(), SimulationError> {
        push_rows(&mut self.stats, y, b);
        self.samples += b as u64;
        self.correlation.accept_block(k0, rate, b, y)?;
        if let Some(s) = self.spectra.as_mut() {
            s.accept_block(k0, rate, b, y)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_statistics_are_those_of_one_value_at_a_time() {
        let (nch, b) = (6, 97);
        let mut y: Vec<f64> = (0..nch * b)
            .map(|k| (((k * 7919) % 23) as f64 - 11.0) * 0.37)
            .collect();
        y[5] = -0.0;
        y[b + 3] = 0.0;
        let mut one = vec![Running::new(); nch];
        let mut blocks = vec![Running::new(); nch];
        for _ in 0..3 {
            for (c, s) in one.iter_mut().enumerate() {
                for v in &y[c * b..(c + 1) * b] {
                    s.push(*v);
                }
            }
            push_rows(&mut blocks, &y, b);
            y.iter_mut().for_each(|v| *v *= -1.1);
        }
        for (a, c) in one.iter().zip(blocks.iter()) {
            assert_eq!(a.summary("x"), c.summary("x"));
            assert_eq!(a.sum.to_bits(), c.sum.to_bits());
            assert_eq!(a.sumsq.to_bits(), c.sumsq.to_bits());
            assert_eq!(
                (a.min.to_bits(), a.max.to_bits()),
                (c.min.to_bits(), c.max.to_bits())
            );
        }
    }
}
