//! Linear least-squares baseline y = a·z + b on z-score normalised inputs, solved by SVD.
//!
//! [`crate::linalg::dense::least_squares`] (faer's SVD; nalgebra's fails on rank-deficient
//! designs, see there): singular values at or below `rcond·σ_max` are discarded, giving the
//! minimum-norm solution for rank-deficient inputs (as LAPACK `gelss`).

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::mlp::dot;
use super::{NeuralError, Normaliser, check_finite, check_rows, check_targets, exact_f64};
use crate::linalg::dense::least_squares;

/// Settings of [`LinearModel::fit`].
///
/// | name | default | unit | range |
/// |------|---------|------|-------|
/// | `rcond` | 1e-10 | fraction of the largest singular value | [0, 1), finite |
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LinearSettings {
    /// Relative cutoff: singular values ≤ `rcond·σ_max` are treated as zero.
    pub rcond: f64,
}

impl Default for LinearSettings {
    fn default() -> Self {
        Self { rcond: 1e-10 }
    }
}

impl LinearSettings {
    /// Checks every setting against its range.
    ///
    /// # Errors
    /// [`NeuralError::InvalidSetting`] naming the bad setting.
    pub fn validate(&self) -> Result<(), NeuralError> {
        if !(self.rcond.is_finite() && (0.0..1.0).contains(&self.rcond)) {
            return Err(NeuralError::InvalidSetting {
                name: "rcond",
                value: self.rcond.to_string(),
                requirement: "finite and in [0, 1)",
            });
        }
        Ok(())
    }
}

/// Report of a linear fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinearFit {
    /// Effective rank of the design matrix [z, 1] after the cutoff.
    pub rank: usize,
    /// Number of coefficients (inputs + 1 for the intercept).
    pub n_coefficients: usize,
    /// True if `rank < n_coefficients` (collinear or constant inputs, or too few samples).
    pub rank_deficient: bool,
    /// Singular values of the design matrix, descending.
    #[serde(with = "exact_f64::vec")]
    pub singular_values: Vec<f64>,
    /// Absolute cutoff `rcond·σ_max` that was applied.
    #[serde(with = "exact_f64")]
    pub cutoff: f64,
    /// Training MSE on the normalised target.
    #[serde(with = "exact_f64")]
    pub mse: f64,
}

/// Linear model y = a·z + b with z the normalised inputs and y the normalised target.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinearModel {
    /// Normaliser of the inputs.
    pub input_norm: Normaliser,
    /// Normaliser of the target.
    pub output_norm: Normaliser,
    /// Weights `a` in normalised coordinates.
    #[serde(with = "exact_f64::vec")]
    pub weights: Vec<f64>,
    /// Intercept `b` in normalised coordinates.
    #[serde(with = "exact_f64")]
    pub bias: f64,
}

impl LinearModel {
    /// Fits the model on `inputs` (rows = samples) and `targets` by truncated SVD.
    ///
    /// # Errors
    /// Bad data ([`NeuralError::EmptyData`], [`NeuralError::RaggedRows`],
    /// [`NeuralError::NonFinite`], [`NeuralError::LengthMismatch`]),
    /// [`NeuralError::InvalidSetting`], or [`NeuralError::Numerical`] if the SVD does not converge.
    pub fn fit(
        inputs: &[Vec<f64>],
        targets: &[f64],
        settings: &LinearSettings,
    ) -> Result<(LinearModel, LinearFit), NeuralError> {
        settings.validate()?;
        let n_in = check_rows(inputs, "inputs")?;
        check_targets(targets, inputs.len())?;
        let input_norm = Normaliser::fit(inputs)?;
        let output_norm = Normaliser::fit_values(targets)?;
        let (n, q) = (inputs.len(), n_in + 1);
        // Design matrix [z, 1].
        let design = DMatrix::from_fn(n, q, |s, c| {
            if c < n_in {
                input_norm.apply_unchecked(c, inputs[s][c])
            } else {
                1.0
            }
        });
        let y = DVector::from_iterator(
            n,
            targets.iter().map(|&v| output_norm.apply_unchecked(0, v)),
        );
        let ls = least_squares(&design, &y, settings.rcond)
            .map_err(|e| NeuralError::Numerical(format!("{n}x{q} design matrix: {e}")))?;
        let (coef, rank, cutoff, sv) = (ls.x, ls.rank, ls.cutoff, ls.singular_values);
        let mse = (&design * &coef - &y).norm_squared() / n as f64;
        let model = LinearModel {
            input_norm,
            output_norm,
            weights: coef.iter().take(n_in).copied().collect(),
            bias: coef[n_in],
        };
        let fit = LinearFit {
            rank,
            n_coefficients: q,
            rank_deficient: rank < q,
            singular_values: sv,
            cutoff,
            mse,
        };
        Ok((model, fit))
    }

    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.weights.len()
    }

    /// Predicts one sample (raw units); NaN for a wrong-length or non-finite `x`
    /// (see [`LinearModel::try_predict`]).
    pub fn predict(&self, x: &[f64]) -> f64 {
        self.try_predict(x).unwrap_or(f64::NAN)
    }

    /// Predicts one sample (raw units).
    ///
    /// # Errors
    /// [`NeuralError::DimensionMismatch`] for a wrong-length `x`, [`NeuralError::NonFinite`]
    /// for NaN/inf, [`NeuralError::InvalidModel`] if the normaliser does not match the weights.
    pub fn try_predict(&self, x: &[f64]) -> Result<f64, NeuralError> {
        if self.input_norm.dim() != self.weights.len() || self.output_norm.dim() != 1 {
            return Err(NeuralError::InvalidModel(format!(
                "linear model with {} weights, input normaliser of {} columns, output of {}",
                self.weights.len(),
                self.input_norm.dim(),
                self.output_norm.dim()
            )));
        }
        check_finite(x, "prediction input", 0)?;
        let z = self.input_norm.apply(x)?;
        let y = self.bias + dot(&self.weights, &z);
        Ok(self.output_norm.invert_unchecked(0, y))
    }

    /// Coefficients in raw units: `(a, b)` with y = a·x + b.
    pub fn raw_coefficients(&self) -> (Vec<f64>, f64) {
        let (my, sy) = (
            self.output_norm.mean.first().copied().unwrap_or(f64::NAN),
            self.output_norm.std.first().copied().unwrap_or(f64::NAN),
        );
        let mut b = my + sy * self.bias;
        let a = self
            .weights
            .iter()
            .enumerate()
            .map(|(i, &w)| {
                let (m, s) = (
                    self.input_norm.mean.get(i).copied().unwrap_or(f64::NAN),
                    self.input_norm.std.get(i).copied().unwrap_or(f64::NAN),
                );
                b -= sy * w * m / s;
                sy * w / s
            })
            .collect();
        (a, b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane() -> (Vec<Vec<f64>>, Vec<f64>) {
        let x: Vec<Vec<f64>> = (0..50)
            .map(|i| vec![i as f64 * 0.1, (i as f64 * 0.7).sin()])
            .collect();
        let t = x.iter().map(|r| 2.0 * r[0] - 3.0 * r[1] + 1.0).collect();
        (x, t)
    }

    #[test]
    fn exact_plane_and_raw_coefficients() {
        let (x, t) = plane();
        let (m, fit) = LinearModel::fit(&x, &t, &LinearSettings::default()).unwrap();
        assert_eq!(fit.rank, 3);
        assert!(!fit.rank_deficient);
        assert!(fit.mse < 1e-28, "{}", fit.mse);
        for (xi, ti) in x.iter().zip(&t) {
            assert!((m.predict(xi) - ti).abs() < 1e-12);
        }
        let (a, b) = m.raw_coefficients();
        assert!(
            (a[0] - 2.0).abs() < 1e-12 && (a[1] + 3.0).abs() < 1e-12 && (b - 1.0).abs() < 1e-12
        );
        let json = serde_json::to_string(&m).unwrap();
        assert_eq!(m, serde_json::from_str::<LinearModel>(&json).unwrap());
    }

    #[test]
    fn rank_deficiency_is_reported() {
        let (x, t) = plane();
        // Third input duplicates the first (scaled); fourth is constant.
        let x3: Vec<Vec<f64>> = x
            .iter()
            .map(|r| vec![r[0], r[1], 3.0 * r[0], 7.0])
            .collect();
        let (m, fit) = LinearModel::fit(&x3, &t, &LinearSettings::default()).unwrap();
        assert_eq!(fit.n_coefficients, 5);
        assert_eq!(fit.rank, 3);
        assert!(fit.rank_deficient);
        for (xi, ti) in x3.iter().zip(&t) {
            assert!(
                (m.predict(xi) - ti).abs() < 1e-11,
                "{} vs {ti}",
                m.predict(xi)
            );
        }
        // Minimum-norm solution shares the weight between the collinear pair.
        assert!((m.weights[0] - m.weights[2]).abs() < 1e-9);
        assert_eq!(m.weights[3], 0.0);
    }

    #[test]
    fn errors() {
        let s = LinearSettings::default();
        assert!(matches!(
            LinearModel::fit(&[], &[], &s),
            Err(NeuralError::EmptyData { .. })
        ));
        let bad = LinearSettings { rcond: f64::NAN };
        assert!(bad.validate().is_err());
        // Settings files written with the former Jacobi sweep limit still read.
        let old: LinearSettings =
            serde_json::from_str("{\"rcond\": 1e-8, \"max_sweeps\": 100}").unwrap();
        assert_eq!(old.rcond, 1e-8);
        assert!(matches!(
            LinearModel::fit(&[vec![1.0], vec![f64::NAN]], &[1.0, 2.0], &s),
            Err(NeuralError::NonFinite { row: 1, .. })
        ));
        let bad = LinearSettings { rcond: 1.5 };
        assert!(matches!(
            LinearModel::fit(&[vec![1.0]], &[1.0], &bad),
            Err(NeuralError::InvalidSetting { name: "rcond", .. })
        ));
        let (x, t) = plane();
        let (m, _) = LinearModel::fit(&x, &t, &s).unwrap();
        assert!(m.predict(&[1.0]).is_nan());
        assert!(m.try_predict(&[1.0, f64::INFINITY]).is_err());
    }
}
