//! Writing records as HDF5 files (one 1-D `f64` dataset per channel, `t` first, and a root
//! attribute `channels` with the order) and as MATLAB v7.3 MAT-files (one `double` column vector
//! per channel), with the pure-Rust `hdf5-pure`, through an [`OutputFile`].

use std::path::{Path, PathBuf};

use hdf5_pure::mat::{MatBuilder, Options};
use hdf5_pure::{AttrValue, FileBuilder};

use super::IoError;
use super::output::OutputFile;
use super::writer::{ColumnBuffer, RecordWriter};

fn failed(path: &Path, e: impl std::fmt::Display) -> IoError {
    IoError::Content {
        path: path.display().to_string(),
        message: format!("HDF5: {e}"),
    }
}

/// Write named columns as an HDF5 file.
///
/// # Errors
/// [`IoError`] naming the file.
pub fn write_hdf5(path: &Path, columns: &[(&str, &[f64])]) -> Result<(), IoError> {
    let mut b = FileBuilder::new();
    for (name, data) in columns {
        b.create_dataset(name).with_f64_data(data);
    }
    b.set_attr(
        "channels",
        AttrValue::VarLenStringArray(columns.iter().map(|(n, _)| n.to_string()).collect()),
    );
    let mut out = OutputFile::create(path)?;
    b.finish_to(out.writer()?).map_err(|e| failed(path, e))?;
    out.commit()
}

/// Write named columns as a MATLAB v7.3 MAT-file (column vectors).
///
/// # Errors
/// [`IoError`] naming the file.
pub fn write_mat73(path: &Path, columns: &[(&str, &[f64])]) -> Result<(), IoError> {
    let mut b = MatBuilder::new(Options::default());
    for (name, data) in columns {
        b.write_f64(name, &[data.len(), 1], data)
            .map_err(|e| failed(path, e))?;
    }
    let mut out = OutputFile::create(path)?;
    b.finish_to(out.writer()?).map_err(|e| failed(path, e))?;
    out.commit()
}

/// Which HDF5 flavour a writer writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hdf5Flavour {
    /// Plain HDF5 (`.h5`).
    Plain,
    /// MATLAB v7.3 (`.mat`).
    Mat73,
}

/// An HDF5 or v7.3 MAT-file record writer: samples are kept in memory and written by
/// [`RecordWriter::finish`].
pub struct Hdf5Writer {
    path: PathBuf,
    flavour: Hdf5Flavour,
    buffer: ColumnBuffer,
}

impl Hdf5Writer {
    /// A writer of `path` for the channels `labels`.
    pub fn create(path: &Path, labels: &[String], flavour: Hdf5Flavour) -> Self {
        Hdf5Writer {
            path: path.to_path_buf(),
            flavour,
            buffer: ColumnBuffer::new(labels),
        }
    }
}

super::writer::buffered_sink!(Hdf5Writer);

impl RecordWriter for Hdf5Writer {
    fn finish(self: Box<Self>) -> Result<(), IoError> {
        let cols = self.buffer.named();
        match self.flavour {
            Hdf5Flavour::Plain => write_hdf5(&self.path, &cols),
            Hdf5Flavour::Mat73 => write_mat73(&self.path, &cols),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::hdf5::Hdf5Source;
    use super::super::source::{Flow, RecordSource};
    use super::*;

    fn read_all(p: &Path) -> (Vec<String>, Vec<f64>) {
        let mut s = Hdf5Source::open(p).unwrap();
        let cols = s.columns().to_vec();
        let idx: Vec<usize> = (0..cols.len()).collect();
        let mut got = Vec::new();
        s.stream(&idx, &mut |b| {
            got.extend_from_slice(b.values);
            Ok(Flow::Continue)
        })
        .unwrap();
        (cols, got)
    }

    #[test]
    fn written_files_read_back() {
        let dir = std::env::temp_dir().join(format!("ambfdi-h5-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let t: Vec<f64> = (0..6).map(|k| k as f64 * 0.5).collect();
        let z: Vec<f64> = (0..6).map(|k| -(k as f64)).collect();
        let a: Vec<f64> = (0..6).map(|k| (k * 3) as f64).collect();
        for (file, mat) in [("a.h5", false), ("a.mat", true)] {
            let p = dir.join(file);
            let cols: [(&str, &[f64]); 3] = [("t", &t), ("z1", &z), ("a", &a)];
            if mat {
                write_mat73(&p, &cols).unwrap();
                assert!(super::super::mat5::is_mat73(&p));
            } else {
                write_hdf5(&p, &cols).unwrap();
            }
            let (names, values) = read_all(&p);
            assert_eq!(names, ["t", "z1", "a"], "{file}");
            assert_eq!(&values[6..12], z.as_slice());
            assert_eq!(&values[12..], a.as_slice());
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
