//! A SISO transfer function `num(s)/den(s)` (descending powers) and its realisation in a
//! frequency-scaled controllable canonical form.

use nalgebra::{Complex, DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::{ControllerError, StateSpace};

/// `num(s)/den(s)`, coefficients in descending powers of s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TransferFunction {
    /// Numerator coefficients (descending powers).
    pub num: Vec<f64>,
    /// Denominator coefficients (descending powers).
    pub den: Vec<f64>,
}

impl TransferFunction {
    /// Validate: finite, non-empty, a non-zero leading denominator coefficient, proper.
    ///
    /// # Errors
    /// [`ControllerError::TransferFunction`] with the reason.
    pub fn new(num: Vec<f64>, den: Vec<f64>) -> Result<Self, ControllerError> {
        let tf = TransferFunction { num, den };
        tf.validate()?;
        Ok(tf)
    }

    /// As [`TransferFunction::new`].
    ///
    /// # Errors
    /// [`ControllerError::TransferFunction`] with the reason.
    pub fn validate(&self) -> Result<(), ControllerError> {
        let bad = |m: String| Err(ControllerError::TransferFunction(m));
        if self.num.is_empty() || self.den.is_empty() {
            return bad("num and den must both have at least one coefficient".into());
        }
        if let Some(v) = self
            .num
            .iter()
            .chain(self.den.iter())
            .find(|v| !v.is_finite())
        {
            return bad(format!("coefficient {v} is not finite"));
        }
        let den = trim(&self.den);
        if den.is_empty() {
            return bad("den is identically zero".into());
        }
        let num = trim(&self.num);
        if num.len() > den.len() {
            return bad(format!(
                "improper: numerator degree {} exceeds denominator degree {}",
                num.len() - 1,
                den.len() - 1
            ));
        }
        Ok(())
    }

    /// Value at complex `s` (Horner).
    pub fn eval(&self, s: Complex<f64>) -> Complex<f64> {
        horner(&self.num, s) / horner(&self.den, s)
    }

    /// Realise in the frequency-scaled controllable canonical form.
    ///
    /// With the denominator made monic, `s^n + a_{n-1} s^{n-1} + ... + a_0`, and
    /// `w0 = max_k |a_k|^(1/(n-k))` (1 if all a_k are zero), the states are
    /// `xc_i = w0^(n-i+1) s^(i-1) X(s)` with `X = V/den`:
    /// `Ac` has `w0` on the super-diagonal and last row `-a_k / w0^(n-k-1)`, `Bc = w0 e_n`,
    /// `Cc_k = (b_k - b_n a_k) / w0^(n-k)`, `Dc = b_n` (b the numerator padded to degree n).
    /// Every entry is then of the size of w0, which keeps the closed loop well scaled.
    ///
    /// # Errors
    /// As [`TransferFunction::validate`].
    pub fn realise(&self) -> Result<StateSpace, ControllerError> {
        self.validate()?;
        let den = trim(&self.den);
        let lead = den[0];
        let n = den.len() - 1;
        // a[k] is the coefficient of s^k of the monic denominator, k = 0..n-1.
        let a: Vec<f64> = (0..n).map(|k| den[n - k] / lead).collect();
        let num = trim(&self.num);
        let mut b = vec![0.0; n + 1]; // b[k] coefficient of s^k
        for (i, v) in num.iter().rev().enumerate() {
            b[i] = v / lead;
        }
        if n == 0 {
            return StateSpace::new(
                DMatrix::zeros(0, 0),
                DVector::zeros(0),
                DVector::zeros(0),
                b[0],
            )
            .map_err(Into::into);
        }
        let w0 = (0..n)
            .filter(|&k| a[k] != 0.0)
            .map(|k| a[k].abs().powf(1.0 / (n - k) as f64))
            .fold(0.0_f64, f64::max);
        let w0 = if w0 > 0.0 { w0 } else { 1.0 };
        let mut am = DMatrix::zeros(n, n);
        for i in 0..n - 1 {
            am[(i, i + 1)] = w0;
        }
        for k in 0..n {
            am[(n - 1, k)] = -a[k] / w0.powi((n - k - 1) as i32);
        }
        let mut bv = DVector::zeros(n);
        bv[n - 1] = w0;
        let d = b[n];
        let cv = DVector::from_fn(n, |k, _| (b[k] - d * a[k]) / w0.powi((n - k) as i32));
        Ok(StateSpace::new(am, bv, cv, d)?)
    }
}

/// Coefficients with leading zeros removed.
fn trim(c: &[f64]) -> Vec<f64> {
    let first = c.iter().position(|v| *v != 0.0).unwrap_or(c.len());
    c[first..].to_vec()
}

fn horner(c: &[f64], s: Complex<f64>) -> Complex<f64> {
    c.iter().fold(Complex::new(0.0, 0.0), |acc, v| {
        acc * s + Complex::new(*v, 0.0)
    })
}

/// Product of two polynomials in descending powers.
pub fn poly_mul(p: &[f64], q: &[f64]) -> Vec<f64> {
    if p.is_empty() || q.is_empty() {
        return Vec::new();
    }
    let mut out = vec![0.0; p.len() + q.len() - 1];
    for (i, a) in p.iter().enumerate() {
        for (j, b) in q.iter().enumerate() {
            out[i + j] += a * b;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn test_points() -> Vec<Complex<f64>> {
        vec![
            Complex::new(0.0, 2.0 * std::f64::consts::PI * 50.0),
            Complex::new(-30.0, 900.0),
            Complex::new(0.0, 2.0 * std::f64::consts::PI * 1234.0),
            Complex::new(150.0, -7000.0),
            Complex::new(-5.0, 0.0),
        ]
    }

    #[test]
    fn realisation_round_trips_proper_and_strictly_proper() {
        let cases = [
            (vec![3.0, 5.0e3, 2.0e7], vec![1.0, 2.0e3, 4.0e6, 1.0e9]),
            (vec![2.0, 1.0, 7.0], vec![4.0, 8.0, 3.0]),
            (vec![0.0, 0.0, 1.0e6], vec![1.0, 1.0e3, 0.0]),
        ];
        for (num, den) in cases {
            let tf = TransferFunction::new(num, den).unwrap();
            let ss = tf.realise().unwrap();
            for s in test_points() {
                let want = tf.eval(s);
                let got = ss.eval(s).unwrap();
                assert!(
                    (want - got).norm() <= 1e-11 * want.norm(),
                    "{s}: {want} vs {got}"
                );
            }
        }
    }

    #[test]
    fn improper_and_empty_are_errors() {
        assert!(TransferFunction::new(vec![1.0, 0.0, 0.0], vec![1.0, 1.0]).is_err());
        assert!(TransferFunction::new(vec![1.0], vec![0.0, 0.0]).is_err());
        assert!(TransferFunction::new(vec![f64::NAN], vec![1.0]).is_err());
    }
}
