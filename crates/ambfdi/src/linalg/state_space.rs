//! A SISO linear system in state space: `xc' = Ac xc + Bc v`, `u = Cc xc + Dc v` (paper Eq. 4, where
//! it is an AMB axis's controller). Here, below the bearings and controllers that use it.

use nalgebra::{Complex, DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Errors in a state-space description.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StateSpaceError {
    /// Inconsistent matrix sizes.
    #[error("state space: {0}")]
    Shape(String),
    /// NaN or infinite entries.
    #[error("state-space matrices contain NaN or infinite values")]
    NotFinite,
}

/// A single-input single-output linear controller; input v (sensor volts), output u (command volts).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StateSpace {
    /// State matrix Ac (k x k).
    pub a: DMatrix<f64>,
    /// Input vector Bc (k).
    pub b: DVector<f64>,
    /// Output vector Cc (k).
    pub c: DVector<f64>,
    /// Feed-through Dc.
    pub d: f64,
}

impl StateSpace {
    /// Build and validate a controller.
    ///
    /// # Errors
    /// [`StateSpaceError::Shape`] for inconsistent sizes, [`StateSpaceError::NotFinite`] for NaN/inf.
    pub fn new(
        a: DMatrix<f64>,
        b: DVector<f64>,
        c: DVector<f64>,
        d: f64,
    ) -> Result<Self, StateSpaceError> {
        let ss = StateSpace { a, b, c, d };
        ss.validate()?;
        Ok(ss)
    }

    /// Check shapes and finiteness.
    ///
    /// # Errors
    /// As [`StateSpace::new`].
    pub fn validate(&self) -> Result<(), StateSpaceError> {
        let k = self.a.nrows();
        if self.a.ncols() != k || self.b.len() != k || self.c.len() != k {
            return Err(StateSpaceError::Shape(format!(
                "A is {}x{}, B has {} entries, C has {}: A must be square and B, C as long as A",
                self.a.nrows(),
                self.a.ncols(),
                self.b.len(),
                self.c.len()
            )));
        }
        let finite = self
            .a
            .iter()
            .chain(self.b.iter())
            .chain(self.c.iter())
            .all(|v| v.is_finite())
            && self.d.is_finite();
        if !finite {
            return Err(StateSpaceError::NotFinite);
        }
        Ok(())
    }

    /// Controller order k.
    pub fn order(&self) -> usize {
        self.a.nrows()
    }

    /// State labels `xc1..xck`.
    pub fn state_labels(&self) -> Vec<String> {
        (1..=self.order()).map(|i| format!("xc{i}")).collect()
    }

    /// Frequency response `Cc (sI - Ac)^{-1} Bc + Dc` at complex `s`; `None` at a pole.
    pub fn eval(&self, s: Complex<f64>) -> Option<Complex<f64>> {
        let k = self.order();
        if k == 0 {
            return Some(Complex::new(self.d, 0.0));
        }
        let m = DMatrix::from_fn(k, k, |i, j| {
            let diag = if i == j { s } else { Complex::new(0.0, 0.0) };
            diag - Complex::new(self.a[(i, j)], 0.0)
        });
        let rhs = self.b.map(|v| Complex::new(v, 0.0));
        let x = m.lu().solve(&rhs)?;
        let y: Complex<f64> = self
            .c
            .iter()
            .zip(x.iter())
            .map(|(c, x)| Complex::new(*c, 0.0) * x)
            .sum();
        Some(y + Complex::new(self.d, 0.0))
    }
}
