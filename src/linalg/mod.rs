//! Dense linear algebra the pipeline needs (temporary module file; the full one replaces it).
pub mod eigen;
pub use eigen::{EigenDecomposition, eigen};

use nalgebra::{DMatrix, DVector};

/// Diagonal similarity (placeholder until balance.rs lands).
pub struct Balancing {
    /// Diagonal scale.
    pub scale: DVector<f64>,
}

/// Placeholder.
pub fn balance(a: &DMatrix<f64>) -> Result<(DMatrix<f64>, Balancing), String> {
    Ok((
        a.clone(),
        Balancing {
            scale: DVector::from_element(a.nrows(), 1.0),
        },
    ))
}
