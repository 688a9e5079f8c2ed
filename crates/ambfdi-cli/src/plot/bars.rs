//! The MSD of each network for every case, as grouped bars on a log scale, with the thresholds
//! drawn over each network's bars and the published values (lighter) beside ours.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::backend::{Draw, render_sized};
use super::signature::NETWORK_LABEL;
use super::style::{
    AXIS, GRID, GRID_LIGHT, HPos, Mark, REFERENCE, SMALL, TICK, VPos, colour, key, lighter,
    log_tick, text, text_at,
};
use super::{FIGURE_WIDTH, Figure, PlotError, TALL_FIGURE_HEIGHT};

/// Axis label: the index.
pub const MSD_LABEL: &str = "MSD (%)";
/// Axis label: the cases.
pub const CASE_LABEL: &str = "Case";

/// A bar's value as written on it: three significant digits, `-` when not finite.
fn bar_value(v: f64) -> String {
    if !v.is_finite() {
        return "-".into();
    }
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if a >= 1e-3 {
        let digits = (2 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.1e}")
    }
}

/// One group of bars: a case's MSD per network, and the published values where there are some.
#[derive(Debug, Clone, PartialEq)]
pub struct MsdCase {
    /// Label under the group.
    pub label: String,
    /// Our MSD (%) per network (in the figure's network order).
    pub ours: Vec<f64>,
    /// The published MSD (%) per network, when the case is the paper's.
    pub paper: Option<Vec<f64>>,
}

/// One panel of groups (e.g. one table of the study).
#[derive(Debug, Clone, PartialEq)]
pub struct MsdPanel {
    /// Panel caption.
    pub title: String,
    /// The groups.
    pub cases: Vec<MsdCase>,
}

struct BarsDraw {
    panels: Vec<MsdPanel>,
    networks: Vec<String>,
    thresholds: Vec<f64>,
    floor: f64,
    top: f64,
    any_paper: bool,
    label_bars: bool,
}

/// Grouped bars of MSD (%) (`name.svg`, `name.png`, 1200 x 1000): one panel per entry of
/// `panels` (at most four), groups = cases, bars = `networks`, a black mark at each network's
/// threshold (`thresholds`, %, aligned with `networks`). Values below the axis floor are drawn
/// at the floor. With `label_bars`, each bar carries its value above it and its network's name
/// below it (for few cases: a record's bars).
///
/// # Errors
/// [`PlotError::Data`] when the lengths disagree or there is no case.
pub fn msd_bars_figure(
    name: &str,
    title: &str,
    panels: &[MsdPanel],
    networks: &[String],
    thresholds: &[f64],
    label_bars: bool,
) -> Result<Figure, PlotError> {
    if networks.is_empty() || thresholds.len() != networks.len() {
        return Err(PlotError::Data(format!(
            "MSD bars: {} networks and {} thresholds",
            networks.len(),
            thresholds.len()
        )));
    }
    let panels: Vec<MsdPanel> = panels
        .iter()
        .filter(|p| !p.cases.is_empty())
        .take(4)
        .cloned()
        .collect();
    if panels.is_empty() {
        return Err(PlotError::Data("MSD bars: no case".into()));
    }
    let mut values: Vec<f64> = thresholds.to_vec();
    for c in panels.iter().flat_map(|p| p.cases.iter()) {
        if c.ours.len() != networks.len()
            || c.paper.as_ref().is_some_and(|p| p.len() != networks.len())
        {
            return Err(PlotError::Data(format!(
                "MSD bars: case `{}` does not have one value per network",
                c.label
            )));
        }
        values.extend(c.ours.iter().copied());
        values.extend(c.paper.iter().flatten().copied());
    }
    let positive = values.iter().copied().filter(|v| v.is_finite() && *v > 0.0);
    let (lo, hi) = positive.fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
    let floor = if lo.is_finite() {
        10f64.powf(lo.log10().floor()).clamp(1e-6, 1e-1)
    } else {
        1e-3
    };
    let top = 10f64.powf((hi.max(1.0) * 3.0).log10().ceil());
    let d = BarsDraw {
        any_paper: panels
            .iter()
            .flat_map(|p| &p.cases)
            .any(|c| c.paper.is_some()),
        panels,
        networks: networks.to_vec(),
        thresholds: thresholds.to_vec(),
        floor,
        top,
        label_bars,
    };
    render_sized(
        name,
        title,
        &[
            MSD_LABEL,
            if label_bars {
                NETWORK_LABEL
            } else {
                CASE_LABEL
            },
        ],
        (FIGURE_WIDTH, TALL_FIGURE_HEIGHT),
        &d,
    )
}

impl BarsDraw {
    fn panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        p: &MsdPanel,
        last: bool,
    ) -> Result<(), PlotError> {
        let n = p.cases.len();
        let mut chart = ChartBuilder::on(area)
            .margin(8)
            .margin_right(24)
            .caption(&p.title, text(super::style::CAPTION))
            .x_label_area_size(if last { 62 } else { 36 })
            .y_label_area_size(84)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), (self.floor..self.top).log_scale())?;
        let mut m = chart.configure_mesh();
        m.disable_x_mesh()
            .x_labels(0)
            .y_desc(MSD_LABEL)
            .axis_desc_style(text(AXIS))
            .label_style(text(TICK))
            .bold_line_style(GRID)
            .light_line_style(GRID_LIGHT)
            .max_light_lines(2)
            .y_label_formatter(&|v| log_tick(*v));
        if last {
            m.x_desc(if self.label_bars {
                NETWORK_LABEL
            } else {
                CASE_LABEL
            });
        }
        m.draw()?;
        super::style::frame(&chart);
        let nets = self.networks.len() as f64;
        let slot = 0.84 / nets;
        let clamp = |v: f64| {
            if v.is_finite() {
                v.clamp(self.floor, self.top)
            } else {
                self.floor
            }
        };
        for (i, c) in p.cases.iter().enumerate() {
            let g0 = i as f64 - 0.42;
            for (k, &ours) in c.ours.iter().enumerate() {
                let s0 = g0 + k as f64 * slot;
                let col = colour(k);
                let (ow, pw) = match &c.paper {
                    Some(_) => (slot * 0.46, slot * 0.46),
                    None => (slot * 0.85, 0.0),
                };
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(s0, self.floor), (s0 + ow, clamp(ours))],
                    col.filled(),
                )))?;
                if self.label_bars {
                    let mid = s0 + ow / 2.0;
                    chart.draw_series(std::iter::once(
                        EmptyElement::at((mid, clamp(ours)))
                            + Text::new(
                                bar_value(ours),
                                (0, -6),
                                text_at(SMALL + 1.0, HPos::Center, VPos::Bottom),
                            ),
                    ))?;
                    chart.draw_series(std::iter::once(
                        EmptyElement::at((mid, self.floor))
                            + Text::new(
                                self.networks[k].clone(),
                                (0, 8),
                                text_at(SMALL + 1.0, HPos::Center, VPos::Top),
                            ),
                    ))?;
                }
                if let Some(paper) = &c.paper {
                    let x = s0 + ow;
                    let v = clamp(paper[k]);
                    chart.draw_series(std::iter::once(Rectangle::new(
                        [(x, self.floor), (x + pw, v)],
                        lighter(col, 0.6).filled(),
                    )))?;
                    chart.draw_series(std::iter::once(Rectangle::new(
                        [(x, self.floor), (x + pw, v)],
                        col.stroke_width(1),
                    )))?;
                }
                let t = self.thresholds[k];
                if t.is_finite() && t > 0.0 {
                    let w = ow + pw;
                    chart.draw_series(std::iter::once(PathElement::new(
                        [(s0 - 0.1 * slot, clamp(t)), (s0 + w + 0.1 * slot, clamp(t))],
                        REFERENCE.stroke_width(3),
                    )))?;
                }
            }
            if self.label_bars {
                continue;
            }
            chart.draw_series(std::iter::once(
                EmptyElement::at((i as f64, self.floor))
                    + Text::new(
                        c.label.clone(),
                        (0, 8),
                        text_at(SMALL + 1.0, HPos::Center, VPos::Top),
                    ),
            ))?;
        }
        Ok(())
    }
}

impl Draw for BarsDraw {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let mut items: Vec<(Mark, String)> = self
            .networks
            .iter()
            .enumerate()
            .map(|(i, n)| (Mark::Swatch(colour(i), colour(i)), n.clone()))
            .collect();
        if self.any_paper {
            let grey = RGBColor(90, 90, 90);
            items.push((Mark::Swatch(grey, grey), "ours".into()));
            items.push((
                Mark::Swatch(lighter(grey, 0.6), grey),
                "paper (lighter, right of ours)".into(),
            ));
        }
        items.push((Mark::Line(REFERENCE, 3), "threshold".into()));
        let rest = key(area, &items)?;
        let n = self.panels.len();
        let h = rest.dim_in_pixel().1 as i32;
        // The last panel also carries the x description.
        let extra = 26;
        let each = (h - extra) / n as i32;
        let mut breaks: Vec<i32> = (1..n).map(|i| i as i32 * each).collect();
        breaks.retain(|b| *b > 0 && *b < h);
        let areas = rest.split_by_breakpoints(Vec::<i32>::new(), breaks);
        for (i, (p, a)) in self.panels.iter().zip(areas.iter()).enumerate() {
            self.panel(a, p, i + 1 == n)?;
        }
        Ok(())
    }
}
