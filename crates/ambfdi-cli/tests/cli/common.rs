//! Helpers for integration tests that drive the real binary.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Run `ambfdi` with arguments.
pub fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ambfdi"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// Stdout as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A fresh scratch directory for one test, removed when the test ends (kept when it fails, for a
/// look at what it wrote).
pub struct Scratch(PathBuf);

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

/// A fresh scratch directory for one test (see [`Scratch`]).
pub fn scratch(name: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!("ambfdi-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    Scratch(dir)
}

/// A scratch directory for what a whole run of the tests shares (a detector trained once): in
/// Cargo's scratch folder for integration tests (`target/tmp`), made afresh by each run and kept.
pub fn shared(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("cli-shared-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Write a file and return its path as a string.
pub fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

/// The embedded default rig file text.
pub fn default_rig() -> String {
    stdout(&run(&["rig", "default"]))
}

/// Assert a failed run: non-zero exit that is not a panic, with stderr containing every needle.
pub fn assert_user_error(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert!(
        !o.status.success(),
        "expected failure, got success; stderr: {err}"
    );
    assert_ne!(o.status.code(), Some(101), "panicked: {err}");
    assert!(!err.contains("panicked"), "panicked: {err}");
    for n in needles {
        assert!(err.contains(n), "stderr lacks {n:?}: {err}");
    }
}

/// Run `ambfdi` with arguments that print JSON; assert success and parse stdout.
pub fn run_json(args: &[&str]) -> serde_json::Value {
    let o = run(args);
    assert!(o.status.success(), "{:?}: {}", args, stderr(&o));
    serde_json::from_str(&stdout(&o)).unwrap_or_else(|e| panic!("{args:?}: not JSON ({e})"))
}

/// Run `ambfdi` with standard output going to `path` (opened for writing, e.g. `/dev/full`).
pub fn run_stdout_to(args: &[&str], path: &Path) -> Output {
    let f = std::fs::OpenOptions::new()
        .write(true)
        .open(path)
        .expect("the stdout file opens");
    Command::new(env!("CARGO_BIN_EXE_ambfdi"))
        .args(args)
        .stdout(f)
        .stderr(std::process::Stdio::piped())
        .output()
        .expect("the binary runs")
}

/// Run `ambfdi` with files limited to `bytes` (RLIMIT_FSIZE; SIGXFSZ ignored, so that a write
/// past it fails with EFBIG as on a full disk).
#[cfg(unix)]
pub fn run_file_limited(args: &[&str], bytes: u64) -> Output {
    use std::os::unix::process::CommandExt;
    let mut c = Command::new(env!("CARGO_BIN_EXE_ambfdi"));
    c.args(args);
    // SAFETY: only async-signal-safe calls between fork and exec.
    unsafe {
        c.pre_exec(move || {
            libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
            let lim = libc::rlimit {
                rlim_cur: bytes as libc::rlim_t,
                rlim_max: bytes as libc::rlim_t,
            };
            if libc::setrlimit(libc::RLIMIT_FSIZE, &lim) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    c.output().expect("the binary runs")
}

/// The names in a directory, sorted.
pub fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Assert a directory holds no temporary file.
pub fn assert_no_temporaries(dir: &Path) {
    for n in names(dir) {
        assert!(
            !n.ends_with(".partial"),
            "left behind in {}: {n}",
            dir.display()
        );
    }
}

/// A small deterministic generator for fuzz-like tests (SplitMix64).
pub struct Rng(pub u64);

impl Rng {
    /// The next 64 random bits.
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A number in 0..n.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }

    /// One of the items.
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// Assert a run ended by itself, with 0 or the user-error status 2: no panic, no abort.
pub fn assert_no_crash(o: &Output, what: &str) {
    let err = stderr(o);
    assert!(
        matches!(o.status.code(), Some(0) | Some(2)),
        "{what}: status {:?}: {err}",
        o.status
    );
    assert!(!err.contains("panicked"), "{what}: {err}");
}

/// Words of the program's insides that a message must not show.
pub const INTERNAL_WORDS: [&str; 4] =
    ["van_loan", ".partial", "non-finite entry", "RUST_BACKTRACE"];

/// Assert an error message is said once and in the user's words.
pub fn assert_clean_message(o: &Output, what: &str) {
    let err = stderr(o);
    for w in INTERNAL_WORDS {
        assert!(!err.contains(w), "{what}: the message shows `{w}`: {err}");
    }
    // No part of the message repeated back to back (`X: X`).
    let parts: Vec<&str> = err.trim().split(": ").collect();
    for w in parts.windows(2) {
        assert!(
            w[0] != w[1] || w[0].is_empty(),
            "{what}: repeated `{}`: {err}",
            w[0]
        );
    }
}

/// A detector trained once per test run (by the first test that asks) with `train ARGS`:
/// its path and what `train` printed.
pub struct Trained {
    /// The detector file.
    pub path: PathBuf,
    /// `train`'s standard output.
    pub stdout: String,
}

fn train_once(
    cell: &'static std::sync::OnceLock<Trained>,
    name: &str,
    extra: &[&str],
) -> &'static Trained {
    cell.get_or_init(|| {
        let path = shared(name).join("detector.json");
        let mut args = vec!["train"];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", path.to_str().unwrap()]);
        let o = run(&args);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        Trained {
            path,
            stdout: stdout(&o),
        }
    })
}

/// The embedded rig's detector with the default settings (`train`).
pub fn passive_detector() -> &'static Trained {
    static CELL: std::sync::OnceLock<Trained> = std::sync::OnceLock::new();
    train_once(&CELL, "passive", &[])
}

/// The embedded rig's detector with test signals on z1 and z4 (`train --inject z1,z4`).
pub fn active_detector() -> &'static Trained {
    static CELL: std::sync::OnceLock<Trained> = std::sync::OnceLock::new();
    train_once(&CELL, "active", &["--inject", "z1,z4"])
}
