//! Trends over a record: the MSD of every network window by window against its threshold, and,
//! with test signals, the active estimates block by block as deviations from nominal with their
//! 95 % intervals against the tolerances.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::backend::{Draw, render};
use super::style::{Mark, builder, colour, dashed, key, lighter, log_tick, mesh, number, padded};
use super::{Figure, PlotError};

/// Axis label: time in the record.
pub const RECORD_TIME_LABEL: &str = "Time in the record (s)";
/// Axis label: MSD of a window.
pub const WINDOW_MSD_LABEL: &str = "MSD of the window (%)";
/// Axis label: deviation of an active estimate.
pub const DEVIATION_LABEL: &str = "Deviation from nominal (%)";

/// One network's MSD window by window.
#[derive(Debug, Clone, PartialEq)]
pub struct MsdTrend {
    /// The network.
    pub network: String,
    /// Window centres (s).
    pub t_s: Vec<f64>,
    /// MSD of each window (%).
    pub msd: Vec<f64>,
    /// The threshold (%).
    pub threshold: f64,
}

/// One active estimate block by block.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimateTrend {
    /// What it is (`sensor gain z4`).
    pub label: String,
    /// Block centres (s).
    pub t_s: Vec<f64>,
    /// Deviation from nominal (%).
    pub deviation: Vec<f64>,
    /// Its 95 % interval (%).
    pub interval: Vec<[f64; 2]>,
    /// The tolerance (%).
    pub tolerance: f64,
}

struct TrendDraw {
    msd: Vec<MsdTrend>,
    active: Vec<EstimateTrend>,
    t_max: f64,
}

/// The trends of a record (`record_trend.svg`, `record_trend.png`): the passive panel when there
/// are networks, the active panel when there are test signals.
///
/// # Errors
/// [`PlotError::Data`] when there is nothing to draw.
pub fn trend_figure(
    msd: &[MsdTrend],
    active: &[EstimateTrend],
    duration_s: f64,
) -> Result<Figure, PlotError> {
    let msd: Vec<MsdTrend> = msd.iter().filter(|m| !m.t_s.is_empty()).cloned().collect();
    let active: Vec<EstimateTrend> = active
        .iter()
        .filter(|a| !a.t_s.is_empty())
        .cloned()
        .collect();
    if msd.is_empty() && active.is_empty() {
        return Err(PlotError::Data("record trend: no window".into()));
    }
    let mut labels = vec![RECORD_TIME_LABEL];
    if !msd.is_empty() {
        labels.push(WINDOW_MSD_LABEL);
    }
    if !active.is_empty() {
        labels.push(DEVIATION_LABEL);
    }
    render(
        "record_trend",
        "The evidence over the record: window by window",
        &labels,
        &TrendDraw {
            msd,
            active,
            t_max: duration_s.max(1e-3),
        },
    )
}

impl TrendDraw {
    fn msd_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), PlotError> {
        let values = self
            .msd
            .iter()
            .flat_map(|m| m.msd.iter().copied().chain(std::iter::once(m.threshold)))
            .filter(|v| v.is_finite() && *v > 0.0);
        let (lo, hi) = values.fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
        let (lo, hi) = if hi > 0.0 {
            (
                10f64.powf(lo.log10().floor()),
                10f64.powf((hi * 2.0).log10().ceil()),
            )
        } else {
            (1e-3, 1.0)
        };
        let mut chart = builder(
            area,
            Some("Passive: MSD of each network in each window, its threshold dashed"),
            84,
        )
        .build_cartesian_2d(0.0..self.t_max, (lo..hi).log_scale())?;
        mesh(
            &mut chart,
            RECORD_TIME_LABEL,
            WINDOW_MSD_LABEL,
            Some(&|v: &f64| number(*v)),
            Some(&|v: &f64| log_tick(*v)),
        )?;
        for (i, m) in self.msd.iter().enumerate() {
            let c = colour(i);
            if m.threshold.is_finite() && m.threshold > 0.0 {
                chart.draw_series(dashed(
                    (0.0, m.threshold),
                    (self.t_max, m.threshold),
                    lighter(c, 0.2),
                    2,
                ))?;
            }
            let pts: Vec<(f64, f64)> = m
                .t_s
                .iter()
                .zip(m.msd.iter())
                .filter(|(_, v)| v.is_finite())
                .map(|(t, v)| (*t, v.clamp(lo, hi)))
                .collect();
            chart.draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))?;
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled())))?;
        }
        Ok(())
    }

    fn active_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), PlotError> {
        let mut lo: f64 = 0.0;
        let mut hi: f64 = 0.0;
        for a in &self.active {
            lo = lo.min(-a.tolerance);
            hi = hi.max(a.tolerance);
            for iv in &a.interval {
                if iv[0].is_finite() && iv[1].is_finite() {
                    lo = lo.min(iv[0]);
                    hi = hi.max(iv[1]);
                }
            }
        }
        let (lo, hi) = padded(lo, hi, 0.1);
        let mut chart = builder(
            area,
            Some("Active: estimates of each block, 95 % intervals, tolerances dashed"),
            84,
        )
        .build_cartesian_2d(0.0..self.t_max, lo..hi)?;
        mesh(
            &mut chart,
            RECORD_TIME_LABEL,
            DEVIATION_LABEL,
            Some(&|v: &f64| number(*v)),
            Some(&|v: &f64| number(*v)),
        )?;
        let mut tolerances: Vec<f64> = self.active.iter().map(|a| a.tolerance).collect();
        tolerances.sort_by(f64::total_cmp);
        tolerances.dedup();
        for t in tolerances {
            for s in [-t, t] {
                chart.draw_series(dashed((0.0, s), (self.t_max, s), RGBColor(90, 90, 90), 1))?;
            }
        }
        for (i, a) in self.active.iter().enumerate() {
            let c = colour(i);
            let pts: Vec<(f64, f64)> = a
                .t_s
                .iter()
                .copied()
                .zip(a.deviation.iter().copied())
                .collect();
            chart.draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))?;
            chart.draw_series(pts.iter().map(|&p| TriangleMarker::new(p, 7, c.filled())))?;
            chart.draw_series(a.t_s.iter().zip(a.interval.iter()).map(|(&t, iv)| {
                PathElement::new([(t, iv[0].max(lo)), (t, iv[1].min(hi))], c.stroke_width(2))
            }))?;
        }
        Ok(())
    }
}

impl Draw for TrendDraw {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let mut items: Vec<(Mark, String)> = self
            .msd
            .iter()
            .enumerate()
            .map(|(i, m)| (Mark::LineDot(colour(i), 2), m.network.clone()))
            .collect();
        items.extend(
            self.active
                .iter()
                .enumerate()
                .map(|(i, a)| (Mark::Triangle(colour(i)), a.label.clone())),
        );
        let area = key(area, &items)?;
        match (self.msd.is_empty(), self.active.is_empty()) {
            (false, false) => {
                let h = area.dim_in_pixel().1 as i32;
                let (top, bottom) = area.split_vertically(h / 2);
                self.msd_panel(&top)?;
                self.active_panel(&bottom)?;
            }
            (false, true) => self.msd_panel(&area)?,
            _ => self.active_panel(&area)?,
        }
        Ok(())
    }
}
