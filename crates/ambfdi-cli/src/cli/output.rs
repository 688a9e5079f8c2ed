//! Output helpers: JSON matrices as nested rows, pretty JSON, diagnoses as JSON.

use nalgebra::DMatrix;
use serde_json::Value;

/// A matrix as nested row arrays.
pub fn rows(m: &DMatrix<f64>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|i| Value::Array((0..m.ncols()).map(|j| json_f64(m[(i, j)])).collect()))
            .collect(),
    )
}

/// A float as JSON (non-finite values become null).
pub fn json_f64(v: f64) -> Value {
    serde_json::Number::from_f64(v)
        .map(Value::Number)
        .unwrap_or(Value::Null)
}

pub use crate::report::{diagnosis_json, json_text};
