//! Euler–Bernoulli shaft element: stiffness, consistent mass, rotary inertia and gyroscopic matrices
//! on `(u_a, slope_a, u_b, slope_b)` (Przemieniecki, *Theory of Matrix Structural Analysis*, 1968;
//! Nelson & McVaugh, ASME J. Eng. Ind. 98, 1976, for the rotating-shaft terms).

use serde::{Deserialize, Serialize};

use super::RotorError;

/// One uniform beam element between two consecutive nodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShaftElement {
    /// Length L (m), > 0.
    pub length: f64,
    /// Cross-section area A (m^2), > 0.
    pub area: f64,
    /// Area moment of inertia I (m^4), > 0 (same about y and z).
    pub area_moment: f64,
    /// Young's modulus E (Pa), > 0.
    pub youngs_modulus: f64,
    /// Density rho (kg/m^3), > 0.
    pub density: f64,
    /// Factor on EI (1 = healthy; a shaft-stiffness fault sets it below 1).
    pub stiffness_factor: f64,
}

/// A 4x4 element matrix.
pub type Mat4 = [[f64; 4]; 4];

impl ShaftElement {
    /// A hollow circular tube (outer and inner diameter in m).
    pub fn tube(
        length: f64,
        outer_diameter: f64,
        inner_diameter: f64,
        youngs_modulus: f64,
        density: f64,
    ) -> Self {
        let pi = std::f64::consts::PI;
        let (d, di) = (outer_diameter, inner_diameter);
        ShaftElement {
            length,
            area: pi * (d * d - di * di) / 4.0,
            area_moment: pi * (d.powi(4) - di.powi(4)) / 64.0,
            youngs_modulus,
            density,
            stiffness_factor: 1.0,
        }
    }

    /// Check that every property is finite and positive.
    ///
    /// # Errors
    /// [`RotorError::InvalidElement`] naming the property and its value.
    pub fn validate(&self, index: usize) -> Result<(), RotorError> {
        let fields = [
            ("length", self.length),
            ("area", self.area),
            ("area_moment", self.area_moment),
            ("youngs_modulus", self.youngs_modulus),
            ("density", self.density),
            ("stiffness_factor", self.stiffness_factor),
        ];
        for (name, v) in fields {
            if !(v.is_finite() && v > 0.0) {
                return Err(RotorError::InvalidElement {
                    index: index + 1,
                    field: name,
                    value: v,
                });
            }
        }
        Ok(())
    }

    /// Bending stiffness `EI/L^3 [12 6L -12 6L; 6L 4L^2 -6L 2L^2; ...]`.
    pub fn stiffness(&self) -> Mat4 {
        let l = self.length;
        let k = self.stiffness_factor * self.youngs_modulus * self.area_moment / l.powi(3);
        let l2 = l * l;
        scale(
            [
                [12.0, 6.0 * l, -12.0, 6.0 * l],
                [6.0 * l, 4.0 * l2, -6.0 * l, 2.0 * l2],
                [-12.0, -6.0 * l, 12.0, -6.0 * l],
                [6.0 * l, 2.0 * l2, -6.0 * l, 4.0 * l2],
            ],
            k,
        )
    }

    /// Consistent translational mass `rho A L/420 [156 22L 54 -13L; ...]`.
    pub fn mass(&self) -> Mat4 {
        let l = self.length;
        let m = self.density * self.area * l / 420.0;
        let l2 = l * l;
        scale(
            [
                [156.0, 22.0 * l, 54.0, -13.0 * l],
                [22.0 * l, 4.0 * l2, 13.0 * l, -3.0 * l2],
                [54.0, 13.0 * l, 156.0, -22.0 * l],
                [-13.0 * l, -3.0 * l2, -22.0 * l, 4.0 * l2],
            ],
            m,
        )
    }

    /// `int N'^T N' dx` times 30 L: the common shape of rotary inertia and gyroscopic matrices.
    fn slope_shape(&self) -> Mat4 {
        let l = self.length;
        let l2 = l * l;
        [
            [36.0, 3.0 * l, -36.0, 3.0 * l],
            [3.0 * l, 4.0 * l2, -3.0 * l, -l2],
            [-36.0, -3.0 * l, 36.0, -3.0 * l],
            [3.0 * l, -l2, -3.0 * l, 4.0 * l2],
        ]
    }

    /// Rotary inertia `rho I/(30 L) [36 3L -36 3L; ...]` (per plane).
    pub fn rotary_inertia(&self) -> Mat4 {
        scale(
            self.slope_shape(),
            self.density * self.area_moment / (30.0 * self.length),
        )
    }

    /// Gyroscopic coupling per unit spin, y-plane rows against z-plane columns:
    /// `rho (2I)/(30 L) [36 3L ...]`; the z-plane rows carry the negative (skew-symmetric).
    pub fn gyroscopic_yz(&self) -> Mat4 {
        scale(
            self.slope_shape(),
            self.density * 2.0 * self.area_moment / (30.0 * self.length),
        )
    }

    /// The cubic Hermite shape functions at `xi = s / L` (0 at node a, 1 at node b), on
    /// `(u_a, slope_a, u_b, slope_b)`: `u(s) = N . q`, the Euler-Bernoulli element's displacement
    /// field (the one its stiffness and consistent mass are integrated from).
    pub fn hermite(&self, xi: f64) -> [f64; 4] {
        let l = self.length;
        let (x2, x3) = (xi * xi, xi * xi * xi);
        [
            1.0 - 3.0 * x2 + 2.0 * x3,
            l * (xi - 2.0 * x2 + x3),
            3.0 * x2 - 2.0 * x3,
            l * (x3 - x2),
        ]
    }

    /// Mass of the element (kg).
    pub fn total_mass(&self) -> f64 {
        self.density * self.area * self.length
    }
}

fn scale(m: Mat4, s: f64) -> Mat4 {
    let mut out = m;
    for row in out.iter_mut() {
        for v in row.iter_mut() {
            *v *= s;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_tube_section() {
        // method.md section 1: 6 mm / 4 mm tube gives A = 1.57e-5 m^2 and I = 5.10e-11 m^4.
        let e = ShaftElement::tube(0.15, 0.006, 0.004, 2.1e11, 7850.0);
        assert!((e.area - 1.5708e-5).abs() < 1e-9);
        assert!((e.area_moment - 5.1051e-11).abs() < 1e-14);
    }

    #[test]
    fn consistent_mass_sums_to_element_mass() {
        let e = ShaftElement::tube(0.15, 0.006, 0.004, 2.1e11, 7850.0);
        let m = e.mass();
        // A rigid translation u = [1, 0, 1, 0] carries the whole mass.
        let u = [1.0, 0.0, 1.0, 0.0];
        let mut total = 0.0;
        for i in 0..4 {
            for j in 0..4 {
                total += u[i] * m[i][j] * u[j];
            }
        }
        assert!((total - e.total_mass()).abs() < 1e-15);
    }

    #[test]
    fn stiffness_has_rigid_body_null_space() {
        let e = ShaftElement::tube(0.2, 0.01, 0.0, 2.1e11, 7850.0);
        let k = e.stiffness();
        let l = e.length;
        for mode in [[1.0, 0.0, 1.0, 0.0], [0.0, 1.0, l, 1.0]] {
            for row in &k {
                let f: f64 = row.iter().zip(mode.iter()).map(|(a, b)| a * b).sum();
                assert!(f.abs() < 1e-6 * k[0][0]);
            }
        }
    }
}
