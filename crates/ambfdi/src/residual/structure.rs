//! The closed loop in descriptor form without inverses, `E x' = Ã x + B̃ f`, with
//! `E = diag(I, M, I)`: the structure the compatibility equations are derived from.
//! Multiplying the Lyapunov equation (paper Eq. 13) by E on both sides gives
//! `Ã P E^T + E P Ã^T + B̃ S E^T + E S^T B̃^T + B̃ W B̃^T = 0` with `S = E[f x^T]`, whose
//! entries are exact products of physical parameters (no `M^{-1}` round-off).

use nalgebra::DMatrix;

use crate::closed_loop::ClosedLoop;

/// Descriptor form of a closed loop.
#[derive(Debug, Clone)]
pub struct DescriptorForm {
    /// `E = diag(I, M, I)`.
    pub e: DMatrix<f64>,
    /// `Ã = [[0, I, 0], [-K_eff, -(C+G), ki kp e_d Cc], [Bc ks e_d^T, 0, Ac]]`.
    pub a: DMatrix<f64>,
    /// `B̃ = [0; I; 0]`: generalised forces enter the velocity rows.
    pub b: DMatrix<f64>,
    /// Number of DOF.
    pub n_dof: usize,
    /// State labels.
    pub labels: Vec<String>,
}

impl DescriptorForm {
    /// Build from a closed loop's physical matrices.
    pub fn new(cl: &ClosedLoop) -> Self {
        let n = cl.n_dof();
        let ns = cl.n_states();
        let mut e = DMatrix::identity(ns, ns);
        e.view_mut((n, n), (n, n)).copy_from(cl.m());
        let mut a = DMatrix::zeros(ns, ns);
        for i in 0..n {
            a[(i, n + i)] = 1.0;
        }
        a.view_mut((n, 0), (n, n)).copy_from(&(-cl.k_effective()));
        a.view_mut((n, n), (n, n)).copy_from(&(-(cl.c() + cl.g())));
        for ax in cl.axes() {
            let o = ax.state_offset;
            let order = ax.controller.order();
            for k in 0..order {
                a[(n + ax.dof, o + k)] += ax.force_per_command() * ax.controller.c[k];
                a[(o + k, ax.dof)] += ax.controller.b[k] * ax.params.sensor_gain;
            }
            a.view_mut((o, o), (order, order))
                .copy_from(&ax.controller.a);
        }
        let mut b = DMatrix::zeros(ns, n);
        for i in 0..n {
            b[(n + i, i)] = 1.0;
        }
        DescriptorForm {
            e,
            a,
            b,
            n_dof: n,
            labels: cl.state_labels().to_vec(),
        }
    }

    /// Row `i` of `x'` is exactly `c x_k` (one non-zero in Ã, an identity row of E, no force):
    /// then `R(x_k, x_i) = E[x_i' x_i]/c = 0` at zero lag in stationarity.
    pub fn is_derivative_of(&self, i: usize, k: usize) -> bool {
        let ns = self.a.nrows();
        let e_identity = (0..ns).all(|j| self.e[(i, j)] == if i == j { 1.0 } else { 0.0 });
        let no_force = (0..self.n_dof).all(|m| self.b[(i, m)] == 0.0);
        let nz: Vec<usize> = (0..ns).filter(|&j| self.a[(i, j)] != 0.0).collect();
        e_identity && no_force && nz == [k]
    }
}
