//! Columns held whole in memory, handed out in blocks: the streaming half of every record format
//! that is read column by column (in memory, MATLAB, HDF5).

use super::IoError;
use super::source::{BLOCK_ROWS, Block, Flow};

/// Stream `rows` rows of the columns `data` (named `names`, for messages) in blocks of
/// [`BLOCK_ROWS`], checking that every value is finite.
///
/// # Errors
/// [`IoError::Content`] naming the file, column and row of a non-finite value; errors from `f`.
pub(crate) fn stream_columns(
    file: &str,
    names: &[&str],
    data: &[&[f64]],
    rows: usize,
    f: &mut dyn FnMut(Block<'_>) -> Result<Flow, IoError>,
) -> Result<u64, IoError> {
    let n = data.len();
    let mut block = vec![0.0; n * BLOCK_ROWS.min(rows.max(1))];
    let mut first = 0usize;
    while first < rows {
        let len = BLOCK_ROWS.min(rows - first);
        for (c, col) in data.iter().enumerate() {
            let src = &col[first..first + len];
            if let Some(r) = src.iter().position(|v| !v.is_finite()) {
                return Err(IoError::Content {
                    path: file.to_string(),
                    message: format!(
                        "column `{}`, row {}: {} is not a finite number",
                        names[c],
                        first + r + 1,
                        src[r]
                    ),
                });
            }
            block[c * len..(c + 1) * len].copy_from_slice(src);
        }
        let flow = f(Block {
            first_row: first as u64,
            rows: len,
            values: &block[..n * len],
        })?;
        first += len;
        if flow == Flow::Stop {
            break;
        }
    }
    Ok(first as u64)
}
