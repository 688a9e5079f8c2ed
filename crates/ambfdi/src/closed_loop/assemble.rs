//! Assembly of the closed-loop state matrix A and force-input matrix B.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::ClosedLoopError;
use crate::bearing::{AmbAxisParams, AxisId, Bearing};
use crate::linalg::StateSpace;
use crate::rotor::{Direction, Rotor, RotorMatrices};

/// One actuation axis of the closed loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AmbAxis {
    /// The axis (direction and node).
    pub id: AxisId,
    /// Index of its translational DOF in q.
    pub dof: usize,
    /// Actual parameters.
    pub params: AmbAxisParams,
    /// Nominal (design) parameters.
    pub nominal: AmbAxisParams,
    /// The controller.
    pub controller: StateSpace,
    /// Index in x of the first controller state.
    pub state_offset: usize,
}

impl AmbAxis {
    /// Gain from controller output u (V) to force (N): `ki kp`.
    pub fn force_per_command(&self) -> f64 {
        self.params.ki() * self.params.amplifier_gain
    }
}

/// The closed-loop model at one speed: the second-order [`LoopStructure`] and the state space
/// built from it (private, so that A, B and `M^{-1}` always match the structure).
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    /// M, C, K, G, the labels and the AMB axes.
    structure: LoopStructure,
    /// State matrix.
    a: DMatrix<f64>,
    /// Input matrix from the n generalised forces to x'.
    b: DMatrix<f64>,
    /// `M^{-1}`.
    m_inv: DMatrix<f64>,
}

/// The closed loop's second-order structure, without the state-space matrices (no `M^{-1}`):
/// what large models need for shift-invert eigen-solves, and what [`ClosedLoop`] builds its state
/// space from.
#[derive(Debug, Clone)]
pub struct LoopStructure {
    /// Spin speed (rad/s).
    pub speed: f64,
    /// Number of mechanical DOF n.
    pub n_dof: usize,
    /// Mass matrix.
    pub m: DMatrix<f64>,
    /// Damping: structural plus linear bearings.
    pub c: DMatrix<f64>,
    /// Stiffness: shaft plus linear bearings minus kz at AMB axes.
    pub k: DMatrix<f64>,
    /// Gyroscopic matrix at this speed.
    pub g: DMatrix<f64>,
    /// Labels of q.
    pub dof_labels: Vec<String>,
    /// Labels of x (`y1`, `dz1`, `xc3_z1`, ...).
    pub state_labels: Vec<String>,
    /// AMB axes in state order (all y axes by node, then all z axes by node).
    pub axes: Vec<AmbAxis>,
}

impl LoopStructure {
    /// Assemble M, C, K, G and the AMB axes of a rotor on bearings at spin speed `speed` (rad/s).
    ///
    /// # Errors
    /// [`ClosedLoopError`] for bearings on missing nodes, duplicated AMBs or a bad speed.
    pub fn new(rotor: &Rotor, bearings: &[Bearing], speed: f64) -> Result<Self, ClosedLoopError> {
        if !speed.is_finite() {
            return Err(ClosedLoopError::BadSpeed(speed));
        }
        let map = rotor.dofs();
        let n = map.n_dof();
        // Owned, so that K and C are amended and G scaled in place (no copies of n x n).
        let RotorMatrices {
            m,
            mut k,
            mut c,
            g_unit,
        } = rotor.matrices();
        let g = g_unit * speed;
        let mut amb_nodes = Vec::new();
        let mut axes_raw = Vec::new();
        for (i, b) in bearings.iter().enumerate() {
            if b.node() >= rotor.n_nodes() {
                return Err(ClosedLoopError::NoSuchNode {
                    index: i + 1,
                    node: b.node() + 1,
                    n_nodes: rotor.n_nodes(),
                });
            }
            match b {
                Bearing::Linear(lb) => {
                    for (dir, kk, cc) in [
                        (Direction::Y, lb.kyy, lb.cyy),
                        (Direction::Z, lb.kzz, lb.czz),
                    ] {
                        let d = map.index(dir.translation(), lb.node);
                        k[(d, d)] += kk;
                        c[(d, d)] += cc;
                    }
                }
                Bearing::Magnetic(mb) => {
                    if amb_nodes.contains(&mb.node) {
                        return Err(ClosedLoopError::DuplicateAmb(mb.node + 1));
                    }
                    amb_nodes.push(mb.node);
                    for dir in Direction::BOTH {
                        axes_raw.push((
                            AxisId {
                                direction: dir,
                                node: mb.node,
                            },
                            mb.axis(dir).clone(),
                            mb.nominal.clone(),
                            mb.controller.clone(),
                        ));
                    }
                }
            }
        }
        axes_raw.sort_by_key(|a| a.0);
        let mut offset = 2 * n;
        let mut axes = Vec::new();
        for (id, params, nominal, controller) in axes_raw {
            let dof = map.index(id.direction.translation(), id.node);
            // Negative stiffness of the AMB (paper Eq. 2-3): f = kz x, i.e. -kz in K.
            k[(dof, dof)] -= params.kz();
            let order = controller.order();
            axes.push(AmbAxis {
                id,
                dof,
                params,
                nominal,
                controller,
                state_offset: offset,
            });
            offset += order;
        }
        let dof_labels = map.labels();
        let mut state_labels: Vec<String> = dof_labels.clone();
        state_labels.extend(dof_labels.iter().map(|l| format!("d{l}")));
        for ax in &axes {
            for s in ax.controller.state_labels() {
                state_labels.push(format!("{s}_{}", ax.id.label()));
            }
        }
        Ok(LoopStructure {
            speed,
            n_dof: n,
            m,
            c,
            k,
            g,
            dof_labels,
            state_labels,
            axes,
        })
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.state_labels.len()
    }

    /// The stiffness with the controllers' feed-through `ki kp Dc ks` folded in.
    pub fn k_effective(&self) -> DMatrix<f64> {
        fold_feed_through(&self.k, &self.axes)
    }

    /// The entries of [`LoopStructure::k_effective`] that differ from K, `(dof, value)` at each
    /// AMB DOF (the same bits), for those who form K_eff entry by entry.
    pub fn k_effective_diagonal(&self) -> Vec<(usize, f64)> {
        self.axes
            .iter()
            .map(|ax| (ax.dof, self.k[(ax.dof, ax.dof)] - feed_through(ax)))
            .collect()
    }

    /// Index of a state by label.
    pub fn state_index(&self, label: &str) -> Option<usize> {
        self.state_labels.iter().position(|l| l == label)
    }

    /// The axis with a given id.
    pub fn axis(&self, id: AxisId) -> Option<&AmbAxis> {
        self.axes.iter().find(|a| a.id == id)
    }
}

/// `K - sum over axes of ki kp Dc ks` at each AMB DOF: the stiffness the state matrix's
/// displacement block sees once the controllers' direct feed-through is folded in.
fn fold_feed_through(k: &DMatrix<f64>, axes: &[AmbAxis]) -> DMatrix<f64> {
    let mut k_eff = k.clone();
    for ax in axes {
        k_eff[(ax.dof, ax.dof)] -= feed_through(ax);
    }
    k_eff
}

/// An axis's direct feed-through stiffness `ki kp Dc ks`.
fn feed_through(ax: &AmbAxis) -> f64 {
    ax.force_per_command() * ax.controller.d * ax.params.sensor_gain
}

impl ClosedLoop {
    /// Build the closed loop of a rotor on bearings at spin speed `speed` (rad/s).
    ///
    /// # Errors
    /// [`ClosedLoopError`] for bearings on missing nodes, duplicated AMBs, a singular M or a bad speed.
    pub fn build(rotor: &Rotor, bearings: &[Bearing], speed: f64) -> Result<Self, ClosedLoopError> {
        Self::from_structure(LoopStructure::new(rotor, bearings, speed)?)
    }

    /// The state space of an assembled structure (paper Eq. 10-11).
    ///
    /// # Errors
    /// [`ClosedLoopError::SingularMass`] when M is not positive definite.
    pub fn from_structure(s: LoopStructure) -> Result<Self, ClosedLoopError> {
        let n = s.n_dof;
        let ns = s.n_states();
        let m_inv =
            s.m.clone()
                .cholesky()
                .ok_or(ClosedLoopError::SingularMass)?
                .inverse();
        let mut a = DMatrix::zeros(ns, ns);
        for i in 0..n {
            a[(i, n + i)] = 1.0;
        }
        let mk = -(&m_inv * s.k_effective());
        let mcg = -(&m_inv * (&s.c + &s.g));
        a.view_mut((n, 0), (n, n)).copy_from(&mk);
        a.view_mut((n, n), (n, n)).copy_from(&mcg);
        for ax in &s.axes {
            let order = ax.controller.order();
            let o = ax.state_offset;
            let fpc = ax.force_per_command();
            // Force of the axis on the rotor: ki kp Cc xc (method.md section 4).
            for kidx in 0..order {
                let coef = fpc * ax.controller.c[kidx];
                if coef != 0.0 {
                    for r in 0..n {
                        a[(n + r, o + kidx)] += m_inv[(r, ax.dof)] * coef;
                    }
                }
            }
            // Controller driven by the sensor: xc' = Ac xc + Bc ks x.
            a.view_mut((o, o), (order, order))
                .copy_from(&ax.controller.a);
            for kidx in 0..order {
                a[(o + kidx, ax.dof)] += ax.controller.b[kidx] * ax.params.sensor_gain;
            }
        }
        let mut b = DMatrix::zeros(ns, n);
        b.view_mut((n, 0), (n, n)).copy_from(&m_inv);
        Ok(ClosedLoop {
            structure: s,
            a,
            b,
            m_inv,
        })
    }

    /// The second-order structure the state space was built from.
    pub fn structure(&self) -> &LoopStructure {
        &self.structure
    }

    /// Spin speed (rad/s).
    pub fn speed(&self) -> f64 {
        self.structure.speed
    }

    /// Number of mechanical DOF n.
    pub fn n_dof(&self) -> usize {
        self.structure.n_dof
    }

    /// Mass matrix.
    pub fn m(&self) -> &DMatrix<f64> {
        &self.structure.m
    }

    /// Damping: structural plus linear bearings.
    pub fn c(&self) -> &DMatrix<f64> {
        &self.structure.c
    }

    /// Stiffness: shaft plus linear bearings minus kz at AMB axes.
    pub fn k(&self) -> &DMatrix<f64> {
        &self.structure.k
    }

    /// Gyroscopic matrix at this speed.
    pub fn g(&self) -> &DMatrix<f64> {
        &self.structure.g
    }

    /// State matrix.
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }

    /// Input matrix from the n generalised forces to x'.
    pub fn b(&self) -> &DMatrix<f64> {
        &self.b
    }

    /// `M^{-1}`.
    pub fn m_inv(&self) -> &DMatrix<f64> {
        &self.m_inv
    }

    /// Labels of q.
    pub fn dof_labels(&self) -> &[String] {
        &self.structure.dof_labels
    }

    /// Labels of x (`y1`, `dz1`, `xc3_z1`, ...).
    pub fn state_labels(&self) -> &[String] {
        &self.structure.state_labels
    }

    /// AMB axes in state order (all y axes by node, then all z axes by node).
    pub fn axes(&self) -> &[AmbAxis] {
        &self.structure.axes
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.structure.n_states()
    }

    /// The stiffness with the controllers' feed-through `ki kp Dc ks` folded in.
    pub fn k_effective(&self) -> DMatrix<f64> {
        self.structure.k_effective()
    }

    /// Index of a state by label.
    pub fn state_index(&self, label: &str) -> Option<usize> {
        self.structure.state_index(label)
    }

    /// The axis with a given id.
    pub fn axis(&self, id: AxisId) -> Option<&AmbAxis> {
        self.structure.axis(id)
    }

    /// Input vector of a signal added to the amplifier command of an axis: `i = kp (u + d)`
    /// gives the force `ki kp d` at the axis DOF.
    pub fn command_input(&self, axis: &AmbAxis) -> DVector<f64> {
        let n = self.n_dof();
        let mut col = DVector::zeros(self.n_states());
        let f = axis.force_per_command();
        for r in 0..n {
            col[n + r] = self.m_inv[(r, axis.dof)] * f;
        }
        col
    }
}
