//! Dense non-symmetric eigen-decomposition (faer's QR algorithm) of a real matrix, balanced first
//! (Parlett & Reinsch 1969) so that badly scaled closed loops keep their small eigenvalues accurate.
//! Sequential: faer's parallel eigen-solver changes its rounding with the thread count.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{ComputeEigenvectors, evd_real, evd_scratch};
use faer::{Mat, Par, diag::Diag};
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
    let (ab, bal) = balance(a).map_err(|e| e.to_string())?;
    let (values, u) = real_evd(&ab, vectors)?;
    let Some(u) = u else {
        return Ok(EigenDecomposition {
            values,
            vectors: DMatrix::zeros(0, 0),
            scale: bal.scale.clone(),
        });
    };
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

/// Eigenvalues and the matching right eigenvectors (columns).
pub type Eigenpairs = (Vec<Complex<f64>>, DMatrix<Complex<f64>>);

/// Eigenvalues and right eigenvectors of a real square matrix as it is (no balancing): faer's
/// real QR algorithm, the vectors as faer returns them (conjugate pairs adjacent, `Im > 0` first).
///
/// # Errors
/// A message when the matrix is not square, holds NaN/inf, or the QR iteration fails.
pub fn eigenpairs(a: &DMatrix<f64>) -> Result<Eigenpairs, String> {
    let n = a.nrows();
    if a.ncols() != n {
        return Err(format!("matrix is {}x{}, not square", n, a.ncols()));
    }
    if a.iter().any(|v| !v.is_finite()) {
        return Err("matrix holds NaN or infinite entries".into());
    }
    let (values, u) = real_evd(a, true)?;
    Ok((values, u.unwrap_or_else(|| DMatrix::zeros(n, n))))
}

/// Eigenvalues and, when asked for, the eigenvectors.
type RealEvd = (Vec<Complex<f64>>, Option<DMatrix<Complex<f64>>>);

/// faer's `evd_real` with `Par::Seq` (the calls of faer's `Mat::eigenvalues` / `Mat::eigen`, with
/// the parallelism explicit), complex eigenvectors built from the real ones when `vectors`.
fn real_evd(a: &DMatrix<f64>, vectors: bool) -> Result<RealEvd, String> {
    let n = a.nrows();
    let par = Par::Seq;
    let fa = Mat::<f64>::from_fn(n, n, |i, j| a[(i, j)]);
    let (mut s_re, mut s_im) = (Diag::<f64>::zeros(n), Diag::<f64>::zeros(n));
    let mut u_real = Mat::<f64>::zeros(if vectors { n } else { 0 }, if vectors { n } else { 0 });
    let right = if vectors {
        ComputeEigenvectors::Yes
    } else {
        ComputeEigenvectors::No
    };
    let req = evd_scratch::<f64>(n, ComputeEigenvectors::No, right, par, Default::default());
    evd_real(
        fa.as_ref(),
        s_re.as_mut(),
        s_im.as_mut(),
        None,
        vectors.then_some(u_real.as_mut()),
        par,
        MemStack::new(&mut MemBuffer::new(req)),
        Default::default(),
    )
    .map_err(|e| format!("{e:?}"))?;
    let (re, im) = (s_re.column_vector(), s_im.column_vector());
    if !vectors {
        return Ok(((0..n).map(|i| Complex::new(re[i], im[i])).collect(), None));
    }
    // faer's `real_to_cplx`: a pair (re +- i im) has eigenvectors u_j +- i u_{j+1}
    let mut values = Vec::with_capacity(n);
    let mut u = DMatrix::from_element(n, n, Complex::new(0.0, 0.0));
    let mut j = 0;
    while j < n {
        if im[j] == 0.0 {
            values.push(Complex::new(re[j], 0.0));
            for i in 0..n {
                u[(i, j)] = Complex::new(u_real[(i, j)], 0.0);
            }
            j += 1;
        } else {
            values.push(Complex::new(re[j], im[j]));
            values.push(Complex::new(re[j], -im[j]));
            for i in 0..n {
                let (x, y) = (u_real[(i, j)], u_real[(i, j + 1)]);
                u[(i, j)] = Complex::new(x, y);
                u[(i, j + 1)] = Complex::new(x, -y);
            }
            j += 2;
        }
    }
    Ok((values, Some(u)))
}
