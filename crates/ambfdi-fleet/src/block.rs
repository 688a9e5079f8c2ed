//! The sample block: a compact, self-checking binary form of consecutive samples of one machine
//! (the layout is in the crate documentation).

/// The first four bytes of a block.
pub const BLOCK_MAGIC: [u8; 4] = *b"AMBS";
/// The version this crate writes and reads.
pub const BLOCK_VERSION: u16 = 1;
/// Bytes of the fixed header.
pub const HEADER_BYTES: usize = 40;
/// At most this many columns in a block.
pub const MAX_COLUMNS: usize = 4096;
/// At most this many bytes in a column label.
pub const MAX_LABEL_BYTES: usize = 255;
/// At most this many bytes in a block (the NATS server's default maximum payload).
pub const MAX_BLOCK_BYTES: usize = 1 << 20;

const FLAG_LABELS: u16 = 1;

/// Errors decoding (or encoding) a block.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BlockError {
    /// Fewer bytes than the header or the sizes it states.
    #[error("sample block truncated: {need} bytes needed, {have} present")]
    Truncated {
        /// Bytes the block needs.
        need: usize,
        /// Bytes present.
        have: usize,
    },
    /// Not a sample block.
    #[error("not a sample block: magic {found:?}, expected {BLOCK_MAGIC:?}")]
    Magic {
        /// The first four bytes.
        found: [u8; 4],
    },
    /// A version this crate does not read.
    #[error("sample block version {0}: this build reads version {BLOCK_VERSION}")]
    Version(u16),
    /// Unknown flag bits.
    #[error("sample block flags {0:#06x}: unknown bits set")]
    Flags(u16),
    /// The checksum does not match: the bytes were changed.
    #[error("sample block checksum {found:#010x}, computed {computed:#010x}: corrupted")]
    Checksum {
        /// The checksum in the block.
        found: u32,
        /// The checksum of its bytes.
        computed: u32,
    },
    /// Bytes after the block's end.
    #[error("sample block: {0} bytes after its checksum")]
    Trailing(usize),
    /// A header field out of range, or labels that do not fit.
    #[error("sample block: {0}")]
    Invalid(String),
    /// A value that is NaN or infinite.
    #[error(
        "sample block: row {row} (sample {sample}), column {column}: value {value} is not finite"
    )]
    NonFinite {
        /// Row in the block (0-based).
        row: usize,
        /// The sample's index in the stream.
        sample: u64,
        /// Column (0-based).
        column: usize,
        /// The value.
        value: f64,
    },
}

/// Consecutive samples of one machine at a fixed rate, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleBlock {
    /// Index of the first row in the machine's stream (0-based; rows are samples
    /// `first_sample ..`).
    pub first_sample: u64,
    /// Sample rate (Hz).
    pub rate_hz: f64,
    /// Time of sample 0 of the stream (s): row `r` is at `t0 + (first_sample + r) / rate_hz`.
    pub t0: f64,
    /// Column labels, when the block carries them (else the machine's map names the columns).
    pub labels: Option<Vec<String>>,
    /// Columns per row.
    pub columns: usize,
    /// The values, row after row: sample `first_sample + r`, column `c` is
    /// `values[r * columns + c]`.
    pub values: Vec<f64>,
}

impl SampleBlock {
    /// Rows (samples) in the block.
    pub fn rows(&self) -> usize {
        self.values.len().checked_div(self.columns).unwrap_or(0)
    }

    /// The index of the sample after the block's last.
    pub fn end_sample(&self) -> u64 {
        self.first_sample + self.rows() as u64
    }

    /// Check the fields an encoder or a decoder relies on.
    ///
    /// # Errors
    /// [`BlockError::Invalid`] or [`BlockError::NonFinite`].
    pub fn check(&self) -> Result<(), BlockError> {
        let bad = |m: String| Err(BlockError::Invalid(m));
        if self.columns == 0 || self.columns > MAX_COLUMNS {
            return bad(format!("{} columns (1 to {MAX_COLUMNS})", self.columns));
        }
        if !self.values.len().is_multiple_of(self.columns) {
            return bad(format!(
                "{} values are not whole rows of {} columns",
                self.values.len(),
                self.columns
            ));
        }
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) {
            return bad(format!("rate {} Hz must be positive", self.rate_hz));
        }
        if !self.t0.is_finite() {
            return bad(format!("t0 {} s must be finite", self.t0));
        }
        if let Some(l) = &self.labels {
            if l.len() != self.columns {
                return bad(format!("{} labels for {} columns", l.len(), self.columns));
            }
            for (c, s) in l.iter().enumerate() {
                if s.is_empty() || s.len() > MAX_LABEL_BYTES {
                    return bad(format!(
                        "column {c}: label of {} bytes (1 to {MAX_LABEL_BYTES})",
                        s.len()
                    ));
                }
            }
        }
        if let Some(i) = self.values.iter().position(|v| !v.is_finite()) {
            let row = i / self.columns;
            return Err(BlockError::NonFinite {
                row,
                sample: self.first_sample + row as u64,
                column: i % self.columns,
                value: self.values[i],
            });
        }
        Ok(())
    }

    /// The block's bytes.
    ///
    /// # Errors
    /// As [`SampleBlock::check`], and [`BlockError::Invalid`] when it is larger than
    /// [`MAX_BLOCK_BYTES`].
    pub fn encode(&self) -> Result<Vec<u8>, BlockError> {
        self.check()?;
        let label_bytes: usize = self
            .labels
            .iter()
            .flatten()
            .map(|l| 2 + l.len())
            .sum::<usize>();
        let size = HEADER_BYTES + label_bytes + 8 * self.values.len() + 4;
        if size > MAX_BLOCK_BYTES {
            return Err(BlockError::Invalid(format!(
                "{size} bytes, more than {MAX_BLOCK_BYTES}: use fewer rows per block"
            )));
        }
        let mut b = Vec::with_capacity(size);
        b.extend_from_slice(&BLOCK_MAGIC);
        b.extend_from_slice(&BLOCK_VERSION.to_le_bytes());
        let flags = if self.labels.is_some() {
            FLAG_LABELS
        } else {
            0
        };
        b.extend_from_slice(&flags.to_le_bytes());
        b.extend_from_slice(&self.first_sample.to_le_bytes());
        b.extend_from_slice(&(self.rows() as u32).to_le_bytes());
        b.extend_from_slice(&(self.columns as u32).to_le_bytes());
        b.extend_from_slice(&self.rate_hz.to_le_bytes());
        b.extend_from_slice(&self.t0.to_le_bytes());
        for l in self.labels.iter().flatten() {
            b.extend_from_slice(&(l.len() as u16).to_le_bytes());
            b.extend_from_slice(l.as_bytes());
        }
        for v in &self.values {
            b.extend_from_slice(&v.to_le_bytes());
        }
        let crc = crc32(&b);
        b.extend_from_slice(&crc.to_le_bytes());
        Ok(b)
    }

    /// A block from its bytes.
    ///
    /// # Errors
    /// [`BlockError`] naming what is wrong: too short, not a block, another version, a checksum
    /// that does not match, labels that do not fit, a value that is not finite.
    pub fn decode(bytes: &[u8]) -> Result<SampleBlock, BlockError> {
        let need = |n: usize| {
            if bytes.len() < n {
                Err(BlockError::Truncated {
                    need: n,
                    have: bytes.len(),
                })
            } else {
                Ok(())
            }
        };
        need(HEADER_BYTES + 4)?;
        let found: [u8; 4] = bytes[0..4].try_into().unwrap_or_default();
        if found != BLOCK_MAGIC {
            return Err(BlockError::Magic { found });
        }
        let version = u16_at(bytes, 4);
        if version != BLOCK_VERSION {
            return Err(BlockError::Version(version));
        }
        let flags = u16_at(bytes, 6);
        if flags & !FLAG_LABELS != 0 {
            return Err(BlockError::Flags(flags));
        }
        let first_sample = u64::from_le_bytes(bytes[8..16].try_into().unwrap_or_default());
        let rows = u32_at(bytes, 16) as usize;
        let columns = u32_at(bytes, 20) as usize;
        let rate_hz = f64_at(bytes, 24);
        let t0 = f64_at(bytes, 32);
        if columns == 0 || columns > MAX_COLUMNS {
            return Err(BlockError::Invalid(format!(
                "{columns} columns (1 to {MAX_COLUMNS})"
            )));
        }
        if rows > MAX_BLOCK_BYTES / 8 {
            return Err(BlockError::Invalid(format!("{rows} rows: too many")));
        }
        let mut at = HEADER_BYTES;
        let labels = if flags & FLAG_LABELS != 0 {
            let mut v = Vec::with_capacity(columns);
            for c in 0..columns {
                need(at + 2 + 4)?;
                let n = u16_at(bytes, at) as usize;
                at += 2;
                need(at + n + 4)?;
                let s = std::str::from_utf8(&bytes[at..at + n]).map_err(|e| {
                    BlockError::Invalid(format!("column {c}: label is not UTF-8: {e}"))
                })?;
                v.push(s.to_string());
                at += n;
            }
            Some(v)
        } else {
            None
        };
        let end = at + 8 * rows * columns;
        need(end + 4)?;
        if bytes.len() > end + 4 {
            return Err(BlockError::Trailing(bytes.len() - end - 4));
        }
        let found = u32_at(bytes, end);
        let computed = crc32(&bytes[..end]);
        if found != computed {
            return Err(BlockError::Checksum { found, computed });
        }
        let values = bytes[at..end]
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap_or_default()))
            .collect();
        let block = SampleBlock {
            first_sample,
            rate_hz,
            t0,
            labels,
            columns,
            values,
        };
        block.check()?;
        Ok(block)
    }
}

fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap_or_default())
}

fn f64_at(b: &[u8], at: usize) -> f64 {
    f64::from_le_bytes(b[at..at + 8].try_into().unwrap_or_default())
}

/// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320), as zlib's `crc32`.
pub fn crc32(bytes: &[u8]) -> u32 {
    const TABLE: [u32; 256] = {
        let mut t = [0u32; 256];
        let mut i = 0;
        while i < 256 {
            let mut c = i as u32;
            let mut k = 0;
            while k < 8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
                k += 1;
            }
            t[i] = c;
            i += 1;
        }
        t
    };
    let mut c = 0xFFFF_FFFFu32;
    for &b in bytes {
        c = TABLE[((c ^ b as u32) & 0xFF) as usize] ^ (c >> 8);
    }
    !c
}
