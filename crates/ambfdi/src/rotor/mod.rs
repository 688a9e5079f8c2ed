//! The rotor: shaft elements and discs on a line of nodes, assembled into M, K, C and G
//! for `M q'' + (C + G) q' + K q = f` (paper Eq. 5; method.md section 1).

mod disc;
mod dof;
mod element;
mod interpolate;

pub use disc::Disc;
pub use dof::{Direction, DofKind, DofMap};
pub use element::{Mat4, ShaftElement};

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Errors in a rotor description.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RotorError {
    /// The rotor has no shaft element.
    #[error("the rotor needs at least one shaft element")]
    NoElements,
    /// An element property is not finite and positive.
    #[error("shaft element {index}: {field} = {value} must be finite and positive")]
    InvalidElement {
        /// 1-based element index.
        index: usize,
        /// The property.
        field: &'static str,
        /// The bad value.
        value: f64,
    },
    /// A disc property is not finite and non-negative.
    #[error("disc {index}: {field} = {value} must be finite and non-negative")]
    InvalidDisc {
        /// 1-based disc index.
        index: usize,
        /// The property.
        field: &'static str,
        /// The bad value.
        value: f64,
    },
    /// Something sits on a node that does not exist.
    #[error("{what} is on node {node}, but the rotor has nodes 1..={n_nodes}")]
    NoSuchNode {
        /// What refers to the node.
        what: String,
        /// 1-based node.
        node: usize,
        /// Number of nodes.
        n_nodes: usize,
    },
    /// Structural damping coefficient is negative or not finite.
    #[error("structural_beta = {0} s must be finite and >= 0")]
    InvalidBeta(f64),
}

/// Optional shaft terms (method.md section 1: both off by default).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct RotorOptions {
    /// Include the shaft's rotary inertia in M.
    pub shaft_rotary_inertia: bool,
    /// Include the shaft's own gyroscopic matrix in G.
    pub shaft_gyroscopics: bool,
}

/// A finite-element rotor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rotor {
    /// Elements in order along x; element i joins nodes i and i+1 (0-based).
    pub elements: Vec<ShaftElement>,
    /// Discs.
    pub discs: Vec<Disc>,
    /// Stiffness-proportional structural damping `C = beta K_shaft` (s).
    pub structural_beta: f64,
    /// Optional shaft terms.
    pub options: RotorOptions,
}

/// The assembled matrices of a rotor (shaft and discs only; bearings are added by the closed loop).
#[derive(Debug, Clone)]
pub struct RotorMatrices {
    /// Mass M (kg, kg m^2).
    pub m: DMatrix<f64>,
    /// Shaft stiffness K_shaft.
    pub k: DMatrix<f64>,
    /// Structural damping `beta K_shaft`.
    pub c: DMatrix<f64>,
    /// Gyroscopic matrix per unit spin speed (G = Omega * g_unit), skew-symmetric.
    pub g_unit: DMatrix<f64>,
}

impl Rotor {
    /// Validate and build a rotor.
    ///
    /// # Errors
    /// A [`RotorError`] naming the first bad element, disc or value.
    pub fn new(
        elements: Vec<ShaftElement>,
        discs: Vec<Disc>,
        structural_beta: f64,
        options: RotorOptions,
    ) -> Result<Self, RotorError> {
        let rotor = Rotor {
            elements,
            discs,
            structural_beta,
            options,
        };
        rotor.validate()?;
        Ok(rotor)
    }

    /// Check every element, disc and the damping coefficient.
    ///
    /// # Errors
    /// A [`RotorError`] naming the first problem found.
    pub fn validate(&self) -> Result<(), RotorError> {
        if self.elements.is_empty() {
            return Err(RotorError::NoElements);
        }
        for (i, e) in self.elements.iter().enumerate() {
            e.validate(i)?;
        }
        let n = self.n_nodes();
        for (i, d) in self.discs.iter().enumerate() {
            d.validate(i, n)?;
        }
        if !(self.structural_beta.is_finite() && self.structural_beta >= 0.0) {
            return Err(RotorError::InvalidBeta(self.structural_beta));
        }
        Ok(())
    }

    /// Number of nodes (elements + 1).
    pub fn n_nodes(&self) -> usize {
        self.elements.len() + 1
    }

    /// DOF index arithmetic.
    pub fn dofs(&self) -> DofMap {
        DofMap {
            n_nodes: self.n_nodes(),
        }
    }

    /// Axial positions of the nodes (m), the first at x = 0.
    pub fn node_positions(&self) -> Vec<f64> {
        let mut x = vec![0.0];
        for e in &self.elements {
            let last = x[x.len() - 1];
            x.push(last + e.length);
        }
        x
    }

    /// Total mass of shaft and discs (kg).
    pub fn total_mass(&self) -> f64 {
        self.elements.iter().map(|e| e.total_mass()).sum::<f64>()
            + self.discs.iter().map(|d| d.mass).sum::<f64>()
    }

    /// Assemble M, K_shaft, C = beta K_shaft and G per unit speed (method.md section 1).
    pub fn matrices(&self) -> RotorMatrices {
        let map = self.dofs();
        let n = map.n_dof();
        let mut m = DMatrix::zeros(n, n);
        let mut k = DMatrix::zeros(n, n);
        let mut g = DMatrix::zeros(n, n);
        for (a, e) in self.elements.iter().enumerate() {
            let (iy, iz) = map.element_indices(a);
            let ke = e.stiffness();
            let mut me = e.mass();
            if self.options.shaft_rotary_inertia {
                let mr = e.rotary_inertia();
                for r in 0..4 {
                    for c in 0..4 {
                        me[r][c] += mr[r][c];
                    }
                }
            }
            for idx in [iy, iz] {
                scatter(&mut k, &idx, &idx, &ke, 1.0);
                scatter(&mut m, &idx, &idx, &me, 1.0);
            }
            if self.options.shaft_gyroscopics {
                let ge = e.gyroscopic_yz();
                scatter(&mut g, &iy, &iz, &ge, 1.0);
                scatter(&mut g, &iz, &iy, &ge, -1.0);
            }
        }
        for d in &self.discs {
            let y = map.index(DofKind::Y, d.node);
            let z = map.index(DofKind::Z, d.node);
            let phi = map.index(DofKind::Phi, d.node);
            let theta = map.index(DofKind::Theta, d.node);
            m[(y, y)] += d.mass;
            m[(z, z)] += d.mass;
            m[(phi, phi)] += d.diametral_inertia;
            m[(theta, theta)] += d.diametral_inertia;
            // G[phi, theta] = +Ip, G[theta, phi] = -Ip per unit speed (method.md section 1).
            g[(phi, theta)] += d.polar_inertia;
            g[(theta, phi)] -= d.polar_inertia;
        }
        let c = &k * self.structural_beta;
        RotorMatrices { m, k, c, g_unit: g }
    }
}

fn scatter(target: &mut DMatrix<f64>, rows: &[usize; 4], cols: &[usize; 4], e: &Mat4, s: f64) {
    for (r, &gr) in rows.iter().enumerate() {
        for (c, &gc) in cols.iter().enumerate() {
            target[(gr, gc)] += s * e[r][c];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference() -> Rotor {
        let e = ShaftElement::tube(0.15, 0.006, 0.004, 2.1e11, 7850.0);
        let discs = (0..4)
            .map(|node| Disc {
                node,
                mass: 0.088,
                diametral_inertia: 3.10e-5,
                polar_inertia: 6.02e-5,
            })
            .collect();
        Rotor::new(vec![e; 3], discs, 3.67e-5, RotorOptions::default()).unwrap()
    }

    #[test]
    fn symmetry_and_skew_symmetry() {
        let mut r = reference();
        r.options = RotorOptions {
            shaft_rotary_inertia: true,
            shaft_gyroscopics: true,
        };
        let mats = r.matrices();
        let scale_m = mats.m.amax();
        let scale_k = mats.k.amax();
        assert!((&mats.m - mats.m.transpose()).amax() <= 1e-15 * scale_m);
        assert!((&mats.k - mats.k.transpose()).amax() <= 1e-15 * scale_k);
        assert!((&mats.g_unit + mats.g_unit.transpose()).amax() == 0.0);
        assert!(mats.g_unit.amax() > 0.0);
    }

    #[test]
    fn total_mass_is_carried_by_rigid_translation() {
        let r = reference();
        let mats = r.matrices();
        let map = r.dofs();
        let mut u = nalgebra::DVector::zeros(map.n_dof());
        for node in 0..4 {
            u[map.index(DofKind::Y, node)] = 1.0;
        }
        let mass = (u.transpose() * &mats.m * &u)[(0, 0)];
        assert!((mass - r.total_mass()).abs() < 1e-12);
    }

    #[test]
    fn bad_disc_node_is_named() {
        let e = ShaftElement::tube(0.15, 0.006, 0.004, 2.1e11, 7850.0);
        let d = Disc {
            node: 7,
            mass: 1.0,
            diametral_inertia: 0.0,
            polar_inertia: 0.0,
        };
        let err = Rotor::new(vec![e], vec![d], 0.0, RotorOptions::default()).unwrap_err();
        assert!(err.to_string().contains("node 8"), "{err}");
    }
}
