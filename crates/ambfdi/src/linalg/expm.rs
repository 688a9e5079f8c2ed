//! Matrix exponential (scaling and squaring with Pade approximants, Al-Mohy & Higham (2009),
//! via nalgebra) and exact discretisations by block exponentials, Van Loan (1978).

use nalgebra::DMatrix;

use super::{
    LinalgError, balance, check_finite, check_shape, check_square, check_symmetric, symmetrize,
};

/// Above this 1-norm the argument is pre-scaled by a power of two (and squared back), which
/// keeps nalgebra's backward-error estimate (`|A|^27`) from overflowing.
const PRESCALE_NORM: f64 = 1_048_576.0;

fn one_norm(a: &DMatrix<f64>) -> f64 {
    a.column_iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Nearest power of two to `x > 0`.
fn pow2_near(x: f64) -> f64 {
    if x > 0.0 && x.is_finite() {
        2f64.powi(x.log2().round().clamp(-1000.0, 1000.0) as i32)
    } else {
        1.0
    }
}

fn check_step(what: &'static str, h: f64) -> Result<(), LinalgError> {
    if !(h.is_finite() && h >= 0.0) {
        return Err(LinalgError::InvalidParameter { what, value: h });
    }
    Ok(())
}

/// `e^A` by scaling and squaring with Pade approximants (Al-Mohy & Higham 2009, nalgebra);
/// errors when the result overflows.
pub fn expm(a: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
    let n = check_square("expm", a)?;
    check_finite("expm", a)?;
    if n == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    let norm = one_norm(a);
    let overflow = || LinalgError::NonFiniteResult { what: "expm", norm };
    if !norm.is_finite() {
        return Err(overflow());
    }
    let mut squarings = 0;
    let mut m = a.clone();
    if norm > PRESCALE_NORM {
        squarings = (norm / PRESCALE_NORM).log2().ceil() as i32;
        m *= 2f64.powi(-squarings);
    }
    let mut e = m.exp();
    for _ in 0..squarings {
        if !e.iter().all(|v| v.is_finite()) {
            return Err(overflow());
        }
        e = &e * &e;
    }
    if !e.iter().all(|v| v.is_finite()) {
        return Err(overflow());
    }
    Ok(e)
}

/// `e^A = D e^{A_b} D^{-1}` with `A_b = D^{-1} A D` balanced (LAPACK `dgebal` scaling).
pub fn expm_balanced(a: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
    let (ab, d) = balance(a)?;
    d.from_balanced_square(&expm(&ab)?)
}

/// Exact discretisation of `x' = A x + w`, `E[w w^T] = Q delta`, over a step `h`
/// (Van Loan 1978): `Phi = e^{Ah}` and `Qd = int_0^h e^{As} Q e^{A^T s} ds` (symmetrised),
/// from the exponential of `[[-A, Q], [0, A^T]] h`.
pub fn van_loan(
    a: &DMatrix<f64>,
    w_q: &DMatrix<f64>,
    h: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>), LinalgError> {
    let n = check_square("van_loan: A", a)?;
    check_finite("van_loan: A", a)?;
    check_shape("van_loan: Q", w_q, n, n)?;
    check_finite("van_loan: Q", w_q)?;
    check_symmetric("van_loan: Q", w_q)?;
    check_step("van_loan: h", h)?;
    // Qd is linear in Q: scale Q by a power of two to the size of A (exact), undo at the end.
    let (na, nq) = (one_norm(a), one_norm(w_q));
    let sigma = if na > 0.0 && nq > 0.0 {
        pow2_near(na / nq)
    } else {
        1.0
    };
    let mut m = DMatrix::zeros(2 * n, 2 * n);
    for j in 0..n {
        for i in 0..n {
            m[(i, j)] = -a[(i, j)] * h;
            m[(i, n + j)] = w_q[(i, j)] * (sigma * h);
            m[(n + i, n + j)] = a[(j, i)] * h;
        }
    }
    let e = expm(&m)?;
    let phi = e.view((n, n), (n, n)).transpose();
    let mut qd = &phi * e.view((0, n), (n, n)) / sigma;
    symmetrize(&mut qd);
    Ok((phi, qd))
}

/// [`van_loan`] on the balanced `A_b = D^{-1} A D`, `Q_b = D^{-1} Q D^{-1}`; returns
/// `Phi = D Phi_b D^{-1}`, `Qd = D Qd_b D`.
pub fn van_loan_balanced(
    a: &DMatrix<f64>,
    w_q: &DMatrix<f64>,
    h: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>), LinalgError> {
    let n = check_square("van_loan: A", a)?;
    check_shape("van_loan: Q", w_q, n, n)?;
    let (ab, d) = balance(a)?;
    let (phi, qd) = van_loan(&ab, &d.to_balanced_sym(w_q)?, h)?;
    Ok((d.from_balanced_square(&phi)?, d.from_balanced_sym(&qd)?))
}

/// Zero-order-hold discretisation (Van Loan 1978): `Phi = e^{Ah}` and
/// `Gamma = int_0^h e^{As} ds B`, from the exponential of `[[A, B], [0, 0]] h` (A may be singular).
pub fn zoh(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    h: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>), LinalgError> {
    let n = check_square("zoh: A", a)?;
    check_finite("zoh: A", a)?;
    let m = b.ncols();
    check_shape("zoh: B", b, n, m)?;
    check_finite("zoh: B", b)?;
    check_step("zoh: h", h)?;
    // Gamma is linear in B: balance the block sizes by an exact power of two.
    let (na, nb) = (one_norm(a), one_norm(b));
    let sigma = if na > 0.0 && nb > 0.0 {
        pow2_near(na / nb)
    } else {
        1.0
    };
    let mut big = DMatrix::zeros(n + m, n + m);
    big.view_mut((0, 0), (n, n)).copy_from(&(a * h));
    big.view_mut((0, n), (n, m)).copy_from(&(b * (sigma * h)));
    let e = expm(&big)?;
    let phi = e.view((0, 0), (n, n)).into_owned();
    let gamma = e.view((0, n), (n, m)) / sigma;
    Ok((phi, gamma))
}

/// `Gamma = int_0^h e^{As} ds B` (zero-order-hold input matrix, Van Loan 1978).
pub fn zoh_input(a: &DMatrix<f64>, b: &DMatrix<f64>, h: f64) -> Result<DMatrix<f64>, LinalgError> {
    Ok(zoh(a, b, h)?.1)
}

/// [`zoh`] on the balanced `A_b = D^{-1} A D`, `B_b = D^{-1} B`; returns
/// `Phi = D Phi_b D^{-1}`, `Gamma = D Gamma_b`.
pub fn zoh_balanced(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    h: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>), LinalgError> {
    let n = check_square("zoh: A", a)?;
    check_shape("zoh: B", b, n, b.ncols())?;
    let (ab, d) = balance(a)?;
    let (phi, gamma) = zoh(&ab, &d.to_balanced_columns(b)?, h)?;
    Ok((
        d.from_balanced_square(&phi)?,
        d.from_balanced_columns(&gamma)?,
    ))
}

/// [`zoh_input`] with balancing, see [`zoh_balanced`].
pub fn zoh_input_balanced(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    h: f64,
) -> Result<DMatrix<f64>, LinalgError> {
    Ok(zoh_balanced(a, b, h)?.1)
}

#[cfg(test)]
mod tests {
    use super::super::lyapunov::lyapunov_balanced;
    use super::super::testutil::{low_rank_q, randn, random_stable, rotor_like};
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::ChaCha8Rng;

    fn dm(r: usize, c: usize, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(r, c, v)
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
    }

    #[test]
    fn scalar_closed_forms() {
        let (a, q, b, h) = (-3.0_f64, 2.0_f64, 0.5_f64, 0.1_f64);
        let e = expm(&dm(1, 1, &[a * h])).unwrap();
        assert!(rel(e[(0, 0)], (a * h).exp()) < 4.0 * f64::EPSILON);
        let (phi, qd) = van_loan(&dm(1, 1, &[a]), &dm(1, 1, &[q]), h).unwrap();
        assert!(rel(phi[(0, 0)], (a * h).exp()) < 1e-15);
        let qd_exact = q * ((2.0 * a * h).exp() - 1.0) / (2.0 * a);
        assert!(
            rel(qd[(0, 0)], qd_exact) < 1e-14,
            "{} vs {qd_exact}",
            qd[(0, 0)]
        );
        let g = zoh_input(&dm(1, 1, &[a]), &dm(1, 1, &[b]), h).unwrap();
        let g_exact = ((a * h).exp() - 1.0) / a * b;
        assert!(
            rel(g[(0, 0)], g_exact) < 1e-14,
            "{} vs {g_exact}",
            g[(0, 0)]
        );
        // balanced variants agree
        let (phib, qdb) = van_loan_balanced(&dm(1, 1, &[a]), &dm(1, 1, &[q]), h).unwrap();
        assert!(rel(phib[(0, 0)], phi[(0, 0)]) < 1e-15 && rel(qdb[(0, 0)], qd[(0, 0)]) < 1e-15);
    }

    #[test]
    fn rotation_and_integrators() {
        // e^{[[0, w], [-w, 0]] h} is a rotation
        let (w, h) = (3.0_f64, 0.7_f64);
        let e = expm(&dm(2, 2, &[0.0, w * h, -w * h, 0.0])).unwrap();
        let (c, s) = ((w * h).cos(), (w * h).sin());
        assert!((e - dm(2, 2, &[c, s, -s, c])).norm() < 1e-15);
        // double integrator (singular A): Gamma = [h^2/2; h], Qd = [[h^3/3, h^2/2], [h^2/2, h]]
        let a = dm(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let (phi, g) = zoh(&a, &dm(2, 1, &[0.0, 1.0]), h).unwrap();
        assert!((phi - dm(2, 2, &[1.0, h, 0.0, 1.0])).norm() < 1e-15);
        assert!((g - dm(2, 1, &[h * h / 2.0, h])).norm() < 1e-15);
        let (_, qd) = van_loan(&a, &dm(2, 2, &[0.0, 0.0, 0.0, 1.0]), h).unwrap();
        let exact = dm(2, 2, &[h.powi(3) / 3.0, h * h / 2.0, h * h / 2.0, h]);
        assert!((&qd - &exact).norm() < 1e-15, "{qd}");
        assert_eq!(qd, qd.transpose());
        // h = 0
        let (phi0, qd0) = van_loan(&a, &DMatrix::identity(2, 2), 0.0).unwrap();
        assert_eq!(phi0, DMatrix::identity(2, 2));
        assert_eq!(qd0, DMatrix::zeros(2, 2));
    }

    #[test]
    fn discrete_lyapunov_consistency() {
        // P = Phi P Phi^T + Qd for the continuous Lyapunov solution P of (A, Q); checked in
        // the (exactly) balanced coordinates, where n eps ||Phi||^2 ||P|| is an honest bound.
        let cases = [
            (random_stable(10, 31), 0.05, false),
            (random_stable(40, 32), 0.3, false),
            (rotor_like(20, 33).0, 1e-3, true),
            (rotor_like(20, 35).0, 1e-5, true),
        ];
        for (a, h, balanced) in cases {
            let n = a.nrows();
            let q = low_rank_q(n, 3, 34);
            let p = lyapunov_balanced(&a, &q).unwrap().p;
            let (phi, qd) = if balanced {
                van_loan_balanced(&a, &q, h).unwrap()
            } else {
                van_loan(&a, &q, h).unwrap()
            };
            assert_eq!(qd, qd.transpose());
            let (_, d) = balance(&a).unwrap();
            let (pb, qdb) = (
                d.to_balanced_sym(&p).unwrap(),
                d.to_balanced_sym(&qd).unwrap(),
            );
            let phib = d.to_balanced_square(&phi).unwrap();
            let r = &phib * &pb * phib.transpose() + &qdb - &pb;
            let scale = phib.norm().powi(2) * pb.norm() + qdb.norm() + pb.norm();
            let err = r.norm() / scale;
            assert!(
                err < 100.0 * n as f64 * f64::EPSILON,
                "n={n} h={h}: {err:e}"
            );
            let phi2 = if balanced {
                expm_balanced(&(&a * h)).unwrap()
            } else {
                expm(&(&a * h)).unwrap()
            };
            // scaling-and-squaring error grows with ||A h|| for strongly non-normal A
            let phi2b = d.to_balanced_square(&phi2).unwrap();
            let diff = (&phi2b - &phib).norm() / phib.norm();
            let nah = d.to_balanced_square(&a).unwrap().norm() * h;
            assert!(diff <= 1e4 * f64::EPSILON * nah.max(1.0), "n={n}: {diff:e}");
        }
    }

    #[test]
    fn modal_closed_form_reference() {
        // A = S M S^{-1} with oscillator blocks M_k, e^{M_k h} in closed form
        let (n, m) = (20, 10);
        let mut rng = ChaCha8Rng::seed_from_u64(33);
        let (mut blk, mut eref) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
        for h in [1e-5, 1e-3] {
            for k in 0..m {
                let w = 10f64.powf(1.0 + 3.0 * k as f64 / (m - 1) as f64);
                let z = 0.002 * 25f64.powf(((k * 7) % m) as f64 / m as f64);
                let mk = dm(2, 2, &[0.0, 1.0, -w * w, -2.0 * z * w]);
                let wd = w * (1.0 - z * z).sqrt();
                let ek = ((wd * h).cos() * DMatrix::identity(2, 2)
                    + (&mk + DMatrix::identity(2, 2) * (z * w)) * ((wd * h).sin() / wd))
                    * (-z * w * h).exp();
                blk.view_mut((2 * k, 2 * k), (2, 2)).copy_from(&mk);
                eref.view_mut((2 * k, 2 * k), (2, 2)).copy_from(&ek);
            }
            let s = DMatrix::identity(n, n) + randn(n, n, &mut rng) * (0.3 / (n as f64).sqrt());
            let sinv = s.clone().try_inverse().unwrap();
            let a = &s * &blk * &sinv;
            let (ab, d) = balance(&a).unwrap();
            let erb = d.to_balanced_square(&(&s * &eref * &sinv)).unwrap();
            let tol = 1e4 * f64::EPSILON * (ab.norm() * h).max(1.0);
            let e1 = d
                .to_balanced_square(&expm_balanced(&(&a * h)).unwrap())
                .unwrap();
            let e2 = d
                .to_balanced_square(
                    &van_loan_balanced(&a, &DMatrix::identity(n, n), h)
                        .unwrap()
                        .0,
                )
                .unwrap();
            let e3 = d
                .to_balanced_square(&zoh_balanced(&a, &DMatrix::identity(n, 1), h).unwrap().0)
                .unwrap();
            for (name, e) in [("expm", e1), ("van_loan", e2), ("zoh", e3)] {
                let err = (&e - &erb).norm() / erb.norm();
                assert!(err < tol, "{name} h={h}: {err:e} (tol {tol:e})");
            }
        }
    }

    #[test]
    fn zoh_matches_integral_formula() {
        // for invertible A: Gamma = A^{-1} (e^{Ah} - I) B
        let a = random_stable(12, 41);
        let b = low_rank_q(12, 2, 42).columns(0, 2).into_owned();
        let h = 0.2;
        let (phi, g) = zoh(&a, &b, h).unwrap();
        let inv = a.clone().try_inverse().unwrap();
        let exact = inv * (&phi - DMatrix::identity(12, 12)) * &b;
        assert!((&g - &exact).norm() < 1e-12 * exact.norm());
        let gb = zoh_input_balanced(&a, &b, h).unwrap();
        assert!((&gb - &exact).norm() < 1e-12 * exact.norm());
    }

    #[test]
    fn errors_and_overflow() {
        let a = DMatrix::identity(2, 2) * -1.0;
        assert!(matches!(
            expm(&DMatrix::zeros(2, 3)),
            Err(LinalgError::NotSquare { .. })
        ));
        assert!(matches!(
            van_loan(&a, &DMatrix::identity(3, 3), 0.1),
            Err(LinalgError::DimensionMismatch { rows: 3, .. })
        ));
        assert!(matches!(
            zoh(&a, &DMatrix::zeros(3, 1), 0.1),
            Err(LinalgError::DimensionMismatch { .. })
        ));
        assert!(matches!(
            van_loan(&a, &DMatrix::identity(2, 2), -0.1),
            Err(LinalgError::InvalidParameter { .. })
        ));
        assert!(matches!(
            zoh(&a, &DMatrix::zeros(2, 1), f64::NAN),
            Err(LinalgError::InvalidParameter { .. })
        ));
        let mut bad = a.clone();
        bad[(1, 0)] = f64::INFINITY;
        assert!(matches!(
            expm(&bad),
            Err(LinalgError::NonFinite { row: 1, col: 0, .. })
        ));
        assert!(matches!(
            van_loan(&a, &dm(2, 2, &[1.0, 2.0, 0.0, 1.0]), 0.1),
            Err(LinalgError::NotSymmetric { .. })
        ));
        // e^{1000} overflows; huge norms are pre-scaled instead of looping forever
        assert!(matches!(
            expm(&(DMatrix::identity(2, 2) * 1000.0)),
            Err(LinalgError::NonFiniteResult { .. })
        ));
        assert!(expm(&(DMatrix::identity(3, 3) * 1e300)).is_err());
        let big = expm(&dm(2, 2, &[-1e7, 1e12, 0.0, -1e7])).unwrap();
        assert!(big.iter().all(|v| v.is_finite()));
        assert_eq!(expm(&DMatrix::zeros(0, 0)).unwrap().len(), 0);
        assert_eq!(
            expm(&DMatrix::zeros(3, 3)).unwrap(),
            DMatrix::identity(3, 3)
        );
    }
}
