//! What a mode shape looks like along the shaft, as a rotordynamicist names it: a rigid-body
//! mode (cylindrical, the shaft translating; conical, the shaft tilting about a point on it) or a
//! bending mode with its nodal points, read from the FE field between the nodes.

use std::fmt;

use serde::{Deserialize, Serialize};

use super::ModeShape;
use crate::rotor::Rotor;

/// The kind of a mode shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShapeKind {
    /// Rigid body, translating: the shaft stays straight and does not cross the axis.
    Cylindrical,
    /// Rigid body, tilting: straight, crossing the axis once.
    Conical,
    /// Bending, with this many nodal points along the shaft.
    Bending {
        /// Nodal points (sign changes of the deflection line).
        nodes: usize,
    },
}

impl fmt::Display for ShapeKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ShapeKind::Cylindrical => f.write_str("cylindrical"),
            ShapeKind::Conical => f.write_str("conical"),
            // A bent shape that does not cross the axis is a translational mode with the shaft
            // bending, one crossing it once a tilting one.
            ShapeKind::Bending { nodes: 0 } => f.write_str("cylindrical, shaft bending"),
            ShapeKind::Bending { nodes: 1 } => f.write_str("conical, shaft bending"),
            ShapeKind::Bending { nodes } => write!(f, "bending, {nodes} nodal points"),
        }
    }
}

/// A shape whose deflection line departs from its best straight line by less than this share of
/// its RMS is a rigid-body mode.
const RIGID: f64 = 0.2;

/// The kind of a mode shape of `rotor`: the plane (y or z) with the larger motion, its real
/// profile at the phase of its largest nodal value, the deflection line through the elements'
/// shape functions, and its departure from a straight line.
pub fn shape_kind(rotor: &Rotor, shape: &ModeShape) -> ShapeKind {
    let norm = |v: &[[f64; 2]]| v.iter().map(|c| c[0] * c[0] + c[1] * c[1]).sum::<f64>();
    let (u, s) = if norm(&shape.y) >= norm(&shape.z) {
        (&shape.y, &shape.phi)
    } else {
        (&shape.z, &shape.theta)
    };
    let r = u.iter().copied().fold([0.0f64, 0.0f64], |a, c| {
        if c[0].hypot(c[1]) > a[0].hypot(a[1]) {
            c
        } else {
            a
        }
    });
    let m = r[0].hypot(r[1]).max(f64::MIN_POSITIVE);
    let real = |v: &[[f64; 2]]| -> Vec<f64> {
        v.iter().map(|c| (c[0] * r[0] + c[1] * r[1]) / m).collect()
    };
    let (uv, sv) = (real(u), real(s));
    let slopes = if sv.len() == uv.len() {
        sv
    } else {
        vec![0.0; uv.len()]
    };
    let Some(line) = rotor.deflection_line(&uv, &slopes, 20) else {
        return ShapeKind::Bending { nodes: 0 };
    };
    let n = line.len() as f64;
    let (mx, mv) = (
        line.iter().map(|p| p[0]).sum::<f64>() / n,
        line.iter().map(|p| p[1]).sum::<f64>() / n,
    );
    let sxx: f64 = line.iter().map(|p| (p[0] - mx).powi(2)).sum();
    let sxv: f64 = line.iter().map(|p| (p[0] - mx) * (p[1] - mv)).sum();
    let b = if sxx > 0.0 { sxv / sxx } else { 0.0 };
    let fit = |x: f64| mv + b * (x - mx);
    let rms = (line.iter().map(|p| p[1] * p[1]).sum::<f64>() / n).sqrt();
    let dev = (line.iter().map(|p| (p[1] - fit(p[0])).powi(2)).sum::<f64>() / n).sqrt();
    if dev < RIGID * rms {
        let (a, z) = (fit(line[0][0]), fit(line[line.len() - 1][0]));
        return if a * z < 0.0 {
            ShapeKind::Conical
        } else {
            ShapeKind::Cylindrical
        };
    }
    let peak = line.iter().map(|p| p[1].abs()).fold(0.0, f64::max);
    let mut nodes = 0;
    let mut last = 0.0;
    for p in &line {
        if p[1].abs() < 1e-3 * peak {
            continue;
        }
        if last != 0.0 && p[1].signum() != last {
            nodes += 1;
        }
        last = p[1].signum();
    }
    ShapeKind::Bending { nodes }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotor::{RotorOptions, ShaftElement};

    fn rotor() -> Rotor {
        let e = ShaftElement::tube(0.15, 0.006, 0.004, 2.1e11, 7850.0);
        Rotor::new(vec![e; 3], vec![], 0.0, RotorOptions::default()).unwrap()
    }

    /// A shape from a real function and its derivative at the nodes, in the z plane with a
    /// common phase.
    fn shape(f: &dyn Fn(f64) -> (f64, f64)) -> ModeShape {
        let x = rotor().node_positions();
        let c = |v: f64| [0.6 * v, -0.8 * v];
        ModeShape {
            y: vec![[0.0, 0.0]; x.len()],
            phi: vec![[0.0, 0.0]; x.len()],
            z: x.iter().map(|&x| c(f(x).0)).collect(),
            theta: x.iter().map(|&x| c(f(x).1)).collect(),
        }
    }

    #[test]
    fn rigid_and_bending_shapes_are_named() {
        let r = rotor();
        let l = 0.45;
        assert_eq!(
            shape_kind(&r, &shape(&|_| (1.0, 0.0))),
            ShapeKind::Cylindrical
        );
        assert_eq!(
            shape_kind(&r, &shape(&|x| (0.2 + x, 1.0))),
            ShapeKind::Cylindrical
        );
        assert_eq!(
            shape_kind(&r, &shape(&|x| (x - 0.3 * l, 1.0))),
            ShapeKind::Conical
        );
        let k = 2.0 * std::f64::consts::PI / l;
        assert_eq!(
            shape_kind(&r, &shape(&|x| ((k * x).cos(), -k * (k * x).sin()))),
            ShapeKind::Bending { nodes: 2 }
        );
        assert_eq!(
            ShapeKind::Bending { nodes: 2 }.to_string(),
            "bending, 2 nodal points"
        );
    }
}
