//! Textbook examples: uniform Euler–Bernoulli beams against their closed-form frequencies
//! (Blevins, *Formulas for Natural Frequency and Mode Shape*, 1979, table 8-1).

use ambfdi::analysis::undamped_frequencies;
use ambfdi::bearing::{Bearing, LinearBearing};
use ambfdi::closed_loop::ClosedLoop;
use ambfdi::rotor::{Rotor, RotorOptions, ShaftElement};

const L: f64 = 1.0;
const D: f64 = 0.05;
const E: f64 = 2.1e11;
const RHO: f64 = 7850.0;

fn beam(n: usize) -> Rotor {
    let e = ShaftElement::tube(L / n as f64, D, 0.0, E, RHO);
    Rotor::new(vec![e; n], vec![], 0.0, RotorOptions::default()).unwrap()
}

fn sqrt_ei_over_rho_a() -> f64 {
    let e = ShaftElement::tube(1.0, D, 0.0, E, RHO);
    (E * e.area_moment / (RHO * e.area)).sqrt()
}

/// Frequencies per plane: the y and z planes are identical, so take every other value.
fn per_plane(f: &[f64]) -> Vec<f64> {
    f.iter().step_by(2).copied().collect()
}

#[test]
fn pinned_pinned_first_three_within_0_1_percent() {
    let n = 40;
    let rotor = beam(n);
    // Pins as stiff translational springs (a penalty far above the beam's own stiffness).
    let k_pin = 1e6 * E * ShaftElement::tube(L / n as f64, D, 0.0, E, RHO).area_moment
        / (L / n as f64).powi(3);
    let bearings = [0, n].map(|node| {
        Bearing::Linear(LinearBearing {
            node,
            kyy: k_pin,
            kzz: k_pin,
            cyy: 0.0,
            czz: 0.0,
        })
    });
    let cl = ClosedLoop::build(&rotor, &bearings, 0.0).unwrap();
    let f = per_plane(&undamped_frequencies(cl.m(), cl.k()).unwrap());
    for (i, got) in f.iter().take(3).enumerate() {
        let k = (i + 1) as f64;
        let want = (k * std::f64::consts::PI / L).powi(2) * sqrt_ei_over_rho_a()
            / (2.0 * std::f64::consts::PI);
        let rel = (got - want).abs() / want;
        assert!(
            rel < 1e-3,
            "mode {}: {got} Hz vs {want} Hz ({rel:e})",
            i + 1
        );
    }
}

#[test]
fn free_free_first_three_within_0_1_percent() {
    let rotor = beam(40);
    let mats = rotor.matrices();
    let f = per_plane(&undamped_frequencies(&mats.m, &mats.k).unwrap());
    // Two rigid-body modes per plane (zero up to round-off, relative to the first bending mode).
    assert!(
        f[0] < 1e-4 * f[2] && f[1] < 1e-4 * f[2],
        "rigid-body modes {:?}",
        &f[..3]
    );
    for (i, bl) in [4.730040745, 7.853204624, 10.995607838].iter().enumerate() {
        let want = (bl / L).powi(2) * sqrt_ei_over_rho_a() / (2.0 * std::f64::consts::PI);
        let got = f[i + 2];
        let rel = (got - want).abs() / want;
        assert!(
            rel < 1e-3,
            "mode {}: {got} Hz vs {want} Hz ({rel:e})",
            i + 1
        );
    }
}
