//! Zero-lag correlations of channel pairs over consecutive windows, means not removed
//! (method.md section 6): `R_w(a, b) = (1/N) sum_{k in w} a_k b_k`. A streaming sink: a record
//! of any length needs memory for one window's sums only.

use serde::{Deserialize, Serialize};

use crate::simulation::{SampleSink, SimulationError};

/// Correlations of one window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WindowCorrelations {
    /// Index of the first sample of the window.
    pub start_sample: u64,
    /// Samples in the window.
    pub samples: u64,
    /// Mean products, one per pair.
    pub values: Vec<f64>,
}

/// Streaming accumulator of windowed zero-lag correlations of channel pairs.
#[derive(Debug, Clone)]
pub struct WindowedCorrelation {
    /// Channel labels of the stream.
    pub labels: Vec<String>,
    /// Pairs of channel indices.
    pub pairs: Vec<(usize, usize)>,
    window: u64,
    sums: Vec<f64>,
    count: u64,
    start: u64,
    /// Completed windows.
    pub windows: Vec<WindowCorrelations>,
    /// Samples seen after the last complete window (discarded at the end).
    pub leftover: u64,
}

impl WindowedCorrelation {
    /// Accumulate `pairs` of a stream with `labels` over windows of `window` samples.
    ///
    /// # Errors
    /// [`SimulationError::Settings`] for a zero window or a pair index out of range.
    pub fn new(
        labels: Vec<String>,
        pairs: Vec<(usize, usize)>,
        window: u64,
    ) -> Result<Self, SimulationError> {
        if window == 0 {
            return Err(SimulationError::Settings(
                "a correlation window needs at least one sample".into(),
            ));
        }
        if let Some(p) = pairs
            .iter()
            .find(|(a, b)| *a >= labels.len() || *b >= labels.len())
        {
            return Err(SimulationError::Settings(format!(
                "pair {p:?} refers to a channel beyond the {} channels",
                labels.len()
            )));
        }
        let n = pairs.len();
        Ok(WindowedCorrelation {
            labels,
            pairs,
            window,
            sums: vec![0.0; n],
            count: 0,
            start: 0,
            windows: Vec::new(),
            leftover: 0,
        })
    }

    /// Every pair (a, b) with a <= b of `n` channels, row by row.
    pub fn all_pairs(n: usize) -> Vec<(usize, usize)> {
        (0..n).flat_map(|a| (a..n).map(move |b| (a, b))).collect()
    }

    /// Pairs by label, e.g. `("xc1_z1", "z1")`.
    ///
    /// # Errors
    /// [`SimulationError::MissingChannel`] naming a label the stream does not have.
    pub fn pairs_by_label(
        labels: &[String],
        wanted: &[(String, String)],
    ) -> Result<Vec<(usize, usize)>, SimulationError> {
        let find = |l: &str| {
            labels
                .iter()
                .position(|x| x == l)
                .ok_or_else(|| SimulationError::MissingChannel(l.to_string()))
        };
        wanted
            .iter()
            .map(|(a, b)| Ok((find(a)?, find(b)?)))
            .collect()
    }

    fn close_window(&mut self) {
        let n = self.count as f64;
        self.windows.push(WindowCorrelations {
            start_sample: self.start,
            samples: self.count,
            values: self.sums.iter().map(|s| s / n).collect(),
        });
        self.start += self.count;
        self.count = 0;
        self.sums.iter_mut().for_each(|s| *s = 0.0);
    }

    /// Finish the stream: the incomplete last window is discarded and counted in `leftover`.
    pub fn finish(&mut self) {
        self.leftover += self.count;
        self.count = 0;
    }

    /// The value of pair `p` in every complete window.
    pub fn series(&self, p: usize) -> Vec<f64> {
        self.windows.iter().map(|w| w.values[p]).collect()
    }
}

impl SampleSink for WindowedCorrelation {
    fn discontinuity(&mut self) -> Result<(), SimulationError> {
        // The incomplete window ends at the break; its samples are counted as left over.
        self.leftover += self.count;
        self.start += self.count;
        self.count = 0;
        self.sums.iter_mut().for_each(|s| *s = 0.0);
        Ok(())
    }

    fn accept(&mut self, _k: u64, _t: f64, y: &[f64]) -> Result<(), SimulationError> {
        for (s, &(a, b)) in self.sums.iter_mut().zip(self.pairs.iter()) {
            *s += y[a] * y[b];
        }
        self.count += 1;
        if self.count == self.window {
            self.close_window();
        }
        Ok(())
    }

    fn accept_block(
        &mut self,
        _k0: u64,
        _rate: f64,
        b: usize,
        y: &[f64],
    ) -> Result<(), SimulationError> {
        let mut s0 = 0;
        while s0 < b {
            let room = (self.window - self.count) as usize;
            let len = room.min(b - s0);
            accumulate_pairs(&mut self.sums, &self.pairs, y, b, s0, len);
            self.count += len as u64;
            s0 += len;
            if self.count == self.window {
                self.close_window();
            }
        }
        Ok(())
    }
}

/// Pairs accumulated together: independent sums in flight hide the latency of the additions.
const LANES: usize = 4;

/// `sums[p] += sum_{i < len} y[a_p][s0 + i] y[b_p][s0 + i]`: each pair's products are added in
/// sample order into a sum that starts at zero (the same bits as one pair at a time), [`LANES`]
/// pairs at once.
#[allow(clippy::needless_range_loop)]
fn accumulate_pairs(
    sums: &mut [f64],
    pairs: &[(usize, usize)],
    y: &[f64],
    b: usize,
    s0: usize,
    len: usize,
) {
    let row = |c: usize| &y[c * b + s0..c * b + s0 + len];
    let mut sum_chunks = sums.chunks_exact_mut(LANES);
    let mut pair_chunks = pairs.chunks_exact(LANES);
    for (sc, pc) in (&mut sum_chunks).zip(&mut pair_chunks) {
        let ra: [&[f64]; LANES] = std::array::from_fn(|l| row(pc[l].0));
        let rb: [&[f64]; LANES] = std::array::from_fn(|l| row(pc[l].1));
        let mut acc = [0.0; LANES];
        for i in 0..len {
            for l in 0..LANES {
                acc[l] += ra[l][i] * rb[l][i];
            }
        }
        for l in 0..LANES {
            sc[l] += acc[l];
        }
    }
    for (sum, &(pa, pb)) in sum_chunks
        .into_remainder()
        .iter_mut()
        .zip(pair_chunks.remainder())
    {
        let (ra, rb) = (row(pa), row(pb));
        let mut acc = 0.0;
        for i in 0..len {
            acc += ra[i] * rb[i];
        }
        *sum += acc;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_give_the_bits_of_one_pair_at_a_time() {
        let (nch, b) = (7, 300);
        let y: Vec<f64> = (0..nch * b)
            .map(|k| ((k as f64) * 0.731).sin() * (1.0 + (k % 13) as f64))
            .collect();
        let pairs = WindowedCorrelation::all_pairs(nch);
        let mut sums = vec![0.5; pairs.len()];
        accumulate_pairs(&mut sums, &pairs, &y, b, 17, 250);
        for (p, &(a, c)) in pairs.iter().enumerate() {
            let mut acc = 0.0;
            for i in 17..267 {
                acc += y[a * b + i] * y[c * b + i];
            }
            assert_eq!(sums[p].to_bits(), (0.5 + acc).to_bits());
        }
    }
}
