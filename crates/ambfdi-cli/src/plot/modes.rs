//! Mode shapes: the y and z displacements of the lowest rotor modes along the shaft, drawn as the
//! FE solution between the nodes (the elements' Hermite shape functions, computed by the caller).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::backend::{Draw, render};
use super::style::{Mark, OPERATING, REFERENCE, builder, colour, key, mesh, number, padded};
use super::{Figure, PlotError};

/// Axis label: position along the shaft.
pub const POSITION_LABEL: &str = "Position along the shaft x (m)";
/// Axis label: normalised displacement.
pub const SHAPE_LABEL: &str = "Normalised displacement (-)";

/// Real profiles of a whirling mode shape, on a common scale: y at the instant the largest
/// nodal amplitude (of y or z) peaks, z a quarter period after that instant for forward whirl
/// (before it for backward), so that a circular whirl shows y and z alike and a planar shape its
/// real profile. The largest value is 1 in magnitude for a circular whirl.
pub fn whirl_profiles(y: &[[f64; 2]], z: &[[f64; 2]], forward: bool) -> (Vec<f64>, Vec<f64>) {
    let norm2 = |v: &[f64; 2]| v[0] * v[0] + v[1] * v[1];
    let mut r = [0.0, 0.0];
    let mut from_y = true;
    for (k, v) in y
        .iter()
        .map(|v| (true, v))
        .chain(z.iter().map(|v| (false, v)))
    {
        if norm2(v) > norm2(&r) * (1.0 + 1e-9) {
            r = *v;
            from_y = k;
        }
    }
    let n2 = norm2(&r);
    if n2 == 0.0 {
        return (vec![0.0; y.len()], vec![0.0; z.len()]);
    }
    // Forward whirl: Z = -j Y, so the z reference is r (-j) and the y reference r (+j).
    let minus_j = [r[1], -r[0]];
    let plus_j = [-r[1], r[0]];
    let (ry, rz) = match (from_y, forward) {
        (true, true) => (r, minus_j),
        (true, false) => (r, plus_j),
        (false, true) => (plus_j, r),
        (false, false) => (minus_j, r),
    };
    let proj = |c: &[[f64; 2]], rf: [f64; 2]| -> Vec<f64> {
        c.iter()
            .map(|v| (v[0] * rf[0] + v[1] * rf[1]) / n2)
            .collect()
    };
    (proj(y, ry), proj(z, rz))
}

/// A mode's shape along the shaft for the figure: the complex y and z fields at points `x` (the
/// FE solution between the nodes, from the elements' shape functions), and which points are nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeCurve {
    /// Panel caption (mode number, frequency, whirl, damping, shape).
    pub caption: String,
    /// Forward whirl (for the z profile's quarter period).
    pub forward: bool,
    /// Positions along the shaft (m).
    pub x: Vec<f64>,
    /// y at each position, `[re, im]`.
    pub y: Vec<[f64; 2]>,
    /// z at each position, `[re, im]`.
    pub z: Vec<[f64; 2]>,
    /// Indices of the nodes in `x`.
    pub nodes: Vec<usize>,
}

struct Panel {
    caption: String,
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    nodes: Vec<usize>,
}

struct ModesDraw {
    x_range: (f64, f64),
    bearings: Vec<f64>,
    panels: Vec<Panel>,
}

/// Mode shapes (`modes.svg`, `modes.png`): one panel per mode (at most six), the y and z fields
/// along the shaft as curves with the nodes marked; `bearing_x_m` are the bearing positions (m),
/// marked on the axis.
///
/// # Errors
/// [`PlotError::Data`] when there is no mode or a curve's lengths disagree.
pub fn mode_shapes_figure(
    curves: &[ModeCurve],
    bearing_x_m: &[f64],
    speed_rpm: f64,
) -> Result<Figure, PlotError> {
    let mut panels = Vec::new();
    for c in curves.iter().take(6) {
        if c.y.len() != c.x.len()
            || c.z.len() != c.x.len()
            || c.nodes.iter().any(|&i| i >= c.x.len())
        {
            return Err(PlotError::Data(format!(
                "mode shapes: {} positions, {} y and {} z values",
                c.x.len(),
                c.y.len(),
                c.z.len()
            )));
        }
        let (y, z) = whirl_profiles(&c.y, &c.z, c.forward);
        panels.push(Panel {
            caption: c.caption.clone(),
            x: c.x.clone(),
            y,
            z,
            nodes: c.nodes.clone(),
        });
    }
    if panels.is_empty() {
        return Err(PlotError::Data(
            "mode shapes: no mode carries a shape".into(),
        ));
    }
    let lo = panels
        .iter()
        .flat_map(|p| p.x.iter().copied())
        .fold(f64::INFINITY, f64::min);
    let hi = panels
        .iter()
        .flat_map(|p| p.x.iter().copied())
        .fold(f64::NEG_INFINITY, f64::max);
    let d = ModesDraw {
        x_range: padded(lo, hi, 0.06),
        bearings: bearing_x_m.to_vec(),
        panels,
    };
    render(
        "modes",
        &format!(
            "Mode shapes of the lowest rotor modes at {} rpm",
            number(speed_rpm)
        ),
        &[POSITION_LABEL, SHAPE_LABEL],
        &d,
    )
}

impl Draw for ModesDraw {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let area = key(
            area,
            &[
                (Mark::LineDot(colour(0), 3), "y (dots: nodes)".into()),
                (
                    Mark::DashedSquare(colour(1), 3),
                    "z (squares: nodes)".into(),
                ),
                (Mark::Triangle(OPERATING), "bearing".into()),
            ],
        )?;
        let cols = 3.min(self.panels.len());
        let rows = self.panels.len().div_ceil(cols);
        let cells = area.split_evenly((rows, cols));
        let (x0, x1) = self.x_range;
        for (p, cell) in self.panels.iter().zip(cells.iter()) {
            let mut chart =
                builder(cell, Some(&p.caption), 70).build_cartesian_2d(x0..x1, -1.25..1.25)?;
            mesh(
                &mut chart,
                POSITION_LABEL,
                SHAPE_LABEL,
                Some(&|v: &f64| number(*v)),
                Some(&|v: &f64| number(*v)),
            )?;
            chart.draw_series(LineSeries::new(
                [(x0, 0.0), (x1, 0.0)],
                REFERENCE.mix(0.5).stroke_width(1),
            ))?;
            chart.draw_series(
                self.bearings
                    .iter()
                    .map(|&b| TriangleMarker::new((b, -1.12), 9, OPERATING.filled())),
            )?;
            chart.draw_series(LineSeries::new(
                p.x.iter().copied().zip(p.y.iter().copied()),
                colour(0).stroke_width(3),
            ))?;
            chart.draw_series(
                p.nodes
                    .iter()
                    .map(|&i| Circle::new((p.x[i], p.y[i]), 5, colour(0).filled())),
            )?;
            chart.draw_series(DashedLineSeries::new(
                p.x.iter().copied().zip(p.z.iter().copied()),
                12,
                6,
                colour(1).stroke_width(3),
            ))?;
            chart.draw_series(p.nodes.iter().map(|&i| {
                EmptyElement::at((p.x[i], p.z[i]))
                    + Rectangle::new([(-6, -6), (6, 6)], colour(1).stroke_width(2))
            }))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circular_whirl_shows_y_and_z_alike() {
        // Forward: y = (1, 0.5), z = -j y.
        let (y, z) = whirl_profiles(&[[1.0, 0.0], [0.5, 0.0]], &[[0.0, -1.0], [0.0, -0.5]], true);
        assert!((y[0] - 1.0).abs() < 1e-12 && (y[1] - 0.5).abs() < 1e-12);
        assert!((z[0] - 1.0).abs() < 1e-12 && (z[1] - 0.5).abs() < 1e-12);
        // A planar shape rotated by 90 degrees keeps its real profile.
        let (y, _) = whirl_profiles(&[[0.0, 1.0], [0.0, -0.5]], &[[0.0, 0.0], [0.0, 0.0]], true);
        assert!((y[0] - 1.0).abs() < 1e-12 && (y[1] + 0.5).abs() < 1e-12);
    }
}
