//! The FE solution along the shaft: nodal displacements and slopes joined by each element's
//! cubic Hermite shape functions (not by straight lines), so that a drawn bending mode is the
//! curve the element matrices assume.

use super::Rotor;

impl Rotor {
    /// The field `u(x)` of one plane from its nodal displacements `u` and slopes `slope` (one per
    /// node): `per_element` points on each element (at least 1; the nodes included, each once),
    /// as `[x, u]` pairs from x = 0. `None` when `u` or `slope` does not have one value per node.
    ///
    /// ```
    /// use ambfdi::rotor::{Rotor, RotorOptions, ShaftElement};
    /// let e = ShaftElement::tube(0.5, 0.02, 0.0, 2.1e11, 7850.0);
    /// let r = Rotor::new(vec![e; 2], vec![], 0.0, RotorOptions::default())?;
    /// // u = x^2 on 0..1 m: nodal values 0, 0.25, 1 and slopes 0, 1, 2; the cubic is exact.
    /// let line = r.deflection_line(&[0.0, 0.25, 1.0], &[0.0, 1.0, 2.0], 4).unwrap();
    /// assert_eq!(line.len(), 9);
    /// assert!((line[1][1] - 0.125f64.powi(2)).abs() < 1e-15);
    /// # Ok::<(), ambfdi::rotor::RotorError>(())
    /// ```
    pub fn deflection_line(
        &self,
        u: &[f64],
        slope: &[f64],
        per_element: usize,
    ) -> Option<Vec<[f64; 2]>> {
        let n = self.n_nodes();
        if u.len() != n || slope.len() != n {
            return None;
        }
        let per = per_element.max(1);
        let x = self.node_positions();
        let mut out = Vec::with_capacity(per * self.elements.len() + 1);
        out.push([x[0], u[0]]);
        for (a, e) in self.elements.iter().enumerate() {
            let q = [u[a], slope[a], u[a + 1], slope[a + 1]];
            for k in 1..=per {
                let xi = k as f64 / per as f64;
                let nf = e.hermite(xi);
                let v: f64 = nf.iter().zip(q.iter()).map(|(a, b)| a * b).sum();
                out.push([x[a] + xi * e.length, v]);
            }
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use crate::rotor::{DofKind, Rotor, RotorOptions, ShaftElement};

    fn beam(elements: usize, length: f64) -> Rotor {
        let e = ShaftElement::tube(length / elements as f64, 0.01, 0.0, 2.1e11, 7850.0);
        Rotor::new(vec![e; elements], vec![], 0.0, RotorOptions::default()).unwrap()
    }

    #[test]
    fn a_cubic_is_reproduced_exactly() {
        let r = beam(3, 0.45);
        let f = |x: f64| 2.0 - x + 3.0 * x * x - 5.0 * x * x * x;
        let df = |x: f64| -1.0 + 6.0 * x - 15.0 * x * x;
        let x = r.node_positions();
        let u: Vec<f64> = x.iter().map(|&x| f(x)).collect();
        let s: Vec<f64> = x.iter().map(|&x| df(x)).collect();
        let line = r.deflection_line(&u, &s, 7).unwrap();
        assert_eq!(line.len(), 22);
        for p in &line {
            assert!((p[1] - f(p[0])).abs() < 1e-12, "{p:?}");
        }
        assert!(r.deflection_line(&u[..3], &s, 7).is_none());
    }

    /// A cantilever under a tip load P: the FE solution of the assembled stiffness is exact at the
    /// nodes and, the exact deflection being cubic, exact between them through the shape functions:
    /// `u(x) = P x^2 (3 L - x) / (6 E I)`.
    #[test]
    fn the_fe_solution_of_a_cantilever_is_the_analytic_deflection() {
        let (len, p) = (0.6, 3.0);
        let r = beam(3, len);
        let map = r.dofs();
        let k = r.matrices().k;
        // Clamp node 1 (y and phi): solve on the free y-plane DOF.
        let free: Vec<usize> = (1..r.n_nodes())
            .flat_map(|n| [map.index(DofKind::Y, n), map.index(DofKind::Phi, n)])
            .collect();
        let kf = nalgebra::DMatrix::from_fn(free.len(), free.len(), |i, j| k[(free[i], free[j])]);
        let mut f = nalgebra::DVector::zeros(free.len());
        f[free.len() - 2] = p;
        let q = kf.lu().solve(&f).unwrap();
        let mut u = vec![0.0; r.n_nodes()];
        let mut s = vec![0.0; r.n_nodes()];
        for n in 1..r.n_nodes() {
            u[n] = q[2 * (n - 1)];
            s[n] = q[2 * (n - 1) + 1];
        }
        let e = &r.elements[0];
        let ei = e.youngs_modulus * e.area_moment;
        let exact = |x: f64| p * x * x * (3.0 * len - x) / (6.0 * ei);
        let tip = exact(len);
        for pt in r.deflection_line(&u, &s, 10).unwrap() {
            assert!((pt[1] - exact(pt[0])).abs() < 1e-9 * tip, "{pt:?}");
        }
    }

    /// A sine half-wave from its nodal values and slopes: the Hermite curve stays within the
    /// cubic interpolation error `h^4 max|f''''| / 384` of it, where straight lines miss by
    /// `h^2 max|f''| / 8`.
    #[test]
    fn a_bending_shape_is_drawn_as_a_curve() {
        let len = 0.45;
        let r = beam(3, len);
        let k = std::f64::consts::PI / len;
        let x = r.node_positions();
        let u: Vec<f64> = x.iter().map(|&x| (k * x).sin()).collect();
        let s: Vec<f64> = x.iter().map(|&x| k * (k * x).cos()).collect();
        let h = len / 3.0;
        let bound = h.powi(4) * k.powi(4) / 384.0;
        let mut worst: f64 = 0.0;
        for pt in r.deflection_line(&u, &s, 20).unwrap() {
            worst = worst.max((pt[1] - (k * pt[0]).sin()).abs());
        }
        assert!(worst <= bound * 1.0001, "{worst} > {bound}");
        assert!(worst < 0.1 * h * h * k * k / 8.0);
    }
}
