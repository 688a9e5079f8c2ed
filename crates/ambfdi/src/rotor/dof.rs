//! Degrees of freedom and their order: `q = [y1..yn, phi1..phin, z1..zn, theta1..thetan]` (paper Eq. 6).

use serde::{Deserialize, Serialize};

/// The four kinds of nodal DOF; `phi = dy/dx`, `theta = dz/dx` (method.md section 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum DofKind {
    /// Lateral displacement along y (m).
    Y,
    /// Slope dy/dx (rad).
    Phi,
    /// Lateral displacement along z (m).
    Z,
    /// Slope dz/dx (rad).
    Theta,
}

impl DofKind {
    /// All kinds in the paper's block order.
    pub const ALL: [DofKind; 4] = [DofKind::Y, DofKind::Phi, DofKind::Z, DofKind::Theta];

    /// The block offset (0..4) of this kind in `q`.
    pub fn block(self) -> usize {
        match self {
            DofKind::Y => 0,
            DofKind::Phi => 1,
            DofKind::Z => 2,
            DofKind::Theta => 3,
        }
    }

    /// Short label prefix (`y`, `phi`, `z`, `theta`).
    pub fn prefix(self) -> &'static str {
        match self {
            DofKind::Y => "y",
            DofKind::Phi => "phi",
            DofKind::Z => "z",
            DofKind::Theta => "theta",
        }
    }
}

/// A lateral direction of a bearing axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Direction {
    /// The y direction.
    Y,
    /// The z direction.
    Z,
}

impl Direction {
    /// Both directions, y first.
    pub const BOTH: [Direction; 2] = [Direction::Y, Direction::Z];

    /// The translational DOF kind of this direction.
    pub fn translation(self) -> DofKind {
        match self {
            Direction::Y => DofKind::Y,
            Direction::Z => DofKind::Z,
        }
    }

    /// The slope DOF kind of this direction.
    pub fn slope(self) -> DofKind {
        match self {
            Direction::Y => DofKind::Phi,
            Direction::Z => DofKind::Theta,
        }
    }

    /// `y` or `z`.
    pub fn letter(self) -> &'static str {
        match self {
            Direction::Y => "y",
            Direction::Z => "z",
        }
    }
}

/// Index arithmetic for the DOF vector of a rotor with `n_nodes` nodes (0-based internally).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct DofMap {
    /// Number of nodes.
    pub n_nodes: usize,
}

impl DofMap {
    /// Total number of DOF (4 per node).
    pub fn n_dof(&self) -> usize {
        4 * self.n_nodes
    }

    /// Index of DOF `kind` at 0-based `node` in `q`.
    pub fn index(&self, kind: DofKind, node: usize) -> usize {
        kind.block() * self.n_nodes + node
    }

    /// Label of DOF `kind` at 0-based `node` (`y1`, `theta4`, nodes shown 1-based).
    pub fn label(&self, kind: DofKind, node: usize) -> String {
        format!("{}{}", kind.prefix(), node + 1)
    }

    /// Labels of all DOF in order.
    pub fn labels(&self) -> Vec<String> {
        DofKind::ALL
            .iter()
            .flat_map(|&k| (0..self.n_nodes).map(move |n| (k, n)))
            .map(|(k, n)| self.label(k, n))
            .collect()
    }

    /// The (kind, node) of a DOF index.
    pub fn decode(&self, index: usize) -> (DofKind, usize) {
        (DofKind::ALL[index / self.n_nodes], index % self.n_nodes)
    }

    /// The 8 global indices of an element joining nodes `a` and `a+1`:
    /// `[y_a, phi_a, y_b, phi_b]` then `[z_a, theta_a, z_b, theta_b]`.
    pub fn element_indices(&self, a: usize) -> ([usize; 4], [usize; 4]) {
        let b = a + 1;
        (
            [
                self.index(DofKind::Y, a),
                self.index(DofKind::Phi, a),
                self.index(DofKind::Y, b),
                self.index(DofKind::Phi, b),
            ],
            [
                self.index(DofKind::Z, a),
                self.index(DofKind::Theta, a),
                self.index(DofKind::Z, b),
                self.index(DofKind::Theta, b),
            ],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_order_for_four_nodes() {
        let map = DofMap { n_nodes: 4 };
        let labels = map.labels();
        assert_eq!(labels[0], "y1");
        assert_eq!(labels[4], "phi1");
        assert_eq!(labels[8], "z1");
        assert_eq!(labels[15], "theta4");
        assert_eq!(map.decode(11), (DofKind::Z, 3));
    }
}
