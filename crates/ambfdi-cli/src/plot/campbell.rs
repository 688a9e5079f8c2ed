//! The Campbell diagram: the rotor modes tracked across speeds as lines (forward and backward
//! whirl apart), the 1x and 2x lines, their crossings (numbered: the critical speeds), the
//! operating band shaded and the operating speed; a zoom on the range where the orders meet the
//! modes; each mode's logarithmic decrement on a log scale in a panel below.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::backend::{Draw, render};
use super::style::{
    BACKWARD, FORWARD, HPos, Mark, OPERATING, REFERENCE, SMALL, VPos, builder, dashed, key,
    log_tick, mesh, number, text_at,
};
use super::{Figure, PlotError};
use ambfdi::analysis::{Crossing, ModeTrack, Whirl};

/// Axis label: speed.
pub const SPEED_LABEL: &str = "Speed (rpm)";
/// Axis label: frequency.
pub const FREQUENCY_LABEL: &str = "Damped frequency (Hz)";
/// Axis label: damping.
pub const DAMPING_LABEL: &str = "Log decrement (-)";

/// The smallest logarithmic decrement API 617 accepts for a mode in the operating range.
pub const API_LOG_DECREMENT: f64 = 0.1;

/// Colour of the 2x line.
const TWO_X: RGBColor = RGBColor(120, 120, 120);
/// Colour of the operating band.
const BAND: RGBColor = RGBColor(214, 236, 214);

/// What the Campbell diagram shows.
///
/// | name | default | unit | meaning |
/// |---|---|---|---|
/// | `operating_rpm` | 3000 | rpm | marked by a vertical line |
/// | `band_rpm` | none | rpm | the operating band, shaded |
/// | `max_frequency_hz` | 1000 | Hz | modes above are left out |
/// | `min_mechanical_fraction` | 0.1 | - | rotor modes only (controller modes left out) |
/// | `max_damping_ratio` | 0.9 | - | overdamped (non-oscillating) modes left out of the diagram |
#[derive(Debug, Clone, PartialEq)]
pub struct CampbellOptions {
    /// Operating speed (rpm).
    pub operating_rpm: f64,
    /// The operating band (rpm), shaded.
    pub band_rpm: Option<[f64; 2]>,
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
            band_rpm: None,
            max_frequency_hz: 1000.0,
            min_mechanical_fraction: 0.1,
            max_damping_ratio: 0.9,
        }
    }
}

impl CampbellOptions {
    /// Whether a mode is a rotor mode (not a controller mode) in the frequency range.
    pub fn is_rotor_mode(&self, m: &ambfdi::analysis::Mode) -> bool {
        m.mechanical_fraction >= self.min_mechanical_fraction
            && m.damped_frequency_hz <= self.max_frequency_hz
    }

    /// Whether a mode is drawn: a rotor mode that oscillates.
    pub fn shows(&self, m: &ambfdi::analysis::Mode) -> bool {
        self.is_rotor_mode(m)
            && m.damping_ratio < self.max_damping_ratio
            && m.damped_frequency_hz > 0.5
    }
}

struct CampbellDraw {
    tracks: Vec<ModeTrack>,
    crossings: Vec<Crossing>,
    max_rpm: f64,
    operating_rpm: f64,
    band: Option<[f64; 2]>,
    max_hz: f64,
    zoom_hz: f64,
    log_range: (f64, f64),
}

/// The Campbell diagram of mode tracks (`campbell.svg`, `campbell.png`) up to `max_rpm`, with
/// their crossings (numbered in the order given).
///
/// # Errors
/// [`PlotError::Data`] when no track is left to show; drawing failures.
pub fn campbell_figure(
    tracks: &[ModeTrack],
    crossings: &[Crossing],
    max_rpm: f64,
    o: &CampbellOptions,
) -> Result<Figure, PlotError> {
    let tracks: Vec<ModeTrack> = tracks
        .iter()
        .filter(|t| !t.points.is_empty())
        .cloned()
        .collect();
    if tracks.is_empty() {
        return Err(PlotError::Data(
            "Campbell diagram: no rotor mode in the frequency range".into(),
        ));
    }
    let max_rpm = max_rpm.max(o.operating_rpm).max(1.0);
    let top = tracks
        .iter()
        .flat_map(|t| t.points.iter().map(|p| p.frequency_hz))
        .fold(0.0, f64::max);
    let max_hz = (top * 1.05).min(o.max_frequency_hz).max(1.0);
    let zoom_hz = (2.5 * max_rpm / 60.0).min(max_hz);
    let decs: Vec<f64> = tracks
        .iter()
        .flat_map(|t| t.points.iter().map(|p| p.log_decrement))
        .filter(|d| d.is_finite() && *d > 0.0)
        .collect();
    let lo = decs
        .iter()
        .copied()
        .fold(API_LOG_DECREMENT, f64::min)
        .max(1e-4)
        / 2.0;
    let hi = decs.iter().copied().fold(1.0, f64::max);
    let log_range = (
        10f64.powf(lo.log10().floor()),
        10f64.powf((hi * 1.5).log10().ceil()),
    );
    let d = CampbellDraw {
        tracks,
        crossings: crossings.to_vec(),
        max_rpm,
        operating_rpm: o.operating_rpm,
        band: o.band_rpm,
        max_hz,
        zoom_hz,
        log_range,
    };
    render(
        "campbell",
        "Campbell diagram of the closed loop (rotor modes)",
        &[SPEED_LABEL, FREQUENCY_LABEL, DAMPING_LABEL],
        &d,
    )
}

fn whirl_style(w: Whirl) -> (RGBColor, bool) {
    match w {
        Whirl::Forward => (FORWARD, false),
        Whirl::Backward => (BACKWARD, true),
    }
}

impl CampbellDraw {
    fn frequency_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        caption: &str,
        max_hz: f64,
        numbered: bool,
    ) -> Result<(), PlotError> {
        let mut chart =
            builder(area, Some(caption), 78).build_cartesian_2d(0.0..self.max_rpm, 0.0..max_hz)?;
        if let Some([a, b]) = self.band {
            chart.draw_series(std::iter::once(Rectangle::new(
                [(a, 0.0), (b, max_hz)],
                BAND.filled(),
            )))?;
        }
        chart.draw_series(dashed(
            (self.operating_rpm, 0.0),
            (self.operating_rpm, max_hz),
            OPERATING,
            3,
        ))?;
        mesh(
            &mut chart,
            SPEED_LABEL,
            FREQUENCY_LABEL,
            Some(&|v: &f64| number(*v)),
            Some(&|v: &f64| number(*v)),
        )?;
        for (order, colour, is_dashed) in [(1.0, REFERENCE, false), (2.0, TWO_X, true)] {
            let end = self.max_rpm.min(max_hz * 60.0 / order);
            let from = (0.0, 0.0);
            let to = (end, order * end / 60.0);
            if is_dashed {
                chart.draw_series(dashed(from, to, colour, 2))?;
            } else {
                chart.draw_series(LineSeries::new([from, to], colour.stroke_width(2)))?;
            }
        }
        for t in &self.tracks {
            let (c, is_dashed) = whirl_style(t.whirl);
            let pts: Vec<(f64, f64)> = t
                .points
                .iter()
                .map(|p| (p.speed_rpm, p.frequency_hz))
                .filter(|p| p.1 <= max_hz)
                .collect();
            if is_dashed {
                chart.draw_series(DashedLineSeries::new(pts.clone(), 10, 5, c.stroke_width(3)))?;
            } else {
                chart.draw_series(LineSeries::new(pts.clone(), c.stroke_width(3)))?;
            }
        }
        let mut placed: Vec<[i32; 4]> = Vec::new();
        for (i, c) in self.crossings.iter().enumerate() {
            if c.frequency_hz > max_hz || c.speed_rpm > self.max_rpm {
                continue;
            }
            let p = (c.speed_rpm, c.frequency_hz);
            chart.draw_series(std::iter::once(Circle::new(p, 7, BLACK.stroke_width(2))))?;
            if numbered {
                let label = format!("{}", i + 1);
                let (px, py) = chart.backend_coord(&p);
                let (fx, fy) = chart.plotting_area().get_pixel_range();
                let (w, h) = (9 * label.len() as i32 + 2, 16);
                // The first place around the mark, farther out step by step, that stays inside
                // the plot and clear of the marks and numbers placed so far.
                let spot = (1..=6)
                    .flat_map(|r| {
                        let d = 9 + 12 * (r - 1);
                        [(-d - w, -d - h), (d, -d - h), (-d - w, d), (d, d)]
                    })
                    .map(|(dx, dy)| [px + dx, py + dy, px + dx + w, py + dy + h])
                    .find(|b| {
                        b[0] >= fx.start + 2
                            && b[2] <= fx.end - 2
                            && b[1] >= fy.start + 2
                            && b[3] <= fy.end - 2
                            && placed
                                .iter()
                                .all(|q| b[2] < q[0] || q[2] < b[0] || b[3] < q[1] || q[3] < b[1])
                    });
                if let Some(b) = spot {
                    placed.push(b);
                    let (dx, dy) = (b[0] - px, b[1] - py);
                    chart.draw_series(std::iter::once(
                        EmptyElement::at(p)
                            + Text::new(label, (dx + 1, dy), text_at(SMALL, HPos::Left, VPos::Top)),
                    ))?;
                }
            }
        }
        Ok(())
    }

    fn damping_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), PlotError> {
        let (lo, hi) = self.log_range;
        let mut chart = builder(
            area,
            Some("Logarithmic decrement of the same modes (log scale)"),
            78,
        )
        .build_cartesian_2d(0.0..self.max_rpm, (lo..hi).log_scale())?;
        if let Some([a, b]) = self.band {
            chart.draw_series(std::iter::once(Rectangle::new(
                [(a, lo), (b, hi)],
                BAND.filled(),
            )))?;
        }
        chart.draw_series(dashed(
            (self.operating_rpm, lo),
            (self.operating_rpm, hi),
            OPERATING,
            3,
        ))?;
        mesh(
            &mut chart,
            SPEED_LABEL,
            DAMPING_LABEL,
            Some(&|v: &f64| number(*v)),
            Some(&|v: &f64| log_tick(*v)),
        )?;
        chart.draw_series(dashed(
            (0.0, API_LOG_DECREMENT),
            (self.max_rpm, API_LOG_DECREMENT),
            REFERENCE,
            2,
        ))?;
        for t in &self.tracks {
            let (c, is_dashed) = whirl_style(t.whirl);
            let pts: Vec<(f64, f64)> = t
                .points
                .iter()
                .filter(|p| p.log_decrement.is_finite())
                .map(|p| (p.speed_rpm, p.log_decrement.clamp(lo, hi)))
                .collect();
            if is_dashed {
                chart.draw_series(DashedLineSeries::new(pts, 10, 5, c.stroke_width(3)))?;
            } else {
                chart.draw_series(LineSeries::new(pts, c.stroke_width(3)))?;
            }
        }
        Ok(())
    }
}

impl Draw for CampbellDraw {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let mut items = vec![
            (Mark::Line(FORWARD, 3), "forward whirl".to_string()),
            (Mark::Dashed(BACKWARD, 3), "backward whirl".into()),
            (Mark::Line(REFERENCE, 2), "1x".into()),
            (Mark::Dashed(TWO_X, 2), "2x".into()),
            (Mark::Ring(BLACK), "crossing (numbered)".into()),
        ];
        if self.band.is_some() {
            items.push((Mark::Swatch(BAND, BAND), "operating band".into()));
        }
        items.push((
            Mark::Dashed(OPERATING, 3),
            format!("{} rpm", number(self.operating_rpm)),
        ));
        items.push((
            Mark::Dashed(REFERENCE, 2),
            format!("log dec {API_LOG_DECREMENT} (API 617)"),
        ));
        let area = key(area, &items)?;
        let h = area.dim_in_pixel().1 as i32;
        let (top, bottom) = area.split_vertically(h * 62 / 100);
        let w = top.dim_in_pixel().0 as i32;
        let (full, zoom) = top.split_horizontally(w * 55 / 100);
        self.frequency_panel(
            &full,
            &format!("0 - {} Hz", number(self.max_hz)),
            self.max_hz,
            false,
        )?;
        self.frequency_panel(
            &zoom,
            &format!("zoom: 0 - {} Hz, the crossings", number(self.zoom_hz)),
            self.zoom_hz,
            true,
        )?;
        self.damping_panel(&bottom)?;
        Ok(())
    }
}
