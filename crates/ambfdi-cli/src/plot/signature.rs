//! The fault signature matrix as a heat map: candidate faults (kind and location, at their test
//! magnitude) against the residual networks, coloured by the analytic MSD over the network's
//! threshold on a log scale, one panel per measurement view.

use std::collections::BTreeMap;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::backend::{Draw, render};
use super::style::{AXIS, CAPTION, HPos, Pos, SMALL, TICK, VPos, number, text, text_at};
use super::{Figure, PlotError};
use ambfdi::diagnosis::SignatureTable;

/// Axis label: rows.
pub const FAULT_LABEL: &str = "Candidate fault (test magnitude)";
/// Axis label: columns.
pub const NETWORK_LABEL: &str = "Residual (network)";
/// Colour scale label.
pub const RATIO_LABEL: &str = "MSD / threshold (-)";

/// Decades of the colour scale either side of the threshold.
const DECADES: f64 = 3.0;

/// The colour of a ratio (MSD / threshold) on a log scale saturating at 10^-3 and 10^3: pale
/// blue-grey shades below the threshold, white at it, and a clear step to red above it.
pub fn ratio_colour(ratio: f64) -> RGBColor {
    let u = if ratio > 0.0 && ratio.is_finite() {
        (ratio.log10() / DECADES).clamp(-1.0, 1.0)
    } else if ratio.is_infinite() {
        1.0
    } else {
        -1.0
    };
    let mix = |a: (f64, f64, f64), b: (f64, f64, f64), t: f64| {
        RGBColor(
            (a.0 + (b.0 - a.0) * t).round() as u8,
            (a.1 + (b.1 - a.1) * t).round() as u8,
            (a.2 + (b.2 - a.2) * t).round() as u8,
        )
    };
    if u <= 0.0 {
        mix((250.0, 250.0, 250.0), (150.0, 180.0, 215.0), -u)
    } else {
        mix((244.0, 165.0, 130.0), (165.0, 15.0, 30.0), u)
    }
}

fn ratio_text(r: f64) -> String {
    if !r.is_finite() {
        "-".into()
    } else if r < 10f64.powf(-DECADES) {
        format!("<{}", number(10f64.powf(-DECADES)))
    } else if r >= 10.0 {
        format!("{r:.0}")
    } else if r >= 1.0 {
        format!("{r:.1}")
    } else {
        let digits = (-r.log10().floor()).max(1.0) as usize;
        format!("{r:.digits$}")
    }
}

struct Cell {
    ratio: f64,
    stable: bool,
    responds: bool,
}

struct HeatDraw {
    views: Vec<String>,
    rows: Vec<String>,
    networks: Vec<String>,
    /// cells[view][row][network]
    cells: Vec<Vec<Vec<Cell>>>,
}

/// The signature matrix of a detector's tables (`signatures.svg`, `signatures.png`); `networks`
/// in column order, `thresholds` (%) by network.
///
/// # Errors
/// [`PlotError::Data`] for no table, no candidate or no network.
pub fn signature_figure(
    tables: &[SignatureTable],
    networks: &[String],
    thresholds: &BTreeMap<String, f64>,
) -> Result<Figure, PlotError> {
    let tables: Vec<&SignatureTable> = tables.iter().take(2).collect();
    let Some(first) = tables.first() else {
        return Err(PlotError::Data("signature matrix: no table".into()));
    };
    if first.entries.is_empty() || networks.is_empty() {
        return Err(PlotError::Data(
            "signature matrix: no candidate fault or no network".into(),
        ));
    }
    let rows: Vec<String> = first.entries.iter().map(|e| e.test_fault.clone()).collect();
    let mut cells = Vec::new();
    for t in &tables {
        let mut v = Vec::new();
        for r in &rows {
            let e = t.entries.iter().find(|e| &e.test_fault == r);
            v.push(
                networks
                    .iter()
                    .map(|n| {
                        let th = thresholds.get(n).copied().unwrap_or(f64::NAN);
                        match e {
                            Some(e) => Cell {
                                ratio: e.msd.get(n).map(|m| m / th).unwrap_or(f64::NAN),
                                stable: e.stable,
                                responds: e.responds.contains(n),
                            },
                            None => Cell {
                                ratio: f64::NAN,
                                stable: true,
                                responds: false,
                            },
                        }
                    })
                    .collect(),
            );
        }
        cells.push(v);
    }
    let d = HeatDraw {
        views: tables
            .iter()
            .map(|t| format!("{} view", t.view.name()))
            .collect(),
        rows,
        networks: networks.to_vec(),
        cells,
    };
    render(
        "signatures",
        "Fault signatures: analytic MSD of each network under each candidate fault",
        &[FAULT_LABEL, NETWORK_LABEL, RATIO_LABEL],
        &d,
    )
}

impl Draw for HeatDraw {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let (w, h) = area.dim_in_pixel();
        let (w, h) = (w as i32, h as i32);
        let row_style = text_at(TICK - 2.0, HPos::Right, VPos::Center);
        let mut label_w = 60;
        for r in &self.rows {
            label_w = label_w.max(area.estimate_text_size(r, &row_style)?.0 as i32 + 12);
        }
        let left = 40 + label_w;
        let bar_w = 175;
        let gap = 36;
        let nv = self.views.len() as i32;
        let nc = self.networks.len() as i32;
        let top = 64;
        let bottom = h - 52;
        let panel_w = (w - left - bar_w - gap * (nv - 1)) / nv;
        let cw = (panel_w / nc).max(8);
        let rh = ((bottom - top) / self.rows.len() as i32).max(8);
        let bottom = top + rh * self.rows.len() as i32;
        let cell_font = if cw >= 56 {
            SMALL
        } else if cw >= 44 {
            SMALL - 1.5
        } else {
            SMALL - 4.0
        };
        // Row labels and the rotated row description.
        area.draw(&Text::new(
            FAULT_LABEL,
            (14, (top + bottom) / 2),
            text(AXIS)
                .transform(FontTransform::Rotate270)
                .pos(Pos::new(HPos::Center, VPos::Top)),
        ))?;
        for (i, r) in self.rows.iter().enumerate() {
            area.draw(&Text::new(
                r.clone(),
                (left - 8, top + rh * i as i32 + rh / 2),
                row_style.clone(),
            ))?;
        }
        let mut x_end = left;
        for (v, view) in self.views.iter().enumerate() {
            let x0 = left + v as i32 * (cw * nc + gap);
            x_end = x0 + cw * nc;
            let (bx, by) = area.get_base_pixel();
            super::style::note_frame(bx + x0..bx + x_end, by + top..by + bottom);
            area.draw(&Text::new(
                view.clone(),
                ((x0 + x_end) / 2, 8),
                text_at(CAPTION, HPos::Center, VPos::Top),
            ))?;
            for (j, n) in self.networks.iter().enumerate() {
                area.draw(&Text::new(
                    n.clone(),
                    (x0 + cw * j as i32 + cw / 2, top - 8),
                    text_at(TICK, HPos::Center, VPos::Bottom),
                ))?;
            }
            for (i, row) in self.cells[v].iter().enumerate() {
                for (j, c) in row.iter().enumerate() {
                    let (cx, cy) = (x0 + cw * j as i32, top + rh * i as i32);
                    draw_cell(area, c, (cx, cy), (cw, rh), cell_font)?;
                }
            }
        }
        area.draw(&Text::new(
            NETWORK_LABEL,
            ((left + x_end) / 2, bottom + 14),
            text_at(AXIS, HPos::Center, VPos::Top),
        ))?;
        draw_ratio_scale(area, x_end + 40, top, bottom)?;
        area.draw(&Text::new(
            "outlined: above the threshold; grey: unstable",
            (w - 4, bottom + 16),
            text_at(SMALL - 1.0, HPos::Right, VPos::Top),
        ))?;
        Ok(())
    }
}

/// One cell of the heat map at `(cx, cy)`, `cw` by `rh` pixels: its colour, outline and ratio.
fn draw_cell<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    c: &Cell,
    (cx, cy): (i32, i32),
    (cw, rh): (i32, i32),
    cell_font: f64,
) -> Result<(), PlotError> {
    let fill = if !c.stable {
        RGBColor(170, 170, 170)
    } else if c.ratio.is_nan() {
        RGBColor(255, 255, 255)
    } else {
        ratio_colour(c.ratio)
    };
    area.draw(&Rectangle::new(
        [(cx, cy), (cx + cw, cy + rh)],
        fill.filled(),
    ))?;
    area.draw(&Rectangle::new(
        [(cx, cy), (cx + cw, cy + rh)],
        RGBColor(255, 255, 255).stroke_width(1),
    ))?;
    if c.responds {
        area.draw(&Rectangle::new(
            [(cx + 2, cy + 2), (cx + cw - 2, cy + rh - 2)],
            BLACK.stroke_width(2),
        ))?;
    }
    let label = if c.stable {
        ratio_text(c.ratio)
    } else {
        "unst.".into()
    };
    let dark = c.stable && c.ratio.is_finite() && c.ratio > 10.0;
    let colour = if dark { WHITE } else { BLACK };
    area.draw(&Text::new(
        label,
        (cx + cw / 2, cy + rh / 2),
        text_at(cell_font, HPos::Center, VPos::Center).color(&colour),
    ))?;
    Ok(())
}

/// The colour scale of the ratios at `bx`, from `top` to `bottom`, with a tick per decade.
fn draw_ratio_scale<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    bx: i32,
    top: i32,
    bottom: i32,
) -> Result<(), PlotError> {
    let steps = 60;
    let bh = bottom - top;
    for s in 0..steps {
        let u = 1.0 - 2.0 * (s as f64 + 0.5) / steps as f64;
        let r = 10f64.powf(u * DECADES);
        let y0 = top + bh * s / steps;
        let y1 = top + bh * (s + 1) / steps;
        area.draw(&Rectangle::new(
            [(bx, y0), (bx + 24, y1 + 1)],
            ratio_colour(r).filled(),
        ))?;
    }
    area.draw(&Rectangle::new(
        [(bx, top), (bx + 24, bottom)],
        BLACK.stroke_width(1),
    ))?;
    for k in -(DECADES as i32)..=(DECADES as i32) {
        let y = top + ((DECADES - k as f64) / (2.0 * DECADES) * bh as f64) as i32;
        area.draw(&PathElement::new(
            [(bx + 24, y), (bx + 30, y)],
            BLACK.stroke_width(1),
        ))?;
        area.draw(&Text::new(
            number(10f64.powi(k)),
            (bx + 34, y),
            text_at(TICK - 2.0, HPos::Left, VPos::Center),
        ))?;
    }
    area.draw(&PathElement::new(
        [(bx - 4, (top + bottom) / 2), (bx + 28, (top + bottom) / 2)],
        BLACK.stroke_width(2),
    ))?;
    area.draw(&Text::new(
        RATIO_LABEL,
        (bx + 92, (top + bottom) / 2),
        text(AXIS - 2.0)
            .transform(FontTransform::Rotate90)
            .pos(Pos::new(HPos::Center, VPos::Top)),
    ))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn threshold_is_white_and_the_extremes_saturate() {
        assert_eq!(ratio_colour(1.0), RGBColor(250, 250, 250));
        assert_eq!(ratio_colour(1e6), ratio_colour(1e3));
        assert_eq!(ratio_colour(0.0), ratio_colour(1e-3));
        assert_eq!(ratio_text(31.6), "32");
        assert_eq!(ratio_text(0.05), "0.05");
    }
}
