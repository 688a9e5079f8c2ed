//! Amplitude spectra at the bearings: the record's averaged spectrum beside the healthy model's
//! prediction (its noise floor as read in a bin of the same spectrum, its unbalance line at 1x and
//! its test-signal lines), the running speed's orders marked, one panel per channel.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::backend::{Draw, render};
use super::style::{
    HPos, Mark, REFERENCE, SMALL, VPos, builder, dashed, key, log_tick, mesh, number, text_at,
};
use super::{Amplitude, Figure, PlotError};

/// Axis label: frequency.
pub const SPECTRUM_FREQUENCY_LABEL: &str = "Frequency (Hz)";

/// Colour of the record's spectrum.
const RECORD: RGBColor = RGBColor(31, 119, 180);
/// Colour of the model's test-signal lines.
const TEST_LINE: RGBColor = RGBColor(255, 127, 14);
/// Colour of the running speed's orders.
const ORDER: RGBColor = RGBColor(150, 150, 150);

/// One channel's spectra, amplitudes in m (0-peak).
#[derive(Debug, Clone, PartialEq)]
pub struct SpectrumPanel {
    /// The channel (`z1`).
    pub channel: String,
    /// The record's spectrum: frequencies (Hz) and the 0-peak amplitude of each bin (m).
    pub record: Option<(Vec<f64>, Vec<f64>)>,
    /// The healthy model's noise as read in a bin of that spectrum: frequencies (Hz), m.
    pub model_floor: (Vec<f64>, Vec<f64>),
    /// The healthy model's lines: frequency (Hz), 0-peak amplitude (m), a test-signal line.
    pub model_lines: Vec<(f64, f64, bool)>,
}

/// What the spectrum figure marks.
#[derive(Debug, Clone, PartialEq)]
pub struct SpectrumMarks {
    /// The running speed (Hz): its orders are marked.
    pub running_hz: f64,
    /// Top of the frequency axis (Hz).
    pub max_hz: f64,
    /// 0-peak or peak-to-peak.
    pub amplitude: Amplitude,
    /// The record's name, when there is one.
    pub record: Option<String>,
}

struct SpectrumDraw {
    panels: Vec<SpectrumPanel>,
    marks: SpectrumMarks,
    range: (f64, f64),
}

/// The spectra of up to four channels (`spectra.svg`, `spectra.png`).
///
/// # Errors
/// [`PlotError::Data`] for no panel or nothing positive to draw.
pub fn spectrum_figure(
    panels: &[SpectrumPanel],
    marks: &SpectrumMarks,
) -> Result<Figure, PlotError> {
    let panels: Vec<SpectrumPanel> = panels.iter().take(4).cloned().collect();
    if panels.is_empty() {
        return Err(PlotError::Data("spectra: no channel".into()));
    }
    let k = marks.amplitude.factor() * 1e6;
    let values = panels.iter().flat_map(|p| {
        let rec = p.record.iter().flat_map(|(f, a)| {
            f.iter()
                .zip(a.iter())
                .filter(|(f, _)| **f > 0.5 && **f <= marks.max_hz)
                .map(|(_, a)| *a)
        });
        rec.chain(p.model_floor.1.iter().copied())
            .chain(p.model_lines.iter().map(|l| l.1))
            .collect::<Vec<_>>()
    });
    let (lo, hi) = values
        .map(|v| v * k)
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
    if hi <= 0.0 {
        return Err(PlotError::Data("spectra: nothing positive to draw".into()));
    }
    let lo = lo.max(hi * 1e-6);
    let range = (
        10f64.powf(lo.log10().floor()),
        10f64.powf((hi * 3.0).log10().ceil()),
    );
    let title = match &marks.record {
        Some(r) => format!("Amplitude spectra at the bearings: record {r} and the healthy model"),
        None => "Amplitude spectra at the bearings: the healthy model".to_string(),
    };
    let label = marks.amplitude.label();
    render(
        "spectra",
        &title,
        &[SPECTRUM_FREQUENCY_LABEL, label],
        &SpectrumDraw {
            panels,
            marks: marks.clone(),
            range,
        },
    )
}

impl SpectrumDraw {
    fn panel<DB: DrawingBackend>(
        &self,
        cell: &DrawingArea<DB, Shift>,
        p: &SpectrumPanel,
    ) -> Result<(), PlotError> {
        let (lo, hi) = self.range;
        let k = self.marks.amplitude.factor() * 1e6;
        let max_hz = self.marks.max_hz;
        let mut chart = builder(cell, Some(&p.channel), 84)
            .build_cartesian_2d(0.0..max_hz, (lo..hi).log_scale())?;
        mesh(
            &mut chart,
            SPECTRUM_FREQUENCY_LABEL,
            self.marks.amplitude.label(),
            Some(&|v: &f64| number(*v)),
            Some(&|v: &f64| log_tick(*v)),
        )?;
        let run = self.marks.running_hz;
        if run > 0.0 {
            let mut order = 1;
            while order as f64 * run <= max_hz && order <= 20 {
                let f = order as f64 * run;
                chart.draw_series(dashed((f, lo), (f, hi), ORDER, 1))?;
                if order <= 4 {
                    chart.draw_series(std::iter::once(
                        EmptyElement::at((f, hi))
                            + Text::new(
                                format!("{order}x"),
                                (3, 4),
                                text_at(SMALL, HPos::Left, VPos::Top),
                            ),
                    ))?;
                }
                order += 1;
            }
        }
        let clamp = |v: f64| (v * k).clamp(lo, hi);
        if let Some((f, a)) = &p.record {
            let pts: Vec<(f64, f64)> = f
                .iter()
                .zip(a.iter())
                .filter(|(f, _)| **f > 0.0 && **f <= max_hz)
                .map(|(f, a)| (*f, clamp(*a)))
                .collect();
            chart.draw_series(LineSeries::new(pts, RECORD.stroke_width(2)))?;
        }
        let floor: Vec<(f64, f64)> = p
            .model_floor
            .0
            .iter()
            .zip(p.model_floor.1.iter())
            .filter(|(f, _)| **f <= max_hz)
            .map(|(f, a)| (*f, clamp(*a)))
            .collect();
        chart.draw_series(DashedLineSeries::new(
            floor,
            8,
            5,
            REFERENCE.stroke_width(2),
        ))?;
        for &(f, a, test) in p.model_lines.iter().filter(|l| l.0 <= max_hz) {
            if test {
                chart.draw_series(std::iter::once(Circle::new(
                    (f, clamp(a)),
                    3,
                    TEST_LINE.filled(),
                )))?;
            } else {
                chart.draw_series(std::iter::once(Circle::new(
                    (f, clamp(a)),
                    8,
                    BLACK.stroke_width(2),
                )))?;
            }
        }
        Ok(())
    }
}

impl Draw for SpectrumDraw {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let mut items = Vec::new();
        if self.panels.iter().any(|p| p.record.is_some()) {
            items.push((Mark::Line(RECORD, 2), "record".to_string()));
        }
        items.push((Mark::Dashed(REFERENCE, 2), "model: noise".into()));
        items.push((Mark::Ring(BLACK), "model: unbalance at 1x".into()));
        if self
            .panels
            .iter()
            .any(|p| p.model_lines.iter().any(|l| l.2))
        {
            items.push((Mark::Dot(TEST_LINE), "model: test-signal lines".into()));
        }
        items.push((Mark::Dashed(ORDER, 1), "orders of the running speed".into()));
        let area = key(area, &items)?;
        let n = self.panels.len();
        let (rows, cols) = if n == 1 { (1, 1) } else { (n.div_ceil(2), 2) };
        let cells = area.split_evenly((rows, cols));
        for (p, cell) in self.panels.iter().zip(cells.iter()) {
            self.panel(cell, p)?;
        }
        Ok(())
    }
}
