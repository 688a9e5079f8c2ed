//! Bearing signals: a stretch of the y and z displacements at each bearing against time, and the
//! orbit (z against y) at each bearing, records side by side (e.g. healthy beside faulty).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::backend::{Draw, render};
use super::style::{CAPTION, Mark, builder, colour, key, lighter, mesh, number};

/// Colour of the noise-free orbit.
const STEADY: RGBColor = RGBColor(20, 20, 20);
use super::{Figure, PlotError};

/// Axis label: time.
pub const TIME_LABEL: &str = "Time (s)";
/// Axis label: displacement.
pub const DISPLACEMENT_LABEL: &str = "Displacement (\u{b5}m)";
/// Axis label: orbit horizontal.
pub const ORBIT_Y_LABEL: &str = "y (\u{b5}m)";
/// Axis label: orbit vertical.
pub const ORBIT_Z_LABEL: &str = "z (\u{b5}m)";

/// A short record of displacements (m), e.g. the first 0.1 s of a simulation or a CSV file.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    /// What the record is (`healthy`, `sensor-gain:z1=16000`, a file name).
    pub title: String,
    /// Times (s).
    pub t: Vec<f64>,
    /// Channels by label, values in m.
    pub channels: Vec<(String, Vec<f64>)>,
    /// The noise-free part (the unbalance response alone) of channels at the same times (m),
    /// when known (simulations); empty for measured records.
    pub steady: Vec<(String, Vec<f64>)>,
}

impl Trace {
    fn channel(&self, label: &str) -> Option<&[f64]> {
        self.channels
            .iter()
            .find(|(l, _)| l == label)
            .map(|(_, v)| v.as_slice())
    }

    fn steady_channel(&self, label: &str) -> Option<&[f64]> {
        self.steady
            .iter()
            .find(|(l, v)| l == label && v.len() == self.t.len())
            .map(|(_, v)| v.as_slice())
    }
}

/// A bearing: its y and z channel labels.
pub type BearingChannels = (String, String);

struct SignalsDraw {
    records: Vec<Trace>,
    bearings: Vec<BearingChannels>,
    orbit: bool,
}

fn check(records: &[Trace], bearings: &[BearingChannels]) -> Result<(), PlotError> {
    if records.is_empty() || bearings.is_empty() {
        return Err(PlotError::Data("signals: no record or no bearing".into()));
    }
    for r in records {
        if r.t.len() < 2 {
            return Err(PlotError::Data(format!(
                "signals: record `{}` has fewer than two samples",
                r.title
            )));
        }
        for (y, z) in bearings {
            for l in [y, z] {
                match r.channel(l) {
                    Some(v) if v.len() == r.t.len() => {}
                    _ => {
                        return Err(PlotError::Data(format!(
                            "signals: record `{}` lacks channel `{l}`",
                            r.title
                        )));
                    }
                }
            }
        }
    }
    Ok(())
}

/// Time signals (`signals.svg`, `signals.png`): one row per bearing (at most three), one column
/// per record (at most three), y and z in um against time; the rows share their scale.
///
/// # Errors
/// [`PlotError::Data`] for a record without the channels; drawing failures.
pub fn signals_figure(
    records: &[Trace],
    bearings: &[BearingChannels],
) -> Result<Figure, PlotError> {
    check(records, bearings)?;
    render(
        "signals",
        "Displacements at the bearings",
        &[TIME_LABEL, DISPLACEMENT_LABEL],
        &SignalsDraw {
            records: records.iter().take(3).cloned().collect(),
            bearings: bearings.iter().take(3).cloned().collect(),
            orbit: false,
        },
    )
}

/// Orbits (`orbits.svg`, `orbits.png`): z against y at each bearing, one column per record, at
/// equal scales on both axes and across the records of a bearing.
///
/// # Errors
/// As [`signals_figure`].
pub fn orbits_figure(records: &[Trace], bearings: &[BearingChannels]) -> Result<Figure, PlotError> {
    check(records, bearings)?;
    render(
        "orbits",
        "Orbits at the bearings",
        &[ORBIT_Y_LABEL, ORBIT_Z_LABEL],
        &SignalsDraw {
            records: records.iter().take(3).cloned().collect(),
            bearings: bearings.iter().take(3).cloned().collect(),
            orbit: true,
        },
    )
}

/// Largest |value| (um) of a bearing's channels over all records.
fn reach(records: &[Trace], b: &BearingChannels) -> f64 {
    records
        .iter()
        .flat_map(|r| {
            [&b.0, &b.1]
                .into_iter()
                .filter_map(|l| r.channel(l))
                .flat_map(|v| v.iter().map(|x| (x * 1e6).abs()))
                .collect::<Vec<_>>()
        })
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max)
        .max(1e-6)
}

const Y_AREA: u32 = 84;

impl SignalsDraw {
    fn time_panel<DB: DrawingBackend>(
        &self,
        cell: &DrawingArea<DB, Shift>,
        r: &Trace,
        b: &BearingChannels,
        span: f64,
    ) -> Result<(), PlotError> {
        let (t0, t1) = (r.t[0], r.t[r.t.len() - 1]);
        let caption = format!("{}: {}, {}", r.title, b.0, b.1);
        let mut chart = builder(cell, Some(&caption), Y_AREA)
            .build_cartesian_2d(t0..t1.max(t0 + 1e-9), -span..span)?;
        mesh(
            &mut chart,
            TIME_LABEL,
            DISPLACEMENT_LABEL,
            Some(&|v: &f64| number(*v)),
            Some(&|v: &f64| number(*v)),
        )?;
        for (k, l) in [&b.0, &b.1].into_iter().enumerate() {
            let Some(v) = r.channel(l) else { continue };
            chart.draw_series(LineSeries::new(
                r.t.iter().copied().zip(v.iter().map(|x| x * 1e6)),
                colour(k).stroke_width(2),
            ))?;
        }
        Ok(())
    }

    fn orbit_panel<DB: DrawingBackend>(
        &self,
        cell: &DrawingArea<DB, Shift>,
        r: &Trace,
        b: &BearingChannels,
        span: f64,
    ) -> Result<(), PlotError> {
        // Equal scales: widen the horizontal range by the plotting area's aspect ratio.
        let (cw, ch) = cell.dim_in_pixel();
        let pw = (cw as f64 - Y_AREA as f64 - 36.0).max(10.0);
        let ph = (ch as f64 - 58.0 - 24.0 - CAPTION * 1.6).max(10.0);
        let (sy, sz) = if pw >= ph {
            (span * pw / ph, span)
        } else {
            (span, span * ph / pw)
        };
        let node: String = b.0.chars().skip_while(|c| !c.is_ascii_digit()).collect();
        let caption = format!("{}: orbit at node {node}", r.title);
        let mut chart =
            builder(cell, Some(&caption), Y_AREA).build_cartesian_2d(-sy..sy, -sz..sz)?;
        mesh(
            &mut chart,
            ORBIT_Y_LABEL,
            ORBIT_Z_LABEL,
            Some(&|v: &f64| number(*v)),
            Some(&|v: &f64| number(*v)),
        )?;
        let (Some(y), Some(z)) = (r.channel(&b.0), r.channel(&b.1)) else {
            return Ok(());
        };
        chart.draw_series(LineSeries::new(
            y.iter().zip(z.iter()).map(|(a, b)| (a * 1e6, b * 1e6)),
            lighter(colour(0), 0.25).stroke_width(2),
        ))?;
        if let (Some(ys), Some(zs)) = (r.steady_channel(&b.0), r.steady_channel(&b.1)) {
            chart.draw_series(LineSeries::new(
                ys.iter().zip(zs.iter()).map(|(a, b)| (a * 1e6, b * 1e6)),
                STEADY.stroke_width(3),
            ))?;
        }
        chart.draw_series(std::iter::once(Circle::new(
            (y[0] * 1e6, z[0] * 1e6),
            6,
            colour(1).filled(),
        )))?;
        Ok(())
    }
}

impl Draw for SignalsDraw {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let items: Vec<(Mark, String)> = if self.orbit {
            let mut v = vec![(
                Mark::Line(lighter(colour(0), 0.25), 2),
                "orbit (with noise)".to_string(),
            )];
            if self.records.iter().any(|r| !r.steady.is_empty()) {
                v.push((
                    Mark::Line(STEADY, 3),
                    "unbalance response alone (no noise)".into(),
                ));
            }
            v.push((Mark::Dot(colour(1)), "first sample".into()));
            v
        } else {
            vec![
                (Mark::Line(colour(0), 2), "y".into()),
                (Mark::Line(colour(1), 2), "z".into()),
            ]
        };
        let area = key(area, &items)?;
        let cells = area.split_evenly((self.bearings.len(), self.records.len()));
        for (i, b) in self.bearings.iter().enumerate() {
            let span = reach(&self.records, b) * 1.1;
            for (j, r) in self.records.iter().enumerate() {
                let cell = &cells[i * self.records.len() + j];
                if self.orbit {
                    self.orbit_panel(cell, r, b, span)?;
                } else {
                    self.time_panel(cell, r, b, span)?;
                }
            }
        }
        Ok(())
    }
}
