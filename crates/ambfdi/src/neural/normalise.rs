//! Z-score normalisation fitted on training data (as MATLAB's `mapstd`).

use serde::{Deserialize, Serialize};

use super::{NeuralError, check_rows, check_targets, exact_f64};

/// A column whose sample standard deviation is at most this fraction of |mean| (or exactly
/// zero) is treated as constant: its `std` is set to 1 and it is listed in `constant_columns`.
pub const CONSTANT_RELATIVE_TOLERANCE: f64 = 1e-12;

/// Per-column z-score map z = (x − mean) / std with the sample (n − 1) standard deviation (MATLAB `mapstd`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "NormaliserData")]
pub struct Normaliser {
    /// Column means.
    #[serde(with = "exact_f64::vec")]
    pub mean: Vec<f64>,
    /// Column standard deviations (1 for constant columns), all finite and > 0.
    #[serde(with = "exact_f64::vec")]
    pub std: Vec<f64>,
    /// Columns found constant in the training data (their `std` was set to 1).
    #[serde(default)]
    pub constant_columns: Vec<usize>,
}

/// Unvalidated mirror of [`Normaliser`] used for deserialisation.
#[derive(Deserialize)]
struct NormaliserData {
    #[serde(with = "exact_f64::vec")]
    mean: Vec<f64>,
    #[serde(with = "exact_f64::vec")]
    std: Vec<f64>,
    #[serde(default)]
    constant_columns: Vec<usize>,
}

impl TryFrom<NormaliserData> for Normaliser {
    type Error = NeuralError;
    fn try_from(d: NormaliserData) -> Result<Self, NeuralError> {
        let n = Normaliser {
            mean: d.mean,
            std: d.std,
            constant_columns: d.constant_columns,
        };
        n.validate()?;
        Ok(n)
    }
}

/// Mean and sample standard deviation of `n` values by the corrected two-pass algorithm (Chan, Golub & LeVeque 1983).
fn mean_std(values: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let (sum, n) = values
        .clone()
        .fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    let nf = n as f64;
    let mean = sum / nf;
    if n < 2 {
        return (mean, 0.0);
    }
    let (sq, lin) = values.fold((0.0, 0.0), |(sq, lin), v| {
        let d = v - mean;
        (sq + d * d, lin + d)
    });
    let var = ((sq - lin * lin / nf) / (nf - 1.0)).max(0.0);
    (mean, var.sqrt())
}

impl Normaliser {
    /// Builds a normaliser from explicit means and standard deviations.
    ///
    /// # Errors
    /// [`NeuralError::InvalidModel`] if the lengths differ, a value is non-finite or a std ≤ 0.
    pub fn new(mean: Vec<f64>, std: Vec<f64>) -> Result<Self, NeuralError> {
        let n = Normaliser {
            mean,
            std,
            constant_columns: Vec::new(),
        };
        n.validate()?;
        Ok(n)
    }

    /// Fits per-column mean and std on `rows` (rows = samples).
    ///
    /// # Errors
    /// [`NeuralError::EmptyData`], [`NeuralError::NoColumns`], [`NeuralError::RaggedRows`],
    /// [`NeuralError::NonFinite`].
    pub fn fit(rows: &[Vec<f64>]) -> Result<Self, NeuralError> {
        let n_cols = check_rows(rows, "normaliser data")?;
        let mut mean = Vec::with_capacity(n_cols);
        let mut std = Vec::with_capacity(n_cols);
        let mut constant_columns = Vec::new();
        for c in 0..n_cols {
            let (m, s) = mean_std(rows.iter().map(|r| r[c]));
            let constant = s == 0.0 || s <= CONSTANT_RELATIVE_TOLERANCE * m.abs();
            if constant {
                constant_columns.push(c);
            }
            mean.push(m);
            std.push(if constant { 1.0 } else { s });
        }
        Ok(Normaliser {
            mean,
            std,
            constant_columns,
        })
    }

    /// Fits a one-column normaliser on `values` (e.g. the targets).
    ///
    /// # Errors
    /// [`NeuralError::EmptyData`], [`NeuralError::NonFinite`].
    pub fn fit_values(values: &[f64]) -> Result<Self, NeuralError> {
        check_targets(values, values.len())?;
        let (m, s) = mean_std(values.iter().copied());
        let constant = s == 0.0 || s <= CONSTANT_RELATIVE_TOLERANCE * m.abs();
        Ok(Normaliser {
            mean: vec![m],
            std: vec![if constant { 1.0 } else { s }],
            constant_columns: if constant { vec![0] } else { Vec::new() },
        })
    }

    /// Number of columns.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Checks that mean and std have equal lengths, are finite and std > 0.
    ///
    /// # Errors
    /// [`NeuralError::InvalidModel`] describing the problem.
    pub fn validate(&self) -> Result<(), NeuralError> {
        if self.mean.is_empty() || self.mean.len() != self.std.len() {
            return Err(NeuralError::InvalidModel(format!(
                "normaliser has {} means and {} standard deviations",
                self.mean.len(),
                self.std.len()
            )));
        }
        for (i, (&m, &s)) in self.mean.iter().zip(&self.std).enumerate() {
            if !m.is_finite() || !s.is_finite() || s <= 0.0 {
                return Err(NeuralError::InvalidModel(format!(
                    "normaliser column {i}: mean {m}, std {s} (need finite mean and std > 0)"
                )));
            }
        }
        if let Some(&c) = self
            .constant_columns
            .iter()
            .find(|&&c| c >= self.mean.len())
        {
            return Err(NeuralError::InvalidModel(format!(
                "normaliser constant column {c} out of range (dim {})",
                self.mean.len()
            )));
        }
        Ok(())
    }

    fn check_len(&self, found: usize) -> Result<(), NeuralError> {
        if self.std.len() != self.mean.len() {
            return Err(NeuralError::InvalidModel(format!(
                "normaliser has {} means and {} standard deviations",
                self.mean.len(),
                self.std.len()
            )));
        }
        if found != self.mean.len() {
            return Err(NeuralError::DimensionMismatch {
                what: "normaliser input",
                expected: self.mean.len(),
                found,
            });
        }
        Ok(())
    }

    /// Maps one raw sample to z-scores.
    ///
    /// # Errors
    /// [`NeuralError::DimensionMismatch`] if `x.len() != self.dim()`.
    pub fn apply(&self, x: &[f64]) -> Result<Vec<f64>, NeuralError> {
        self.check_len(x.len())?;
        Ok(x.iter()
            .zip(self.mean.iter().zip(&self.std))
            .map(|(&v, (&m, &s))| (v - m) / s)
            .collect())
    }

    /// Maps one z-scored sample back to raw units.
    ///
    /// # Errors
    /// [`NeuralError::DimensionMismatch`] if `z.len() != self.dim()`.
    pub fn invert(&self, z: &[f64]) -> Result<Vec<f64>, NeuralError> {
        self.check_len(z.len())?;
        Ok(z.iter()
            .zip(self.mean.iter().zip(&self.std))
            .map(|(&v, (&m, &s))| v * s + m)
            .collect())
    }

    /// Maps every row of `rows` to z-scores.
    ///
    /// # Errors
    /// [`NeuralError::DimensionMismatch`] for the first row of the wrong length.
    pub fn apply_rows(&self, rows: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, NeuralError> {
        rows.iter().map(|r| self.apply(r)).collect()
    }

    /// z-score of value `v` in column `col` (caller guarantees `col < dim()`; NaN otherwise).
    pub(crate) fn apply_unchecked(&self, col: usize, v: f64) -> f64 {
        match (self.mean.get(col), self.std.get(col)) {
            (Some(m), Some(s)) => (v - m) / s,
            _ => f64::NAN,
        }
    }

    /// Raw value of z-score `z` in column `col` (NaN if `col` is out of range).
    pub(crate) fn invert_unchecked(&self, col: usize, z: f64) -> f64 {
        match (self.mean.get(col), self.std.get(col)) {
            (Some(m), Some(s)) => z * s + m,
            _ => f64::NAN,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fits_apply_invert() {
        let rows = vec![
            vec![1.0, 10.0, 5.0],
            vec![2.0, 20.0, 5.0],
            vec![3.0, 60.0, 5.0],
        ];
        let n = Normaliser::fit(&rows).unwrap();
        assert_eq!(n.mean[0], 2.0);
        assert!((n.std[0] - 1.0).abs() < 1e-15);
        assert!((n.mean[1] - 30.0).abs() < 1e-12);
        assert!((n.std[1] - 700f64.sqrt()).abs() < 1e-12);
        assert_eq!(n.constant_columns, vec![2]);
        assert_eq!(n.std[2], 1.0);
        for r in &rows {
            let z = n.apply(r).unwrap();
            assert_eq!(z[2], 0.0);
            let back = n.invert(&z).unwrap();
            for (a, b) in back.iter().zip(r) {
                assert!((a - b).abs() <= 1e-13 * b.abs().max(1.0));
            }
        }
        let z: Vec<Vec<f64>> = n.apply_rows(&rows).unwrap();
        let m1: f64 = z.iter().map(|r| r[1]).sum::<f64>() / 3.0;
        assert!(m1.abs() < 1e-15);
    }

    #[test]
    fn nearly_constant_large_column_is_constant() {
        let rows = vec![vec![1e6], vec![1e6 + 1e-7], vec![1e6]];
        let n = Normaliser::fit(&rows).unwrap();
        assert_eq!(n.constant_columns, vec![0]);
        let single = Normaliser::fit_values(&[3.0]).unwrap();
        assert_eq!((single.mean[0], single.std[0]), (3.0, 1.0));
        assert_eq!(single.constant_columns, vec![0]);
    }

    #[test]
    fn errors() {
        assert!(matches!(
            Normaliser::fit(&[]),
            Err(NeuralError::EmptyData { .. })
        ));
        assert!(matches!(
            Normaliser::fit(&[vec![1.0], vec![f64::INFINITY]]),
            Err(NeuralError::NonFinite {
                row: 1,
                column: 0,
                ..
            })
        ));
        assert!(matches!(
            Normaliser::fit_values(&[]),
            Err(NeuralError::EmptyData { .. })
        ));
        let n = Normaliser::new(vec![0.0, 1.0], vec![1.0, 2.0]).unwrap();
        assert!(matches!(
            n.apply(&[1.0]),
            Err(NeuralError::DimensionMismatch {
                expected: 2,
                found: 1,
                ..
            })
        ));
        assert!(n.invert(&[1.0, 2.0, 3.0]).is_err());
        assert!(Normaliser::new(vec![0.0], vec![0.0]).is_err());
        assert!(Normaliser::new(vec![0.0], vec![1.0, 2.0]).is_err());
        let bad = "{\"mean\":[\"0.0\"],\"std\":[\"-1.0\"]}";
        assert!(serde_json::from_str::<Normaliser>(bad).is_err());
        let ok: Normaliser = serde_json::from_str("{\"mean\":[0.5],\"std\":[2]}").unwrap();
        assert_eq!(ok.std, vec![2.0]);
    }
}
