//! Dense non-symmetric eigen-decomposition (faer's QR algorithm) of a real matrix, balanced first
//! (Parlett & Reinsch 1969) so that badly scaled closed loops keep their small eigenvalues accurate.

use nalgebra::{Complex, DMatrix};

use super::balance;

/// Eigenvalues and (optionally) right eigenvectors, columns normalised to unit 2-norm.
#[derive(Debug, Clone)]
pub struct EigenDecomposition {
    /// Eigenvalues.
    pub values: Vec<Complex<f64>>,
    /// Right eigenvectors as columns (empty when not requested).
    pub vectors: DMatrix<Complex<f64>>,
    /// The balancing scale D (`A_b = D^-1 A D`): `vectors[i] / scale[i]` is the eigenvector of the
    /// balanced matrix, whose entries are of comparable size across physical units.
    pub scale: nalgebra::DVector<f64>,
}

/// Eigenvalues (and eigenvectors if `vectors`) of a real square matrix.
///
/// # Errors
/// A message when the matrix is not square, holds NaN/inf, or the QR iteration fails.
pub fn eigen(a: &DMatrix<f64>, vectors: bool) -> Result<EigenDecomposition, String> {
    let n = a.nrows();
    if a.ncols() != n {
        return Err(format!("matrix is {}x{}, not square", n, a.ncols()));
    }
    if a.iter().any(|v| !v.is_finite()) {
        return Err("matrix holds NaN or infinite entries".into());
    }
    if n == 0 {
        return Ok(EigenDecomposition {
            values: vec![],
            vectors: DMatrix::zeros(0, 0),
            scale: nalgebra::DVector::zeros(0),
        });
    }
    super::sequential();
    let (ab, bal) = balance(a).map_err(|e| e.to_string())?;
    let fa = faer::Mat::<f64>::from_fn(n, n, |i, j| ab[(i, j)]);
    if !vectors {
        let values = fa.eigenvalues().map_err(|e| format!("{e:?}"))?;
        return Ok(EigenDecomposition {
            values,
            vectors: DMatrix::zeros(0, 0),
            scale: bal.scale.clone(),
        });
    }
    let evd = fa.eigen().map_err(|e| format!("{e:?}"))?;
    let s = evd.S();
    let u = evd.U();
    let values: Vec<Complex<f64>> = (0..n).map(|i| s[i]).collect();
    let mut v = DMatrix::from_fn(n, n, |i, j| u[(i, j)] * bal.scale[i]);
    for mut col in v.column_iter_mut() {
        let norm = col.iter().map(|c| c.norm_sqr()).sum::<f64>().sqrt();
        if norm > 0.0 {
            col /= Complex::new(norm, 0.0);
        }
    }
    Ok(EigenDecomposition {
        values,
        vectors: v,
        scale: bal.scale.clone(),
    })
}
