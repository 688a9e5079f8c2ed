//! Output files written whole or not at all: bytes go to a temporary file beside the target,
//! which replaces the target only when complete; dropped unfinished, the temporary is removed.
//! Every writer of the tool (records, detectors, reports) goes through [`OutputFile`].

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use super::IoError;

fn os(path: &Path, source: std::io::Error) -> IoError {
    IoError::Os {
        path: path.display().to_string(),
        source,
    }
}

fn partial_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    path.with_file_name(format!(".{name}.partial"))
}

/// A file being written: a buffered writer to a temporary file, moved into place by
/// [`OutputFile::commit`].
pub struct OutputFile {
    w: Option<BufWriter<File>>,
    tmp: PathBuf,
    path: PathBuf,
}

impl OutputFile {
    /// Start writing `path`.
    ///
    /// # Errors
    /// [`IoError::Os`] naming the file.
    pub fn create(path: &Path) -> Result<Self, IoError> {
        let tmp = partial_path(path);
        let f = File::create(&tmp).map_err(|e| os(&tmp, e))?;
        Ok(OutputFile {
            w: Some(BufWriter::with_capacity(1 << 20, f)),
            tmp,
            path: path.to_path_buf(),
        })
    }

    /// The target's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The writer.
    ///
    /// # Errors
    /// [`IoError::Os`] when the file was already committed.
    pub fn writer(&mut self) -> Result<&mut BufWriter<File>, IoError> {
        let tmp = self.tmp.clone();
        self.w.as_mut().ok_or_else(|| {
            os(
                &tmp,
                std::io::Error::other("the output file was already committed"),
            )
        })
    }

    /// Write bytes, naming the target in an error.
    ///
    /// # Errors
    /// [`IoError::Os`].
    pub fn write_all(&mut self, bytes: &[u8]) -> Result<(), IoError> {
        let path = self.path.clone();
        self.writer()?.write_all(bytes).map_err(|e| os(&path, e))
    }

    /// Flush, sync and move the file into place.
    ///
    /// # Errors
    /// [`IoError::Os`] naming the file; the temporary is removed.
    pub fn commit(mut self) -> Result<(), IoError> {
        let res = (|| {
            if let Some(mut w) = self.w.take() {
                w.flush().map_err(|e| os(&self.path, e))?;
                let f = w.into_inner().map_err(|e| os(&self.path, e.into_error()))?;
                f.sync_all().map_err(|e| os(&self.path, e))?;
            }
            std::fs::rename(&self.tmp, &self.path).map_err(|e| os(&self.path, e))
        })();
        if res.is_err() {
            let _ = std::fs::remove_file(&self.tmp);
        }
        res
    }
}

impl Drop for OutputFile {
    fn drop(&mut self) {
        // Not committed: remove the partial file.
        if self.w.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Write bytes as a whole file: a failure never leaves a partial output file.
///
/// # Errors
/// [`IoError::Os`] naming the file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    let mut f = OutputFile::create(path)?;
    f.write_all(bytes)?;
    f.commit()
}
