//! CSV records: a header of column names, then rows of numbers separated by commas. Streams the
//! selected columns in blocks; every field is checked (a number, finite) and every row must have
//! the header's length.

use std::fs::File;
use std::io::{BufRead, BufReader, Seek, SeekFrom};
use std::path::Path;

use super::IoError;
use super::source::{BLOCK_ROWS, Block, Flow, RecordSource};

/// A CSV file opened for reading.
pub struct CsvSource {
    name: String,
    reader: BufReader<File>,
    columns: Vec<String>,
    /// Byte offset of the first data line.
    data_start: u64,
}

impl CsvSource {
    /// Open a CSV file and read its header.
    ///
    /// # Errors
    /// [`IoError`] for a missing file, an empty file or a bad header (an empty or repeated name).
    pub fn open(path: &Path) -> Result<Self, IoError> {
        let name = path.display().to_string();
        let os = |source| IoError::Os {
            path: name.clone(),
            source,
        };
        let f = File::open(path).map_err(os)?;
        let mut reader = BufReader::with_capacity(1 << 20, f);
        let mut line = String::new();
        let n = reader.read_line(&mut line).map_err(os)?;
        if n == 0 {
            return Err(IoError::Format {
                path: name,
                line: 1,
                message: "the file is empty (expected a header of column names)".into(),
            });
        }
        let columns = parse_header(&name, &line)?;
        Ok(CsvSource {
            name,
            reader,
            columns,
            data_start: n as u64,
        })
    }
}

fn parse_header(name: &str, line: &str) -> Result<Vec<String>, IoError> {
    let fmt = |m: String| IoError::Format {
        path: name.to_string(),
        line: 1,
        message: m,
    };
    let cols: Vec<String> = line
        .trim_end()
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    for (i, l) in cols.iter().enumerate() {
        if l.is_empty() {
            return Err(fmt(format!("column {} has an empty name", i + 1)));
        }
        if cols[..i].contains(l) {
            return Err(fmt(format!("column `{l}` appears twice")));
        }
    }
    Ok(cols)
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
        self.reader
            .seek(SeekFrom::Start(self.data_start))
            .map_err(os)?;
        let fmt = |line: u64, message: String| IoError::Format {
            path: name.clone(),
            line,
            message,
        };
        let ncols = self.columns.len();
        let nsel = columns.len();
        let mut values = vec![0.0; ncols];
        let mut block = vec![0.0; nsel * BLOCK_ROWS];
        let mut filled = 0usize;
        let mut row: u64 = 0;
        let mut first: u64 = 0;
        let mut lineno: u64 = 1;
        let mut line = String::new();
        let emit = |block: &mut Vec<f64>,
                    filled: usize,
                    first: u64,
                    f: &mut dyn FnMut(Block<'_>) -> Result<Flow, IoError>|
         -> Result<Flow, IoError> {
            if filled < BLOCK_ROWS {
                // Compact to `filled` rows per column.
                for c in 1..nsel {
                    block.copy_within(c * BLOCK_ROWS..c * BLOCK_ROWS + filled, c * filled);
                }
            }
            f(Block {
                first_row: first,
                rows: filled,
                values: &block[..nsel * filled],
            })
        };
        loop {
            line.clear();
            if self.reader.read_line(&mut line).map_err(os)? == 0 {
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
                let v: f64 = field.trim().parse().map_err(|_| {
                    fmt(
                        lineno,
                        format!(
                            "column `{}`: `{}` is not a number",
                            self.columns[i],
                            field.trim()
                        ),
                    )
                })?;
                if !v.is_finite() {
                    return Err(fmt(
                        lineno,
                        format!(
                            "column `{}` holds {v}, not a finite number",
                            self.columns[i]
                        ),
                    ));
                }
                values[i] = v;
                n += 1;
            }
            if n != ncols {
                return Err(fmt(lineno, format!("{n} fields, the header has {ncols}")));
            }
            for (c, &col) in columns.iter().enumerate() {
                block[c * BLOCK_ROWS + filled] = values[col];
            }
            filled += 1;
            row += 1;
            if filled == BLOCK_ROWS {
                let flow = emit(&mut block, filled, first, f)?;
                first = row;
                filled = 0;
                if flow == Flow::Stop {
                    return Ok(row);
                }
            }
        }
        if filled > 0 {
            emit(&mut block, filled, first, f)?;
        }
        Ok(row)
    }
}
