//! The look shared by every figure: font, sizes, colours, grid, legends and number formats.

use plotters::coord::Shift;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::prelude::*;
pub use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::PlotError;

/// Font family name (the embedded DejaVu Sans is registered under it; SVG viewers use their own
/// sans-serif).
pub const FONT: &str = "sans-serif";
/// Figure title size (px).
pub const TITLE: f64 = 30.0;
/// Panel caption size (px).
pub const CAPTION: f64 = 22.0;
/// Axis description size (px).
pub const AXIS: f64 = 20.0;
/// Tick label size (px).
pub const TICK: f64 = 17.0;
/// Legend text size (px).
pub const LEGEND: f64 = 17.0;
/// Small annotations (px).
pub const SMALL: f64 = 15.0;

/// A categorical palette (colour-blind-friendly order of the "tableau" colours).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// Forward whirl.
pub const FORWARD: RGBColor = RGBColor(31, 119, 180);
/// Backward whirl.
pub const BACKWARD: RGBColor = RGBColor(214, 39, 40);
/// Reference lines (1x, operating speed, thresholds).
pub const REFERENCE: RGBColor = RGBColor(40, 40, 40);
/// The operating speed.
pub const OPERATING: RGBColor = RGBColor(44, 160, 44);
/// Grid lines.
pub const GRID: RGBColor = RGBColor(215, 215, 215);
/// Faint grid lines.
pub const GRID_LIGHT: RGBColor = RGBColor(238, 238, 238);

/// Palette colour `i` (wrapping).
pub fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// A lighter shade of a colour (mixed with white by `t`, 0..1).
pub fn lighter(c: RGBColor, t: f64) -> RGBColor {
    let m = |v: u8| {
        (v as f64 + (255.0 - v as f64) * t)
            .round()
            .clamp(0.0, 255.0) as u8
    };
    RGBColor(m(c.0), m(c.1), m(c.2))
}

/// A text style of the figure font.
pub fn text(size: f64) -> TextStyle<'static> {
    (FONT, size).into_font().color(&BLACK)
}

/// A text style with an anchor.
pub fn text_at(size: f64, h: HPos, v: VPos) -> TextStyle<'static> {
    text(size).pos(Pos::new(h, v))
}

/// Give the figure its title; returns the area below it.
pub fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, PlotError> {
    Ok(root.margin(8, 0, 0, 0).titled(title, text(TITLE))?)
}

/// A chart builder with the standard margins and label areas.
pub fn builder<'a, 'b, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: Option<&str>,
    y_label_area: u32,
) -> ChartBuilder<'a, 'b, DB> {
    let mut b = ChartBuilder::on(area);
    b.margin(12)
        .margin_right(24)
        .x_label_area_size(58)
        .y_label_area_size(y_label_area);
    if let Some(c) = caption {
        b.caption(c, text(CAPTION));
    }
    b
}

/// A tick label formatter.
pub type Formatter<'a, T> = &'a dyn Fn(&T) -> String;

/// Draw the standard mesh: grid, tick labels, and the axis descriptions (with units).
pub fn mesh<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    x_desc: &str,
    y_desc: &str,
    x_fmt: Option<Formatter<'_, X::ValueType>>,
    y_fmt: Option<Formatter<'_, Y::ValueType>>,
) -> Result<(), PlotError>
where
    DB: DrawingBackend,
    X: Ranged + ValueFormatter<X::ValueType>,
    Y: Ranged + ValueFormatter<Y::ValueType>,
{
    let mut m = chart.configure_mesh();
    m.x_desc(x_desc)
        .y_desc(y_desc)
        .axis_desc_style(text(AXIS))
        .label_style(text(TICK))
        .bold_line_style(GRID)
        .light_line_style(GRID_LIGHT)
        .max_light_lines(2)
        .x_labels(8)
        .y_labels(8);
    if let Some(f) = x_fmt {
        m.x_label_formatter(f);
    }
    if let Some(f) = y_fmt {
        m.y_label_formatter(f);
    }
    m.draw()?;
    frame(chart);
    Ok(())
}

thread_local! {
    /// The plotting frames of the figure being drawn (pixels: x0, y0, x1, y1).
    static FRAMES: std::cell::RefCell<Vec<[i32; 4]>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Note a plotting frame of the figure being drawn (its plot area in pixels).
pub(crate) fn note_frame(x: std::ops::Range<i32>, y: std::ops::Range<i32>) {
    FRAMES.with(|f| f.borrow_mut().push([x.start, y.start, x.end, y.end]));
}

/// The frames noted since the last call (and forget them).
pub(crate) fn take_frames() -> Vec<[i32; 4]> {
    FRAMES.with(|f| std::mem::take(&mut *f.borrow_mut()))
}

/// Note a chart's plot area as a frame of the figure (for the layout checks).
pub fn frame<DB: DrawingBackend, CT: plotters::coord::CoordTranslate>(
    chart: &ChartContext<'_, DB, CT>,
) {
    let (x, y) = chart.plotting_area().get_pixel_range();
    note_frame(x, y);
}

/// Draw the series legend of a chart.
pub fn legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), PlotError>
where
    DB: DrawingBackend + 'a,
    CT: plotters::coord::CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(position)
        .label_font(text(LEGEND))
        .background_style(WHITE.mix(0.88))
        .border_style(RGBColor(150, 150, 150))
        .margin(10)
        .draw()?;
    Ok(())
}

/// A mark in a figure's key.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mark {
    /// A filled circle.
    Dot(RGBColor),
    /// A filled triangle.
    Triangle(RGBColor),
    /// A square outline.
    Square(RGBColor),
    /// A circle outline.
    Ring(RGBColor),
    /// A solid line of a width.
    Line(RGBColor, u32),
    /// A dashed line of a width.
    Dashed(RGBColor, u32),
    /// A solid line with a dot on it.
    LineDot(RGBColor, u32),
    /// A dashed line with a square on it.
    DashedSquare(RGBColor, u32),
    /// A filled box with an edge colour.
    Swatch(RGBColor, RGBColor),
}

fn draw_mark<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    m: Mark,
    x: i32,
    y: i32,
) -> Result<(), PlotError> {
    let line = |c: RGBColor, w: u32, dashed: bool| -> Result<(), PlotError> {
        if dashed {
            for (a, b) in [(0, 8), (14, 22), (28, 34)] {
                area.draw(&PathElement::new(
                    [(x + a, y), (x + b, y)],
                    c.stroke_width(w),
                ))?;
            }
        } else {
            area.draw(&PathElement::new([(x, y), (x + 34, y)], c.stroke_width(w)))?;
        }
        Ok(())
    };
    match m {
        Mark::Dot(c) => area.draw(&Circle::new((x + 17, y), 5, c.filled()))?,
        Mark::Triangle(c) => area.draw(&TriangleMarker::new((x + 17, y), 7, c.filled()))?,
        Mark::Ring(c) => area.draw(&Circle::new((x + 17, y), 7, c.stroke_width(2)))?,
        Mark::Square(c) => area.draw(&Rectangle::new(
            [(x + 12, y - 5), (x + 22, y + 5)],
            c.stroke_width(2),
        ))?,
        Mark::Line(c, w) => line(c, w, false)?,
        Mark::Dashed(c, w) => line(c, w, true)?,
        Mark::LineDot(c, w) => {
            line(c, w, false)?;
            area.draw(&Circle::new((x + 17, y), 5, c.filled()))?;
        }
        Mark::DashedSquare(c, w) => {
            line(c, w, true)?;
            area.draw(&Rectangle::new(
                [(x + 12, y - 5), (x + 22, y + 5)],
                c.stroke_width(2),
            ))?;
        }
        Mark::Swatch(fill, edge) => {
            area.draw(&Rectangle::new(
                [(x + 4, y - 9), (x + 30, y + 9)],
                fill.filled(),
            ))?;
            area.draw(&Rectangle::new(
                [(x + 4, y - 9), (x + 30, y + 9)],
                edge.stroke_width(1),
            ))?;
        }
    }
    Ok(())
}

/// Height of a row of a key strip (px).
pub const KEY_HEIGHT: i32 = 34;

/// A figure's key: its marks and labels in centred rows at the top of `area` (outside every
/// plot, so that it hides no data), as many rows as the width needs. Returns the area below it.
pub fn key<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    items: &[(Mark, String)],
) -> Result<DrawingArea<DB, Shift>, PlotError> {
    let style = text_at(LEGEND, HPos::Left, VPos::Center);
    let mut widths = Vec::new();
    for (_, label) in items {
        widths.push(area.estimate_text_size(label, &style)?.0 as i32);
    }
    let gap = 30;
    let w = area.dim_in_pixel().0 as i32;
    // Greedy rows: items in order while they fit.
    let mut rows: Vec<Vec<usize>> = vec![Vec::new()];
    let mut used = 0;
    for (i, tw) in widths.iter().enumerate() {
        let need = 34 + 8 + tw + if used > 0 { gap } else { 0 };
        if used > 0 && used + need > w - 16 {
            rows.push(Vec::new());
            used = 0;
        }
        used += 34 + 8 + tw + if used > 0 { gap } else { 0 };
        if let Some(r) = rows.last_mut() {
            r.push(i);
        }
    }
    let (strip, rest) = area.split_vertically(KEY_HEIGHT * rows.len() as i32);
    for (r, row) in rows.iter().enumerate() {
        let total: i32 = row.iter().map(|&i| 34 + 8 + widths[i]).sum::<i32>()
            + gap * (row.len() as i32 - 1).max(0);
        let mut x = ((w - total) / 2).max(4);
        let y = KEY_HEIGHT * r as i32 + KEY_HEIGHT / 2;
        for &i in row {
            let (m, label) = &items[i];
            draw_mark(&strip, *m, x, y)?;
            strip.draw(&Text::new(label.clone(), (x + 42, y), style.clone()))?;
            x += 34 + 8 + widths[i] + gap;
        }
    }
    Ok(rest)
}

/// A number for a tick label: plain decimals, trimmed (`0.001`, `0.5`, `10`, `1000`).
pub fn number(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    let s = if !(1e-4..1e5).contains(&a) {
        format!("{v:.0e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else {
        let digits = (2.0 - a.log10().floor()).max(0.0) as usize;
        format!("{v:.digits$}")
    };
    if s.contains('.') && !s.contains('e') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A tick label of a log axis: only at powers of ten, `number` formatted.
pub fn log_tick(v: f64) -> String {
    let e = v.log10();
    if (e - e.round()).abs() < 1e-6 {
        number(10f64.powi(e.round() as i32))
    } else {
        String::new()
    }
}

/// A dashed vertical or horizontal reference line as a series of points (in data coordinates).
pub fn dashed<X: Clone, Y: Clone>(
    from: (X, Y),
    to: (X, Y),
    colour: RGBColor,
    width: u32,
) -> DashedLineSeries<std::vec::IntoIter<(X, Y)>, u32> {
    DashedLineSeries::new(
        vec![from, to],
        10,
        6,
        ShapeStyle {
            color: colour.to_rgba(),
            filled: false,
            stroke_width: width,
        },
    )
}

/// Pad a range by a fraction of its width (a flat range gets a unit width).
pub fn padded(lo: f64, hi: f64, fraction: f64) -> (f64, f64) {
    let (lo, hi) = if lo.is_finite() && hi.is_finite() && hi > lo {
        (lo, hi)
    } else if lo.is_finite() {
        (lo - 0.5, lo + 0.5)
    } else {
        (0.0, 1.0)
    };
    let d = (hi - lo) * fraction;
    (lo - d, hi + d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short() {
        assert_eq!(number(0.001), "0.001");
        assert_eq!(number(0.5), "0.5");
        assert_eq!(number(10.0), "10");
        assert_eq!(number(1000.0), "1000");
        assert_eq!(number(2.5), "2.5");
        assert_eq!(log_tick(100.0), "100");
        assert_eq!(log_tick(200.0), "");
    }
}
