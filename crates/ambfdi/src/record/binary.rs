//! The compact binary record (`.bin`): the same columns as a CSV record (`t`, then the channels),
//! as little-endian f64, so a record reads at memory speed and without rounding.
//!
//! Layout (all integers and floats little-endian):
//!
//! | offset | size | field |
//! |---|---|---|
//! | 0 | 8 | magic `AMBFDIB` followed by a zero byte |
//! | 8 | 4 | format version, u32 (1) |
//! | 12 | 4 | number of columns `c`, u32 (1 to 4096) |
//! | 16 | 8 | sample rate (Hz), f64 (informational; 0 when unknown) |
//! | 24 | 8 | number of rows `n`, u64 (`u64::MAX` while the file is being written) |
//! | 32 | - | `c` column names, each a u16 byte length and that many bytes of UTF-8 |
//! | - | - | zero bytes up to a multiple of 8 |
//! | `d` | `8 c n` | the rows, one after the other, each `c` f64 |
//!
//! The file's length must be exactly `d + 8 c n`.

use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::Path;

use super::IoError;
use super::output::OutputFile;
use super::source::{BLOCK_ROWS, Block, Flow, RecordSource};
use crate::simulation::{SampleSink, SimulationError};

/// The first 8 bytes of a binary record.
pub const BINARY_MAGIC: [u8; 8] = *b"AMBFDIB\0";
/// The format version this ambfdi writes and reads.
pub const BINARY_VERSION: u32 = 1;
/// The most columns a binary record may have.
pub const BINARY_MAX_COLUMNS: usize = 4096;
const ROWS_OFFSET: u64 = 24;

/// A binary record opened for reading.
pub struct BinarySource {
    name: String,
    file: File,
    columns: Vec<String>,
    rate_hz: f64,
    rows: u64,
    data_start: u64,
}

fn content(name: &str, message: String) -> IoError {
    IoError::Content {
        path: name.to_string(),
        message,
    }
}

impl BinarySource {
    /// Open a binary record and read its header.
    ///
    /// # Errors
    /// [`IoError`] for a missing file, another format, an unfinished or truncated file, or bad
    /// column names.
    pub fn open(path: &Path) -> Result<Self, IoError> {
        let name = path.display().to_string();
        let os = |source| IoError::Os {
            path: name.clone(),
            source,
        };
        let file = File::open(path).map_err(os)?;
        let len = file.metadata().map_err(os)?.len();
        let mut r = BufReader::new(file);
        let mut head = [0u8; 32];
        r.read_exact(&mut head)
            .map_err(|_| content(&name, "too short for a binary record header".into()))?;
        if head[..8] != BINARY_MAGIC {
            return Err(content(
                &name,
                "not an ambfdi binary record (bad magic)".into(),
            ));
        }
        let u32_at = |o: usize| u32::from_le_bytes(head[o..o + 4].try_into().unwrap_or([0; 4]));
        let u64_at = |o: usize| u64::from_le_bytes(head[o..o + 8].try_into().unwrap_or([0; 8]));
        let version = u32_at(8);
        if version != BINARY_VERSION {
            return Err(content(
                &name,
                format!(
                    "binary record version {version}; this ambfdi reads version {BINARY_VERSION}"
                ),
            ));
        }
        let c = u32_at(12) as usize;
        if c == 0 || c > BINARY_MAX_COLUMNS {
            return Err(content(
                &name,
                format!("{c} columns (a binary record has 1 to {BINARY_MAX_COLUMNS})"),
            ));
        }
        let rate_hz = f64::from_bits(u64_at(16));
        let rows = u64_at(24);
        if rows == u64::MAX {
            return Err(content(
                &name,
                "the file was not finished (no row count)".into(),
            ));
        }
        let mut columns: Vec<String> = Vec::with_capacity(c);
        let mut offset = 32u64;
        for i in 0..c {
            let bad = || {
                content(
                    &name,
                    format!("the header breaks off in the name of column {}", i + 1),
                )
            };
            let mut l = [0u8; 2];
            r.read_exact(&mut l).map_err(|_| bad())?;
            let mut bytes = vec![0u8; u16::from_le_bytes(l) as usize];
            r.read_exact(&mut bytes).map_err(|_| bad())?;
            offset += 2 + bytes.len() as u64;
            let label = String::from_utf8(bytes).map_err(|_| {
                content(&name, format!("the name of column {} is not UTF-8", i + 1))
            })?;
            if label.is_empty() {
                return Err(content(
                    &name,
                    format!("column {} has an empty name", i + 1),
                ));
            }
            if columns.contains(&label) {
                return Err(content(&name, format!("column `{label}` appears twice")));
            }
            columns.push(label);
        }
        let data_start = offset.div_ceil(8) * 8;
        let expect = rows
            .checked_mul(8 * c as u64)
            .and_then(|d| d.checked_add(data_start));
        if expect != Some(len) {
            return Err(content(
                &name,
                format!(
                    "{len} bytes, but a header of {data_start} bytes and {rows} rows of {c} columns make {}",
                    expect.map_or("more than 2^64".to_string(), |e| e.to_string())
                ),
            ));
        }
        Ok(BinarySource {
            name,
            file: r.into_inner(),
            columns,
            rate_hz,
            rows,
            data_start,
        })
    }

    /// The sample rate the header states (Hz; 0 when unknown).
    pub fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    /// Rows in the file.
    pub fn rows(&self) -> u64 {
        self.rows
    }
}

impl RecordSource for BinarySource {
    fn name(&self) -> &str {
        &self.name
    }

    fn columns(&self) -> &[String] {
        &self.columns
    }

    fn stream(
        &mut self,
        columns: &[usize],
        f: &mut dyn FnMut(Block<'_>) -> Result<Flow, IoError>,
    ) -> Result<u64, IoError> {
        let name = self.name.clone();
        let os = |source| IoError::Os {
            path: name.clone(),
            source,
        };
        self.file
            .seek(SeekFrom::Start(self.data_start))
            .map_err(os)?;
        let c = self.columns.len();
        let nsel = columns.len();
        let mut raw = vec![0u8; 8 * c * BLOCK_ROWS];
        let mut block = vec![0.0; nsel * BLOCK_ROWS];
        let mut row = 0u64;
        while row < self.rows {
            let b = (self.rows - row).min(BLOCK_ROWS as u64) as usize;
            let bytes = &mut raw[..8 * c * b];
            self.file.read_exact(bytes).map_err(os)?;
            for (k, &col) in columns.iter().enumerate() {
                let out = &mut block[k * b..(k + 1) * b];
                for (r, o) in out.iter_mut().enumerate() {
                    let at = 8 * (r * c + col);
                    let v = f64::from_le_bytes(bytes[at..at + 8].try_into().unwrap_or([0; 8]));
                    if !v.is_finite() {
                        return Err(content(
                            &self.name,
                            format!(
                                "row {}: column `{}` holds {v}, not a finite number",
                                row + r as u64 + 1,
                                self.columns[col]
                            ),
                        ));
                    }
                    *o = v;
                }
            }
            let flow = f(Block {
                first_row: row,
                rows: b,
                values: &block[..nsel * b],
            })?;
            row += b as u64;
            if flow == Flow::Stop {
                break;
            }
        }
        Ok(row)
    }
}

/// A binary record sink: columns `t, <labels>`, one row per sample, `t = k / rate`.
pub struct BinaryWriter {
    out: OutputFile,
    columns: usize,
    rows: u64,
    row: Vec<u8>,
}

impl BinaryWriter {
    /// Start writing `path` (to a temporary file until [`BinaryWriter::finish`]).
    ///
    /// # Errors
    /// [`IoError`] for an OS error, too many columns, or a name longer than 65535 bytes.
    pub fn create(path: &Path, labels: &[String], rate_hz: f64) -> Result<Self, IoError> {
        let name = path.display().to_string();
        let columns = labels.len() + 1;
        if columns > BINARY_MAX_COLUMNS {
            return Err(content(
                &name,
                format!("{columns} columns, more than the {BINARY_MAX_COLUMNS} of a binary record"),
            ));
        }
        let mut head = Vec::new();
        head.extend_from_slice(&BINARY_MAGIC);
        head.extend_from_slice(&BINARY_VERSION.to_le_bytes());
        head.extend_from_slice(&(columns as u32).to_le_bytes());
        head.extend_from_slice(&rate_hz.to_bits().to_le_bytes());
        head.extend_from_slice(&u64::MAX.to_le_bytes());
        for l in std::iter::once("t").chain(labels.iter().map(String::as_str)) {
            let len = u16::try_from(l.len())
                .map_err(|_| content(&name, format!("the column name `{l}` is too long")))?;
            head.extend_from_slice(&len.to_le_bytes());
            head.extend_from_slice(l.as_bytes());
        }
        head.resize(head.len().div_ceil(8) * 8, 0);
        let mut out = OutputFile::create(path)?;
        out.write_all(&head)?;
        Ok(BinaryWriter {
            out,
            columns,
            rows: 0,
            row: Vec::with_capacity(8 * columns * BLOCK_ROWS),
        })
    }

    /// Write the row count, flush and move the file into place.
    ///
    /// # Errors
    /// [`IoError::Os`].
    pub fn finish(mut self) -> Result<(), IoError> {
        let path = self.out.path().to_path_buf();
        let os = |source| IoError::Os {
            path: path.display().to_string(),
            source,
        };
        self.out.seek(SeekFrom::Start(ROWS_OFFSET))?;
        let w = self.out.writer()?;
        w.write_all(&self.rows.to_le_bytes()).map_err(os)?;
        self.out.commit()
    }

    fn flush_rows(&mut self) -> Result<(), SimulationError> {
        let path = self.out.path().display().to_string();
        let w = self
            .out
            .writer()
            .map_err(|e| SimulationError::Sink(e.to_string()))?;
        w.write_all(&self.row)
            .map_err(|e| SimulationError::Sink(format!("{path}: {e}")))?;
        self.row.clear();
        Ok(())
    }
}

impl SampleSink for BinaryWriter {
    fn accept(&mut self, _k: u64, t: f64, y: &[f64]) -> Result<(), SimulationError> {
        debug_assert_eq!(y.len() + 1, self.columns);
        self.row.extend_from_slice(&t.to_le_bytes());
        for v in y {
            self.row.extend_from_slice(&v.to_le_bytes());
        }
        self.rows += 1;
        self.flush_rows()
    }

    fn accept_block(
        &mut self,
        k0: u64,
        rate: f64,
        b: usize,
        y: &[f64],
    ) -> Result<(), SimulationError> {
        let nch = self.columns - 1;
        for s in 0..b {
            let k = k0 + s as u64;
            self.row.extend_from_slice(&(k as f64 / rate).to_le_bytes());
            for ch in 0..nch {
                self.row.extend_from_slice(&y[ch * b + s].to_le_bytes());
            }
        }
        self.rows += b as u64;
        self.flush_rows()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_and_reads_back_every_bit() {
        let p = std::env::temp_dir().join(format!("ambfdi-bin-{}.bin", std::process::id()));
        let labels = vec!["z1".to_string(), "xc1_z1".to_string()];
        let mut w = BinaryWriter::create(&p, &labels, 1e4).unwrap();
        let n = 1300;
        let y: Vec<f64> = (0..2 * n).map(|k| (k as f64 * 0.37).sin() * 1e-6).collect();
        w.accept_block(0, 1e4, n, &y).unwrap();
        w.accept(n as u64, n as f64 / 1e4, &[1.5, -2.5]).unwrap();
        w.finish().unwrap();
        let mut src = BinarySource::open(&p).unwrap();
        assert_eq!(src.columns(), ["t", "z1", "xc1_z1"]);
        assert_eq!((src.rate_hz(), src.rows()), (1e4, n as u64 + 1));
        let mut got: Vec<[f64; 2]> = Vec::new();
        let rows = src
            .stream(&[2, 0], &mut |b| {
                for r in 0..b.rows {
                    got.push([b.values[r], b.values[b.rows + r]]);
                }
                Ok(Flow::Continue)
            })
            .unwrap();
        assert_eq!(rows, n as u64 + 1);
        for (s, g) in got.iter().take(n).enumerate() {
            assert_eq!(g[0].to_bits(), y[n + s].to_bits());
            assert_eq!(g[1].to_bits(), (s as f64 / 1e4).to_bits());
        }
        assert_eq!(got[n], [-2.5, n as f64 / 1e4]);
        // A truncated file is refused.
        let bytes = std::fs::read(&p).unwrap();
        std::fs::write(&p, &bytes[..bytes.len() - 8]).unwrap();
        let e = BinarySource::open(&p).err().unwrap().to_string();
        assert!(e.contains("rows of 3 columns make"), "{e}");
        let _ = std::fs::remove_file(&p);
    }
}
