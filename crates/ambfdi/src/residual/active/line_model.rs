//! The nominal model at the test-signal lines: the reduced dynamic stiffness, the controllers,
//! the zero-order hold and the AMB constants of every axis.

use nalgebra::{Complex, DMatrix};
use serde::{Deserialize, Serialize};

use super::{c, pair};
use crate::bearing::AxisId;
use crate::closed_loop::ClosedLoop;
use crate::residual::ResidualError;

/// The nominal model at the lines.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LineModel {
    /// AMB axes (rows), in closed-loop order.
    pub axes: Vec<AxisId>,
    /// Line frequencies (rad/s).
    pub omega: Vec<f64>,
    /// `D_bb` per line: the dynamic stiffness of the rotor without AMB forces, reduced to the axes
    /// (row-major n_ax x n_ax, `[re, im]`).
    pub d_bb: Vec<Vec<[f64; 2]>>,
    /// Controller response `C(jw)` per line per axis (`[re, im]`).
    pub controller: Vec<Vec<[f64; 2]>>,
    /// Zero-order-hold factor per line.
    pub zoh: Vec<[f64; 2]>,
    /// Nominal kz per axis (N/m).
    pub kz: Vec<f64>,
    /// Nominal ki kp per axis (N/V).
    pub g: Vec<f64>,
    /// Nominal ki per axis (N/A).
    pub ki: Vec<f64>,
    /// Nominal ks per axis (V/m).
    pub ks: Vec<f64>,
    /// Nominal bias current per axis (A).
    pub ib: Vec<f64>,
    /// Nominal amplifier gain per axis (A/V).
    pub kp: Vec<f64>,
}

impl LineModel {
    /// Build the model of a nominal closed loop at line frequencies `omega` (rad/s) and sample step h.
    ///
    /// # Errors
    /// [`ResidualError::Singular`] when the dynamic stiffness is singular at a line.
    pub fn new(cl: &ClosedLoop, omega: &[f64], h: f64) -> Result<Self, ResidualError> {
        let n = cl.n_dof();
        let mut k0 = cl.k().clone();
        for ax in cl.axes() {
            k0[(ax.dof, ax.dof)] += ax.params.kz();
        }
        let na = cl.axes().len();
        let mut d_bb = Vec::new();
        let mut ctrl = Vec::new();
        let mut zoh = Vec::new();
        for &w in omega {
            let dyn_st = DMatrix::from_fn(n, n, |i, j| {
                Complex::new(
                    k0[(i, j)] - w * w * cl.m()[(i, j)],
                    w * (cl.c()[(i, j)] + cl.g()[(i, j)]),
                )
            });
            let rhs = DMatrix::from_fn(n, na, |i, j| {
                if i == cl.axes()[j].dof {
                    Complex::new(1.0, 0.0)
                } else {
                    Complex::new(0.0, 0.0)
                }
            });
            let x = dyn_st.lu().solve(&rhs).ok_or(ResidualError::Singular {
                what: "rotor's dynamic stiffness",
                omega: w,
            })?;
            let hbb = DMatrix::from_fn(na, na, |i, j| x[(cl.axes()[i].dof, j)]);
            let dbb = hbb.try_inverse().ok_or(ResidualError::Singular {
                what: "reduced compliance",
                omega: w,
            })?;
            d_bb.push((0..na * na).map(|k| pair(dbb[(k / na, k % na)])).collect());
            ctrl.push(
                cl.axes()
                    .iter()
                    .map(|ax| pair(ax.controller.eval(Complex::new(0.0, w)).unwrap_or_default()))
                    .collect(),
            );
            zoh.push(pair(crate::analysis::zoh_factor(w, h)));
        }
        Ok(LineModel {
            axes: cl.axes().iter().map(|a| a.id).collect(),
            omega: omega.to_vec(),
            d_bb,
            controller: ctrl,
            zoh,
            kz: cl.axes().iter().map(|a| a.params.kz()).collect(),
            g: cl.axes().iter().map(|a| a.force_per_command()).collect(),
            ki: cl.axes().iter().map(|a| a.params.ki()).collect(),
            ks: cl.axes().iter().map(|a| a.params.sensor_gain).collect(),
            ib: cl.axes().iter().map(|a| a.params.bias_current).collect(),
            kp: cl.axes().iter().map(|a| a.params.amplifier_gain).collect(),
        })
    }

    /// `D_bb(w_l)` entry `(a, b)`.
    pub(super) fn dbb(&self, l: usize, a: usize, b: usize) -> Complex<f64> {
        c(self.d_bb[l][a * self.axes.len() + b])
    }
}
