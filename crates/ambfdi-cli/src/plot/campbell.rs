//! The Campbell diagram: damped natural frequencies of the rotor modes against speed, forward and
//! backward whirl apart, the 1x line and the operating speed; a zoom on the low range where 1x
//! meets the modes; the damping ratios in a panel below.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::backend::{Draw, render};
use super::style::{
    BACKWARD, FORWARD, Mark, OPERATING, REFERENCE, builder, dashed, key, mesh, number, padded,
};
use super::{Figure, PlotError};
use ambfdi::analysis::{CampbellResult, Whirl};

/// Axis label: speed.
pub const SPEED_LABEL: &str = "Speed (rpm)";
/// Axis label: frequency.
pub const FREQUENCY_LABEL: &str = "Damped natural frequency (Hz)";
/// Axis label: damping.
pub const DAMPING_LABEL: &str = "Damping ratio (%)";

/// What the Campbell diagram shows.
///
/// | name | default | unit | meaning |
/// |---|---|---|---|
/// | `operating_rpm` | 3000 | rpm | marked by a vertical line |
/// | `max_frequency_hz` | 1000 | Hz | modes above are left out |
/// | `min_mechanical_fraction` | 0.1 | - | rotor modes only (controller modes left out) |
/// | `max_damping_ratio` | 0.9 | - | overdamped (non-oscillating) modes left out |
#[derive(Debug, Clone, PartialEq)]
pub struct CampbellOptions {
    /// Operating speed (rpm).
    pub operating_rpm: f64,
    /// Highest frequency shown (Hz).
    pub max_frequency_hz: f64,
    /// Smallest share of the rotor's states for a mode to be shown.
    pub min_mechanical_fraction: f64,
    /// Largest damping ratio shown.
    pub max_damping_ratio: f64,
}

impl Default for CampbellOptions {
    fn default() -> Self {
        CampbellOptions {
            operating_rpm: 3000.0,
            max_frequency_hz: 1000.0,
            min_mechanical_fraction: 0.1,
            max_damping_ratio: 0.9,
        }
    }
}

impl CampbellOptions {
    /// Whether a mode is shown.
    pub fn shows(&self, m: &ambfdi::analysis::Mode) -> bool {
        m.mechanical_fraction >= self.min_mechanical_fraction
            && m.damping_ratio < self.max_damping_ratio
            && m.damped_frequency_hz > 0.5
            && m.damped_frequency_hz <= self.max_frequency_hz
    }
}

/// One plotted point: speed (rpm), frequency (Hz), damping ratio (%), forward.
type Point = (f64, f64, f64, bool);

struct CampbellDraw {
    points: Vec<Point>,
    max_rpm: f64,
    operating_rpm: f64,
    max_hz: f64,
    zoom_hz: f64,
}

/// The Campbell diagram of a [`CampbellResult`] (`campbell.svg`, `campbell.png`).
///
/// # Errors
/// [`PlotError::Data`] when no mode is left to show; drawing failures.
pub fn campbell_figure(c: &CampbellResult, o: &CampbellOptions) -> Result<Figure, PlotError> {
    let points: Vec<Point> = c
        .points
        .iter()
        .flat_map(|p| {
            p.modes.iter().filter(|m| o.shows(m)).map(move |m| {
                (
                    p.speed_rpm,
                    m.damped_frequency_hz,
                    100.0 * m.damping_ratio,
                    m.whirl == Whirl::Forward,
                )
            })
        })
        .collect();
    if points.is_empty() {
        return Err(PlotError::Data(
            "Campbell diagram: no rotor mode in the frequency range".into(),
        ));
    }
    let max_rpm = c
        .points
        .iter()
        .map(|p| p.speed_rpm)
        .fold(o.operating_rpm, f64::max)
        .max(1.0);
    let max_hz = points.iter().map(|p| p.1).fold(0.0, f64::max) * 1.05;
    let max_hz = max_hz.min(o.max_frequency_hz).max(1.0);
    let zoom_hz = (2.5 * max_rpm / 60.0).min(max_hz);
    let d = CampbellDraw {
        points,
        max_rpm,
        operating_rpm: o.operating_rpm,
        max_hz,
        zoom_hz,
    };
    render(
        "campbell",
        "Campbell diagram of the closed loop (rotor modes)",
        &[SPEED_LABEL, FREQUENCY_LABEL, DAMPING_LABEL],
        &d,
    )
}

impl CampbellDraw {
    fn frequency_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        caption: &str,
        max_hz: f64,
    ) -> Result<(), PlotError> {
        let mut chart =
            builder(area, Some(caption), 78).build_cartesian_2d(0.0..self.max_rpm, 0.0..max_hz)?;
        mesh(
            &mut chart,
            SPEED_LABEL,
            FREQUENCY_LABEL,
            Some(&|v: &f64| number(*v)),
            Some(&|v: &f64| number(*v)),
        )?;
        let shown = |p: &&Point| p.1 <= max_hz;
        chart.draw_series(
            self.points
                .iter()
                .filter(shown)
                .filter(|p| !p.3)
                .map(|p| TriangleMarker::new((p.0, p.1), 7, BACKWARD.filled())),
        )?;
        chart.draw_series(
            self.points
                .iter()
                .filter(shown)
                .filter(|p| p.3)
                .map(|p| Circle::new((p.0, p.1), 4, FORWARD.filled())),
        )?;
        let one_x_end = self.max_rpm.min(max_hz * 60.0);
        chart.draw_series(LineSeries::new(
            [(0.0, 0.0), (one_x_end, one_x_end / 60.0)],
            REFERENCE.stroke_width(2),
        ))?;
        chart.draw_series(dashed(
            (self.operating_rpm, 0.0),
            (self.operating_rpm, max_hz),
            OPERATING,
            3,
        ))?;
        Ok(())
    }

    fn damping_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), PlotError> {
        let top = self.points.iter().map(|p| p.2).fold(0.0, f64::max);
        let (_, hi) = padded(0.0, top, 0.08);
        let mut chart = builder(area, Some("Damping ratio of the same modes"), 78)
            .build_cartesian_2d(0.0..self.max_rpm, 0.0..hi)?;
        mesh(
            &mut chart,
            SPEED_LABEL,
            DAMPING_LABEL,
            Some(&|v: &f64| number(*v)),
            Some(&|v: &f64| number(*v)),
        )?;
        chart.draw_series(
            self.points
                .iter()
                .filter(|p| !p.3)
                .map(|p| TriangleMarker::new((p.0, p.2), 7, BACKWARD.filled())),
        )?;
        chart.draw_series(
            self.points
                .iter()
                .filter(|p| p.3)
                .map(|p| Circle::new((p.0, p.2), 4, FORWARD.filled())),
        )?;
        chart.draw_series(dashed(
            (self.operating_rpm, 0.0),
            (self.operating_rpm, hi),
            OPERATING,
            3,
        ))?;
        Ok(())
    }
}

impl Draw for CampbellDraw {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let area = key(
            area,
            &[
                (Mark::Dot(FORWARD), "forward whirl".into()),
                (Mark::Triangle(BACKWARD), "backward whirl".into()),
                (Mark::Line(REFERENCE, 2), "1x (speed / 60)".into()),
                (
                    Mark::Dashed(OPERATING, 3),
                    format!("operating speed {} rpm", number(self.operating_rpm)),
                ),
            ],
        )?;
        let h = area.dim_in_pixel().1 as i32;
        let (top, bottom) = area.split_vertically(h * 62 / 100);
        let w = top.dim_in_pixel().0 as i32;
        let (full, zoom) = top.split_horizontally(w * 58 / 100);
        self.frequency_panel(
            &full,
            &format!("0 - {} Hz", number(self.max_hz)),
            self.max_hz,
        )?;
        self.frequency_panel(
            &zoom,
            &format!(
                "zoom: 0 - {} Hz, where 1x meets the modes",
                number(self.zoom_hz)
            ),
            self.zoom_hz,
        )?;
        self.damping_panel(&bottom)?;
        Ok(())
    }
}
