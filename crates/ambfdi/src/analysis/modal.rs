//! Modal analysis of the closed loop: eigenvalues, natural and damped frequencies, damping ratios
//! and whirl direction of each oscillatory mode.

use nalgebra::{Complex, DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::AnalysisError;
use crate::closed_loop::{ClosedLoop, Stability};
use crate::rig::rad_s_to_rpm;
use crate::rotor::{DofKind, DofMap};

/// Whirl direction of a mode, from the y-z phase at its largest translational DOF: forward when
/// z lags y by 90 degrees (y = cos, z = sin: the orbit turns from +y to +z, the spin direction).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Whirl {
    /// Orbit turns with the spin.
    Forward,
    /// Orbit turns against the spin.
    Backward,
}

/// Nodal y and z amplitudes of a mode and their slopes (complex, normalised to unit largest
/// translation): with the element's Hermite shape functions they give the shape along the shaft.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModeShape {
    /// y at each node, `[re, im]`.
    pub y: Vec<[f64; 2]>,
    /// z at each node, `[re, im]`.
    pub z: Vec<[f64; 2]>,
    /// Slope phi = dy/dx at each node, `[re, im]` (1/m in these units).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub phi: Vec<[f64; 2]>,
    /// Slope theta = dz/dx at each node, `[re, im]`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub theta: Vec<[f64; 2]>,
}

/// One oscillatory mode (eigenvalue with positive imaginary part).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mode {
    /// |lambda| / 2 pi (Hz).
    pub natural_frequency_hz: f64,
    /// Im(lambda) / 2 pi (Hz).
    pub damped_frequency_hz: f64,
    /// -Re(lambda) / |lambda|.
    pub damping_ratio: f64,
    /// Whirl direction.
    pub whirl: Whirl,
    /// The eigenvalue `[re, im]` (1/s, rad/s).
    pub eigenvalue: [f64; 2],
    /// Share of the mechanical states (q, q') in the eigenvector of the balanced state matrix,
    /// 0..1: near 1 for rotor modes, small for controller modes (a heuristic, for display).
    pub mechanical_fraction: f64,
    /// Mode shape (only when requested).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shape: Option<ModeShape>,
}

impl Mode {
    /// Logarithmic decrement `2 pi zeta / sqrt(1 - zeta^2)`: the log of the ratio of successive
    /// peaks of the free decay (infinite for an overdamped mode).
    pub fn log_decrement(&self) -> f64 {
        let z = self.damping_ratio;
        if z >= 1.0 {
            f64::INFINITY
        } else {
            2.0 * std::f64::consts::PI * z / (1.0 - z * z).sqrt()
        }
    }

    /// Overdamped in practice: no oscillation worth the name (damping ratio of 0.9 or more).
    pub fn is_overdamped(&self) -> bool {
        self.damping_ratio >= 0.9
    }
}

/// Settings of [`modal_analysis`].
///
/// | name | default | unit | range |
/// |---|---|---|---|
/// | `shapes` | false | - | - |
#[derive(Debug, Clone, Default)]
pub struct ModalSettings {
    /// Keep the nodal mode shapes.
    pub shapes: bool,
}

/// Result of a modal analysis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModalResult {
    /// Speed (rpm).
    pub speed_rpm: f64,
    /// Number of mechanical DOF.
    pub n_dof: usize,
    /// Number of states.
    pub n_states: usize,
    /// All eigenvalues in the open left half-plane.
    pub stable: bool,
    /// Largest real part (1/s).
    pub max_real_part: f64,
    /// All eigenvalues `[re, im]`, sorted by imaginary part then real part.
    pub eigenvalues: Vec<[f64; 2]>,
    /// Oscillatory modes (Im > 0), sorted by damped frequency.
    pub modes: Vec<Mode>,
}

/// Full modal analysis by a dense eigen-decomposition of the balanced state matrix.
///
/// # Errors
/// [`AnalysisError::Eigen`] when the eigen-solver fails.
///
/// ```
/// use ambfdi::analysis::{ModalSettings, modal_analysis};
/// let rig = ambfdi::config::load(None)?.rig;
/// let m = modal_analysis(&rig.closed_loop()?, &ModalSettings::default())?;
/// assert_eq!(m.n_states, 56);
/// assert!(m.modes.iter().all(|x| x.damping_ratio > 0.0));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn modal_analysis(
    cl: &ClosedLoop,
    settings: &ModalSettings,
) -> Result<ModalResult, AnalysisError> {
    let evd = crate::linalg::eigen(cl.a(), true).map_err(AnalysisError::Eigen)?;
    let map = DofMap {
        n_nodes: cl.n_dof() / 4,
    };
    let stability = Stability::from_eigenvalues(&evd.values);
    let mut eigenvalues: Vec<[f64; 2]> = evd.values.iter().map(|v| [v.re, v.im]).collect();
    eigenvalues.sort_by(|a, b| a[1].total_cmp(&b[1]).then(a[0].total_cmp(&b[0])));
    let mut picked: Vec<(Complex<f64>, DVector<Complex<f64>>)> = evd
        .values
        .iter()
        .enumerate()
        .filter(|(_, v)| v.im > 0.0)
        .map(|(i, v)| (*v, evd.vectors.column(i).into_owned()))
        .collect();
    picked.sort_by(|a, b| a.0.im.total_cmp(&b.0.im));
    let mut modes = modes_from_pairs(&picked, map, settings.shapes);
    for (md, (_, v)) in modes.iter_mut().zip(picked.iter()) {
        md.mechanical_fraction = mechanical_share(v, &evd.scale, 2 * cl.n_dof());
    }
    Ok(ModalResult {
        speed_rpm: rad_s_to_rpm(cl.speed()),
        n_dof: cl.n_dof(),
        n_states: cl.n_states(),
        stable: stability.stable,
        max_real_part: stability.max_real_part,
        eigenvalues,
        modes,
    })
}

/// Build modes from (eigenvalue, eigenvector) pairs sorted by imaginary part; near-double
/// eigenvalues (isotropic rotors at rest) are split into pure forward and backward whirl.
pub fn modes_from_pairs(
    pairs: &[(Complex<f64>, DVector<Complex<f64>>)],
    map: DofMap,
    shapes: bool,
) -> Vec<Mode> {
    let mut vecs: Vec<DVector<Complex<f64>>> = pairs.iter().map(|p| p.1.clone()).collect();
    let mut forced: Vec<Option<Whirl>> = vec![None; pairs.len()];
    let mut i = 0;
    while i + 1 < pairs.len() {
        let (l1, l2) = (pairs[i].0, pairs[i + 1].0);
        if (l1 - l2).norm() <= 1e-6 * l1.norm() {
            let node = dominant_node(&(&vecs[i] + &vecs[i + 1]), map);
            let f = |v: &DVector<Complex<f64>>| circular(v, map, node, 1.0);
            let b = |v: &DVector<Complex<f64>>| circular(v, map, node, -1.0);
            let (v1, v2) = (vecs[i].clone(), vecs[i + 1].clone());
            let wf = &v1 * b(&v2) - &v2 * b(&v1);
            let wb = &v1 * f(&v2) - &v2 * f(&v1);
            if wf.norm() > 1e-12 && wb.norm() > 1e-12 {
                vecs[i] = wf.normalize();
                vecs[i + 1] = wb.normalize();
                forced[i] = Some(Whirl::Forward);
                forced[i + 1] = Some(Whirl::Backward);
            }
            i += 2;
        } else {
            i += 1;
        }
    }
    pairs
        .iter()
        .zip(vecs.iter())
        .zip(forced)
        .map(|(((lambda, _), v), forced)| {
            let node = dominant_node(v, map);
            let fw = circular(v, map, node, 1.0).norm();
            let bw = circular(v, map, node, -1.0).norm();
            let whirl = forced.unwrap_or(if fw >= bw {
                Whirl::Forward
            } else {
                Whirl::Backward
            });
            let wn = lambda.norm();
            Mode {
                natural_frequency_hz: wn / (2.0 * std::f64::consts::PI),
                damped_frequency_hz: lambda.im / (2.0 * std::f64::consts::PI),
                damping_ratio: if wn > 0.0 { -lambda.re / wn } else { 0.0 },
                whirl,
                eigenvalue: [lambda.re, lambda.im],
                mechanical_fraction: 1.0,
                shape: shapes.then(|| mode_shape(v, map)),
            }
        })
        .collect()
}

/// Share of the first `n_mech` states in `v / scale` (the balanced eigenvector).
fn mechanical_share(v: &DVector<Complex<f64>>, scale: &DVector<f64>, n_mech: usize) -> f64 {
    let w: Vec<f64> = v
        .iter()
        .zip(scale.iter())
        .map(|(c, s)| c.norm_sqr() / (s * s))
        .collect();
    let total: f64 = w.iter().sum();
    if total > 0.0 {
        w.iter().take(n_mech).sum::<f64>() / total
    } else {
        0.0
    }
}

/// `V_y + s j V_z` at a node: the forward (s = +1) or backward (s = -1) circular component.
fn circular(v: &DVector<Complex<f64>>, map: DofMap, node: usize, s: f64) -> Complex<f64> {
    let y = v[map.index(DofKind::Y, node)];
    let z = v[map.index(DofKind::Z, node)];
    y + Complex::new(0.0, s) * z
}

fn dominant_node(v: &DVector<Complex<f64>>, map: DofMap) -> usize {
    (0..map.n_nodes)
        .map(|n| {
            let a = v[map.index(DofKind::Y, n)].norm_sqr() + v[map.index(DofKind::Z, n)].norm_sqr();
            (n, a)
        })
        .fold((0, -1.0), |best, x| if x.1 > best.1 { x } else { best })
        .0
}

fn mode_shape(v: &DVector<Complex<f64>>, map: DofMap) -> ModeShape {
    let node = dominant_node(v, map);
    let y0 = v[map.index(DofKind::Y, node)];
    let z0 = v[map.index(DofKind::Z, node)];
    let refv = if y0.norm() >= z0.norm() { y0 } else { z0 };
    let scale = if refv.norm() > 0.0 {
        refv.inv()
    } else {
        Complex::new(1.0, 0.0)
    };
    let pick = |kind: DofKind| {
        (0..map.n_nodes)
            .map(|n| {
                let c = v[map.index(kind, n)] * scale;
                [c.re, c.im]
            })
            .collect()
    };
    ModeShape {
        y: pick(DofKind::Y),
        z: pick(DofKind::Z),
        phi: pick(DofKind::Phi),
        theta: pick(DofKind::Theta),
    }
}

/// Undamped natural frequencies (Hz, ascending) of `K v = w^2 M v`, M symmetric positive definite.
///
/// # Errors
/// [`AnalysisError::SingularMass`] when M is not positive definite.
pub fn undamped_frequencies(m: &DMatrix<f64>, k: &DMatrix<f64>) -> Result<Vec<f64>, AnalysisError> {
    let chol = m.clone().cholesky().ok_or(AnalysisError::SingularMass)?;
    let l = chol.l();
    let linv = l
        .clone()
        .try_inverse()
        .ok_or_else(|| AnalysisError::Eigen("singular Cholesky factor".into()))?;
    let mut a = &linv * k * linv.transpose();
    a = (&a + a.transpose()) * 0.5;
    let eig = nalgebra::SymmetricEigen::new(a);
    let mut f: Vec<f64> = eig
        .eigenvalues
        .iter()
        .map(|w2| w2.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
        .collect();
    f.sort_by(f64::total_cmp);
    Ok(f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_decrement_of_a_damping_ratio() {
        let m = |z: f64| Mode {
            natural_frequency_hz: 1.0,
            damped_frequency_hz: 1.0,
            damping_ratio: z,
            whirl: Whirl::Forward,
            eigenvalue: [0.0, 1.0],
            mechanical_fraction: 1.0,
            shape: None,
        };
        // 2 pi 0.1 / sqrt(0.99).
        assert!((m(0.1).log_decrement() - 0.631_483_9).abs() < 1e-6);
        // Light damping: about 2 pi zeta.
        assert!((m(0.001).log_decrement() - 2e-3 * std::f64::consts::PI).abs() < 1e-8);
        assert!(m(1.0).log_decrement().is_infinite() && m(0.95).is_overdamped());
    }
}
