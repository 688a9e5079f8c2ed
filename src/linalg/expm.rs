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
