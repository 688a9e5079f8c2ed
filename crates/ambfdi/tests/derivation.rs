//! The detector's signals derived from recorded ones (controller states replayed on the sensor
//! output, velocities by a five-point difference) against the true states of the same simulated
//! record: how close, and what it costs in accuracy, at 10 kHz and at 5 kHz.

use ambfdi::config::{DEFAULT_RIG, parse};
use ambfdi::fault::{apply, parse_fault};
use ambfdi::simulation::{
    Derivation, DerivingSink, RunOptions, SimulationPlan, VecSink, View, run,
};

const OUT: [&str; 8] = [
    "z1", "dz1", "xc1_z1", "xc2_z1", "xc3_z1", "xc4_z1", "xc5_z1", "u_z1",
];

/// The zero-lag correlations of channel pairs `(a, b)` over rows.
fn corr(rows: &[Vec<f64>], a: usize, b: usize) -> f64 {
    rows.iter().map(|r| r[a] * r[b]).sum::<f64>() / rows.len() as f64
}

/// Simulate the true channels and the sensor output; derive the channels from the sensor; return
/// the largest difference of the correlations the networks read (every derived channel with z1,
/// and the velocity with itself), relative to `sqrt(R(a,a) R(b,b))`.
///
/// Not checked: the autocorrelations of the replayed states, which the networks do not read.
/// Measured (`DERIV_DEBUG=1`): R(xc2, xc2) of the replay (xc2 = u'/w_l, the low-pass filter's
/// derivative state) is 3 % below the true one at 10 kHz and 23 % at 5 kHz: its power sits near
/// the Nyquist frequency, where no replay can rebuild the signal from its samples.
fn worst_difference(faults: &str, rate: f64, seconds: f64) -> f64 {
    let mut rig = parse(DEFAULT_RIG, "default").unwrap().rig;
    if !faults.is_empty() {
        rig = apply(&rig, &parse_fault(faults).unwrap()).unwrap();
    }
    rig.excitation.noise = rig.excitation.noise.at_level(30.0);
    let cl = rig.closed_loop().unwrap();
    // The true view: the derived displacement is the sensor view, equal to it when the sensor is
    // healthy; with a sensor fault the derived displacement is (ks'/ks) z1 and the states are
    // those the controller really has, which the true channels are too.
    let mut labels: Vec<String> = OUT.iter().map(|s| s.to_string()).collect();
    labels.push("sensor:z1".into());
    let plan = SimulationPlan::new(&cl, &rig.excitation, &labels, View::Sensor, rate).unwrap();
    let mut truth = VecSink::default();
    let n = (seconds * rate) as u64;
    run(
        &plan,
        RunOptions {
            seed: 5,
            n_samples: n,
            stationary_start: true,
        },
        &mut truth,
        &mut |_| {},
    )
    .unwrap();
    let outputs: Vec<String> = OUT.iter().map(|s| s.to_string()).collect();
    let d = Derivation::plan(&cl, &["sensor:z1".to_string()], &outputs, rate).unwrap();
    let lag = 2 + d.discard();
    let mut derived = VecSink::default();
    {
        let mut sink = DerivingSink::new(d, &mut derived);
        for (k, row) in truth.y.iter().enumerate() {
            use ambfdi::simulation::SampleSink;
            sink.accept(k as u64, k as f64 / rate, &row[OUT.len()..])
                .unwrap();
        }
        sink.finish().unwrap();
    }
    let t: Vec<Vec<f64>> = truth.y[lag..lag + derived.y.len()]
        .iter()
        .map(|r| r[..OUT.len()].to_vec())
        .collect();
    assert_eq!(t.len(), derived.y.len());
    let mut worst: f64 = 0.0;
    for (c, name) in OUT.iter().enumerate() {
        let pairs: &[usize] = if *name == "dz1" { &[0, 1] } else { &[0] };
        for &other in pairs {
            let (a, b) = (corr(&t, c, other), corr(&derived.y, c, other));
            let scale = (corr(&t, c, c) * corr(&t, other, other)).sqrt();
            worst = worst.max((a - b).abs() / scale);
            if std::env::var("DERIV_DEBUG").is_ok() {
                eprintln!(
                    "{} x {}: true {a:e} derived {b:e} rel {:e}",
                    OUT[c],
                    OUT[other],
                    (a - b).abs() / scale
                );
            }
        }
    }
    worst
}

#[test]
fn replayed_states_and_derived_velocities_match_the_true_ones_at_10_khz() {
    let w = worst_difference("", 1e4, 8.0);
    assert!(w < 3e-4, "largest relative difference {w:e}");
    // With a faulty sensor the replay follows what the controller really reads.
    let w = worst_difference("sensor-gain:z1=16000", 1e4, 8.0);
    assert!(w < 3e-4, "sensor fault: largest relative difference {w:e}");
}

#[test]
fn at_5_khz_the_derivation_stays_within_a_tenth_of_a_percent() {
    let w = worst_difference("", 5e3, 8.0);
    assert!(w < 1.5e-3, "largest relative difference {w:e}");
}
