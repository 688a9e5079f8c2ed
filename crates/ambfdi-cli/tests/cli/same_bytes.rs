//! Same inputs and seed, same bytes: every output file of `train`, `simulate`, `reproduce --json`,
//! `reproduce --out` and `reproduce --report` is identical between runs, on one thread or two.

use crate::common::*;

use std::path::Path;
use std::process::{Command, Output};

fn run_threads(threads: usize, args: &[&str]) -> Output {
    let o = Command::new(env!("CARGO_BIN_EXE_ambfdi"))
        .args(args)
        .env("RAYON_NUM_THREADS", threads.to_string())
        .output()
        .expect("the binary runs");
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    o
}

/// Every file below `dir`, by relative path, with its bytes.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().display().to_string();
                out.push((rel, std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

fn same_files(a: &Path, b: &Path) {
    let (fa, fb) = (files(a), files(b));
    let names = |f: &[(String, Vec<u8>)]| f.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&fa), names(&fb));
    assert!(!fa.is_empty());
    for ((n, x), (_, y)) in fa.iter().zip(fb.iter()) {
        assert!(x == y, "{n} differs between runs");
    }
}

#[test]
fn train_and_simulate_write_the_same_bytes_at_any_thread_count() {
    let dir = scratch("same-train");
    let d = dir.join("run");
    for (threads, name) in [(1, "a"), (2, "b")] {
        std::fs::create_dir_all(&d).unwrap();
        run_threads(
            threads,
            &[
                "train",
                "--samples",
                "60",
                "--out",
                d.join("det.json").to_str().unwrap(),
            ],
        );
        run_threads(
            threads,
            &[
                "simulate",
                "--duration",
                "0.5",
                "--seed",
                "5",
                "--out",
                d.join("rec.csv").to_str().unwrap(),
            ],
        );
        std::fs::rename(&d, dir.join(name)).unwrap();
    }
    same_files(&dir.join("a"), &dir.join("b"));
}

#[test]
fn reproduce_writes_the_same_bytes_at_any_thread_count() {
    // The same command line both times (the page shows it): run in one place, then move the
    // outputs aside.
    let dir = scratch("same-reproduce");
    let d = dir.join("run");
    let mut stdouts = Vec::new();
    for (threads, name) in [(1, "a"), (2, "b")] {
        let o = run_threads(
            threads,
            &[
                "reproduce",
                "--json",
                "--windows",
                "2",
                "--out",
                d.join("out").to_str().unwrap(),
                "--report",
                d.join("report").to_str().unwrap(),
            ],
        );
        stdouts.push(o.stdout);
        std::fs::rename(&d, dir.join(name)).unwrap();
    }
    assert!(
        stdouts[0] == stdouts[1],
        "reproduce --json differs between runs"
    );
    let v: serde_json::Value = serde_json::from_slice(&stdouts[0]).unwrap();
    assert!(v.get("seconds").is_none() && v.get("training_seconds").is_none());
    same_files(&dir.join("a"), &dir.join("b"));
}
