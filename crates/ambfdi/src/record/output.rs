//! Output files written whole or not at all: bytes go to a temporary file beside the target,
//! which replaces the target only when complete; dropped unfinished, the temporary is removed.
//! Every writer of the tool (records, detectors, reports) goes through [`OutputFile`].
//!
//! What an output may replace: only a regular file, or nothing. A symbolic link, a directory, a
//! device node (`/dev/null`), a FIFO or a socket at the target is refused with an error naming the
//! path, and left as it is. The path `-` is standard output (a stream: written as it comes).
//!
//! The temporary file is `.NAME.PID-N.partial` in the target's folder, created exclusively
//! (`O_CREAT | O_EXCL` through [`std::fs::OpenOptions::create_new`], which also refuses to follow
//! a symbolic link planted at that name), so two writers of one target never share it: each
//! renames its own complete file over the target, and the target is always one whole result.
//! Every live temporary is in a process-wide registry: [`remove_pending`] removes them (the
//! command line calls it when it receives SIGINT, SIGTERM or SIGHUP). A temporary left by a
//! process killed outright (SIGKILL) is removed by the next write of the same target, once no
//! process of that id runs (Linux; elsewhere it stays).
//!
//! Residual race, stated honestly: the target's type is checked with `symlink_metadata` when the
//! file is created and again just before the rename, but a link or device planted between that
//! last check and the `rename` would still be replaced by the rename (the link itself, never what
//! it points to: `rename` does not follow links). Closing that window needs `renameat2` with
//! `RENAME_NOREPLACE`/`RENAME_EXCHANGE`, which the standard library does not offer; the library
//! keeps free of `libc`.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use super::IoError;

fn os(path: &Path, source: std::io::Error) -> IoError {
    IoError::Os {
        path: if is_stdout(path) {
            "standard output".into()
        } else {
            path.display().to_string()
        },
        source,
    }
}

fn refused(path: &Path, message: String) -> IoError {
    IoError::Content {
        path: path.display().to_string(),
        message,
    }
}

/// The live temporaries of this process, and whether the process is closing (then no new one
/// is created).
struct Registry {
    files: Vec<PathBuf>,
    closing: bool,
}

static PENDING: Mutex<Registry> = Mutex::new(Registry {
    files: Vec::new(),
    closing: false,
});

static COUNTER: AtomicU64 = AtomicU64::new(0);

fn registry() -> std::sync::MutexGuard<'static, Registry> {
    PENDING.lock().unwrap_or_else(|p| p.into_inner())
}

/// Remove every temporary file this process is writing, and refuse new ones from then on.
/// Returns how many were removed. For a signal handler's thread (not the handler itself: it
/// takes a lock) just before the process ends.
pub fn remove_pending() -> usize {
    let mut r = registry();
    r.closing = true;
    let mut n = 0;
    for f in r.files.drain(..) {
        if std::fs::remove_file(&f).is_ok() {
            n += 1;
        }
    }
    n
}

/// The temporaries this process is writing now.
pub fn pending() -> Vec<PathBuf> {
    registry().files.clone()
}

fn unregister(tmp: &Path) {
    registry().files.retain(|f| f != tmp);
}

/// Whether `path` names standard output (`-`).
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// What is at a path, in words, when it is not a regular file an output may replace.
fn not_replaceable(path: &Path) -> Result<Option<&'static str>, IoError> {
    let m = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(os(path, e)),
    };
    let t = m.file_type();
    if t.is_file() {
        return Ok(None);
    }
    if t.is_symlink() {
        return Ok(Some("a symbolic link"));
    }
    if t.is_dir() {
        return Ok(Some("a directory"));
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_char_device() || t.is_block_device() {
            return Ok(Some("a device"));
        }
        if t.is_fifo() {
            return Ok(Some("a FIFO (named pipe)"));
        }
        if t.is_socket() {
            return Ok(Some("a socket"));
        }
    }
    Ok(Some("not a regular file"))
}

/// Refuse a target that is not a regular file (or absent).
fn check_target(path: &Path) -> Result<(), IoError> {
    if let Some(what) = not_replaceable(path)? {
        return Err(refused(
            path,
            format!(
                "is {what}; an output replaces only a regular file, and this one is left untouched (write to a regular file, or to `-` for standard output where the format allows)"
            ),
        ));
    }
    Ok(())
}

/// The folder of a target (`.` for a bare name).
fn folder(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into())
}

/// Remove temporaries of `name` left in `dir` by processes that no longer run (Linux: by their
/// `/proc` entry).
fn remove_stale(dir: &Path, name: &str) {
    if !cfg!(target_os = "linux") {
        return;
    }
    let prefix = format!(".{name}.");
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let fname = e.file_name().to_string_lossy().into_owned();
        let Some(rest) = fname
            .strip_prefix(&prefix)
            .and_then(|r| r.strip_suffix(".partial"))
        else {
            continue;
        };
        let Some((pid, n)) = rest.split_once('-') else {
            continue;
        };
        let (Ok(pid), Ok(_)) = (pid.parse::<u32>(), n.parse::<u64>()) else {
            continue;
        };
        let is_file = e.file_type().map(|t| t.is_file()).unwrap_or(false);
        if is_file && pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// Create this process's own temporary for `path`, exclusively, and register it.
fn create_temporary(path: &Path) -> Result<(File, PathBuf), IoError> {
    let dir = folder(path);
    let name = file_name(path);
    match std::fs::metadata(&dir) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            return Err(refused(
                path,
                format!("{} is not a directory", dir.display()),
            ));
        }
        Err(e) => {
            return Err(refused(
                path,
                format!("cannot write into the folder {}: {e}", dir.display()),
            ));
        }
    }
    remove_stale(&dir, &name);
    for _ in 0..1000 {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(".{name}.{}-{n}.partial", std::process::id()));
        // The lock is held from creation to registration, so that `remove_pending` never misses
        // a temporary that exists.
        let mut r = registry();
        if r.closing {
            return Err(refused(path, "not written: the program is stopping".into()));
        }
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(f) => {
                r.files.push(tmp.clone());
                return Ok((f, tmp));
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(os(path, e)),
        }
    }
    Err(refused(
        path,
        "cannot create a temporary file beside it: every name is taken".into(),
    ))
}

/// Where the bytes go.
enum Sink {
    File(File),
    Stdout(std::io::Stdout),
}

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self {
            Sink::File(f) => f.write(buf),
            Sink::Stdout(s) => s.write(buf),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match self {
            Sink::File(f) => f.flush(),
            Sink::Stdout(s) => s.flush(),
        }
    }
}

/// A file being written: a buffered writer to a temporary file, moved into place by
/// [`OutputFile::commit`]; or standard output for the path `-`.
pub struct OutputFile {
    w: Option<BufWriter<Sink>>,
    /// The temporary; `None` for standard output.
    tmp: Option<PathBuf>,
    path: PathBuf,
}

impl OutputFile {
    /// Start writing `path` (`-`: standard output).
    ///
    /// # Errors
    /// [`IoError::Content`] naming the path when it is a symbolic link, a directory, a device, a
    /// FIFO or a socket, or its folder does not exist; [`IoError::Os`] naming the path.
    pub fn create(path: &Path) -> Result<Self, IoError> {
        if is_stdout(path) {
            return Ok(OutputFile {
                w: Some(BufWriter::with_capacity(
                    1 << 16,
                    Sink::Stdout(std::io::stdout()),
                )),
                tmp: None,
                path: path.to_path_buf(),
            });
        }
        check_target(path)?;
        let (f, tmp) = create_temporary(path)?;
        // Keep the permissions of the file replaced.
        if let Ok(m) = std::fs::metadata(path)
            && m.is_file()
        {
            let _ = f.set_permissions(m.permissions());
        }
        Ok(OutputFile {
            w: Some(BufWriter::with_capacity(1 << 20, Sink::File(f))),
            tmp: Some(tmp),
            path: path.to_path_buf(),
        })
    }

    /// The target's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The target for messages: its path, or `standard output`.
    pub fn name(&self) -> String {
        if self.tmp.is_none() {
            "standard output".into()
        } else {
            self.path.display().to_string()
        }
    }

    /// The writer.
    ///
    /// # Errors
    /// [`IoError::Os`] when the file was already committed.
    pub fn writer(&mut self) -> Result<&mut (dyn Write + Send), IoError> {
        match self.w.as_mut() {
            Some(w) => Ok(w),
            None => Err(os(
                &self.path,
                std::io::Error::other("the output file was already committed"),
            )),
        }
    }

    /// Move the write position of a file (flushing what is buffered first).
    ///
    /// # Errors
    /// [`IoError::Content`] for standard output, which cannot seek; [`IoError::Os`].
    pub fn seek(&mut self, to: std::io::SeekFrom) -> Result<(), IoError> {
        use std::io::Seek;
        let path = self.path.clone();
        let w = self.w.as_mut().ok_or_else(|| {
            os(
                &path,
                std::io::Error::other("the output file was already committed"),
            )
        })?;
        w.flush().map_err(|e| os(&path, e))?;
        match w.get_mut() {
            Sink::File(f) => f.seek(to).map(|_| ()).map_err(|e| os(&path, e)),
            Sink::Stdout(_) => Err(IoError::Content {
                path: "standard output".into(),
                message: "this format cannot be streamed (its header is written last); give a file"
                    .into(),
            }),
        }
    }

    /// Write bytes, naming the target in an error.
    ///
    /// # Errors
    /// [`IoError::Os`].
    pub fn write_all(&mut self, bytes: &[u8]) -> Result<(), IoError> {
        let path = self.path.clone();
        self.writer()?.write_all(bytes).map_err(|e| os(&path, e))
    }

    /// Flush, sync and move the file into place (flush standard output).
    ///
    /// # Errors
    /// [`IoError::Os`] naming the target; [`IoError::Content`] when the target became something
    /// other than a regular file meanwhile. The temporary is removed.
    pub fn commit(mut self) -> Result<(), IoError> {
        let res = self.finish();
        if let Some(tmp) = self.tmp.take() {
            if res.is_err() {
                let _ = std::fs::remove_file(&tmp);
            }
            unregister(&tmp);
        }
        res
    }

    fn finish(&mut self) -> Result<(), IoError> {
        let Some(mut w) = self.w.take() else {
            return Ok(());
        };
        w.flush().map_err(|e| os(&self.path, e))?;
        let sink = w.into_inner().map_err(|e| os(&self.path, e.into_error()))?;
        let Sink::File(f) = sink else {
            return Ok(());
        };
        f.sync_all().map_err(|e| os(&self.path, e))?;
        drop(f);
        check_target(&self.path)?;
        let tmp = self.tmp.as_ref().expect("a file output has a temporary");
        std::fs::rename(tmp, &self.path).map_err(|e| os(&self.path, e))
    }
}

impl Drop for OutputFile {
    fn drop(&mut self) {
        // Not committed: remove the temporary.
        if let Some(tmp) = self.tmp.take() {
            let _ = std::fs::remove_file(&tmp);
            unregister(&tmp);
        }
    }
}

/// Write bytes as a whole file (`-`: standard output): a failure never leaves a partial output
/// file.
///
/// # Errors
/// As [`OutputFile::create`] and [`OutputFile::commit`].
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    let mut f = OutputFile::create(path)?;
    f.write_all(bytes)?;
    f.commit()
}

/// Refuse an output that is not a regular file or absent (`-` is accepted), without writing.
///
/// # Errors
/// As [`OutputFile::create`] for such a target.
pub fn check_output(path: &Path) -> Result<(), IoError> {
    if is_stdout(path) {
        return Ok(());
    }
    check_target(path)
}

/// Whether two paths name the same existing file (by device and inode on Unix, by canonical
/// path elsewhere).
pub fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (std::fs::metadata(a), std::fs::metadata(b)) {
            (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        match (a.canonicalize(), b.canonicalize()) {
            (Ok(x), Ok(y)) => x == y,
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scratch directory, removed when the test passes.
    struct Scratch(PathBuf);

    impl std::ops::Deref for Scratch {
        type Target = Path;
        fn deref(&self) -> &Path {
            &self.0
        }
    }

    impl AsRef<Path> for Scratch {
        fn as_ref(&self) -> &Path {
            &self.0
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            if !std::thread::panicking() {
                let _ = std::fs::remove_dir_all(&self.0);
            }
        }
    }

    fn scratch(name: &str) -> Scratch {
        let d = std::env::temp_dir().join(format!("ambfdi-output-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Scratch(d)
    }

    fn names(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn replaces_a_regular_file_whole() {
        let d = scratch("regular");
        let p = d.join("x.txt");
        std::fs::write(&p, "old").unwrap();
        write_atomic(&p, b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new");
        assert_eq!(names(&d), ["x.txt"]);
    }

    #[test]
    fn dropped_unfinished_leaves_the_old_file_and_no_temporary() {
        let d = scratch("dropped");
        let p = d.join("x.txt");
        std::fs::write(&p, "old").unwrap();
        let mut f = OutputFile::create(&p).unwrap();
        f.write_all(b"half").unwrap();
        assert_eq!(pending().iter().filter(|t| t.starts_with(&d)).count(), 1);
        drop(f);
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "old");
        assert_eq!(names(&d), ["x.txt"]);
        assert!(pending().iter().all(|t| !t.starts_with(&d)));
    }

    #[cfg(unix)]
    #[test]
    fn a_symlinked_target_is_refused_and_untouched() {
        let d = scratch("symlink");
        let victim = d.join("victim.txt");
        std::fs::write(&victim, "keep").unwrap();
        let link = d.join("out.txt");
        std::os::unix::fs::symlink(&victim, &link).unwrap();
        let err = write_atomic(&link, b"x").unwrap_err().to_string();
        assert!(
            err.contains("symbolic link") && err.contains("out.txt"),
            "{err}"
        );
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep");
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(names(&d), ["out.txt", "victim.txt"]);
    }

    #[cfg(unix)]
    #[test]
    fn devices_and_directories_are_refused() {
        let err = write_atomic(Path::new("/dev/null"), b"x")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("/dev/null") && err.contains("a device"),
            "{err}"
        );
        let d = scratch("dir");
        let err = write_atomic(&d, b"x").unwrap_err().to_string();
        assert!(err.contains("a directory"), "{err}");
    }

    #[cfg(unix)]
    #[test]
    fn a_planted_symlink_at_a_temporary_name_is_not_followed() {
        let d = scratch("planted");
        let victim = d.join("victim.txt");
        std::fs::write(&victim, "keep").unwrap();
        // Plant links at the next few temporary names this process would use.
        let next = COUNTER.load(Ordering::Relaxed);
        for n in next..next + 8 {
            let t = d.join(format!(".x.txt.{}-{n}.partial", std::process::id()));
            std::os::unix::fs::symlink(&victim, &t).unwrap();
        }
        write_atomic(&d.join("x.txt"), b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep");
        assert_eq!(std::fs::read_to_string(d.join("x.txt")).unwrap(), "new");
    }

    #[test]
    fn concurrent_writers_give_one_whole_file() {
        let d = scratch("concurrent");
        let p = d.join("x.csv");
        let a = "a,".repeat(200_000);
        let b = "b,".repeat(150_000);
        let mut fa = OutputFile::create(&p).unwrap();
        let mut fb = OutputFile::create(&p).unwrap();
        for k in 0..10 {
            fa.write_all(&a.as_bytes()[k * 40_000..(k + 1) * 40_000])
                .unwrap();
            fb.write_all(&b.as_bytes()[k * 30_000..(k + 1) * 30_000])
                .unwrap();
        }
        fa.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), a);
        fb.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), b);
        assert_eq!(names(&d), ["x.csv"]);
    }

    #[test]
    fn stale_temporaries_of_dead_processes_are_removed() {
        let d = scratch("stale");
        // No process has id 4294967 (above Linux's pid_max limit of 2^22).
        let stale = d.join(".x.txt.4294967-0.partial");
        std::fs::write(&stale, "litter").unwrap();
        let other = d.join(".y.txt.4294967-0.partial");
        std::fs::write(&other, "another target's").unwrap();
        write_atomic(&d.join("x.txt"), b"new").unwrap();
        if cfg!(target_os = "linux") {
            assert!(!stale.exists());
        }
        assert!(other.exists());
    }

    #[test]
    fn errors_name_the_target_not_the_temporary() {
        let d = scratch("nofolder");
        let p = d.join("missing").join("x.txt");
        let err = write_atomic(&p, b"x").unwrap_err().to_string();
        assert!(err.contains("x.txt") && !err.contains(".partial"), "{err}");
    }

    #[test]
    fn same_file_sees_through_paths() {
        let d = scratch("same");
        let p = d.join("a.txt");
        std::fs::write(&p, "x").unwrap();
        assert!(same_file(&p, &d.join(".").join("a.txt")));
        assert!(!same_file(&p, &d.join("b.txt")));
    }
}
