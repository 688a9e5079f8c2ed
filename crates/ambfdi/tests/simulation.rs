//! Time-domain simulation against the analytic model: discretisation, the harmonic steady state,
//! the fast modal stepper against the dense reference, and the statistics of sample correlations.

use ambfdi::analysis::{covariance, unbalance_response};
use ambfdi::config::{DEFAULT_RIG, parse};
use ambfdi::correlation::WindowedCorrelation;
use ambfdi::excitation::unbalance_forces;
use ambfdi::simulation::{
    DenseStepper, RunOptions, SimulationPlan, VecSink, View, default_channel_labels, run,
};
use nalgebra::{Complex, DMatrix, DVector};
use rand::SeedableRng;
use rand_distr::Distribution;

fn reference() -> ambfdi::rig::Rig {
    parse(DEFAULT_RIG, "default").unwrap().rig
}

#[test]
fn discrete_lyapunov_consistency() {
    // P = Phi P Phi^T + Qd for the stationary noise covariance (method.md section 6).
    let rig = reference();
    let cl = rig.closed_loop().unwrap();
    let cov = covariance(&cl, &rig.excitation).unwrap();
    let labels = default_channel_labels(&cl);
    let plan = SimulationPlan::new(&cl, &rig.excitation, &labels, View::True, 10000.0).unwrap();
    let d = &plan.discretisation;
    let s = &d.balancing.scale;
    let n = cl.n_states();
    let pb = DMatrix::from_fn(n, n, |i, j| cov.p_noise[(i, j)] / (s[i] * s[j]));
    let r = &d.phi_b * &pb * d.phi_b.transpose() + &d.qd_b - &pb;
    let rel = r.norm() / pb.norm();
    eprintln!("discrete consistency: {rel:e}");
    assert!(rel < 1e-9, "||Phi P Phi^T + Qd - P|| / ||P|| = {rel:e}");
}

#[test]
fn noise_free_simulation_equals_harmonic_solution() {
    // Dense stepper with a harmonic exosystem, discretised together with the loop, started on the
    // harmonic state: it must stay on Re(X e^{j Omega t}) (method.md section 6: to 1e-10).
    let rig = reference();
    let cl = rig.closed_loop().unwrap();
    let labels = default_channel_labels(&cl);
    let mut exc = rig.excitation.clone();
    exc.noise = exc.noise.at_level(0.0);
    let plan = SimulationPlan::new(&cl, &exc, &labels, View::True, 10000.0).unwrap();
    let d = &plan.discretisation;
    let s = &d.balancing.scale;
    let x = unbalance_response(&cl, &exc.unbalances, cl.speed()).unwrap();
    let x_b = DVector::from_fn(x.len(), |i, _| x[i] / s[i]);
    let f = unbalance_forces(rig.rotor.dofs(), &exc.unbalances, cl.speed());
    let bf = cl.b().map(|v| Complex::new(v, 0.0)) * f;
    let f_b = DVector::from_fn(bf.len(), |i, _| bf[i] / s[i]);
    let mut dense = DenseStepper::with_exosystem(
        &d.a_b,
        plan.h,
        &f_b,
        cl.speed(),
        &x_b,
        &DMatrix::zeros(cl.n_states(), 0),
        &plan.c_b,
    )
    .unwrap();
    let nch = labels.len();
    let mut y = vec![0.0; nch];
    let mut worst: f64 = 0.0;
    let amp: Vec<f64> = plan.harmonic.iter().map(|c| c.norm()).collect();
    for k in 0..10_000u64 {
        dense.output(&mut y);
        let t = k as f64 * plan.h;
        let e = Complex::from_polar(1.0, cl.speed() * t);
        for ch in 0..nch {
            let want = (plan.harmonic[ch] * e).re;
            worst = worst.max((y[ch] - want).abs() / amp[ch]);
        }
        dense.step(&[]);
    }
    eprintln!("exosystem vs harmonic: {worst:e}");
    assert!(worst < 1e-10, "worst relative deviation {worst:e}");
    // The fast path (analytic superposition) gives the same trajectory.
    let mut sink = VecSink::default();
    run(
        &plan,
        RunOptions {
            seed: 1,
            n_samples: 2000,
            stationary_start: true,
        },
        &mut sink,
        &mut |_| {},
    )
    .unwrap();
    for (k, row) in sink.y.iter().enumerate() {
        let e = Complex::from_polar(1.0, cl.speed() * k as f64 * plan.h);
        for ch in 0..nch {
            let want = (plan.harmonic[ch] * e).re;
            assert!(
                (row[ch] - want).abs() <= 1e-10 * amp[ch],
                "sample {k}, {}",
                labels[ch]
            );
        }
    }
}

#[test]
fn modal_block_stepper_equals_dense_stepper() {
    let rig = reference();
    let cl = rig.closed_loop().unwrap();
    let labels = default_channel_labels(&cl);
    let plan = SimulationPlan::new(&cl, &rig.excitation, &labels, View::True, 10000.0).unwrap();
    assert!(plan.info.qd_truncation_error <= ambfdi::simulation::NOISE_FACTOR_TOLERANCE);
    let n_samples = 3000u64;
    let mut sink = VecSink::default();
    let seed = 42;
    run(
        &plan,
        RunOptions {
            seed,
            n_samples,
            stationary_start: false,
        },
        &mut sink,
        &mut |_| {},
    )
    .unwrap();
    let mut dense = DenseStepper::new(&plan.discretisation.phi_b, &plan.qd_factor_b, &plan.c_b);
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(seed);
    let r = plan.qd_factor_b.ncols();
    let nch = labels.len();
    let mut y = vec![0.0; nch];
    let mut scale = vec![0.0f64; nch];
    for row in &sink.y {
        for ch in 0..nch {
            scale[ch] = scale[ch].max(row[ch].abs());
        }
    }
    let mut worst: f64 = 0.0;
    for (k, row) in sink.y.iter().enumerate() {
        dense.output(&mut y);
        let e = Complex::from_polar(1.0, plan.omega * k as f64 * plan.h);
        for ch in 0..nch {
            let want = y[ch] + (plan.harmonic[ch] * e).re;
            worst = worst.max((row[ch] - want).abs() / scale[ch]);
        }
        let eta: Vec<f64> = (0..r)
            .map(|_| rand_distr::StandardNormal.sample(&mut rng))
            .collect();
        dense.step(&eta);
    }
    eprintln!(
        "modal vs dense: {worst:e}, noise rank {}",
        plan.info.noise_rank
    );
    assert!(
        worst < 1e-9,
        "modal vs dense: worst relative deviation {worst:e}"
    );
}

/// Standard deviation of the time average of z^2 over T for z = s + n (s harmonic, n Gaussian):
/// `var = (1/T) [4 int_0^inf R_n^2 + 8 int_0^inf R_s R_n]` with the analytic `R_n(tau)`.
fn predicted_sigma(
    plan: &SimulationPlan,
    cov: &ambfdi::analysis::Covariance,
    iz: usize,
    t: f64,
) -> f64 {
    let phi = plan.discretisation.phi();
    let n = phi.nrows();
    let h = plan.h;
    let mut r = DVector::zeros(n).transpose();
    r[iz] = 1.0;
    let p_row = cov.p_noise.row(iz).clone_owned();
    let zs = cov.x_harmonic[iz].norm_sqr() * 0.5;
    let (mut i1, mut i2) = (0.0, 0.0);
    let steps = (2.0 / h) as usize; // 2 s: every mode has decayed by e^-50
    for m in 0..steps {
        let rn = (&r * p_row.transpose())[(0, 0)];
        let rs = zs * (cov.omega * m as f64 * h).cos();
        let w = if m == 0 { 0.5 * h } else { h };
        i1 += w * rn * rn;
        i2 += w * rs * rn;
        r = &r * &phi;
    }
    ((4.0 * i1 + 8.0 * i2) / t).sqrt()
}

#[test]
fn sample_correlation_converges_as_one_over_sqrt_t() {
    let rig = reference();
    let cl = rig.closed_loop().unwrap();
    let cov = covariance(&cl, &rig.excitation).unwrap();
    let labels: Vec<String> = vec!["z1".into(), "z4".into()];
    let plan = SimulationPlan::new(&cl, &rig.excitation, &labels, View::True, 10000.0).unwrap();
    let iz = cl.state_index("z1").unwrap();
    let exact = cov.p[(iz, iz)];
    let s1 = predicted_sigma(&plan, &cov, iz, 1.0);
    let s16 = s1 / 4.0;
    let rel16 = s16 / exact;
    // method.md: about 1.7 % at 1 s, hence about 0.4 % at 16 s.
    assert!(
        rel16 > 0.002 && rel16 < 0.008,
        "predicted relative scatter at 16 s {rel16}"
    );
    let (mut e1, mut n1, mut e16) = (0.0, 0, Vec::new());
    for seed in 0..8 {
        let mut w1 = WindowedCorrelation::new(labels.clone(), vec![(0, 0)], 10_000).unwrap();
        let mut w16 = WindowedCorrelation::new(labels.clone(), vec![(0, 0)], 160_000).unwrap();
        let mut fan = ambfdi::simulation::FanOut(vec![&mut w1, &mut w16]);
        run(
            &plan,
            RunOptions {
                seed: 1000 + seed,
                n_samples: 160_000,
                stationary_start: true,
            },
            &mut fan,
            &mut |_| {},
        )
        .unwrap();
        for v in w1.series(0) {
            e1 += (v - exact).powi(2);
            n1 += 1;
        }
        let e = w16.series(0)[0] - exact;
        assert!(
            e.abs() < 4.5 * s16,
            "seed {seed}: 16 s error {:.3} % vs sigma {:.3} %",
            100.0 * e / exact,
            100.0 * rel16
        );
        e16.push(e);
    }
    let rms1 = (e1 / n1 as f64).sqrt();
    let rms16 = (e16.iter().map(|e| e * e).sum::<f64>() / 8.0).sqrt();
    eprintln!(
        "R(z1,z1): predicted scatter {:.3} % at 1 s, {:.3} % at 16 s; observed {:.3} % and {:.3} %",
        100.0 * s1 / exact,
        100.0 * s16 / exact,
        100.0 * rms1 / exact,
        100.0 * rms16 / exact
    );
    assert!(
        rms1 / s1 > 0.7 && rms1 / s1 < 1.3,
        "1 s: rms {:.3e} vs predicted {:.3e}",
        rms1,
        s1
    );
    assert!(
        rms16 / s16 > 0.3 && rms16 / s16 < 2.0,
        "16 s: rms {:.3e} vs predicted {:.3e}",
        rms16,
        s16
    );
    assert!(
        rms16 < rms1 / 2.0,
        "the error must shrink with T: {rms1:e} -> {rms16:e}"
    );
}

#[test]
fn same_seed_same_samples_other_seed_other_samples() {
    let rig = reference();
    let cl = rig.closed_loop().unwrap();
    let labels = default_channel_labels(&cl);
    let plan = SimulationPlan::new(&cl, &rig.excitation, &labels, View::True, 10000.0).unwrap();
    let go = |seed| {
        let mut s = VecSink::default();
        run(
            &plan,
            RunOptions {
                seed,
                n_samples: 1500,
                stationary_start: true,
            },
            &mut s,
            &mut |_| {},
        )
        .unwrap();
        s.y
    };
    let (a, b, c) = (go(7), go(7), go(8));
    assert!(
        a.iter()
            .flatten()
            .zip(b.iter().flatten())
            .all(|(x, y)| x.to_bits() == y.to_bits())
    );
    assert!(
        a.iter()
            .flatten()
            .zip(c.iter().flatten())
            .any(|(x, y)| x != y)
    );
}

#[test]
fn analytic_lagged_correlation_matches_the_discretisation() {
    // R(h) = P Phi^T exactly for the noise part; the harmonic part rotates by Omega h.
    let rig = reference();
    let cl = rig.closed_loop().unwrap();
    let cov = covariance(&cl, &rig.excitation).unwrap();
    let labels = default_channel_labels(&cl);
    let plan = SimulationPlan::new(&cl, &rig.excitation, &labels, View::True, 10000.0).unwrap();
    let h = plan.h;
    let lag = cov.lagged(&cl, h).unwrap();
    let want_noise = &cov.p_noise * plan.discretisation.phi().transpose();
    let x = &cov.x_harmonic;
    let rot = Complex::from_polar(1.0, -cov.omega * h);
    let n = cl.n_states();
    let want_h = DMatrix::from_fn(n, n, |i, j| 0.5 * (x[i] * x[j].conj() * rot).re);
    let want = want_noise + want_h;
    for (a, b) in [("z1", "z1"), ("xc1_z1", "z1"), ("z1", "dz1"), ("z3", "z4")] {
        let (i, j) = (cl.state_index(a).unwrap(), cl.state_index(b).unwrap());
        let rel = (lag[(i, j)] - want[(i, j)]).abs() / (cov.p[(i, i)] * cov.p[(j, j)]).sqrt();
        assert!(rel < 1e-9, "R_{a}{b}(h): {rel:e}");
    }
    assert!(cov.lagged(&cl, -1.0).is_err());
}

/// Fails after `left` blocks.
struct Failing {
    left: usize,
    seen: VecSink,
}

impl ambfdi::simulation::SampleSink for Failing {
    fn accept(
        &mut self,
        k: u64,
        t: f64,
        y: &[f64],
    ) -> Result<(), ambfdi::simulation::SimulationError> {
        ambfdi::simulation::SampleSink::accept(&mut self.seen, k, t, y)
    }

    fn accept_block(
        &mut self,
        k0: u64,
        rate: f64,
        b: usize,
        y: &[f64],
    ) -> Result<(), ambfdi::simulation::SimulationError> {
        if self.left == 0 {
            return Err(ambfdi::simulation::SimulationError::Sink("full".into()));
        }
        self.left -= 1;
        for s in 0..b {
            let v: Vec<f64> = (0..y.len() / b).map(|c| y[c * b + s]).collect();
            self.seen
                .accept(k0 + s as u64, (k0 + s as u64) as f64 / rate, &v)?;
        }
        Ok(())
    }
}

#[test]
fn pipelined_gives_the_same_bits_and_stops_on_a_sink_error() {
    let rig = reference();
    let cl = rig.closed_loop().unwrap();
    let labels = vec!["z1".to_string(), "xc1_z1".to_string()];
    let plan = SimulationPlan::new(&cl, &rig.excitation, &labels, View::True, 1e4).unwrap();
    let options = RunOptions {
        seed: 7,
        n_samples: 5 * ambfdi::simulation::BLOCK as u64 + 17,
        stationary_start: true,
    };
    let mut a = VecSink::default();
    run(&plan, options, &mut a, &mut |_| {}).unwrap();
    let mut b = VecSink::default();
    ambfdi::simulation::run_pipelined(&plan, options, &mut b, &mut |_| {}).unwrap();
    assert_eq!(a.y.len(), b.y.len());
    for (x, y) in a.y.iter().zip(b.y.iter()) {
        for (u, v) in x.iter().zip(y.iter()) {
            assert_eq!(u.to_bits(), v.to_bits());
        }
    }
    // Over several batches of 8 blocks, with the modal input of each block formed on the noise
    // thread always, never, every other block, or as `run_pipelined` chooses: the same bits.
    let several = RunOptions {
        n_samples: 29 * ambfdi::simulation::BLOCK as u64 + 5,
        ..options
    };
    let mut a = VecSink::default();
    run(&plan, several, &mut a, &mut |_| {}).unwrap();
    let policies: [&(dyn Fn(usize, usize) -> bool + Sync); 4] = [
        &|_, _| true,
        &|_, _| false,
        &|_, j| j % 2 == 0,
        &|queued, _| queued > 0,
    ];
    for (p, on_noise_thread) in policies.into_iter().enumerate() {
        let mut b = VecSink::default();
        ambfdi::simulation::pipelined(&plan, several, &mut b, &mut |_| {}, on_noise_thread)
            .unwrap();
        assert_eq!(a.y.len(), b.y.len(), "policy {p}");
        for (x, y) in a.y.iter().zip(b.y.iter()) {
            for (u, v) in x.iter().zip(y.iter()) {
                assert_eq!(u.to_bits(), v.to_bits(), "policy {p}");
            }
        }
    }
    // A sink that fails early: an error, not a hang (the noise thread runs ahead and stops).
    let long = RunOptions {
        n_samples: 1000 * ambfdi::simulation::BLOCK as u64,
        ..options
    };
    let mut f = Failing {
        left: 2,
        seen: VecSink::default(),
    };
    let e = ambfdi::simulation::run_pipelined(&plan, long, &mut f, &mut |_| {}).unwrap_err();
    assert_eq!(e.to_string(), "full");
    assert_eq!(f.seen.y.len(), 2 * ambfdi::simulation::BLOCK);
    assert_eq!(
        f.seen.y[ambfdi::simulation::BLOCK + 3],
        a.y[ambfdi::simulation::BLOCK + 3]
    );
}
