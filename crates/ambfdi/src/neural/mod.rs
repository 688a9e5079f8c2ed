//! Small neural-network regression models mapping signal correlations to an output correlation.
//!
//! A one-hidden-layer perceptron ([`Mlp`]) is trained by Levenberg–Marquardt
//! ([`levenberg_marquardt`], as MATLAB's `trainlm`) on z-score normalised data
//! ([`Normaliser`], as MATLAB's `mapstd`). [`NetworkModel`] bundles the two normalisers
//! with the network; [`LinearModel`] is a deterministic least-squares baseline.
//!
//! All computations are in `f64`, deterministic for a given seed (independent of the
//! number of rayon threads), and bad input is reported as a [`NeuralError`], never a panic.
//! Models serialise with serde; floating-point values are written in their shortest
//! round-trip decimal form, so a JSON round trip is bit-exact (see [`exact_f64`]).

pub mod levenberg_marquardt;
pub mod linear;
pub mod mlp;
pub mod normalise;

pub use levenberg_marquardt::{
    LmResult, LmSettings, NoObserver, Observer, Termination, train, train_from, train_observed,
};
pub use linear::{LinearFit, LinearModel, LinearSettings};
pub use mlp::Mlp;
pub use normalise::Normaliser;

use serde::{Deserialize, Serialize};

/// Errors of the `neural` module; each names the problem and quotes the offending value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NeuralError {
    /// A data set (inputs or targets) has no samples.
    #[error("{what} is empty (no samples)")]
    EmptyData {
        /// Which data set.
        what: &'static str,
    },
    /// Input rows have no columns.
    #[error("{what} has rows with no columns")]
    NoColumns {
        /// Which data set.
        what: &'static str,
    },
    /// Rows of differing lengths.
    #[error("{what}: row {row} has {found} columns, but row 0 has {expected}")]
    RaggedRows {
        /// Which data set.
        what: &'static str,
        /// Index of the first offending row.
        row: usize,
        /// Length of row 0.
        expected: usize,
        /// Length of the offending row.
        found: usize,
    },
    /// A NaN or infinite value in the data.
    #[error("{what}: non-finite value {value} at row {row}, column {column}")]
    NonFinite {
        /// Which data set.
        what: &'static str,
        /// Row (sample) index.
        row: usize,
        /// Column index (0 for a vector).
        column: usize,
        /// The offending value.
        value: f64,
    },
    /// Numbers of input rows and targets differ.
    #[error("{inputs} input rows but {targets} targets")]
    LengthMismatch {
        /// Number of input rows.
        inputs: usize,
        /// Number of targets.
        targets: usize,
    },
    /// A vector of the wrong length (input sample, parameter vector, ...).
    #[error("{what}: expected length {expected}, got {found}")]
    DimensionMismatch {
        /// What was measured.
        what: &'static str,
        /// Required length.
        expected: usize,
        /// Actual length.
        found: usize,
    },
    /// A setting outside its valid range.
    #[error("invalid setting {name} = {value}: must be {requirement}")]
    InvalidSetting {
        /// Setting name.
        name: &'static str,
        /// The offending value, formatted.
        value: String,
        /// The valid range.
        requirement: &'static str,
    },
    /// An inconsistent model (e.g. after deserialisation or editing public fields).
    #[error("invalid model: {0}")]
    InvalidModel(String),
    /// A numerical failure of a dense solver.
    #[error("numerical failure: {0}")]
    Numerical(String),
}

/// Checks a sample matrix (rows = samples) for emptiness, raggedness and non-finite values.
///
/// Returns the number of columns.
///
/// # Errors
/// [`NeuralError::EmptyData`], [`NeuralError::NoColumns`], [`NeuralError::RaggedRows`],
/// [`NeuralError::NonFinite`].
pub fn check_rows(rows: &[Vec<f64>], what: &'static str) -> Result<usize, NeuralError> {
    let first = rows.first().ok_or(NeuralError::EmptyData { what })?;
    let expected = first.len();
    if expected == 0 {
        return Err(NeuralError::NoColumns { what });
    }
    for (row, r) in rows.iter().enumerate() {
        if r.len() != expected {
            return Err(NeuralError::RaggedRows {
                what,
                row,
                expected,
                found: r.len(),
            });
        }
        check_finite(r, what, row)?;
    }
    Ok(expected)
}

/// Checks that a target vector is non-empty, finite and matches `n_rows` input rows.
///
/// # Errors
/// [`NeuralError::EmptyData`], [`NeuralError::LengthMismatch`], [`NeuralError::NonFinite`].
pub fn check_targets(targets: &[f64], n_rows: usize) -> Result<(), NeuralError> {
    if targets.is_empty() {
        return Err(NeuralError::EmptyData { what: "targets" });
    }
    if targets.len() != n_rows {
        return Err(NeuralError::LengthMismatch {
            inputs: n_rows,
            targets: targets.len(),
        });
    }
    for (row, &value) in targets.iter().enumerate() {
        if !value.is_finite() {
            return Err(NeuralError::NonFinite {
                what: "targets",
                row,
                column: 0,
                value,
            });
        }
    }
    Ok(())
}

/// Checks one sample: every value finite (`row` is used in the error only).
fn check_finite(x: &[f64], what: &'static str, row: usize) -> Result<(), NeuralError> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(column) => Err(NeuralError::NonFinite {
            what,
            row,
            column,
            value: x[column],
        }),
        None => Ok(()),
    }
}

/// Settings of [`NetworkModel::fit`].
///
/// | name | default | unit | range |
/// |------|---------|------|-------|
/// | `n_hidden` | 10 | neurons | ≥ 1 |
/// | `lm` | [`LmSettings::default()`] | — | see [`LmSettings`] |
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct NetworkSettings {
    /// Number of logistic-sigmoid hidden neurons.
    pub n_hidden: usize,
    /// Levenberg–Marquardt training settings.
    pub lm: LmSettings,
}

impl Default for NetworkSettings {
    fn default() -> Self {
        Self {
            n_hidden: 10,
            lm: LmSettings::default(),
        }
    }
}

impl NetworkSettings {
    /// Checks every setting against its range.
    ///
    /// # Errors
    /// [`NeuralError::InvalidSetting`] naming the first bad setting.
    pub fn validate(&self) -> Result<(), NeuralError> {
        if self.n_hidden == 0 {
            return Err(NeuralError::InvalidSetting {
                name: "n_hidden",
                value: "0".into(),
                requirement: ">= 1",
            });
        }
        self.lm.validate()
    }
}

/// A trained network with its input and output z-score normalisers (as MATLAB's `mapstd` + `trainlm`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "NetworkModelData")]
pub struct NetworkModel {
    /// Normaliser of the inputs (one column per input).
    pub input_norm: Normaliser,
    /// Normaliser of the target (one column).
    pub output_norm: Normaliser,
    /// The network, operating on normalised values.
    pub mlp: Mlp,
}

/// Unvalidated mirror of [`NetworkModel`] used for deserialisation.
#[derive(Deserialize)]
struct NetworkModelData {
    input_norm: Normaliser,
    output_norm: Normaliser,
    mlp: Mlp,
}

impl TryFrom<NetworkModelData> for NetworkModel {
    type Error = NeuralError;
    fn try_from(d: NetworkModelData) -> Result<Self, NeuralError> {
        let m = NetworkModel {
            input_norm: d.input_norm,
            output_norm: d.output_norm,
            mlp: d.mlp,
        };
        m.validate()?;
        Ok(m)
    }
}

impl NetworkModel {
    /// Normalises the data, trains the network by Levenberg–Marquardt with restarts and returns it.
    ///
    /// `inputs` has one row per sample; `targets` one value per sample. The returned
    /// [`LmResult`] reports the MSE on the *normalised* target.
    ///
    /// # Errors
    /// Bad data ([`NeuralError::EmptyData`], [`NeuralError::RaggedRows`],
    /// [`NeuralError::NonFinite`], [`NeuralError::LengthMismatch`], ...) or
    /// [`NeuralError::InvalidSetting`].
    pub fn fit(
        inputs: &[Vec<f64>],
        targets: &[f64],
        settings: &NetworkSettings,
    ) -> Result<(NetworkModel, LmResult), NeuralError> {
        Self::fit_impl(inputs, targets, settings, None)
    }

    /// As [`NetworkModel::fit`], reporting progress to `observer` (restarts then run sequentially;
    /// the result is bit-identical to [`NetworkModel::fit`]).
    ///
    /// # Errors
    /// As [`NetworkModel::fit`].
    pub fn fit_observed(
        inputs: &[Vec<f64>],
        targets: &[f64],
        settings: &NetworkSettings,
        observer: &mut dyn Observer,
    ) -> Result<(NetworkModel, LmResult), NeuralError> {
        Self::fit_impl(inputs, targets, settings, Some(observer))
    }

    fn fit_impl(
        inputs: &[Vec<f64>],
        targets: &[f64],
        settings: &NetworkSettings,
        observer: Option<&mut dyn Observer>,
    ) -> Result<(NetworkModel, LmResult), NeuralError> {
        settings.validate()?;
        check_rows(inputs, "inputs")?;
        check_targets(targets, inputs.len())?;
        let input_norm = Normaliser::fit(inputs)?;
        let output_norm = Normaliser::fit_values(targets)?;
        let x = input_norm.apply_rows(inputs)?;
        let t: Vec<f64> = targets
            .iter()
            .map(|&v| output_norm.apply_unchecked(0, v))
            .collect();
        let (mlp, result) = match observer {
            Some(o) => train_observed(&x, &t, settings.n_hidden, &settings.lm, o)?,
            None => train(&x, &t, settings.n_hidden, &settings.lm)?,
        };
        let model = NetworkModel {
            input_norm,
            output_norm,
            mlp,
        };
        Ok((model, result))
    }

    /// Number of inputs the model expects.
    pub fn n_inputs(&self) -> usize {
        self.mlp.n_inputs()
    }

    /// Checks that the normalisers and the network are consistent.
    ///
    /// # Errors
    /// [`NeuralError::InvalidModel`] describing the inconsistency.
    pub fn validate(&self) -> Result<(), NeuralError> {
        self.input_norm.validate()?;
        self.output_norm.validate()?;
        self.mlp.validate()?;
        if self.input_norm.dim() != self.mlp.n_inputs() {
            return Err(NeuralError::InvalidModel(format!(
                "input normaliser has {} columns but the network has {} inputs",
                self.input_norm.dim(),
                self.mlp.n_inputs()
            )));
        }
        if self.output_norm.dim() != 1 {
            return Err(NeuralError::InvalidModel(format!(
                "output normaliser has {} columns, expected 1",
                self.output_norm.dim()
            )));
        }
        Ok(())
    }

    /// Predicts the target for one sample `x` (raw units); NaN if `x` is invalid
    /// (wrong length or non-finite) or the model inconsistent — use [`NetworkModel::try_predict`]
    /// to get the reason.
    pub fn predict(&self, x: &[f64]) -> f64 {
        self.try_predict(x).unwrap_or(f64::NAN)
    }

    /// Predicts the target for one sample `x` (raw units).
    ///
    /// # Errors
    /// [`NeuralError::DimensionMismatch`] for a wrong-length `x`, [`NeuralError::NonFinite`]
    /// for NaN/inf in `x`, [`NeuralError::InvalidModel`] for an inconsistent model.
    pub fn try_predict(&self, x: &[f64]) -> Result<f64, NeuralError> {
        if self.input_norm.dim() != self.mlp.n_inputs() || self.output_norm.dim() != 1 {
            self.validate()?;
        }
        check_finite(x, "prediction input", 0)?;
        let z = self.input_norm.apply(x)?;
        let y = self.mlp.forward(&z)?;
        Ok(self.output_norm.invert_unchecked(0, y))
    }

    /// Predicts every row of `xs` (raw units).
    ///
    /// # Errors
    /// As [`NetworkModel::try_predict`], for the first bad row (with its index).
    pub fn predict_batch(&self, xs: &[Vec<f64>]) -> Result<Vec<f64>, NeuralError> {
        xs.iter()
            .enumerate()
            .map(|(row, x)| {
                check_finite(x, "prediction inputs", row)?;
                self.try_predict(x)
            })
            .collect()
    }
}

/// Serde helpers writing `f64` as its shortest round-trip decimal string in human-readable
/// formats (bit-exact through serde_json, whose default float parser is not correctly rounded),
/// and as a native `f64` otherwise; numbers and strings are both accepted when reading.
pub mod exact_f64 {
    use serde::de::{self, Deserialize, Deserializer, Visitor};
    use serde::ser::{Serialize, Serializer};
    use std::fmt;

    /// An `f64` wrapper with the exact serde representation.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct Exact(pub f64);

    impl Serialize for Exact {
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            if s.is_human_readable() {
                s.collect_str(&format_args!("{:?}", self.0))
            } else {
                s.serialize_f64(self.0)
            }
        }
    }

    struct ExactVisitor;

    impl Visitor<'_> for ExactVisitor {
        type Value = f64;
        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("a number or a decimal string such as \"0.1\", \"1e-3\", \"NaN\"")
        }
        fn visit_f64<E: de::Error>(self, v: f64) -> Result<f64, E> {
            Ok(v)
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> Result<f64, E> {
            Ok(v as f64)
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<f64, E> {
            Ok(v as f64)
        }
        fn visit_str<E: de::Error>(self, v: &str) -> Result<f64, E> {
            v.trim()
                .parse::<f64>()
                .map_err(|_| E::invalid_value(de::Unexpected::Str(v), &self))
        }
    }

    impl<'de> Deserialize<'de> for Exact {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            if d.is_human_readable() {
                d.deserialize_any(ExactVisitor).map(Exact)
            } else {
                d.deserialize_f64(ExactVisitor).map(Exact)
            }
        }
    }

    /// Serialises one `f64` exactly (use as `#[serde(with = "exact_f64")]`).
    ///
    /// # Errors
    /// Those of the serializer.
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        Exact(*v).serialize(s)
    }

    /// Deserialises one `f64` from a number or a decimal string.
    ///
    /// # Errors
    /// Anything but a number or a string that parses as `f64`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Exact::deserialize(d).map(|e| e.0)
    }

    /// The same for `Vec<f64>` (use as `#[serde(with = "exact_f64::vec")]`).
    pub mod vec {
        use super::Exact;
        use serde::{Deserialize, Deserializer, Serializer};

        /// Serialises a slice of `f64` exactly.
        ///
        /// # Errors
        /// Those of the serializer.
        pub fn serialize<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
            s.collect_seq(v.iter().map(|&x| Exact(x)))
        }

        /// Deserialises a sequence of numbers or decimal strings.
        ///
        /// # Errors
        /// Anything but a sequence of numbers or strings that parse as `f64`.
        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
            Vec::<Exact>::deserialize(d).map(|v| v.into_iter().map(|e| e.0).collect())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng, rngs::ChaCha8Rng};

    /// Smooth input functions of the project's case: inputs_k = s*g_k(w) + p^2*h_k(w).
    fn project_like(n: usize, n_inputs: usize, seed: u64) -> (Vec<Vec<f64>>, Vec<f64>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let g = |k: usize, u: f64| 1.0 + 0.5 * ((0.8 + 0.3 * k as f64) * u + 0.4 * k as f64).sin();
        let h = |k: usize, u: f64| 1.0 + 0.4 * (0.9 * u + 0.5 * k as f64).cos() + 0.1 * u * u;
        let mut xs = Vec::with_capacity(n);
        let mut ts = Vec::with_capacity(n);
        for _ in 0..n {
            let s: f64 = rng.random_range(0.5..4.0);
            let w: f64 = rng.random_range(0.9..1.1);
            let p: f64 = rng.random_range(0.0..0.4);
            let u = (w - 1.0) / 0.1;
            xs.push(
                (1..=n_inputs)
                    .map(|k| s * g(k, u) + p * p * h(k, u))
                    .collect(),
            );
            ts.push(s * g(0, u) + p * p * h(0, u));
        }
        (xs, ts)
    }

    fn rms(v: impl Iterator<Item = f64>) -> f64 {
        let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
        (s / n as f64).sqrt()
    }

    /// Samples of sin on [-3, 3]: a smooth one-input target for the trainers' tests.
    pub(super) fn sine(n: usize) -> (Vec<Vec<f64>>, Vec<f64>) {
        let x: Vec<f64> = (0..n)
            .map(|i| -3.0 + 6.0 * i as f64 / (n - 1) as f64)
            .collect();
        (
            x.iter().map(|&v| vec![v]).collect(),
            x.iter().map(|v| v.sin()).collect(),
        )
    }

    #[test]
    fn sine_reaches_error_goal() {
        let (x, t) = sine(200);
        let (model, res) = NetworkModel::fit(&x, &t, &NetworkSettings::default()).unwrap();
        eprintln!("sine: {res}; runs {:?}", res.restart_mse);
        assert_eq!(res.termination, Termination::ErrorGoal);
        assert!(res.mse <= 1e-6 && res.iterations <= 1000);
        assert_eq!(res.history.len(), res.iterations + 1);
        assert!(res.history.windows(2).all(|w| w[1] < w[0]));
        let worst = x
            .iter()
            .zip(&t)
            .map(|(x, t)| (model.predict(x) - t).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-2, "{worst}");
    }

    #[test]
    fn linear_target_reaches_goal_and_linear_model_is_exact() {
        let x: Vec<Vec<f64>> = (0..150)
            .map(|i| {
                vec![
                    (i as f64 * 0.37).sin() * 2.0,
                    (i as f64 * 0.11).cos() + 0.01 * i as f64,
                ]
            })
            .collect();
        let t: Vec<f64> = x.iter().map(|r| 2.0 * r[0] - 3.0 * r[1] + 1.0).collect();
        let (_, res) = NetworkModel::fit(&x, &t, &NetworkSettings::default()).unwrap();
        eprintln!("linear target: {res}");
        assert_eq!(res.termination, Termination::ErrorGoal);
        let (lin, fit) = LinearModel::fit(&x, &t, &LinearSettings::default()).unwrap();
        let worst = x
            .iter()
            .zip(&t)
            .map(|(x, t)| (lin.predict(x) - t).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "{worst}");
        assert_eq!(fit.rank, 3);
    }

    #[test]
    fn project_like_case_generalises() {
        let (x, t) = project_like(400, 6, 11);
        let (xt, tt) = project_like(100, 6, 12);
        let held_out = |predict: &dyn Fn(&[f64]) -> f64| {
            100.0 * rms(xt.iter().zip(&tt).map(|(x, t)| predict(x) - t)) / rms(tt.iter().copied())
        };
        let (lin, _) = LinearModel::fit(&x, &t, &LinearSettings::default()).unwrap();
        let lin_rel = held_out(&|x| lin.predict(x));
        for (goal, limit) in [(1e-6, 0.1), (1e-8, 0.01)] {
            let settings = NetworkSettings {
                lm: LmSettings {
                    error_goal: goal,
                    ..LmSettings::default()
                },
                ..NetworkSettings::default()
            };
            let (model, res) = NetworkModel::fit(&x, &t, &settings).unwrap();
            let rel = held_out(&|x| model.predict(x));
            eprintln!(
                "project-like, goal {goal:e}: {res}; held-out {rel:.2e} % (linear {lin_rel:.2e} %)"
            );
            assert_eq!(res.termination, Termination::ErrorGoal);
            assert!(
                rel < limit,
                "held-out relative RMS error {rel} % (goal {goal})"
            );
        }
    }

    #[test]
    fn serde_round_trip_is_bit_exact() {
        let (x, t) = project_like(120, 5, 3);
        let settings = NetworkSettings {
            n_hidden: 4,
            lm: LmSettings {
                max_iterations: 20,
                restarts: 1,
                ..LmSettings::default()
            },
        };
        let (model, res) = NetworkModel::fit(&x, &t, &settings).unwrap();
        let json = serde_json::to_string(&model).unwrap();
        let back: NetworkModel = serde_json::from_str(&json).unwrap();
        let bits = |m: &NetworkModel| -> Vec<u64> {
            let mut v: Vec<f64> = m.mlp.params().to_vec();
            v.extend(&m.input_norm.mean);
            v.extend(&m.input_norm.std);
            v.extend(&m.output_norm.mean);
            v.extend(&m.output_norm.std);
            v.iter().map(|f| f.to_bits()).collect()
        };
        assert_eq!(bits(&model), bits(&back));
        assert_eq!(model, back);
        for xi in &x {
            assert_eq!(model.predict(xi).to_bits(), back.predict(xi).to_bits());
        }
        let rj = serde_json::to_string(&res).unwrap();
        let rback: LmResult = serde_json::from_str(&rj).unwrap();
        assert_eq!(res.mse.to_bits(), rback.mse.to_bits());
        assert_eq!(res.params, rback.params);
        assert_eq!(res.termination, rback.termination);
        let sj = serde_json::to_string(&settings).unwrap();
        assert_eq!(
            settings,
            serde_json::from_str::<NetworkSettings>(&sj).unwrap()
        );
    }

    #[test]
    fn exact_f64_accepts_numbers_and_rejects_garbage() {
        let v: Vec<f64> = (0..2000)
            .map(|i| ((i as f64) * 0.7391).sin() * 10f64.powi(i % 40 - 20))
            .chain([f64::MIN_POSITIVE, f64::MAX, -0.0, 5e-324])
            .collect();
        #[derive(Serialize, Deserialize)]
        struct W(#[serde(with = "exact_f64::vec")] Vec<f64>);
        let back: W = serde_json::from_str(&serde_json::to_string(&W(v.clone())).unwrap()).unwrap();
        assert!(
            v.iter()
                .zip(&back.0)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
        let w: W = serde_json::from_str("[1, -2, 0.5, \"1e-3\"]").unwrap();
        assert_eq!(w.0, vec![1.0, -2.0, 0.5, 1e-3]);
        assert!(serde_json::from_str::<W>("[\"abc\"]").is_err());
    }

    #[test]
    fn corrupted_model_is_rejected_on_load_and_predict_gives_nan() {
        let (x, t) = project_like(50, 5, 1);
        let s = NetworkSettings {
            n_hidden: 3,
            lm: LmSettings {
                max_iterations: 5,
                restarts: 1,
                ..LmSettings::default()
            },
        };
        let (mut model, _) = NetworkModel::fit(&x, &t, &s).unwrap();
        assert!(model.predict(&[1.0, 2.0]).is_nan());
        assert!(matches!(
            model.try_predict(&[1.0, 2.0]),
            Err(NeuralError::DimensionMismatch {
                expected: 5,
                found: 2,
                ..
            })
        ));
        assert!(matches!(
            model.try_predict(&[1.0, 2.0, f64::NAN, 0.0, 0.0]),
            Err(NeuralError::NonFinite { column: 2, .. })
        ));
        model.input_norm.mean.pop();
        let json = serde_json::to_string(&model).unwrap();
        assert!(serde_json::from_str::<NetworkModel>(&json).is_err());
        assert!(model.predict(&x[0]).is_nan());
    }

    #[test]
    fn fit_reports_bad_data() {
        let s = NetworkSettings::default();
        let good = vec![vec![1.0, 2.0], vec![2.0, 1.0], vec![0.0, 3.0]];
        let t = [1.0, 2.0, 3.0];
        assert!(matches!(
            NetworkModel::fit(&[], &[], &s),
            Err(NeuralError::EmptyData { what: "inputs" })
        ));
        let ragged = vec![vec![1.0, 2.0], vec![2.0], vec![0.0, 3.0]];
        assert!(matches!(
            NetworkModel::fit(&ragged, &t, &s),
            Err(NeuralError::RaggedRows {
                row: 1,
                expected: 2,
                found: 1,
                ..
            })
        ));
        let mut nan = good.clone();
        nan[2][1] = f64::NAN;
        let e = NetworkModel::fit(&nan, &t, &s).unwrap_err();
        assert!(matches!(
            e,
            NeuralError::NonFinite {
                row: 2,
                column: 1,
                ..
            }
        ));
        assert!(e.to_string().contains("NaN"), "{e}");
        assert!(matches!(
            NetworkModel::fit(&good, &[1.0, f64::INFINITY, 0.0], &s),
            Err(NeuralError::NonFinite {
                what: "targets",
                row: 1,
                ..
            })
        ));
        assert!(matches!(
            NetworkModel::fit(&good, &[1.0], &s),
            Err(NeuralError::LengthMismatch {
                inputs: 3,
                targets: 1
            })
        ));
        assert!(matches!(
            NetworkModel::fit(&[vec![], vec![]], &[1.0, 2.0], &s),
            Err(NeuralError::NoColumns { .. })
        ));
        let zero = NetworkSettings {
            n_hidden: 0,
            ..NetworkSettings::default()
        };
        let e = NetworkModel::fit(&good, &t, &zero).unwrap_err();
        assert!(
            matches!(
                e,
                NeuralError::InvalidSetting {
                    name: "n_hidden",
                    ..
                }
            ),
            "{e}"
        );
    }
}
