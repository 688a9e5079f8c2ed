//! CSV records: a header of column names, then rows of numbers separated by commas. Streams the
//! selected columns in blocks; every field is checked (a number, finite) and every row must have
//! the header's length.
//!
//! The file is read in slices of whole lines (growing from 64 KiB to 16 MiB, so that a reader
//! that wants only the first rows reads little), each slice parsed in parallel pieces cut at line
//! ends, and the rows handed on in order: memory is bounded by the slice, not the file. Numbers
//! are converted by a correctly rounded parser (`fast-float2`, the Eisel-Lemire algorithm), so a
//! value reads back to the same f64 as with the standard library.

use std::fs::File;
use std::io::{BufRead, BufReader, Read, Seek, SeekFrom};
use std::path::Path;

use rayon::prelude::*;

use super::IoError;
use super::source::{BLOCK_ROWS, Block, Flow, RecordSource};

/// Limits on what a CSV file may hold, checked with an error naming the file and line.
///
/// | name | default | unit | range |
/// |---|---|---|---|
/// | `max_columns` | 4096 | columns | >= 1 |
/// | `max_line_bytes` | 1 MiB | bytes | >= 1 |
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CsvLimits {
    /// Columns of the header.
    pub max_columns: usize,
    /// Bytes of one line (the header or a row, without its line end).
    pub max_line_bytes: usize,
}

impl Default for CsvLimits {
    fn default() -> Self {
        CsvLimits {
            max_columns: 4096,
            max_line_bytes: 1 << 20,
        }
    }
}

/// A CSV file opened for reading.
pub struct CsvSource {
    name: String,
    file: File,
    columns: Vec<String>,
    /// Byte offset of the first data line.
    data_start: u64,
    limits: CsvLimits,
}

impl CsvSource {
    /// Open a CSV file and read its header, with the default [`CsvLimits`].
    ///
    /// # Errors
    /// [`IoError`] for a missing file, an empty file or a bad header (an empty or repeated name,
    /// too many columns, too long).
    pub fn open(path: &Path) -> Result<Self, IoError> {
        Self::open_with_limits(path, CsvLimits::default())
    }

    /// Open a CSV file and read its header, with the given limits.
    ///
    /// # Errors
    /// As [`CsvSource::open`].
    pub fn open_with_limits(path: &Path, limits: CsvLimits) -> Result<Self, IoError> {
        let name = path.display().to_string();
        let os = |source| IoError::Os {
            path: name.clone(),
            source,
        };
        let f = File::open(path).map_err(os)?;
        let mut reader = BufReader::with_capacity(1 << 16, f);
        let mut line = Vec::new();
        let n = (&mut reader)
            .take(limits.max_line_bytes as u64 + 2)
            .read_until(b'\n', &mut line)
            .map_err(os)?;
        if n == 0 {
            return Err(IoError::Format {
                path: name,
                line: 1,
                message: "the file is empty (expected a header of column names)".into(),
            });
        }
        let text = trim_line_end(&line);
        if text.len() > limits.max_line_bytes {
            return Err(too_long(&name, 1, limits));
        }
        let text = std::str::from_utf8(text).map_err(|_| IoError::Format {
            path: name.clone(),
            line: 1,
            message: "the header is not UTF-8 text".into(),
        })?;
        let columns = parse_header(&name, text, limits)?;
        Ok(CsvSource {
            name,
            file: reader.into_inner(),
            columns,
            data_start: n as u64,
            limits,
        })
    }
}

fn too_long(name: &str, line: u64, limits: CsvLimits) -> IoError {
    IoError::Format {
        path: name.to_string(),
        line,
        message: format!(
            "the line is longer than {} bytes (the limit of a line)",
            limits.max_line_bytes
        ),
    }
}

fn trim_line_end(line: &[u8]) -> &[u8] {
    let mut end = line.len();
    while end > 0 && line[end - 1].is_ascii_whitespace() {
        end -= 1;
    }
    &line[..end]
}

fn parse_header(name: &str, line: &str, limits: CsvLimits) -> Result<Vec<String>, IoError> {
    let fmt = |m: String| IoError::Format {
        path: name.to_string(),
        line: 1,
        message: m,
    };
    let count = line.split(',').count();
    if count > limits.max_columns {
        return Err(fmt(format!(
            "{count} columns, more than the limit of {}",
            limits.max_columns
        )));
    }
    let cols: Vec<String> = line.split(',').map(|s| s.trim().to_string()).collect();
    let mut seen = std::collections::HashSet::new();
    for (i, l) in cols.iter().enumerate() {
        if l.is_empty() {
            return Err(fmt(format!("column {} has an empty name", i + 1)));
        }
        if !seen.insert(l.as_str()) {
            return Err(fmt(format!("column `{l}` appears twice")));
        }
    }
    Ok(cols)
}

/// What is wrong with a row (its line is known to the caller).
enum RowError {
    /// Field count (all of the row's fields).
    Fields(usize),
    /// Column index and the field's text.
    NotANumber(usize, String),
    /// Column index and the value.
    NotFinite(usize, f64),
    /// The line is over the limit.
    TooLong,
}

/// The rows of one piece of a slice: the selected columns, row-major, and where it stopped.
struct Piece {
    values: Vec<f64>,
    /// Physical lines read (blank ones included), up to and including a bad one.
    lines: u64,
    error: Option<RowError>,
}

/// Where each column goes: `Some(k)` for the k-th selected column.
struct Selection {
    ncols: usize,
    slot: Vec<Vec<usize>>,
    nsel: usize,
}

/// Parse one row of `sel.ncols` numbers into `out` (the selected columns).
fn parse_row(line: &[u8], sel: &Selection, out: &mut [f64]) -> Result<(), RowError> {
    let blank = |c: u8| c == b' ' || c == b'\t';
    let mut pos = 0;
    let mut col = 0;
    loop {
        let start = pos;
        while pos < line.len() && blank(line[pos]) {
            pos += 1;
        }
        // A number, blanks, then a comma or the end of the line.
        let mut end = None;
        if let Ok((v, used)) = fast_float2::parse_partial::<f64, _>(&line[pos..]) {
            let mut p = pos + used;
            while p < line.len() && blank(line[p]) {
                p += 1;
            }
            if p == line.len() || line[p] == b',' {
                end = Some((v, p));
            }
        }
        if col >= sel.ncols {
            return Err(RowError::Fields(count_fields(line)));
        }
        let Some((v, p)) = end else {
            let stop = memchr::memchr(b',', &line[start..]).map_or(line.len(), |q| start + q);
            let text = String::from_utf8_lossy(&line[start..stop])
                .trim()
                .to_string();
            return Err(RowError::NotANumber(col, text));
        };
        if !v.is_finite() {
            return Err(RowError::NotFinite(col, v));
        }
        for &k in &sel.slot[col] {
            out[k] = v;
        }
        col += 1;
        if p == line.len() {
            break;
        }
        pos = p + 1;
    }
    if col != sel.ncols {
        return Err(RowError::Fields(col));
    }
    Ok(())
}

fn count_fields(line: &[u8]) -> usize {
    memchr::memchr_iter(b',', line).count() + 1
}

/// Parse the whole lines of `text` (each ending in `\n`, the last one may not).
fn parse_piece(text: &[u8], sel: &Selection, limits: CsvLimits) -> Piece {
    let mut values = Vec::with_capacity(text.len() / (8 * sel.ncols.max(1)) * sel.nsel + sel.nsel);
    let mut row = vec![0.0; sel.nsel];
    let mut lines = 0u64;
    let mut start = 0;
    while start < text.len() {
        let end = memchr::memchr(b'\n', &text[start..]).map_or(text.len(), |p| start + p + 1);
        let raw = &text[start..end];
        start = end;
        lines += 1;
        let line = trim_line_end(raw);
        if line.len() > limits.max_line_bytes {
            return Piece {
                values,
                lines,
                error: Some(RowError::TooLong),
            };
        }
        if line.is_empty() {
            continue;
        }
        if let Err(e) = parse_row(line, sel, &mut row) {
            return Piece {
                values,
                lines,
                error: Some(e),
            };
        }
        values.extend_from_slice(&row);
    }
    Piece {
        values,
        lines,
        error: None,
    }
}

/// Cut `text` into about `n` pieces at line ends.
fn cut(text: &[u8], n: usize) -> Vec<&[u8]> {
    let mut out = Vec::with_capacity(n);
    let step = text.len() / n.max(1) + 1;
    let mut start = 0;
    while start < text.len() {
        let target = (start + step).min(text.len());
        let end = match memchr::memchr(b'\n', &text[target..]) {
            Some(p) => target + p + 1,
            None => text.len(),
        };
        out.push(&text[start..end]);
        start = end;
    }
    out
}

/// Rows gathered into blocks of [`BLOCK_ROWS`] (the same blocks whatever the slices).
struct Blocks<'f> {
    nsel: usize,
    block: Vec<f64>,
    filled: usize,
    row: u64,
    first: u64,
    f: &'f mut dyn FnMut(Block<'_>) -> Result<Flow, IoError>,
}

impl Blocks<'_> {
    fn push(&mut self, values: &[f64]) -> Result<Flow, IoError> {
        for r in values.chunks_exact(self.nsel) {
            for (c, v) in r.iter().enumerate() {
                self.block[c * BLOCK_ROWS + self.filled] = *v;
            }
            self.filled += 1;
            self.row += 1;
            if self.filled == BLOCK_ROWS && self.emit()? == Flow::Stop {
                return Ok(Flow::Stop);
            }
        }
        Ok(Flow::Continue)
    }

    fn emit(&mut self) -> Result<Flow, IoError> {
        let filled = self.filled;
        if filled < BLOCK_ROWS {
            // Compact to `filled` rows per column.
            for c in 1..self.nsel {
                self.block
                    .copy_within(c * BLOCK_ROWS..c * BLOCK_ROWS + filled, c * filled);
            }
        }
        let flow = (self.f)(Block {
            first_row: self.first,
            rows: filled,
            values: &self.block[..self.nsel * filled],
        })?;
        self.first = self.row;
        self.filled = 0;
        Ok(flow)
    }
}

impl CsvSource {
    fn row_error(&self, line: u64, e: RowError) -> IoError {
        let ncols = self.columns.len();
        let message = match e {
            RowError::Fields(n) => format!("{n} fields, the header has {ncols}"),
            RowError::NotANumber(c, text) => {
                format!("column `{}`: `{text}` is not a number", self.columns[c])
            }
            RowError::NotFinite(c, v) => {
                format!(
                    "column `{}` holds {v}, not a finite number",
                    self.columns[c]
                )
            }
            RowError::TooLong => return too_long(&self.name, line, self.limits),
        };
        IoError::Format {
            path: self.name.clone(),
            line,
            message,
        }
    }
}

impl RecordSource for CsvSource {
    fn name(&self) -> &str {
        &self.name
    }

    fn columns(&self) -> &[String] {
        &self.columns
    }

    fn locate(&self, row: u64) -> String {
        format!("line {}", row + 2)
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
        let ncols = self.columns.len();
        let mut slot = vec![Vec::new(); ncols];
        for (k, &c) in columns.iter().enumerate() {
            slot[c].push(k);
        }
        let sel = Selection {
            ncols,
            slot,
            nsel: columns.len(),
        };
        let mut out = Blocks {
            nsel: columns.len(),
            block: vec![0.0; columns.len() * BLOCK_ROWS],
            filled: 0,
            row: 0,
            first: 0,
            f,
        };
        let threads = rayon::current_num_threads().max(1);
        let mut slice_len = 1usize << 16;
        let mut buf: Vec<u8> = Vec::new();
        let mut lines_before: u64 = 1;
        let mut eof = false;
        while !eof {
            // Fill the buffer to the slice length (keeping the unfinished line of the last one).
            let want = slice_len.max(buf.len() + (1 << 16));
            let more = (want - buf.len()) as u64;
            // read_to_end appends without zeroing the buffer first.
            let n = (&mut self.file)
                .take(more)
                .read_to_end(&mut buf)
                .map_err(os)?;
            if (n as u64) < more {
                eof = true;
            }
            let whole = if eof {
                buf.len()
            } else {
                match memchr::memrchr(b'\n', &buf) {
                    Some(p) => p + 1,
                    None => {
                        if buf.len() > self.limits.max_line_bytes + 2 {
                            return Err(too_long(&self.name, lines_before + 1, self.limits));
                        }
                        slice_len = slice_len.saturating_mul(2);
                        continue;
                    }
                }
            };
            let pieces = cut(
                &buf[..whole],
                if whole < (1 << 18) { 1 } else { 4 * threads },
            );
            let parsed: Vec<Piece> = if pieces.len() > 1 {
                pieces
                    .par_iter()
                    .map(|p| parse_piece(p, &sel, self.limits))
                    .collect()
            } else {
                pieces
                    .iter()
                    .map(|p| parse_piece(p, &sel, self.limits))
                    .collect()
            };
            for p in parsed {
                if out.push(&p.values)? == Flow::Stop {
                    return Ok(out.row);
                }
                if let Some(e) = p.error {
                    return Err(self.row_error(lines_before + p.lines, e));
                }
                lines_before += p.lines;
            }
            buf.drain(..whole);
            slice_len = (slice_len * 4).min(1 << 24);
        }
        if out.filled > 0 {
            out.emit()?;
        }
        Ok(out.row)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> std::path::PathBuf {
        let p = std::env::temp_dir().join(format!("ambfdi-csv-{}-{name}", std::process::id()));
        std::fs::write(&p, text).unwrap();
        p
    }

    fn read_all(p: &Path, limits: CsvLimits) -> Result<Vec<Vec<f64>>, IoError> {
        let mut src = CsvSource::open_with_limits(p, limits)?;
        let n = src.columns().len();
        let cols: Vec<usize> = (0..n).collect();
        let mut rows = Vec::new();
        src.stream(&cols, &mut |b| {
            for r in 0..b.rows {
                rows.push((0..n).map(|c| b.values[c * b.rows + r]).collect());
            }
            Ok(Flow::Continue)
        })?;
        Ok(rows)
    }

    #[test]
    fn reads_back_the_same_bits_over_slices_and_pieces() {
        let mut text = String::from("t,a,b\n");
        let mut x = 0.123_456_789_f64;
        let mut want = Vec::new();
        for k in 0..60_000 {
            x = (x * 3.7 + 0.1).fract() - 0.5;
            let row = vec![k as f64 * 1e-4, x * 1e-7, -x * 3e5];
            text += &format!("{},{:e}, {:e} \r\n", row[0], row[1], row[2]);
            if k % 1000 == 7 {
                text += "\n";
            }
            want.push(row);
        }
        let p = write("bits.csv", &text);
        let got = read_all(&p, CsvLimits::default()).unwrap();
        let _ = std::fs::remove_file(&p);
        assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(want.iter()) {
            for (a, b) in g.iter().zip(w.iter()) {
                assert_eq!(a.to_bits(), b.to_bits());
            }
        }
    }

    #[test]
    fn errors_name_the_line() {
        let mut text = String::from("t,a\n");
        for k in 0..50_000 {
            text += &format!("{k},1.5\n");
        }
        text += "\n50000,abc\n";
        let p = write("bad.csv", &text);
        let e = read_all(&p, CsvLimits::default()).unwrap_err().to_string();
        assert!(
            e.ends_with("line 50003: column `a`: `abc` is not a number"),
            "{e}"
        );
        std::fs::write(&p, "t,a\n0,1\n1,2,3\n").unwrap();
        let e = read_all(&p, CsvLimits::default()).unwrap_err().to_string();
        assert!(e.ends_with("line 3: 3 fields, the header has 2"), "{e}");
        std::fs::write(&p, "t,a\n0,inf\n").unwrap();
        let e = read_all(&p, CsvLimits::default()).unwrap_err().to_string();
        assert!(
            e.ends_with("line 2: column `a` holds inf, not a finite number"),
            "{e}"
        );
        std::fs::write(&p, "t,a\n0\n").unwrap();
        let e = read_all(&p, CsvLimits::default()).unwrap_err().to_string();
        assert!(e.ends_with("line 2: 1 fields, the header has 2"), "{e}");
        let _ = std::fs::remove_file(&p);
    }

    #[test]
    fn limits_of_columns_and_lines() {
        let limits = CsvLimits {
            max_columns: 3,
            max_line_bytes: 64,
        };
        let p = write("limits.csv", "a,b,c,d\n1,2,3,4\n");
        let e = CsvSource::open_with_limits(&p, limits)
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("line 1: 4 columns, more than the limit of 3"),
            "{e}"
        );
        std::fs::write(&p, format!("a,b\n1,2\n1,{}\n", "1".repeat(100))).unwrap();
        let e = read_all(&p, limits).unwrap_err().to_string();
        assert!(
            e.contains("line 3: the line is longer than 64 bytes"),
            "{e}"
        );
        std::fs::write(&p, format!("a,{}\n", "b".repeat(100))).unwrap();
        let e = CsvSource::open_with_limits(&p, limits)
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("line 1: the line is longer than 64 bytes"),
            "{e}"
        );
        let _ = std::fs::remove_file(&p);
    }
}
