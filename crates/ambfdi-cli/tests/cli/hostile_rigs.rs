//! Hostile and careless rig files and arguments (issue defects 3, 6 and 7): limits checked before
//! work starts, `rig check` as strict as `simulate` and `train`, no silent acceptance, messages
//! that name the file, table, key and value once; and a fuzz-like property: no generated rig file
//! makes `rig check`, `model` or `covariance` crash, and one `rig check` accepts, `simulate`
//! accepts.

use crate::common::*;

use std::time::{Duration, Instant};

/// Generated rig files tried by [`generated_rig_files_never_crash_and_check_matches_simulate`].
const RIG_CASES: usize = 120;

/// A path for an output that must not be written (the run is refused), in a scratch folder.
fn out(name: &str) -> String {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("unwritten");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name).to_string_lossy().into_owned()
}

fn with(extra: &str) -> String {
    format!("{}\n{extra}\n", default_rig())
}

/// Run and assert a quick, clean user error naming every needle.
fn refused(args: &[&str], needles: &[&str]) {
    let t0 = Instant::now();
    let o = run(args);
    assert_user_error(&o, needles);
    assert_clean_message(&o, &format!("{args:?}"));
    assert!(
        t0.elapsed() < Duration::from_secs(20),
        "{args:?} took {:?} before refusing",
        t0.elapsed()
    );
}

#[test]
fn limits_are_checked_before_work_starts() {
    let dir = scratch("limits");
    let big = write(
        &dir,
        "big.toml",
        &default_rig().replacen("repeat = 3", "repeat = 20000", 1),
    );
    refused(
        &["rig", "check", &big],
        &["big.toml", "repeat = 20000", "limit of 200"],
    );
    refused(&["model", "--config", &big], &["repeat = 20000"]);
    let mid = write(
        &dir,
        "mid.toml",
        &default_rig().replacen("repeat = 3", "repeat = 500", 1),
    );
    refused(
        &["simulate", "--config", &mid, "--out", &out("x.csv")],
        &["repeat = 500"],
    );
    let controller = with(
        "[[bearing]]\nnode = 2\nkind = \"amb\"\nki = 8.0\nbias_current = 0.307\nair_gap = 1.0e-3\nsensor_gain = 19000.0\namplifier_gain = -0.25\n[bearing.controller]\nkind = \"state-space\"\na = [[0.0]]\nb = [1.0]\nc = [1.0]\n"
    )
    .replace("a = [[0.0]]", &format!("a = [{}]", vec![format!("[{}]", ["0.0"; 30].join(",")); 30].join(",")))
    .replace("b = [1.0]", &format!("b = [{}]", ["1.0"; 30].join(",")))
    .replace("c = [1.0]", &format!("c = [{}]", ["1.0"; 30].join(",")));
    let ctl = write(&dir, "controller.toml", &controller);
    refused(&["rig", "check", &ctl], &["a has 30 rows", "20 states"]);
    refused(
        &[
            "train",
            "--samples",
            "18446744073709551615",
            "--out",
            &out("d.json"),
        ],
        &["--samples 18446744073709551615", "100000"],
    );
    let many = write(&dir, "many.toml", &with("[detector]\nsamples = 200000"));
    refused(
        &["train", "--config", &many, "--out", &out("d.json")],
        &["many.toml", "[detector]", "samples = 200000"],
    );
    refused(
        &["reproduce", "--windows", "1000000"],
        &["--windows 1000000", "200"],
    );
    refused(
        &[
            "simulate",
            "--duration",
            "1e6",
            "--out",
            dir.join("huge.csv").to_str().unwrap(),
        ],
        &["--duration", "TB", "--force"],
    );
    assert!(!dir.join("huge.csv").exists());
    let nyquist = write(
        &dir,
        "nyquist.toml",
        &with("[injection]\naxes = [\"z1\"]\nmax_hz = 1e9"),
    );
    for args in [
        vec!["rig", "check", &nyquist],
        vec![
            "simulate",
            "--config",
            &nyquist,
            "--duration",
            "0.02",
            "--out",
            &out("n.csv"),
        ],
        vec![
            "train",
            "--config",
            &nyquist,
            "--samples",
            "10",
            "--out",
            &out("n.json"),
        ],
    ] {
        refused(
            &args,
            &[
                "nyquist.toml",
                "[injection]",
                "max_hz = 1000000000",
                "Nyquist",
            ],
        );
    }
    refused(
        &[
            "simulate",
            "--inject",
            "z1",
            "--rate",
            "1000",
            "--duration",
            "0.1",
            "--out",
            &out("n.csv"),
        ],
        &["max_hz = 500", "Nyquist frequency 500"],
    );
    let level = write(
        &dir,
        "level.toml",
        &with("[injection]\naxes = [\"z1\"]\nlevel_percent = 1e9"),
    );
    refused(
        &["rig", "check", &level],
        &["level.toml", "level_percent = 1000000000"],
    );
    // Readers are bounded: an endless file is an error, not all the memory.
    refused(
        &["model", "--config", "/dev/zero"],
        &["/dev/zero", "not a rig file"],
    );
    refused(
        &["detect", "--detector", "/dev/zero", "--data", "x.csv"],
        &["/dev/zero", "not a detector file"],
    );
    assert_no_temporaries(&dir);
}

/// The README's example rig of before: a linear bearing and an AMB, unstable at 2743 Hz.
const UNSTABLE: &str = "[material]\nyoungs_modulus = 2.1e11\ndensity = 7850.0\n[[shaft]]\nlength = 0.15\nouter_diameter = 0.006\ninner_diameter = 0.004\nrepeat = 3\n[[disc]]\nnode = 1\nmass = 0.088\ndiametral_inertia = 3.10e-5\npolar_inertia = 6.02e-5\n[damping]\nstructural_beta = 3.670e-5\n[[bearing]]\nnode = 1\nkind = \"linear\"\nk = 1.0e5\nc = 10.0\n[[bearing]]\nnode = 4\nkind = \"amb\"\nki = 8.0\nbias_current = 0.307\nair_gap = 1.0e-3\nsensor_gain = 19000.0\namplifier_gain = -0.25\ncontroller = \"reference\"\n[operation]\nspeed_rpm = 3000.0\n";

#[test]
fn rig_check_is_as_strict_as_simulate_and_train() {
    let dir = scratch("strict-check");
    let cases = [
        (
            "unstable.toml",
            UNSTABLE.to_string(),
            vec!["unstable.toml", "unstable"],
        ),
        (
            "fault-axis.toml",
            with("[[fault]]\nkind = \"sensor-gain\"\naxis = \"z2\"\nvalue = 16000.0"),
            vec!["fault-axis.toml", "z2", "not an AMB axis"],
        ),
        (
            "two-faults.toml",
            with(
                "[[fault]]\nkind = \"sensor-gain\"\naxis = \"z1\"\nvalue = 16000.0\n[[fault]]\nkind = \"sensor-gain\"\naxis = \"z1\"\nvalue = 12000.0",
            ),
            vec![
                "two-faults.toml",
                "[[fault]] entry 2",
                "a second sensor-gain fault on z1",
            ],
        ),
        (
            "measure.toml",
            default_rig().replace("extra = [\"y3\", \"z3\"]", "extra = [\"q9\"]"),
            vec!["measure.toml", "[measurement]", "q9"],
        ),
        (
            "sim.toml",
            with("[simulation]\nrate_hz = -1.0"),
            vec!["sim.toml", "[simulation]", "rate_hz = -1"],
        ),
    ];
    for (name, text, needles) in &cases {
        let p = write(&dir, name, text);
        refused(&["rig", "check", &p], needles);
        refused(
            &[
                "simulate",
                "--config",
                &p,
                "--duration",
                "0.02",
                "--out",
                &out("s.csv"),
            ],
            needles,
        );
        refused(
            &[
                "train",
                "--config",
                &p,
                "--samples",
                "10",
                "--out",
                &out("t.json"),
            ],
            needles,
        );
    }
    // A valid rig file: positional or --config, and what it builds is named.
    let ok = write(&dir, "ok.toml", &default_rig());
    for args in [
        vec!["rig", "check", &ok],
        vec!["rig", "check", "--config", &ok],
    ] {
        let o = run(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let out = stdout(&o);
        assert!(
            out.contains("stable") && out.contains("A1c") && out.contains("valid"),
            "{out}"
        );
    }
    // Faults given twice on the command line and in the file.
    let one = write(
        &dir,
        "one.toml",
        &with("[[fault]]\nkind = \"sensor-gain\"\naxis = \"z1\"\nvalue = 16000.0"),
    );
    refused(
        &[
            "simulate",
            "--config",
            &one,
            "--fault",
            "sensor-gain:z1=12000",
            "--duration",
            "0.02",
            "--out",
            &out("s.csv"),
        ],
        &["sensor-gain:z1=12000", "already sets the sensor gain at z1"],
    );
}

#[test]
fn the_simulation_table_is_used() {
    let dir = scratch("simulation-table");
    let rig = write(
        &dir,
        "r.toml",
        &with("[simulation]\nrate_hz = 5000.0\nduration_s = 0.02\nseed = 9"),
    );
    let out = dir.join("r.csv");
    let o = run(&["simulate", "--config", &rig, "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("r.meta.json")).unwrap()).unwrap();
    assert_eq!(meta["rate_hz"], 5000.0);
    assert_eq!(meta["samples"], 100);
    assert_eq!(meta["seed"], 9);
}

#[test]
fn messages_name_what_was_written_once() {
    let dir = scratch("messages");
    let o = run(&["model", "--config", dir.join("nope.toml").to_str().unwrap()]);
    assert_user_error(&o, &["nope.toml", "No such file or directory"]);
    assert_eq!(
        stderr(&o).matches("No such file").count(),
        1,
        "{}",
        stderr(&o)
    );
    let b2 = default_rig().replacen("bias_current = 0.307", "bias_current = 0.307\n", 1);
    let at = b2.rfind("bias_current = 0.307").unwrap();
    let bad = format!(
        "{}bias_current = -1.0{}",
        &b2[..at],
        &b2[at + "bias_current = 0.307".len()..]
    );
    let p = write(&dir, "bias.toml", &bad);
    let o = run(&["rig", "check", &p]);
    assert_user_error(
        &o,
        &["bias.toml", "[[bearing]] entry 2", "bias_current = -1"],
    );
    assert_eq!(
        stderr(&o).matches("[[bearing]] entry 2").count(),
        1,
        "{}",
        stderr(&o)
    );
    let p = write(
        &dir,
        "gap.toml",
        &default_rig().replacen("air_gap = 1.0e-3", "air_gap = 1e308", 1),
    );
    refused(
        &["rig", "check", &p],
        &["gap.toml", "[[bearing]] entry 1", "air_gap = 1e308"],
    );
    let p = write(
        &dir,
        "noise.toml",
        &default_rig().replace("# intensity = 2.74e-7", "intensity = 1e308"),
    );
    let o = run(&["covariance", "--config", &p]);
    assert_no_crash(&o, "intensity = 1e308");
    assert_clean_message(&o, "intensity = 1e308");
    let p = write(&dir, "inj.toml", &with("[injection]\naxes = [\"z2\"]"));
    refused(&["rig", "check", &p], &["inj.toml", "[injection]", "z2"]);
    let p = write(&dir, "sig.toml", &with("[injection]\nsignal = \"chirp\""));
    refused(&["rig", "check", &p], &["sig.toml", "[injection]", "chirp"]);
    let p = write(&dir, "det.toml", &with("[detector]\nhidden = 0"));
    refused(
        &["rig", "check", &p],
        &["det.toml", "[detector]", "hidden = 0"],
    );
    let p = write(
        &dir,
        "fault.toml",
        &with("[[fault]]\nkind = \"sensor-gain\"\naxis = \"z1\"\nvalue = 0.0"),
    );
    refused(&["rig", "check", &p], &["fault.toml", "sensor gain 0"]);
    for (cmd, why) in [
        (vec!["reproduce"], "published values"),
        (vec!["correlate", "--data", "x.csv"], "no rig is involved"),
        (vec!["bench", "--quick"], "embedded reference rig"),
    ] {
        let mut args = cmd.clone();
        args.extend(["--config", "r.toml"]);
        refused(&args, &["--config r.toml", "takes no rig file", why]);
    }
    refused(&["rig", "default", "r.toml"], &["rig check r.toml"]);
}

/// Hostile values for numbers of the rig file.
const HOSTILE: [&str; 26] = [
    "0",
    "-1",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    "1e30",
    "1e-30",
    "nan",
    "inf",
    "-inf",
    "\"x\"",
    "true",
    "[]",
    "3",
    "0.5",
    "1e6",
    "20000",
    "18446744073709551615",
    "-0.0",
    "2.5e-3",
    "1e12",
    "0.9",
    "1.1",
    "7.5e-5",
    "2.0",
];

/// Tables appended to a generated rig file.
const TABLES: [&str; 8] = [
    "[injection]\naxes = [\"z1\"]\nmax_hz = V",
    "[injection]\nspacing_hz = V",
    "[[fault]]\nkind = \"bias-current\"\naxis = \"y4\"\nvalue = V",
    "[[fault]]\nkind = \"shaft-stiffness\"\nelement = 2\nvalue = V",
    "[simulation]\nrate_hz = V",
    "[detector]\nspeed_rpm = [0.0, V]",
    "[detector]\nunbalance_mass = [V, 1e-3]",
    "[noise]\nintensity = V",
];

fn generated_rig(rng: &mut Rng) -> String {
    let mut lines: Vec<String> = default_rig().lines().map(String::from).collect();
    for _ in 0..1 + rng.below(3) {
        let numeric: Vec<usize> = (0..lines.len())
            .filter(|&i| {
                let l = lines[i].split('#').next().unwrap_or("");
                l.contains(" = ") && !l.contains('"') && !l.trim_start().starts_with('[')
            })
            .collect();
        let i = *rng.pick(&numeric);
        let key = lines[i].split(" = ").next().unwrap().to_string();
        lines[i] = format!("{key} = {}", rng.pick(&HOSTILE));
    }
    match rng.below(4) {
        0 => {
            let i = rng.below(lines.len());
            lines.remove(i);
        }
        1 => {
            let v = *rng.pick(&HOSTILE);
            lines.push(rng.pick(&TABLES).replace('V', v));
        }
        _ => {}
    }
    lines.join("\n") + "\n"
}

#[test]
fn generated_rig_files_never_crash_and_check_matches_simulate() {
    let dir = scratch("fuzz-rigs");
    let mut rng = Rng(0xA3B1);
    let (mut accepted, mut refused_n) = (0, 0);
    for case in 0..RIG_CASES {
        let text = generated_rig(&mut rng);
        let p = write(&dir, "g.toml", &text);
        for cmd in [["model", "--json"], ["covariance", "--json"]] {
            let o = run(&[cmd[0], cmd[1], "--config", &p]);
            assert_no_crash(&o, &format!("{} case {case}:\n{text}", cmd[0]));
            if !o.status.success() {
                assert_clean_message(&o, &format!("{} case {case}:\n{text}", cmd[0]));
            }
        }
        let o = run(&["rig", "check", &p]);
        assert_no_crash(&o, &format!("case {case}:\n{text}"));
        if o.status.success() {
            accepted += 1;
            let out = dir.join("g.csv");
            let s = run(&[
                "simulate",
                "--config",
                &p,
                "--duration",
                "0.01",
                "--out",
                out.to_str().unwrap(),
            ]);
            assert!(
                s.status.success(),
                "case {case}: rig check accepted what simulate refuses: {}\n{text}",
                stderr(&s)
            );
        } else {
            refused_n += 1;
            assert_clean_message(&o, &format!("case {case}:\n{text}"));
            assert!(
                stderr(&o).contains("g.toml"),
                "case {case}: the file is not named: {}",
                stderr(&o)
            );
        }
    }
    eprintln!("{RIG_CASES} generated rig files: {accepted} accepted, {refused_n} refused");
    assert!(
        accepted > 5 && refused_n > 10,
        "{accepted} accepted, {refused_n} refused"
    );
    assert_no_temporaries(&dir);
}
