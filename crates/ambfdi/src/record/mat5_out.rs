//! Writing records as level-5 MAT-files (uncompressed, little-endian): one `double` column
//! vector per channel, `t` first, named by the channel labels, as `load` in MATLAB and
//! `scipy.io.loadmat` read them.

use std::path::Path;

use super::IoError;
use super::output::OutputFile;
use super::writer::{ColumnBuffer, RecordWriter};

/// The bytes of one `double` column-vector variable.
fn variable(name: &str, data: &[f64]) -> Result<Vec<u8>, String> {
    let rows = i32::try_from(data.len()).map_err(|_| {
        format!(
            "`{name}`: {} samples are too many for a v5 MAT-file",
            data.len()
        )
    })?;
    let mut body: Vec<u8> = Vec::with_capacity(64 + name.len() + 8 * data.len());
    let tag = |b: &mut Vec<u8>, ty: u32, n: usize| {
        b.extend_from_slice(&ty.to_le_bytes());
        b.extend_from_slice(&(n as u32).to_le_bytes());
    };
    // Array flags: class double (6).
    tag(&mut body, 6, 8);
    body.extend_from_slice(&6u32.to_le_bytes());
    body.extend_from_slice(&0u32.to_le_bytes());
    // Dimensions: rows x 1.
    tag(&mut body, 5, 8);
    body.extend_from_slice(&rows.to_le_bytes());
    body.extend_from_slice(&1i32.to_le_bytes());
    // Name, padded to 8 bytes.
    tag(&mut body, 1, name.len());
    body.extend_from_slice(name.as_bytes());
    body.resize(body.len() + (8 - name.len() % 8) % 8, 0);
    // Real part.
    let bytes = 8 * data.len();
    if bytes > (u32::MAX as usize) - 1024 {
        return Err(format!(
            "`{name}`: {} samples exceed the 4 GiB of a v5 MAT-file variable (write .h5 or a v7.3 .mat)",
            data.len()
        ));
    }
    tag(&mut body, 9, bytes);
    for v in data {
        body.extend_from_slice(&v.to_le_bytes());
    }
    let mut out = Vec::with_capacity(8 + body.len());
    tag(&mut out, 14, body.len());
    out.extend_from_slice(&body);
    Ok(out)
}

/// The 128-byte header of a little-endian level-5 MAT-file (no date, so that equal records make
/// equal files).
fn header() -> [u8; 128] {
    let mut h = [b' '; 128];
    let text = b"MATLAB 5.0 MAT-file, Platform: ambfdi, written by ambfdi";
    h[..text.len()].copy_from_slice(text);
    h[116..124].fill(0);
    h[124..126].copy_from_slice(&0x0100u16.to_le_bytes());
    h[126..128].copy_from_slice(b"IM");
    h
}

/// Write named columns as a level-5 MAT-file through an [`OutputFile`].
///
/// # Errors
/// [`IoError`] naming the file: a variable name MATLAB does not accept, too many samples, or an
/// operating-system error.
pub fn write_mat5(path: &Path, columns: &[(&str, &[f64])]) -> Result<(), IoError> {
    let bad = |message: String| IoError::Content {
        path: path.display().to_string(),
        message,
    };
    let mut out = OutputFile::create(path)?;
    out.write_all(&header())?;
    for (name, data) in columns {
        let ok = name.len() <= 63
            && name.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
            && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !ok {
            return Err(bad(format!(
                "`{name}` is not a MATLAB variable name (letters, digits and _, starting with a letter, at most 63)"
            )));
        }
        out.write_all(&variable(name, data).map_err(bad)?)?;
    }
    out.commit()
}

/// A level-5 MAT-file record writer: samples are kept in memory and written by
/// [`RecordWriter::finish`].
pub struct Mat5Writer {
    path: std::path::PathBuf,
    buffer: ColumnBuffer,
}

impl Mat5Writer {
    /// A writer of `path` for the channels `labels`.
    pub fn create(path: &Path, labels: &[String]) -> Self {
        Mat5Writer {
            path: path.to_path_buf(),
            buffer: ColumnBuffer::new(labels),
        }
    }
}

super::writer::buffered_sink!(Mat5Writer);

impl RecordWriter for Mat5Writer {
    fn finish(self: Box<Self>) -> Result<(), IoError> {
        write_mat5(&self.path, &self.buffer.named())
    }
}

#[cfg(test)]
mod tests {
    use super::super::mat5::Mat5Source;
    use super::super::source::RecordSource;
    use super::*;

    #[test]
    fn a_written_file_reads_back() {
        let dir = std::env::temp_dir().join(format!("ambfdi-mat5-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.mat");
        let t: Vec<f64> = (0..5).map(|k| k as f64 * 0.1).collect();
        let z: Vec<f64> = (0..5).map(|k| (k * k) as f64).collect();
        write_mat5(&p, &[("t", &t), ("xc3_z1", &z)]).unwrap();
        let mut s = Mat5Source::open(&p).unwrap();
        assert_eq!(s.columns(), ["t", "xc3_z1"]);
        let mut got = Vec::new();
        s.stream(&[1, 0], &mut |b| {
            got.extend_from_slice(b.values);
            Ok(super::super::source::Flow::Continue)
        })
        .unwrap();
        assert_eq!(&got[..5], z.as_slice());
        assert_eq!(&got[5..], t.as_slice());
        assert!(write_mat5(&p, &[("1x", &t)]).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
