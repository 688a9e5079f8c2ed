//! Hostile and careless outputs (issue defects 1, 4 and 5): an output replaces only a regular
//! file; device nodes, FIFOs, directories and symbolic links are left untouched (CI runs this as
//! root, where nothing else would stop a write); an output that is also an input is refused;
//! concurrent writers leave one whole file; signals and failures leave no temporary and no empty
//! directory; a failing standard output is an error, not a panic.

use crate::common::*;

use std::path::Path;

/// A short simulation to `out`.
fn simulate_to(out: &str, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["simulate", "--duration", "0.02", "--out", out];
    args.extend_from_slice(extra);
    run(&args)
}

#[cfg(unix)]
fn is_char_device(p: &Path) -> bool {
    use std::os::unix::fs::FileTypeExt;
    std::fs::symlink_metadata(p)
        .map(|m| m.file_type().is_char_device())
        .unwrap_or(false)
}

#[cfg(unix)]
#[test]
fn device_nodes_are_never_replaced() {
    for dev in ["/dev/null", "/dev/full"] {
        for args in [
            vec!["simulate", "--duration", "0.02", "--out", dev],
            vec!["model", "--export", dev],
            vec!["train", "--samples", "10", "--out", dev],
        ] {
            let o = run(&args);
            assert_user_error(&o, &[dev, "a device", "untouched"]);
            assert_clean_message(&o, dev);
            assert!(
                is_char_device(Path::new(dev)),
                "{dev} was replaced by {args:?}"
            );
        }
    }
    assert_no_temporaries(Path::new("/dev"));
}

#[cfg(unix)]
#[test]
fn a_fifo_and_a_symlink_given_to_out_are_left_untouched() {
    use std::os::unix::fs::FileTypeExt;
    let dir = scratch("fifo-symlink");
    let fifo = dir.join("pipe.csv");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: a valid C string.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0);
    let o = simulate_to(fifo.to_str().unwrap(), &[]);
    assert_user_error(&o, &["pipe.csv", "FIFO"]);
    assert!(
        std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo()
    );

    let victim = dir.join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    let link = dir.join("link.csv");
    std::os::unix::fs::symlink(&victim, &link).unwrap();
    let o = simulate_to(link.to_str().unwrap(), &[]);
    assert_user_error(&o, &["link.csv", "symbolic link"]);
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    // The sidecar of a record is an output too.
    let side_victim = dir.join("side.txt");
    std::fs::write(&side_victim, "precious").unwrap();
    std::os::unix::fs::symlink(&side_victim, dir.join("r.meta.json")).unwrap();
    let o = simulate_to(dir.join("r.csv").to_str().unwrap(), &[]);
    assert_user_error(&o, &["r.meta.json", "symbolic link"]);
    assert!(!dir.join("r.csv").exists());
    assert_eq!(std::fs::read_to_string(&side_victim).unwrap(), "precious");
    // A directory.
    let sub = dir.join("sub");
    std::fs::create_dir(&sub).unwrap();
    let o = simulate_to(sub.to_str().unwrap(), &[]);
    assert_user_error(&o, &["a directory"]);
    // A link planted at the old fixed temporary name is not followed.
    std::os::unix::fs::symlink(&victim, dir.join(".x.csv.partial")).unwrap();
    let o = simulate_to(dir.join("x.csv").to_str().unwrap(), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    let planted = dir.join(".x.csv.partial");
    assert!(
        std::fs::symlink_metadata(&planted)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    std::fs::remove_file(planted).unwrap();
    assert_no_temporaries(&dir);
}

#[test]
fn an_output_that_is_an_input_is_refused() {
    let dir = scratch("out-is-input");
    let rig = write(&dir, "rig.toml", &default_rig());
    let before = std::fs::read_to_string(&rig).unwrap();
    for args in [
        vec![
            "simulate",
            "--config",
            &rig,
            "--duration",
            "0.02",
            "--out",
            &rig,
        ],
        vec!["train", "--config", &rig, "--samples", "10", "--out", &rig],
        vec!["model", "--config", &rig, "--export", &rig],
    ] {
        let o = run(&args);
        assert_user_error(&o, &["rig.toml", "also the input of --config"]);
        assert_eq!(std::fs::read_to_string(&rig).unwrap(), before, "{args:?}");
    }
    // The sidecar of --out x.csv is x.meta.json.
    let meta = write(&dir, "x.meta.json", &default_rig());
    let o = run(&[
        "simulate",
        "--config",
        &meta,
        "--duration",
        "0.02",
        "--out",
        dir.join("x.csv").to_str().unwrap(),
    ]);
    assert_user_error(&o, &["x.meta.json", "also the input of --config"]);
    assert_eq!(std::fs::read_to_string(&meta).unwrap(), default_rig());
}

#[test]
fn concurrent_writers_of_one_target_leave_one_whole_file() {
    let dir = scratch("concurrent");
    let out = dir.join("same.csv");
    let reference = |seed: &str| {
        let p = dir.join(format!("ref{seed}.csv"));
        let o = run(&[
            "simulate",
            "--seed",
            seed,
            "--duration",
            "0.5",
            "--out",
            p.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        std::fs::read(&p).unwrap()
    };
    let spawn = |seed: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_ambfdi"))
            .args([
                "simulate",
                "--duration",
                "0.5",
                "--seed",
                seed,
                "--out",
                out.to_str().unwrap(),
            ])
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (spawn("1"), spawn("2"));
    let (oa, ob) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    assert!(oa.status.success() && ob.status.success());
    let got = std::fs::read(&out).unwrap();
    assert!(
        got == reference("1") || got == reference("2"),
        "a mixture of two runs"
    );
    assert_no_temporaries(&dir);
}

#[test]
fn streams_go_to_standard_output() {
    let o = run(&["simulate", "--duration", "0.01", "--out", "-"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.starts_with("t,"), "{}", &text[..text.len().min(200)]);
    assert_eq!(text.lines().count(), 101);
    let v: serde_json::Value = serde_json::from_str(&stdout(&run(&["model", "--export", "-"])))
        .expect("the matrices as JSON");
    assert!(v["A"].is_array());
    let o = run(&["report", "--out", "-"]);
    assert_user_error(&o, &["--out -", "standard output"]);
}

#[cfg(unix)]
fn partial_in(dir: &Path) -> bool {
    names(dir).iter().any(|n| n.ends_with(".partial"))
}

/// Start a long simulation into `dir`, wait for its temporary, send `sig`, and return the
/// output of the run.
#[cfg(unix)]
fn interrupted(dir: &Path, sig: libc::c_int) -> std::process::Output {
    use std::os::unix::process::CommandExt;
    let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_ambfdi"));
    // A test run in the background (`cargo test &`, nohup) hands its children SIGINT or SIGHUP
    // ignored, and an ignored signal is never delivered: give the child the default actions.
    // SAFETY: only async-signal-safe calls between fork and exec.
    unsafe {
        command.pre_exec(|| {
            for s in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
                libc::signal(s, libc::SIG_DFL);
            }
            Ok(())
        });
    }
    let child = command
        .args([
            "simulate",
            "--duration",
            "100",
            "--out",
            dir.join("long.csv").to_str().unwrap(),
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while !partial_in(dir) {
        assert!(t0.elapsed().as_secs() < 30, "no temporary appeared");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(100));
    // SAFETY: signalling our own child.
    unsafe { libc::kill(child.id() as libc::pid_t, sig) };
    child.wait_with_output().unwrap()
}

#[cfg(unix)]
#[test]
fn signals_leave_no_temporary_file() {
    use std::os::unix::process::ExitStatusExt;
    for (sig, name) in [
        (libc::SIGINT, "int"),
        (libc::SIGTERM, "term"),
        (libc::SIGHUP, "hup"),
    ] {
        let dir = scratch(&format!("signal-{name}"));
        let o = interrupted(&dir, sig);
        assert_eq!(o.status.signal(), Some(sig), "{}", stderr(&o));
        assert_eq!(names(&dir), Vec::<String>::new(), "SIG{name}");
    }
    // SIGKILL cannot be caught: the next write of the same output removes what it left.
    let dir = scratch("signal-kill");
    let o = interrupted(&dir, libc::SIGKILL);
    assert_eq!(o.status.signal(), Some(libc::SIGKILL));
    assert!(partial_in(&dir));
    let o = simulate_to(dir.join("long.csv").to_str().unwrap(), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(names(&dir), ["long.csv", "long.meta.json"]);
}

#[cfg(unix)]
#[test]
fn a_full_disk_leaves_nothing_behind() {
    let dir = scratch("full-disk");
    let old = write(&dir, "old.csv", "t,a\n0,1\n");
    let o = run_file_limited(&["simulate", "--duration", "1", "--out", &old], 64 * 1024);
    assert_user_error(&o, &["old.csv"]);
    assert_clean_message(&o, "simulate on a full disk");
    assert_eq!(std::fs::read_to_string(&old).unwrap(), "t,a\n0,1\n");
    assert_eq!(names(&dir), ["old.csv"]);
}

#[cfg(unix)]
#[test]
fn a_failed_report_leaves_no_directory_it_created() {
    let dir = scratch("report-fails");
    let det = dir.join("d.json");
    let o = run(&["train", "--samples", "10", "--out", det.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.join("new-report");
    let o = run_file_limited(
        &[
            "report",
            "--detector",
            det.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        4096,
    );
    assert_user_error(&o, &["new-report"]);
    assert!(!out.exists(), "left {:?}", names(&out));
    assert_eq!(names(&dir), ["d.json"]);
}

#[cfg(unix)]
#[test]
fn a_failing_standard_output_is_an_error_not_a_panic() {
    let full = Path::new("/dev/full");
    for args in [
        vec!["rig", "default"],
        vec!["model"],
        vec!["model", "--json"],
        vec!["equations"],
        vec!["simulate", "--duration", "0.05", "--out", "-"],
    ] {
        let o = run_stdout_to(&args, full);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(err.contains("standard output"), "{args:?}: {err}");
        assert!(err.contains("No space left on device"), "{args:?}: {err}");
    }
}
