//! Rendering a figure twice, to SVG text and to an RGB bitmap encoded as PNG, with the embedded
//! font (no fontconfig, no freetype, no system library).

use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::style::{FONT, take_frames, titled};

/// The embedded font: DejaVu Sans (licence in `assets/DejaVuSans-LICENSE.txt`).
static FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Width of every figure (px, SVG user units).
pub const FIGURE_WIDTH: u32 = 1200;
/// Height of every figure but the tall ones (px, SVG user units).
pub const FIGURE_HEIGHT: u32 = 800;
/// Height of the tall figures: the bar charts of the MSD (px).
pub const TALL_FIGURE_HEIGHT: u32 = 1000;

/// Errors of the plotting layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlotError {
    /// The embedded font could not be loaded.
    #[error("the embedded font could not be loaded")]
    Font,
    /// A drawing operation failed.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// PNG encoding failed.
    #[error("PNG encoding failed: {0}")]
    Png(String),
    /// The data cannot be plotted.
    #[error("{0}")]
    Data(String),
}

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for PlotError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        PlotError::Draw(e.to_string())
    }
}

/// The font family written into the SVG: the embedded font by name, so that a browser with
/// DejaVu Sans lays the text out as the bitmap was, and a sans-serif one otherwise.
pub const SVG_FONT_FAMILY: &str = "DejaVu Sans, Verdana, sans-serif";

/// One rendered figure: its file stem, title, the axis labels it carries, and both renderings.
#[derive(Debug, Clone)]
pub struct Figure {
    /// File stem (`campbell` for `campbell.svg` and `campbell.png`).
    pub name: String,
    /// The figure's title.
    pub title: String,
    /// The axis labels drawn (with units), for captions and checks.
    pub axis_labels: Vec<String>,
    /// The plotting frames (plot areas, in pixels: x0, y0, x1, y1), for the layout checks: no
    /// text may cross their edges.
    pub frames: Vec<[i32; 4]>,
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// The SVG document.
    pub svg: String,
    /// The PNG file's bytes.
    pub png: Vec<u8>,
}

impl Figure {
    /// `name.svg`.
    pub fn svg_file(&self) -> String {
        format!("{}.svg", self.name)
    }

    /// `name.png`.
    pub fn png_file(&self) -> String {
        format!("{}.png", self.name)
    }
}

/// A figure's drawing, generic over the backend so that SVG and PNG come from the same code.
pub(crate) trait Draw {
    /// Draw on the figure's area below its title (already filled white).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError>;
}

fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok { Ok(()) } else { Err(PlotError::Font) }
}

/// Render a drawing to SVG and PNG at the standard size.
pub(crate) fn render<D: Draw>(
    name: &str,
    title: &str,
    axis_labels: &[&str],
    drawing: &D,
) -> Result<Figure, PlotError> {
    render_sized(
        name,
        title,
        axis_labels,
        (FIGURE_WIDTH, FIGURE_HEIGHT),
        drawing,
    )
}

/// Render a drawing to SVG and PNG at a given size (px).
pub(crate) fn render_sized<D: Draw>(
    name: &str,
    title: &str,
    axis_labels: &[&str],
    (w, h): (u32, u32),
    drawing: &D,
) -> Result<Figure, PlotError> {
    ensure_font()?;
    let mut svg = String::new();
    take_frames();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        drawing.draw(&titled(&root, title)?)?;
        root.present()?;
    }
    let frames = take_frames();
    let svg = svg.replace(
        &format!("font-family=\"{FONT}\""),
        &format!("font-family=\"{SVG_FONT_FAMILY}\""),
    );
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        drawing.draw(&titled(&root, title)?)?;
        root.present()?;
    }
    take_frames();
    Ok(Figure {
        name: name.to_string(),
        title: title.to_string(),
        axis_labels: axis_labels.iter().map(|s| s.to_string()).collect(),
        frames,
        width: w,
        height: h,
        svg,
        png: encode_png(&rgb, w, h)?,
    })
}

/// Encode 8-bit RGB pixels as PNG.
fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>, PlotError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Balanced);
        let mut wr = enc
            .write_header()
            .map_err(|e| PlotError::Png(e.to_string()))?;
        wr.write_image_data(rgb)
            .map_err(|e| PlotError::Png(e.to_string()))?;
        wr.finish().map_err(|e| PlotError::Png(e.to_string()))?;
    }
    Ok(out)
}
