//! Compatibility equations: entries (i, j) of the descriptor Lyapunov equation, as lists of terms
//! (a coefficient times a correlation), each classified as measured, unmeasured or identically
//! zero at zero lag (paper Eq. 13-14; method.md section 7).

use std::collections::BTreeMap;

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::structure::DescriptorForm;

/// What a term multiplies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Quantity {
    /// `R(x_a, x_b) = E[x_a x_b]`, a <= b (zero-lag correlations are symmetric).
    Corr(usize, usize),
    /// `E[f_m x_l]`: generalised force m (unbalance) with state l.
    Input(usize, usize),
    /// The white-noise intensity W (N^2 s) of the translational DOF.
    Noise,
}

impl Quantity {
    /// A symmetric correlation key.
    pub fn corr(a: usize, b: usize) -> Quantity {
        Quantity::Corr(a.min(b), a.max(b))
    }
}

/// Status of a term for a given measurement set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Both signals are measured.
    Measured,
    /// At least one signal is not measured (or it is an input term).
    Unmeasured,
    /// Identically zero at zero lag in stationarity (e.g. R(z', z), R(xc6, z)).
    Vanishes,
}

/// One term.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Term {
    /// The coefficient.
    pub coefficient: f64,
    /// What it multiplies.
    pub quantity: Quantity,
    /// Measured, unmeasured or vanishing.
    pub status: Status,
}

/// Which entry of the Lyapunov equation an equation is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum RowKind {
    /// Velocity row of a DOF against its position: `(q'_a, q_a)` (times M).
    Mechanical,
    /// Controller state k (1-based) against the axis position: `(xc_k, q_a)`.
    Controller(usize),
}

/// A compatibility equation `sum_t c_t Q_t = 0`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Equation {
    /// A name, e.g. `mechanical z1` or `controller xc3 z1`.
    pub name: String,
    /// The kind.
    pub kind: RowKind,
    /// Row i and column j of the Lyapunov equation (state indices).
    pub entry: (usize, usize),
    /// The terms, in a deterministic order.
    pub terms: Vec<Term>,
}

/// All correlations an equation can refer to, from a model or from data.
#[derive(Debug, Clone)]
pub struct CorrelationSet {
    /// `P = E[x x^T]`.
    pub p: DMatrix<f64>,
    /// `S = E[f x^T]` (n_dof x n_states), the deterministic-force part.
    pub force_state: DMatrix<f64>,
    /// White-noise intensity per translational DOF (N^2 s).
    pub noise_intensity: f64,
}

/// The value of an equation's left-hand side.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Residual {
    /// `sum_t c_t Q_t`.
    pub value: f64,
    /// `sum_t |c_t Q_t|`.
    pub scale: f64,
    /// `value / scale` (0 when every term is 0).
    pub relative: f64,
}

/// Derive the equation of entry (i, j) of the descriptor Lyapunov equation, terms classified for
/// the measured states `measured`.
pub fn derive(
    form: &DescriptorForm,
    i: usize,
    j: usize,
    name: &str,
    kind: RowKind,
    measured: &[bool],
) -> Equation {
    let ns = form.a.nrows();
    let mut acc: BTreeMap<Quantity, f64> = BTreeMap::new();
    let mut add = |q: Quantity, c: f64| {
        if c != 0.0 {
            *acc.entry(q).or_insert(0.0) += c;
        }
    };
    // Ã P E^T: sum_k sum_l Ã[i,k] E[j,l] R(k,l); E P Ã^T: sum_k sum_l E[i,k] Ã[j,l] R(k,l).
    for k in 0..ns {
        let aik = form.a[(i, k)];
        let eik = form.e[(i, k)];
        for l in 0..ns {
            let c = aik * form.e[(j, l)] + eik * form.a[(j, l)];
            if c != 0.0 {
                add(Quantity::corr(k, l), c);
            }
        }
    }
    // B̃ S E^T + E S^T B̃^T: sum_m sum_l B̃[i,m] E[j,l] S[m,l] + B̃[j,m] E[i,l] S[m,l].
    for m in 0..form.n_dof {
        for l in 0..ns {
            let c = form.b[(i, m)] * form.e[(j, l)] + form.b[(j, m)] * form.e[(i, l)];
            if c != 0.0 {
                add(Quantity::Input(m, l), c);
            }
        }
    }
    // B̃ W B̃^T with W on the translational DOF (y and z blocks of q).
    let n_nodes = form.n_dof / 4;
    let w: f64 = (0..form.n_dof)
        .filter(|m| (m / n_nodes).is_multiple_of(2))
        .map(|m| form.b[(i, m)] * form.b[(j, m)])
        .sum();
    if w != 0.0 {
        add(Quantity::Noise, w);
    }
    let terms = acc
        .into_iter()
        .map(|(q, c)| {
            let status = match q {
                Quantity::Corr(a, b) => {
                    if form.is_derivative_of(a, b) || form.is_derivative_of(b, a) {
                        Status::Vanishes
                    } else if measured[a] && measured[b] {
                        Status::Measured
                    } else {
                        Status::Unmeasured
                    }
                }
                Quantity::Input(..) | Quantity::Noise => Status::Unmeasured,
            };
            Term {
                coefficient: c,
                quantity: q,
                status,
            }
        })
        .collect();
    Equation {
        name: name.to_string(),
        kind,
        entry: (i, j),
        terms,
    }
}

impl Equation {
    /// Evaluate the left-hand side on a set of correlations.
    pub fn evaluate(&self, set: &CorrelationSet) -> Residual {
        let mut value = 0.0;
        let mut scale = 0.0;
        for t in &self.terms {
            let q = match t.quantity {
                Quantity::Corr(a, b) => set.p[(a, b)],
                Quantity::Input(m, l) => set.force_state[(m, l)],
                Quantity::Noise => set.noise_intensity,
            };
            value += t.coefficient * q;
            scale += (t.coefficient * q).abs();
        }
        Residual {
            value,
            scale,
            relative: if scale > 0.0 { value / scale } else { 0.0 },
        }
    }

    /// The terms with a given status.
    pub fn with_status(&self, s: Status) -> impl Iterator<Item = &Term> {
        self.terms.iter().filter(move |t| t.status == s)
    }
}

/// A readable name of a quantity, e.g. `R(xc1_z1, z1)` or `E[f_z1 z1]`.
pub fn quantity_label(q: Quantity, labels: &[String], dof_labels: &[String]) -> String {
    match q {
        Quantity::Corr(a, b) => format!("R({}, {})", labels[a], labels[b]),
        Quantity::Input(m, l) => format!("E[f_{} {}]", dof_labels[m], labels[l]),
        Quantity::Noise => "W".to_string(),
    }
}
