//! Records held in memory: [`MemorySource`], a [`RecordSource`] over named columns (a Python
//! dict of arrays, a data frame, a test), read for a detector by
//! [`Record::from_source`](super::Record::from_source) as [`Record::read`](super::Record::read)
//! reads a file.

use super::IoError;
use super::source::{Block, Flow, RecordSource};
use super::table::stream_columns;

/// Named columns of equal length, in memory.
#[derive(Debug, Clone)]
pub struct MemorySource {
    name: String,
    columns: Vec<String>,
    data: Vec<Vec<f64>>,
}

impl MemorySource {
    /// Columns `(name, values)`, in that order; `name` names the whole record in messages.
    ///
    /// # Errors
    /// [`IoError::Content`] for no column, an empty or repeated column name, or columns of
    /// different lengths.
    pub fn new(name: &str, columns: Vec<(String, Vec<f64>)>) -> Result<Self, IoError> {
        let bad = |message: String| IoError::Content {
            path: name.to_string(),
            message,
        };
        if columns.is_empty() {
            return Err(bad("the record has no column".into()));
        }
        let rows = columns[0].1.len();
        let mut names: Vec<String> = Vec::with_capacity(columns.len());
        let mut data = Vec::with_capacity(columns.len());
        for (n, v) in columns {
            if n.trim().is_empty() {
                return Err(bad(format!("column {} has an empty name", names.len() + 1)));
            }
            if names.contains(&n) {
                return Err(bad(format!("column `{n}` appears twice")));
            }
            if v.len() != rows {
                return Err(bad(format!(
                    "column `{n}` has {} values, column `{}` has {rows}",
                    v.len(),
                    names.first().map(String::as_str).unwrap_or(&n)
                )));
            }
            names.push(n);
            data.push(v);
        }
        Ok(MemorySource {
            name: name.to_string(),
            columns: names,
            data,
        })
    }

    /// Rows (values per column).
    pub fn rows(&self) -> usize {
        self.data.first().map_or(0, Vec::len)
    }
}

impl RecordSource for MemorySource {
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
        let names: Vec<&str> = columns.iter().map(|&c| self.columns[c].as_str()).collect();
        let data: Vec<&[f64]> = columns.iter().map(|&c| self.data[c].as_slice()).collect();
        stream_columns(&self.name, &names, &data, self.rows(), f)
    }
}
