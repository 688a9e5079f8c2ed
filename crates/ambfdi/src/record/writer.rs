//! Record writers of every format: a [`SampleSink`] finished by [`RecordWriter::finish`], and
//! the column buffer the binary formats fill before writing a file whole.

use super::IoError;
use super::binary::BinaryWriter;
use super::csv_out::CsvWriter;
use crate::simulation::{SampleSink, SimulationError};

/// A record being written: samples in, then [`RecordWriter::finish`] writes (or moves) the file
/// into place; dropped unfinished, no file is left.
pub trait RecordWriter: SampleSink {
    /// Write the file whole.
    ///
    /// # Errors
    /// [`IoError`] naming the file.
    fn finish(self: Box<Self>) -> Result<(), IoError>;
}

impl RecordWriter for CsvWriter {
    fn finish(self: Box<Self>) -> Result<(), IoError> {
        CsvWriter::finish(*self)
    }
}

impl RecordWriter for BinaryWriter {
    fn finish(self: Box<Self>) -> Result<(), IoError> {
        BinaryWriter::finish(*self)
    }
}

/// Samples gathered as columns: `t = k / rate`, then one column per channel.
#[derive(Debug, Clone, Default)]
pub struct ColumnBuffer {
    /// Channel labels.
    pub labels: Vec<String>,
    /// Times (s).
    pub t: Vec<f64>,
    /// One column per label.
    pub columns: Vec<Vec<f64>>,
}

impl ColumnBuffer {
    /// An empty buffer for `labels`.
    pub fn new(labels: &[String]) -> Self {
        ColumnBuffer {
            labels: labels.to_vec(),
            t: Vec::new(),
            columns: vec![Vec::new(); labels.len()],
        }
    }

    /// `t` then the labels, with their columns.
    pub fn named(&self) -> Vec<(&str, &[f64])> {
        std::iter::once(("t", self.t.as_slice()))
            .chain(
                self.labels
                    .iter()
                    .zip(&self.columns)
                    .map(|(l, c)| (l.as_str(), c.as_slice())),
            )
            .collect()
    }
}

impl SampleSink for ColumnBuffer {
    fn accept(&mut self, _k: u64, t: f64, y: &[f64]) -> Result<(), SimulationError> {
        self.t.push(t);
        for (c, v) in self.columns.iter_mut().zip(y) {
            c.push(*v);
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
        self.t.extend((0..b).map(|s| (k0 + s as u64) as f64 / rate));
        for (ch, c) in self.columns.iter_mut().enumerate() {
            c.extend_from_slice(&y[ch * b..(ch + 1) * b]);
        }
        Ok(())
    }
}

/// `SampleSink` for a writer that gathers its samples in a `buffer: ColumnBuffer` field and writes
/// the file whole in [`RecordWriter::finish`].
macro_rules! buffered_sink {
    ($writer:ty) => {
        impl $crate::simulation::SampleSink for $writer {
            fn accept(
                &mut self,
                k: u64,
                t: f64,
                y: &[f64],
            ) -> Result<(), $crate::simulation::SimulationError> {
                self.buffer.accept(k, t, y)
            }

            fn accept_block(
                &mut self,
                k0: u64,
                rate: f64,
                b: usize,
                y: &[f64],
            ) -> Result<(), $crate::simulation::SimulationError> {
                self.buffer.accept_block(k0, rate, b, y)
            }
        }
    };
}
pub(crate) use buffered_sink;
