//! The shift-invert Arnoldi path for large models against the dense eigen-solve.

use ambfdi::analysis::{LowestModesSettings, ModalSettings, lowest_modes, modal_analysis};
use ambfdi::closed_loop::{ClosedLoop, LoopStructure};
use ambfdi::config::{DEFAULT_RIG, parse};

/// A finer mesh of the reference rig: `per` elements per original element, discs and AMBs at
/// the original nodes.
fn refined(per: usize) -> String {
    let rig = DEFAULT_RIG
        .replace(
            "length = 0.15 ",
            &format!("length = {} ", 0.15 / per as f64),
        )
        .replace("repeat = 3 ", &format!("repeat = {} ", 3 * per));
    let mut out = String::new();
    let mut in_table = "";
    for line in rig.lines() {
        let t = line.trim_start();
        if t.starts_with("[[") {
            in_table = if t.starts_with("[[disc]]") {
                "disc"
            } else if t.starts_with("[[bearing]]") {
                "bearing"
            } else if t.starts_with("[[unbalance]]") {
                "unbalance"
            } else {
                ""
            };
        } else if t.starts_with('[') {
            in_table = "";
        }
        if !in_table.is_empty() && t.starts_with("node = ") {
            let n: usize = t[7..].split_whitespace().next().unwrap().parse().unwrap();
            out.push_str(&format!("node = {}\n", (n - 1) * per + 1));
            continue;
        }
        if t.starts_with("extra = ") {
            out.push_str(&format!("extra = [\"y{0}\", \"z{0}\"]\n", 2 * per + 1));
            continue;
        }
        out.push_str(line);
        out.push('\n');
    }
    out
}

fn compare(text: &str, n_modes: usize) {
    let rig = parse(text, "refined").unwrap().rig;
    let s = LoopStructure::new(&rig.rotor, &rig.bearings, rig.speed).unwrap();
    let low = lowest_modes(
        &s,
        &LowestModesSettings {
            n_modes,
            ..Default::default()
        },
    )
    .unwrap();
    let cl = ClosedLoop::from_structure(s).unwrap();
    let dense = modal_analysis(&cl, &ModalSettings::default()).unwrap();
    let mut want: Vec<_> = dense.modes.iter().collect();
    want.sort_by(|a, b| a.natural_frequency_hz.total_cmp(&b.natural_frequency_hz));
    let mut got: Vec<_> = low.modes.iter().collect();
    got.sort_by(|a, b| a.natural_frequency_hz.total_cmp(&b.natural_frequency_hz));
    assert_eq!(got.len(), n_modes);
    for (g, w) in got.iter().zip(want.iter()) {
        let rel = (g.natural_frequency_hz - w.natural_frequency_hz).abs() / w.natural_frequency_hz;
        assert!(
            rel < 1e-7,
            "{} Hz vs dense {} Hz",
            g.natural_frequency_hz,
            w.natural_frequency_hz
        );
        assert!((g.damping_ratio - w.damping_ratio).abs() < 1e-6);
    }
}

#[test]
fn arnoldi_matches_dense_on_the_reference_rig() {
    compare(DEFAULT_RIG, 12);
}

#[test]
fn arnoldi_matches_dense_on_a_refined_mesh() {
    compare(&refined(8), 12);
}
