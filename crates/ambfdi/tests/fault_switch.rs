//! A stream that goes from the healthy to the faulty loop (`simulate --fault-at`): switching
//! between a loop and itself changes nothing, the physical state carries over, and a switch
//! at the end is the plain run.

use ambfdi::config::{DEFAULT_RIG, parse};
use ambfdi::fault::{apply, parse_fault};
use ambfdi::simulation::{
    RunOptions, SimulationPlan, VecSink, View, default_channel_labels, run, run_switched,
};

fn plans(fault: &str) -> (SimulationPlan, SimulationPlan) {
    let rig = parse(DEFAULT_RIG, "default").unwrap().rig;
    let faulty = apply(&rig, &parse_fault(fault).unwrap()).unwrap();
    let cl = rig.closed_loop().unwrap();
    let labels = default_channel_labels(&cl);
    let p0 = SimulationPlan::new(&cl, &rig.excitation, &labels, View::True, 1e4).unwrap();
    let clf = faulty.closed_loop().unwrap();
    let p1 = SimulationPlan::new(&clf, &faulty.excitation, &labels, View::True, 1e4).unwrap();
    (p0, p1)
}

fn options(n: u64) -> RunOptions {
    RunOptions {
        seed: 7,
        n_samples: n,
        stationary_start: true,
    }
}

fn simulate(f: impl FnOnce(&mut VecSink)) -> Vec<Vec<f64>> {
    let mut s = VecSink::default();
    f(&mut s);
    s.y
}

#[test]
fn switching_a_loop_to_itself_changes_nothing() {
    let (p0, _) = plans("sensor-gain:z4=16000");
    let n = 3000;
    let plain = simulate(|s| run(&p0, options(n), s, &mut |_| {}).unwrap());
    // Off a block boundary, so that the state is carried over within a block.
    let switched = simulate(|s| run_switched(&p0, &p0, 1234, options(n), s, &mut |_| {}).unwrap());
    assert_eq!(plain.len(), switched.len());
    let scale = plain.iter().flatten().map(|v| v.abs()).fold(0.0, f64::max);
    for (k, (a, b)) in plain.iter().zip(switched.iter()).enumerate() {
        for (x, y) in a.iter().zip(b.iter()) {
            assert!(
                (x - y).abs() <= 1e-9 * scale,
                "sample {k}: {x} against {y} after the state went through its physical form"
            );
        }
    }
}

#[test]
fn the_faulty_loop_takes_over_with_the_state_continuous() {
    let (p0, p1) = plans("bias-current:z1=0.204");
    let (n, at) = (2000, 1000);
    let plain = simulate(|s| run(&p0, options(n), s, &mut |_| {}).unwrap());
    let switched = simulate(|s| run_switched(&p0, &p1, at, options(n), s, &mut |_| {}).unwrap());
    // Up to the switch the healthy run, to the bit.
    assert_eq!(plain[..at as usize], switched[..at as usize]);
    // At the switch, no jump: the step from sample at-1 to at is like its neighbours'.
    let z1 = p0.channel_index("z1").unwrap();
    let step = |k: usize| (switched[k + 1][z1] - switched[k][z1]).abs();
    let typical = (at as usize - 50..at as usize - 2)
        .map(step)
        .fold(0.0, f64::max);
    assert!(
        step(at as usize - 1) <= 2.0 * typical,
        "z1 jumps by {:e} at the switch (steps before: up to {typical:e})",
        step(at as usize - 1)
    );
    // And after it, the faulty loop: the samples differ from the healthy run.
    let late = &switched[n as usize - 1];
    assert_ne!(late, &plain[n as usize - 1]);
}

#[test]
fn a_switch_at_the_end_is_the_plain_run() {
    let (p0, p1) = plans("sensor-gain:z4=16000");
    let n = 700;
    let plain = simulate(|s| run(&p0, options(n), s, &mut |_| {}).unwrap());
    let switched = simulate(|s| run_switched(&p0, &p1, n, options(n), s, &mut |_| {}).unwrap());
    assert_eq!(plain, switched);
}
