//! Parquet records (`.parquet`), behind the cargo feature `parquet`: one numeric column per
//! channel (`t` first in the native layout), any row-group size and the usual codecs (Snappy,
//! uncompressed). Read with the arrow reader, only the selected columns; written as `f64`
//! columns, Snappy, row groups of 65536 rows.

use std::path::Path;
use std::sync::Arc;

use ::parquet::arrow::ArrowWriter;
use ::parquet::arrow::ProjectionMask;
use ::parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use ::parquet::basic::Compression;
use ::parquet::file::properties::WriterProperties;
use arrow_array::cast::AsArray;
use arrow_array::types::{
    Float32Type, Float64Type, Int8Type, Int16Type, Int32Type, Int64Type, UInt8Type, UInt16Type,
    UInt32Type, UInt64Type,
};
use arrow_array::{Array, ArrayRef, Float64Array, RecordBatch};
use arrow_schema::{DataType, Field, Schema};

use super::IoError;
use super::output::OutputFile;
use super::source::{BLOCK_ROWS, Block, Flow, RecordSource};
use super::table::stream_columns;
use super::writer::{ColumnBuffer, RecordWriter};

fn pq(path: &str, e: impl std::fmt::Display) -> IoError {
    IoError::Content {
        path: path.to_string(),
        message: format!("Parquet: {e}"),
    }
}

/// A Parquet file opened for reading.
pub struct ParquetSource {
    name: String,
    path: std::path::PathBuf,
    columns: Vec<String>,
    /// Index of each column among the file's top-level fields.
    fields: Vec<usize>,
}

fn is_numeric(d: &DataType) -> bool {
    d.is_numeric() && !matches!(d, DataType::Float16 | DataType::Decimal128(..))
}

impl ParquetSource {
    /// Open a Parquet file and read its schema; the numeric columns are the channels.
    ///
    /// # Errors
    /// [`IoError`] for a missing or unreadable file.
    pub fn open(path: &Path) -> Result<Self, IoError> {
        let name = path.display().to_string();
        let f = std::fs::File::open(path).map_err(|source| IoError::Os {
            path: name.clone(),
            source,
        })?;
        let b = ParquetRecordBatchReaderBuilder::try_new(f).map_err(|e| pq(&name, e))?;
        let mut columns = Vec::new();
        let mut fields = Vec::new();
        for (i, fd) in b.schema().fields().iter().enumerate() {
            if is_numeric(fd.data_type()) {
                columns.push(fd.name().clone());
                fields.push(i);
            }
        }
        if let Some(i) = columns.iter().position(|c| c == "t") {
            let (c, f) = (columns.remove(i), fields.remove(i));
            columns.insert(0, c);
            fields.insert(0, f);
        }
        Ok(ParquetSource {
            name,
            path: path.to_path_buf(),
            columns,
            fields,
        })
    }
}

/// The values of a numeric arrow array as f64; `None` when it has nulls.
fn as_f64(a: &ArrayRef) -> Option<Vec<f64>> {
    if a.null_count() > 0 {
        return None;
    }
    macro_rules! prim {
        ($t:ty) => {
            a.as_primitive::<$t>()
                .values()
                .iter()
                .map(|&v| v as f64)
                .collect()
        };
    }
    Some(match a.data_type() {
        DataType::Float64 => a.as_primitive::<Float64Type>().values().to_vec(),
        DataType::Float32 => prim!(Float32Type),
        DataType::Int8 => prim!(Int8Type),
        DataType::Int16 => prim!(Int16Type),
        DataType::Int32 => prim!(Int32Type),
        DataType::Int64 => prim!(Int64Type),
        DataType::UInt8 => prim!(UInt8Type),
        DataType::UInt16 => prim!(UInt16Type),
        DataType::UInt32 => prim!(UInt32Type),
        DataType::UInt64 => prim!(UInt64Type),
        _ => return None,
    })
}

impl RecordSource for ParquetSource {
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
        let file = std::fs::File::open(&self.path).map_err(|source| IoError::Os {
            path: name.clone(),
            source,
        })?;
        let b = ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| pq(&name, e))?;
        let mut wanted: Vec<usize> = columns.iter().map(|&c| self.fields[c]).collect();
        wanted.sort_unstable();
        wanted.dedup();
        let mask = ProjectionMask::roots(b.parquet_schema(), wanted.iter().copied());
        let reader = b
            .with_projection(mask)
            .with_batch_size(BLOCK_ROWS * 16)
            .build()
            .map_err(|e| pq(&name, e))?;
        let names: Vec<&str> = columns.iter().map(|&c| self.columns[c].as_str()).collect();
        let mut row: u64 = 0;
        for batch in reader {
            let batch = batch.map_err(|e| pq(&name, e))?;
            let mut data = Vec::with_capacity(columns.len());
            for &c in columns {
                let pos = wanted
                    .iter()
                    .position(|&w| w == self.fields[c])
                    .unwrap_or(0);
                let v = as_f64(batch.column(pos)).ok_or_else(|| {
                    pq(
                        &name,
                        format!("column `{}` has missing (null) values", self.columns[c]),
                    )
                })?;
                data.push(v);
            }
            let slices: Vec<&[f64]> = data.iter().map(Vec::as_slice).collect();
            let mut stop = false;
            let first = row;
            stream_columns(&name, &names, &slices, batch.num_rows(), &mut |blk| {
                let flow = f(Block {
                    first_row: first + blk.first_row,
                    ..blk
                })?;
                stop = flow == Flow::Stop;
                Ok(flow)
            })
            .map_err(|e| match e {
                IoError::Content { path, message } => IoError::Content {
                    path,
                    message: shift_row(&message, first),
                },
                other => other,
            })?;
            row += batch.num_rows() as u64;
            if stop {
                break;
            }
        }
        Ok(row)
    }
}

/// `row N` in a batch's message as the file's row.
fn shift_row(message: &str, first: u64) -> String {
    if let Some(i) = message.find(", row ") {
        let rest = &message[i + 6..];
        let end = rest.find(':').unwrap_or(rest.len());
        if let Ok(n) = rest[..end].parse::<u64>() {
            return format!("{}, row {}{}", &message[..i], n + first, &rest[end..]);
        }
    }
    message.to_string()
}

/// Write named columns as a Parquet file (f64 columns, Snappy).
///
/// # Errors
/// [`IoError`] naming the file.
pub fn write_parquet(path: &Path, columns: &[(&str, &[f64])]) -> Result<(), IoError> {
    let name = path.display().to_string();
    let schema = Arc::new(Schema::new(
        columns
            .iter()
            .map(|(n, _)| Field::new(*n, DataType::Float64, false))
            .collect::<Vec<_>>(),
    ));
    let props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_max_row_group_row_count(Some(65536))
        .build();
    let mut out = OutputFile::create(path)?;
    {
        let mut w = ArrowWriter::try_new(out.writer()?, schema.clone(), Some(props))
            .map_err(|e| pq(&name, e))?;
        let rows = columns.first().map_or(0, |c| c.1.len());
        let step = 65536;
        let mut first = 0;
        while first < rows {
            let len = step.min(rows - first);
            let arrays: Vec<ArrayRef> = columns
                .iter()
                .map(|(_, d)| {
                    Arc::new(Float64Array::from(d[first..first + len].to_vec())) as ArrayRef
                })
                .collect();
            let batch = RecordBatch::try_new(schema.clone(), arrays).map_err(|e| pq(&name, e))?;
            w.write(&batch).map_err(|e| pq(&name, e))?;
            first += len;
        }
        w.close().map_err(|e| pq(&name, e))?;
    }
    out.commit()
}

/// A Parquet record writer: samples are kept in memory and written by [`RecordWriter::finish`].
pub struct ParquetWriter {
    path: std::path::PathBuf,
    buffer: ColumnBuffer,
}

impl ParquetWriter {
    /// A writer of `path` for the channels `labels`.
    pub fn create(path: &Path, labels: &[String]) -> Self {
        ParquetWriter {
            path: path.to_path_buf(),
            buffer: ColumnBuffer::new(labels),
        }
    }
}

super::writer::buffered_sink!(ParquetWriter);

impl RecordWriter for ParquetWriter {
    fn finish(self: Box<Self>) -> Result<(), IoError> {
        write_parquet(&self.path, &self.buffer.named())
    }
}
