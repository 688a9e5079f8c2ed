//! The reference AMB controller: PID with a filtered derivative, a lead section and a second-order
//! low-pass, scaled by the design gain `ki |kp| ks` (method.md section 3), realised with the
//! specified, physically meaningful states.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

use super::transfer_function::poly_mul;
use super::{ControllerError, StateSpace, TransferFunction};

/// Parameters of the PID + lead + low-pass design.
///
/// | name | default | unit | range |
/// |---|---|---|---|
/// | `kp` | 6500 | N/m | finite |
/// | `kd` | 40 | N s/m | finite |
/// | `ki` | 1.0e5 | N/(m s) | finite |
/// | `derivative_filter_hz` | 1500 | Hz | > 0 (tau_d = 1/(2 pi f)) |
/// | `lead_zero_hz` | 400 | Hz | > 0 |
/// | `lead_pole_hz` | 1000 | Hz | > 0 |
/// | `lead_zero_damping` | 0.7 | - | > 0 |
/// | `lead_pole_damping` | 0.7 | - | > 0 |
/// | `lowpass_hz` | 2000 | Hz | > 0 |
/// | `lowpass_damping` | 0.7071 | - | > 0 |
/// | `design_gain` | ki_bearing * abs(kp_amp) * ks = 38000 | N/V | > 0 |
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PidLeadDesign {
    /// Proportional gain (N/m).
    pub kp: f64,
    /// Derivative gain (N s/m).
    pub kd: f64,
    /// Integral gain (N/(m s)).
    pub ki: f64,
    /// Corner frequency of the derivative filter (Hz).
    pub derivative_filter_hz: f64,
    /// Lead numerator natural frequency (Hz).
    pub lead_zero_hz: f64,
    /// Lead denominator natural frequency (Hz).
    pub lead_pole_hz: f64,
    /// Lead numerator damping.
    pub lead_zero_damping: f64,
    /// Lead denominator damping.
    pub lead_pole_damping: f64,
    /// Low-pass natural frequency (Hz).
    pub lowpass_hz: f64,
    /// Low-pass damping.
    pub lowpass_damping: f64,
    /// `ki |kp| ks` of the bearing the design is for (N/V): converts N/m gains to V/V.
    pub design_gain: f64,
}

impl PidLeadDesign {
    /// The method.md reference design for a given design gain (38000 N/V on the reference rig).
    #[allow(clippy::approx_constant)] // 0.7071 is the value method.md specifies, not 1/sqrt(2)
    pub fn reference(design_gain: f64) -> Self {
        PidLeadDesign {
            kp: 6500.0,
            kd: 40.0,
            ki: 1.0e5,
            derivative_filter_hz: 1500.0,
            lead_zero_hz: 400.0,
            lead_pole_hz: 1000.0,
            lead_zero_damping: 0.7,
            lead_pole_damping: 0.7,
            lowpass_hz: 2000.0,
            lowpass_damping: 0.7071,
            design_gain,
        }
    }

    /// Check the parameters.
    ///
    /// # Errors
    /// [`ControllerError::Design`] naming the parameter and value.
    pub fn validate(&self) -> Result<(), ControllerError> {
        for (name, v) in [("kp", self.kp), ("kd", self.kd), ("ki", self.ki)] {
            if !v.is_finite() {
                return Err(ControllerError::Design(format!(
                    "{name} = {v} must be finite"
                )));
            }
        }
        let positive = [
            ("derivative_filter_hz", self.derivative_filter_hz),
            ("lead_zero_hz", self.lead_zero_hz),
            ("lead_pole_hz", self.lead_pole_hz),
            ("lead_zero_damping", self.lead_zero_damping),
            ("lead_pole_damping", self.lead_pole_damping),
            ("lowpass_hz", self.lowpass_hz),
            ("lowpass_damping", self.lowpass_damping),
            ("design_gain", self.design_gain),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(ControllerError::Design(format!(
                    "{name} = {v} must be finite and positive"
                )));
            }
        }
        Ok(())
    }

    /// The realisation of method.md section 3: states
    /// `[u, u'/wl, lead x3, lead x4, derivative filter, integrator]`, `u = xc1`.
    ///
    /// # Errors
    /// As [`PidLeadDesign::validate`].
    pub fn realise(&self) -> Result<StateSpace, ControllerError> {
        self.validate()?;
        let g = self.design_gain;
        let (kp, kd, ki) = (self.kp / g, self.kd / g, self.ki / g);
        let tau = 1.0 / (2.0 * PI * self.derivative_filter_hz);
        let wn = 2.0 * PI * self.lead_zero_hz;
        let wd = 2.0 * PI * self.lead_pole_hz;
        let (zn, zd) = (self.lead_zero_damping, self.lead_pole_damping);
        let wl = 2.0 * PI * self.lowpass_hz;
        let zl = self.lowpass_damping;
        let g0 = (wd / wn).powi(2);
        // PID output w = [w_x (coefficients on xc1..xc6)] xc + w_v v.
        let w_x = [0.0, 0.0, 0.0, 0.0, -kd / tau, ki];
        let w_v = kp + kd / tau;
        // Lead output l = (1-g0) xc3 + g0 (2 zn wn/wd - 2 zd) xc4 + g0 w.
        let mut l_x = [0.0; 6];
        l_x[2] = 1.0 - g0;
        l_x[3] = g0 * (2.0 * zn * wn / wd - 2.0 * zd);
        for k in 0..6 {
            l_x[k] += g0 * w_x[k];
        }
        let l_v = g0 * w_v;
        let mut a = nalgebra::DMatrix::zeros(6, 6);
        let mut b = nalgebra::DVector::zeros(6);
        // xc1' = wl xc2
        a[(0, 1)] = wl;
        // xc2' = -wl xc1 - 2 zl wl xc2 + wl l
        a[(1, 0)] = -wl;
        a[(1, 1)] = -2.0 * zl * wl;
        for k in 0..6 {
            a[(1, k)] += wl * l_x[k];
        }
        b[1] = wl * l_v;
        // xc3' = wd xc4
        a[(2, 3)] = wd;
        // xc4' = -wd xc3 - 2 zd wd xc4 + wd w
        a[(3, 2)] = -wd;
        a[(3, 3)] = -2.0 * zd * wd;
        for k in 0..6 {
            a[(3, k)] += wd * w_x[k];
        }
        b[3] = wd * w_v;
        // xc5' = (v - xc5)/tau
        a[(4, 4)] = -1.0 / tau;
        b[4] = 1.0 / tau;
        // xc6' = v
        b[5] = 1.0;
        let mut c = nalgebra::DVector::zeros(6);
        c[0] = 1.0;
        Ok(StateSpace::new(a, b, c, 0.0)?)
    }

    /// The same controller as an expanded transfer function `PID * Lead * LP / design_gain`.
    ///
    /// # Errors
    /// As [`PidLeadDesign::validate`].
    pub fn transfer_function(&self) -> Result<TransferFunction, ControllerError> {
        self.validate()?;
        let tau = 1.0 / (2.0 * PI * self.derivative_filter_hz);
        let wn = 2.0 * PI * self.lead_zero_hz;
        let wd = 2.0 * PI * self.lead_pole_hz;
        let wl = 2.0 * PI * self.lowpass_hz;
        let g0 = (wd / wn).powi(2);
        // PID: (kP s (1 + tau s) + kI (1 + tau s) + kD s^2) / (s (1 + tau s))
        let num_pid = [self.kp * tau + self.kd, self.kp + self.ki * tau, self.ki];
        let den_pid = [tau, 1.0, 0.0];
        let num_lead = [g0, g0 * 2.0 * self.lead_zero_damping * wn, g0 * wn * wn];
        let den_lead = [1.0, 2.0 * self.lead_pole_damping * wd, wd * wd];
        let num_lp = [wl * wl];
        let den_lp = [1.0, 2.0 * self.lowpass_damping * wl, wl * wl];
        let num = poly_mul(&poly_mul(&num_pid, &num_lead), &num_lp);
        let den = poly_mul(&poly_mul(&den_pid, &den_lead), &den_lp);
        let scale = self.design_gain * den[0];
        TransferFunction::new(
            num.iter().map(|v| v / scale).collect(),
            den.iter().map(|v| v / den[0]).collect(),
        )
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;
    use nalgebra::Complex;

    #[test]
    fn reference_realisation_matches_method_md_numbers() {
        let ss = PidLeadDesign::reference(38000.0).realise().unwrap();
        let want_a = [
            [0.0, 12566.3706, 0.0, 0.0, 0.0, 0.0],
            [
                -12566.3706,
                -17771.3613,
                -65973.4457,
                -65973.4457,
                -779179.295,
                206683.727,
            ],
            [0.0, 0.0, 0.0, 6283.18531, 0.0, 0.0],
            [0.0, 0.0, -6283.18531, -8796.45943, -62334.3436, 16534.6982],
            [0.0, 0.0, 0.0, 0.0, -9424.77796, 0.0],
            [0.0; 6],
        ];
        let want_b = [0.0, 792613.737, 0.0, 63409.0990, 9424.77796, 1.0];
        for i in 0..6 {
            for j in 0..6 {
                let w: f64 = want_a[i][j];
                assert!(
                    (ss.a[(i, j)] - w).abs() <= 1e-8 * w.abs().max(1.0),
                    "A[{i},{j}]"
                );
            }
            assert!((ss.b[i] - want_b[i]).abs() <= 1e-8 * want_b[i].abs().max(1.0));
        }
    }

    #[test]
    fn reference_transfer_function_matches_expanded_coefficients() {
        let tf = PidLeadDesign::reference(38000.0)
            .transfer_function()
            .unwrap();
        let num = [
            9.960278e9,
            3.663978e13,
            6.854664e16,
            1.015287e19,
            1.546205e20,
        ];
        let den = [
            1.0,
            3.599260e4,
            6.041130e8,
            5.424372e12,
            2.593825e16,
            5.875578e19,
            0.0,
        ];
        assert_eq!(tf.num.len(), num.len());
        for (a, b) in tf.num.iter().zip(num.iter()) {
            assert!((a - b).abs() <= 1e-6 * b.abs(), "{a} vs {b}");
        }
        for (a, b) in tf.den.iter().zip(den.iter()) {
            assert!((a - b).abs() <= 1e-6 * b.abs().max(1e-300), "{a} vs {b}");
        }
    }

    #[test]
    fn realisation_equals_transfer_function() {
        let design = PidLeadDesign::reference(38000.0);
        let ss = design.realise().unwrap();
        let tf = design.transfer_function().unwrap();
        for s in [
            Complex::new(0.0, 314.159),
            Complex::new(-100.0, 2500.0),
            Complex::new(0.0, 12000.0),
            Complex::new(40.0, -60000.0),
        ] {
            let a = ss.eval(s).unwrap();
            let b = tf.eval(s);
            assert!((a - b).norm() <= 1e-10 * b.norm(), "{s}: {a} vs {b}");
        }
    }
}
