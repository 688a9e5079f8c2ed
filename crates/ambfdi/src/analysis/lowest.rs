//! The lowest modes of large models by shift-invert Arnoldi (Saad, *Numerical Methods for Large
//! Eigenvalue Problems*, ch. 6), without forming the dense state matrix: `(A - s I)^{-1} v` is
//! applied through the sparse LU of the dynamic stiffness `D(s) = K + s (C + G) + s^2 M - sum_a
//! ki kp ks H_a(s) e_a e_a^T`, `H_a` the controller's transfer function.

use nalgebra::{Complex, DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::{AnalysisError, Mode, modes_from_pairs};
use crate::closed_loop::LoopStructure;
use crate::linalg::arnoldi::{ArnoldiSettings, eigs_shift_invert};
use crate::linalg::sparse::{SparseLu, SparseMatrix};
use crate::rotor::DofMap;

/// Settings of [`lowest_modes`].
///
/// | name | default | unit | range |
/// |---|---|---|---|
/// | `n_modes` | 12 | - | >= 1 |
/// | `shift` | -1 | 1/s | real, not an eigenvalue of a controller |
/// | `tol` | 1e-10 | - | > 0 |
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LowestModesSettings {
    /// Oscillatory modes wanted (Im > 0), lowest natural frequency first.
    pub n_modes: usize,
    /// Real shift s (the integrators of the controllers put a pole at 0, so not 0 itself).
    pub shift: f64,
    /// Arnoldi tolerance.
    pub tol: f64,
}

impl Default for LowestModesSettings {
    fn default() -> Self {
        LowestModesSettings {
            n_modes: 12,
            shift: -1.0,
            tol: 1e-10,
        }
    }
}

/// The lowest modes.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LowestModes {
    /// Modes sorted by damped frequency.
    pub modes: Vec<Mode>,
    /// Every eigenvalue found near the shift `[re, im]`.
    pub eigenvalues: Vec<[f64; 2]>,
    /// Nonzeros of the dynamic stiffness `D(s)` at the shift (the sparse LU's input).
    pub nonzeros: usize,
    /// Shift-invert operator applications.
    pub operator_applications: usize,
    /// Thick restarts.
    pub restarts: usize,
}

struct Operator {
    n: usize,
    sigma: f64,
    d: SparseLu,
    m: SparseMatrix,
    cg_sm: SparseMatrix,
    axes: Vec<AxisBlock>,
}

/// One controller in the operator: its DOF, state offset, ki kp, ks, `(Ac - s I)` factored, Bc, Cc.
struct AxisBlock {
    dof: usize,
    offset: usize,
    force: f64,
    ks: f64,
    lu: nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
    bc: DVector<f64>,
    cc: DVector<f64>,
}

impl Operator {
    /// y = (A - s I)^{-1} v.
    fn apply(&self, v: &[f64], y: &mut [f64]) -> Result<(), String> {
        let n = self.n;
        let s = self.sigma;
        let (vq, rest) = v.split_at(n);
        let vp = &rest[..n];
        let mut t1 = vec![0.0; n];
        let mut t2 = vec![0.0; n];
        self.m.mul_vec(vp, &mut t1).map_err(|e| e.to_string())?;
        self.cg_sm.mul_vec(vq, &mut t2).map_err(|e| e.to_string())?;
        let mut rhs: Vec<f64> = (0..n).map(|i| -t1[i] - t2[i]).collect();
        for ax in &self.axes {
            let k = ax.bc.len();
            let vx = DVector::from_column_slice(&v[ax.offset..ax.offset + k]);
            let w = ax
                .lu
                .solve(&vx)
                .ok_or("singular controller block at the shift")?;
            rhs[ax.dof] += ax.force * ax.cc.dot(&w);
        }
        self.d.solve_in_place(&mut rhs).map_err(|e| e.to_string())?;
        for i in 0..n {
            let yq = rhs[i];
            y[i] = yq;
            y[n + i] = vq[i] + s * yq;
        }
        for ax in &self.axes {
            let k = ax.bc.len();
            let vx = DVector::from_column_slice(&v[ax.offset..ax.offset + k]);
            let r = vx - &ax.bc * (ax.ks * y[ax.dof]);
            let w = ax
                .lu
                .solve(&r)
                .ok_or("singular controller block at the shift")?;
            y[ax.offset..ax.offset + k].copy_from_slice(w.as_slice());
        }
        Ok(())
    }
}

fn sparse(m: &DMatrix<f64>) -> Result<SparseMatrix, AnalysisError> {
    SparseMatrix::from_dense(m).map_err(|e| AnalysisError::Linalg(e.to_string()))
}

/// The lowest modes of a closed loop from its structure, by shift-invert Arnoldi.
///
/// # Errors
/// [`AnalysisError::Linalg`] when the shift is an eigenvalue of D or of a controller, or Arnoldi fails;
/// [`AnalysisError::Settings`] for bad settings.
pub fn lowest_modes(
    s: &LoopStructure,
    settings: &LowestModesSettings,
) -> Result<LowestModes, AnalysisError> {
    if settings.n_modes == 0
        || !settings.shift.is_finite()
        || settings.tol.is_nan()
        || settings.tol <= 0.0
    {
        return Err(AnalysisError::Settings(format!(
            "lowest modes: n_modes = {}, shift = {}, tol = {} (need n_modes >= 1, finite shift, tol > 0)",
            settings.n_modes, settings.shift, settings.tol
        )));
    }
    let n = s.n_dof;
    let map = DofMap { n_nodes: n / 4 };
    let sig = settings.shift;
    // D(sig) = K_eff + (C + G) sig + M sig^2 - the controllers' part at the AMB DOFs, entry by
    // entry as the sums of the dense matrices would be formed (the same bits), straight into
    // the sparse matrix: no dense n x n temporary. K_eff is K with each axis's feed-through
    // subtracted on its diagonal entry (`LoopStructure::k_effective`).
    let diag_k_eff = s.k_effective_diagonal();
    let mut diag_control: Vec<(usize, f64)> = Vec::new();
    let mut axes = Vec::new();
    for ax in &s.axes {
        let k = ax.controller.order();
        let shifted = &ax.controller.a - DMatrix::identity(k, k) * sig;
        let lu = shifted.clone().lu();
        let h = {
            // H(s) = Cc (s I - Ac)^{-1} Bc = -Cc (Ac - s I)^{-1} Bc.
            let w = lu.solve(&ax.controller.b).ok_or_else(|| {
                AnalysisError::Linalg(format!(
                    "the shift {sig} is a pole of the controller of {}",
                    ax.id
                ))
            })?;
            -ax.controller.c.dot(&w)
        };
        let f = ax.force_per_command();
        diag_control.push((ax.dof, f * ax.params.sensor_gain * h));
        axes.push(AxisBlock {
            dof: ax.dof,
            offset: ax.state_offset,
            force: f,
            ks: ax.params.sensor_gain,
            lu,
            bc: ax.controller.b.clone(),
            cc: ax.controller.c.clone(),
        });
    }
    let on_diag = |list: &[(usize, f64)], i: usize, j: usize| {
        if i == j {
            list.iter().find(|(d, _)| *d == i).map(|(_, v)| *v)
        } else {
            None
        }
    };
    let ds = SparseMatrix::from_fn(n, |i, j| {
        let k_eff = on_diag(&diag_k_eff, i, j).unwrap_or(s.k[(i, j)]);
        let v = k_eff + (s.c[(i, j)] + s.g[(i, j)]) * sig + s.m[(i, j)] * (sig * sig);
        match on_diag(&diag_control, i, j) {
            Some(c) => v - c,
            None => v,
        }
    })
    .map_err(|e| AnalysisError::Linalg(e.to_string()))?;
    let nonzeros = ds.nnz();
    let lu = ds
        .factor()
        .map_err(|e| AnalysisError::Linalg(format!("dynamic stiffness at the shift: {e}")))?;
    let op = Operator {
        n,
        sigma: sig,
        d: lu,
        m: sparse(&s.m)?,
        cg_sm: SparseMatrix::from_fn(n, |i, j| s.c[(i, j)] + s.g[(i, j)] + s.m[(i, j)] * sig)
            .map_err(|e| AnalysisError::Linalg(e.to_string()))?,
        axes,
    };
    let ns = s.n_states();
    let mut nev = (2 * settings.n_modes + 8).min(ns - 1);
    loop {
        let res = eigs_shift_invert(
            ns,
            sig,
            |v: &[f64], y: &mut [f64]| op.apply(v, y),
            &ArnoldiSettings {
                nev,
                krylov_dim: None,
                tol: settings.tol,
                max_restarts: 30,
            },
        )
        .map_err(|e| AnalysisError::Linalg(e.to_string()))?;
        let mut pairs: Vec<(Complex<f64>, DVector<Complex<f64>>)> = res
            .eigenvalues
            .iter()
            .enumerate()
            .filter(|(_, l)| l.im > 0.0)
            .map(|(i, l)| (*l, res.eigenvectors.column(i).into_owned()))
            .collect();
        if pairs.len() >= settings.n_modes || nev >= ns - 1 {
            pairs.sort_by(|a, b| a.0.norm().total_cmp(&b.0.norm()));
            pairs.truncate(settings.n_modes);
            pairs.sort_by(|a, b| a.0.im.total_cmp(&b.0.im));
            let modes = modes_from_pairs(&pairs, map, false);
            return Ok(LowestModes {
                modes,
                eigenvalues: res.eigenvalues.iter().map(|l| [l.re, l.im]).collect(),
                nonzeros,
                operator_applications: res.operator_applications,
                restarts: res.restarts,
            });
        }
        nev = (nev * 2).min(ns - 1);
    }
}
