//! Linear least-squares baseline y = a·z + b on z-score normalised inputs, solved by SVD.
//!
//! One-sided Jacobi SVD (Hestenes 1958; Demmel & Veselić 1992); singular values at or below
//! `rcond·σ_max` are discarded, giving the minimum-norm solution for rank-deficient inputs
//! (as LAPACK `gelss`).

use serde::{Deserialize, Serialize};

use super::mlp::dot;
use super::{NeuralError, Normaliser, check_finite, check_rows, check_targets, exact_f64};

/// Settings of [`LinearModel::fit`].
///
/// | name | default | unit | range |
/// |------|---------|------|-------|
/// | `rcond` | 1e-10 | fraction of the largest singular value | [0, 1), finite |
/// | `max_sweeps` | 100 | Jacobi sweeps of the SVD | ≥ 1 |
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LinearSettings {
    /// Relative cutoff: singular values ≤ `rcond·σ_max` are treated as zero.
    pub rcond: f64,
    /// Sweep limit of the Jacobi SVD (failure to converge is reported as an error).
    pub max_sweeps: usize,
}

impl Default for LinearSettings {
    fn default() -> Self {
        Self {
            rcond: 1e-10,
            max_sweeps: 100,
        }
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
        if self.max_sweeps == 0 {
            return Err(NeuralError::InvalidSetting {
                name: "max_sweeps",
                value: "0".into(),
                requirement: ">= 1",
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
        // Design matrix [z, 1], stored by column.
        let mut cols: Vec<Vec<f64>> = (0..n_in)
            .map(|c| {
                inputs
                    .iter()
                    .map(|r| input_norm.apply_unchecked(c, r[c]))
                    .collect()
            })
            .collect();
        cols.push(vec![1.0; n]);
        let design = cols.clone();
        let y: Vec<f64> = targets
            .iter()
            .map(|&v| output_norm.apply_unchecked(0, v))
            .collect();
        let (sv, v) = jacobi_svd(&mut cols, settings.max_sweeps).ok_or_else(|| {
            NeuralError::Numerical(format!(
                "one-sided Jacobi SVD of the {n}x{q} design matrix did not converge in {} sweeps",
                settings.max_sweeps
            ))
        })?;
        let smax = sv.iter().fold(0.0f64, |m, &s| m.max(s));
        let cutoff = settings.rcond * smax;
        // x = Σ_{σ_i > cutoff} v_i (u_iᵀ y) / σ_i with u_i σ_i the rotated column i.
        let mut coef = vec![0.0; q];
        let mut rank = 0;
        for (i, &s) in sv.iter().enumerate() {
            if s > cutoff && s > 0.0 {
                rank += 1;
                let f = dot(&cols[i], &y) / (s * s);
                for (c, vk) in coef.iter_mut().zip(&v[i]) {
                    *c += f * vk;
                }
            }
        }
        let mse = (0..n)
            .map(|s| {
                let r = design
                    .iter()
                    .zip(&coef)
                    .map(|(col, c)| col[s] * c)
                    .fold(0.0, |a, b| a + b)
                    - y[s];
                r * r
            })
            .fold(0.0, |a, b| a + b)
            / n as f64;
        let mut sorted = sv.clone();
        sorted.sort_by(|a, b| b.total_cmp(a));
        let sv = sorted;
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

/// One-sided Jacobi SVD of the matrix whose columns are `cols` (Hestenes 1958).
///
/// On return `cols[i]` holds σ_i u_i; returns the (unsorted) singular values σ_i and the right
/// singular vectors v_i (`v[i]`), or `None` if `max_sweeps` sweeps do not converge.
fn jacobi_svd(cols: &mut [Vec<f64>], max_sweeps: usize) -> Option<(Vec<f64>, Vec<Vec<f64>>)> {
    let q = cols.len();
    let mut v: Vec<Vec<f64>> = (0..q)
        .map(|i| (0..q).map(|k| if i == k { 1.0 } else { 0.0 }).collect())
        .collect();
    let rotate = |a: &mut [Vec<f64>], i: usize, j: usize, c: f64, s: f64| {
        let (lo, hi) = a.split_at_mut(j);
        for (x, y) in lo[i].iter_mut().zip(hi[0].iter_mut()) {
            let (xi, yj) = (*x, *y);
            *x = c * xi - s * yj;
            *y = s * xi + c * yj;
        }
    };
    let mut converged = false;
    for _ in 0..max_sweeps {
        let mut rotated = false;
        for i in 0..q {
            for j in i + 1..q {
                let alpha = dot(&cols[i], &cols[i]);
                let beta = dot(&cols[j], &cols[j]);
                let gamma = dot(&cols[i], &cols[j]);
                if gamma == 0.0 || gamma.abs() <= f64::EPSILON * (alpha * beta).sqrt() {
                    continue;
                }
                rotated = true;
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + zeta.hypot(1.0));
                let c = 1.0 / t.hypot(1.0);
                let s = c * t;
                rotate(cols, i, j, c, s);
                rotate(&mut v, i, j, c, s);
            }
        }
        if !rotated {
            converged = true;
            break;
        }
    }
    if !converged {
        return None;
    }
    let sv = cols.iter().map(|c| dot(c, c).sqrt()).collect();
    Some((sv, v))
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
        let bad = LinearSettings {
            max_sweeps: 0,
            ..s.clone()
        };
        assert!(bad.validate().is_err());
        assert!(matches!(
            LinearModel::fit(&[vec![1.0], vec![f64::NAN]], &[1.0, 2.0], &s),
            Err(NeuralError::NonFinite { row: 1, .. })
        ));
        let bad = LinearSettings {
            rcond: 1.5,
            ..s.clone()
        };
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
