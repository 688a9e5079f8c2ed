//! Residuals and estimates that use a known test input (beyond the paper; method.md section 11),
//! at the test-signal lines, from the parts of the signals correlated with the input:
//! - plant rows: the rotor's dynamic stiffness reduced to the AMB axes,
//!   `D_bb(w) X_b = Kz X_b + Ki kp C_b`, C the total command `u + Z(w) d` (Z the zero-order hold);
//!   row a holds only kz_a and ki_a kp_a;
//! - controller rows: `U_a(w) = C_a(jw) ks_a X_a(w)`, which hold the sensor gain only;
//! - amplifier rows (coil current measured): `I_a = kp_a (U_a + D_a)`.
//!
//! Residuals are whitened by the scatter of the per-period estimates.

mod fit;
mod line_model;
mod noise;
mod spectra;

pub use fit::{AxisFit, Estimate, fit_axes, plant_residuals};
pub use line_model::LineModel;
pub use noise::{LineNoise, line_noise};
pub use spectra::{AxisSpectra, active_channels, predicted_spectra};

use nalgebra::Complex;

/// A complex number from its serialised `[re, im]`.
fn c(v: [f64; 2]) -> Complex<f64> {
    Complex::new(v[0], v[1])
}

/// A complex number as `[re, im]`, for serialisation.
fn pair(z: Complex<f64>) -> [f64; 2] {
    [z.re, z.im]
}
