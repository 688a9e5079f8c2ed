//! Unbalance response against speed: amplitude (log scale) and phase at the bearing axes.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::backend::{Draw, render};
use super::style::{
    Mark, OPERATING, builder, colour, dashed, key, lighter, log_tick, mesh, number,
};
use super::{Figure, PlotError};
use ambfdi::analysis::UnbalanceSweep;

/// Axis label: amplitude, 0-peak.
pub const AMPLITUDE_LABEL: &str = "Amplitude (\u{b5}m 0-pk)";
/// Axis label: amplitude, peak-to-peak.
pub const AMPLITUDE_PK_PK_LABEL: &str = "Amplitude (\u{b5}m pk-pk)";
/// Axis label: phase.
pub const PHASE_LABEL: &str = "Phase (degrees)";

/// How a vibration amplitude is given: 0-peak (the amplitude of the sinusoid) or peak-to-peak
/// (twice it, as a proximity probe's pk-pk reading).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Amplitude {
    /// 0-peak.
    #[default]
    ZeroPeak,
    /// Peak-to-peak.
    PeakPeak,
}

impl Amplitude {
    /// The factor from 0-peak.
    pub fn factor(self) -> f64 {
        match self {
            Amplitude::ZeroPeak => 1.0,
            Amplitude::PeakPeak => 2.0,
        }
    }

    /// `0-pk` or `pk-pk`.
    pub fn name(self) -> &'static str {
        match self {
            Amplitude::ZeroPeak => "0-pk",
            Amplitude::PeakPeak => "pk-pk",
        }
    }

    /// The amplitude axis label in um.
    pub fn label(self) -> &'static str {
        match self {
            Amplitude::ZeroPeak => AMPLITUDE_LABEL,
            Amplitude::PeakPeak => AMPLITUDE_PK_PK_LABEL,
        }
    }
}
/// Axis label: speed.
pub const SPEED_LABEL: &str = "Speed (rpm)";

struct Curve {
    label: String,
    colour: RGBColor,
    width: u32,
    dashed: bool,
    amplitude_um: Vec<f64>,
    phase_deg: Vec<f64>,
}

struct UnbalanceDraw {
    amplitude: Amplitude,
    speeds: Vec<f64>,
    curves: Vec<Curve>,
    operating_rpm: f64,
    amp_range: (f64, f64),
    phase_range: (f64, f64),
}

/// The unbalance response of a sweep whose states are displacements (m), shown in um 0-pk or
/// pk-pk (`unbalance.svg`, `unbalance.png`). Curves of one node share a colour; z is dashed.
///
/// # Errors
/// [`PlotError::Data`] for an empty sweep or one without a positive amplitude.
pub fn unbalance_figure(
    s: &UnbalanceSweep,
    operating_rpm: f64,
    amplitude: Amplitude,
) -> Result<Figure, PlotError> {
    if s.speeds_rpm.is_empty() || s.labels.is_empty() {
        return Err(PlotError::Data("unbalance response: empty sweep".into()));
    }
    let mut nodes: Vec<String> = Vec::new();
    let mut curves = Vec::new();
    for (j, label) in s.labels.iter().enumerate() {
        let node: String = label.chars().skip_while(|c| !c.is_ascii_digit()).collect();
        let k = nodes.iter().position(|n| *n == node).unwrap_or_else(|| {
            nodes.push(node.clone());
            nodes.len() - 1
        });
        // The first bearing's curves are drawn wide and pale beneath the others, so that
        // coinciding curves (a symmetric rotor) stay visible.
        let (c, width) = if k == 0 {
            (lighter(colour(0), 0.45), 8)
        } else {
            (colour(k), 3)
        };
        curves.push(Curve {
            label: label.clone(),
            colour: c,
            width,
            dashed: label.starts_with('z'),
            amplitude_um: s
                .amplitude
                .iter()
                .map(|r| r[j] * 1e6 * amplitude.factor())
                .collect(),
            phase_deg: unwrap_degrees(&s.phase_deg.iter().map(|r| r[j]).collect::<Vec<_>>()),
        });
    }
    let positive = curves
        .iter()
        .flat_map(|c| c.amplitude_um.iter().copied())
        .filter(|v| *v > 0.0 && v.is_finite());
    let (lo, hi) = positive.fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if hi <= 0.0 || hi.is_nan() {
        return Err(PlotError::Data(
            "unbalance response: no positive amplitude".into(),
        ));
    }
    let amp_range = (
        10f64.powf((lo.log10()).floor()).max(hi * 1e-6),
        10f64.powf((hi * 1.5).log10().ceil()),
    );
    let (p0, p1) = curves
        .iter()
        .flat_map(|c| c.phase_deg.iter().copied())
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    let phase_range = if p0.is_finite() {
        (
            (p0 / 90.0).floor() * 90.0 - 10.0,
            (p1 / 90.0).ceil() * 90.0 + 10.0,
        )
    } else {
        (-180.0, 180.0)
    };
    let d = UnbalanceDraw {
        amplitude,
        speeds: s.speeds_rpm.clone(),
        curves,
        operating_rpm,
        amp_range,
        phase_range,
    };
    render(
        "unbalance",
        "Unbalance response at the bearings",
        &[SPEED_LABEL, amplitude.label(), PHASE_LABEL],
        &d,
    )
}

/// A phase curve made continuous: multiples of 360 degrees added where it wraps.
fn unwrap_degrees(p: &[f64]) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::with_capacity(p.len());
    for &v in p {
        match out.last() {
            Some(&last) if v.is_finite() && last.is_finite() => {
                out.push(v + 360.0 * ((last - v) / 360.0).round());
            }
            _ => out.push(v),
        }
    }
    out
}

impl Draw for UnbalanceDraw {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let mut items: Vec<(Mark, String)> = self
            .curves
            .iter()
            .map(|c| {
                let m = if c.dashed {
                    Mark::Dashed(c.colour, c.width.min(6))
                } else {
                    Mark::Line(c.colour, c.width.min(6))
                };
                (m, c.label.clone())
            })
            .collect();
        items.push((
            Mark::Dashed(OPERATING, 3),
            format!("operating speed {} rpm", number(self.operating_rpm)),
        ));
        let area = key(area, &items)?;
        let h = area.dim_in_pixel().1 as i32;
        let (top, bottom) = area.split_vertically(h * 56 / 100);
        let x0 = self
            .speeds
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
            .min(0.0);
        let x1 = self.speeds.iter().copied().fold(0.0, f64::max).max(1.0);
        let (a0, a1) = self.amp_range;
        let caption = format!("Amplitude of the displacement ({})", self.amplitude.name());
        let mut amp =
            builder(&top, Some(&caption), 84).build_cartesian_2d(x0..x1, (a0..a1).log_scale())?;
        mesh(
            &mut amp,
            SPEED_LABEL,
            self.amplitude.label(),
            Some(&|v: &f64| number(*v)),
            Some(&|v: &f64| log_tick(*v)),
        )?;
        for c in &self.curves {
            let pts: Vec<(f64, f64)> = self
                .speeds
                .iter()
                .copied()
                .zip(c.amplitude_um.iter().copied())
                .filter(|(_, a)| *a > 0.0)
                .collect();
            let style = c.colour.stroke_width(c.width);
            if c.dashed {
                amp.draw_series(DashedLineSeries::new(pts, 12, 8, style))?;
            } else {
                amp.draw_series(LineSeries::new(pts, style))?;
            }
        }
        amp.draw_series(dashed(
            (self.operating_rpm, a0),
            (self.operating_rpm, a1),
            OPERATING,
            3,
        ))?;
        let (p0, p1) = self.phase_range;
        let mut ph = builder(
            &bottom,
            Some("Phase against the unbalance force at phase 0 (+y at t = 0), unwrapped"),
            84,
        )
        .build_cartesian_2d(x0..x1, p0..p1)?;
        mesh(
            &mut ph,
            SPEED_LABEL,
            PHASE_LABEL,
            Some(&|v: &f64| number(*v)),
            Some(&|v: &f64| number(*v)),
        )?;
        for c in &self.curves {
            let pts: Vec<(f64, f64)> = self
                .speeds
                .iter()
                .copied()
                .zip(c.phase_deg.iter().copied())
                .collect();
            let style = c.colour.stroke_width(c.width);
            if c.dashed {
                ph.draw_series(DashedLineSeries::new(pts, 12, 8, style))?;
            } else {
                ph.draw_series(LineSeries::new(pts, style))?;
            }
        }
        ph.draw_series(dashed(
            (self.operating_rpm, p0),
            (self.operating_rpm, p1),
            OPERATING,
            3,
        ))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phase_is_made_continuous() {
        let u = unwrap_degrees(&[170.0, 178.0, -178.0, -170.0]);
        assert_eq!(u, vec![170.0, 178.0, 182.0, 190.0]);
    }
}
