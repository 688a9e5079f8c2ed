//! A Campbell diagram read as a rotordynamicist reads it: the modes followed across speeds as
//! tracks (eigenvalue continuity within a whirl direction), their crossings with the running-speed
//! orders (1x, 2x: the critical speeds), and the separation margin of each crossing from an
//! operating band, with the margin API 617 asks for at the mode's amplification factor.

use serde::{Deserialize, Serialize};

use super::{CampbellResult, Mode, Whirl};

/// A mode at one speed of its track.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackPoint {
    /// Speed (rpm).
    pub speed_rpm: f64,
    /// Damped natural frequency Im(lambda)/2 pi (Hz).
    pub frequency_hz: f64,
    /// Damping ratio -Re(lambda)/|lambda|.
    pub damping_ratio: f64,
    /// Logarithmic decrement (see [`Mode::log_decrement`]).
    pub log_decrement: f64,
    /// The eigenvalue `[re, im]` (1/s, rad/s).
    pub eigenvalue: [f64; 2],
}

/// One mode followed across speeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModeTrack {
    /// Whirl direction (the same at every speed of the track).
    pub whirl: Whirl,
    /// The mode at consecutive speeds, by increasing speed.
    pub points: Vec<TrackPoint>,
}

/// Largest relative change of an eigenvalue from its prediction for a mode to continue a track.
const MATCH_TOLERANCE: f64 = 0.3;

fn point(speed_rpm: f64, m: &Mode) -> TrackPoint {
    TrackPoint {
        speed_rpm,
        frequency_hz: m.damped_frequency_hz,
        damping_ratio: m.damping_ratio,
        log_decrement: m.log_decrement(),
        eigenvalue: m.eigenvalue,
    }
}

/// The eigenvalue a track predicts at `speed`: linear extrapolation from its last two points.
fn predicted(t: &ModeTrack, speed: f64) -> [f64; 2] {
    let n = t.points.len();
    let last = t.points[n - 1];
    if n < 2 {
        return last.eigenvalue;
    }
    let prev = t.points[n - 2];
    let ds = last.speed_rpm - prev.speed_rpm;
    if ds.abs() < 1e-12 {
        return last.eigenvalue;
    }
    let r = (speed - last.speed_rpm) / ds;
    [
        last.eigenvalue[0] + r * (last.eigenvalue[0] - prev.eigenvalue[0]),
        last.eigenvalue[1] + r * (last.eigenvalue[1] - prev.eigenvalue[1]),
    ]
}

/// Follow the modes `keep` accepts across the speeds of a Campbell diagram (taken in increasing
/// speed): at each speed, every track that reached the previous speed is continued by the mode of
/// its whirl direction nearest to the eigenvalue it predicts (linear extrapolation; greedy, nearest
/// pairs first, within 30 % of the eigenvalue's size); modes left over start tracks. Tracks are
/// ordered by their frequency at their first speed.
pub fn track_modes(c: &CampbellResult, keep: &dyn Fn(&Mode) -> bool) -> Vec<ModeTrack> {
    let mut order: Vec<usize> = (0..c.points.len()).collect();
    order.sort_by(|&a, &b| c.points[a].speed_rpm.total_cmp(&c.points[b].speed_rpm));
    let mut tracks: Vec<ModeTrack> = Vec::new();
    // The tracks that reached the previous speed.
    let mut open: Vec<usize> = Vec::new();
    for &i in &order {
        let p = &c.points[i];
        let modes: Vec<&Mode> = p.modes.iter().filter(|m| keep(m)).collect();
        let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
        for &t in &open {
            let pred = predicted(&tracks[t], p.speed_rpm);
            let size = (pred[0].hypot(pred[1])).max(1.0);
            for (j, m) in modes.iter().enumerate() {
                if m.whirl != tracks[t].whirl {
                    continue;
                }
                let d = (m.eigenvalue[0] - pred[0]).hypot(m.eigenvalue[1] - pred[1]) / size;
                if d <= MATCH_TOLERANCE {
                    pairs.push((d, t, j));
                }
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        let mut used_track = vec![false; tracks.len()];
        let mut used_mode = vec![false; modes.len()];
        let mut next_open = Vec::new();
        for (_, t, j) in pairs {
            if used_track[t] || used_mode[j] {
                continue;
            }
            used_track[t] = true;
            used_mode[j] = true;
            tracks[t].points.push(point(p.speed_rpm, modes[j]));
            next_open.push(t);
        }
        for (m, _) in modes.iter().zip(&used_mode).filter(|(_, used)| !**used) {
            tracks.push(ModeTrack {
                whirl: m.whirl,
                points: vec![point(p.speed_rpm, m)],
            });
            next_open.push(tracks.len() - 1);
        }
        open = next_open;
    }
    tracks.sort_by(|a, b| {
        a.points[0]
            .frequency_hz
            .total_cmp(&b.points[0].frequency_hz)
    });
    tracks
}

/// A crossing of a mode track with an order of the running speed (`f = order * rpm / 60`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Crossing {
    /// Index of the track in the list given to [`crossings`].
    pub track: usize,
    /// The order (1 for 1x, 2 for 2x).
    pub order: f64,
    /// Speed of the crossing (rpm): a critical speed of that order.
    pub speed_rpm: f64,
    /// Frequency there (Hz).
    pub frequency_hz: f64,
    /// The mode's damping ratio there.
    pub damping_ratio: f64,
    /// The mode's whirl.
    pub whirl: Whirl,
}

/// Every crossing of the tracks with the lines `f = order * rpm / 60` of the given orders, by
/// linear interpolation between the speeds of a track; sorted by speed.
pub fn crossings(tracks: &[ModeTrack], orders: &[f64]) -> Vec<Crossing> {
    let mut out = Vec::new();
    for (ti, t) in tracks.iter().enumerate() {
        for &order in orders {
            let g = |p: &TrackPoint| p.frequency_hz - order * p.speed_rpm / 60.0;
            for w in t.points.windows(2) {
                let (a, b) = (&w[0], &w[1]);
                let (ga, gb) = (g(a), g(b));
                let crosses = (ga > 0.0 && gb <= 0.0) || (ga < 0.0 && gb >= 0.0);
                if !crosses {
                    continue;
                }
                let r = ga / (ga - gb);
                let speed = a.speed_rpm + r * (b.speed_rpm - a.speed_rpm);
                out.push(Crossing {
                    track: ti,
                    order,
                    speed_rpm: speed,
                    frequency_hz: order * speed / 60.0,
                    damping_ratio: a.damping_ratio + r * (b.damping_ratio - a.damping_ratio),
                    whirl: t.whirl,
                });
            }
        }
    }
    out.sort_by(|a, b| a.speed_rpm.total_cmp(&b.speed_rpm));
    out
}

/// The separation of a critical speed from an operating band.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SeparationMargin {
    /// The crossing.
    pub crossing: Crossing,
    /// Amplification factor `1 / (2 zeta)` of the mode at the crossing (the half-power estimate
    /// of a single-degree-of-freedom resonance).
    pub amplification_factor: f64,
    /// Distance to the nearer edge of the band, % of that edge (0 inside the band).
    pub margin_percent: f64,
    /// The crossing lies inside the band.
    pub inside_band: bool,
    /// The margin API 617 requires at this amplification factor (%): none below AF 2.5
    /// (critically damped); `17 (1 - 1/(AF - 1.5))` below the band; `10 + 17 (1 - 1/(AF - 1.5))`,
    /// at most 26, above it.
    pub required_percent: Option<f64>,
}

impl SeparationMargin {
    /// The margin is at least the required one (or none is required).
    pub fn meets_requirement(&self) -> bool {
        match self.required_percent {
            None => true,
            Some(r) => !self.inside_band && self.margin_percent >= r,
        }
    }
}

/// The separation margin of a crossing from the band `[low, high]` (rpm).
pub fn separation_margin(c: &Crossing, band_rpm: [f64; 2]) -> SeparationMargin {
    let [lo, hi] = band_rpm;
    let n = c.speed_rpm;
    let (margin, inside, below) = if n < lo {
        (100.0 * (lo - n) / lo, false, true)
    } else if n > hi {
        (100.0 * (n - hi) / hi, false, false)
    } else {
        (0.0, true, n < 0.5 * (lo + hi))
    };
    let af = if c.damping_ratio > 0.0 {
        1.0 / (2.0 * c.damping_ratio)
    } else {
        f64::INFINITY
    };
    let required = if af < 2.5 {
        None
    } else {
        let base = 17.0 * (1.0 - 1.0 / (af - 1.5));
        Some(if below { base } else { (10.0 + base).min(26.0) })
    };
    SeparationMargin {
        crossing: *c,
        amplification_factor: af,
        margin_percent: margin,
        inside_band: inside,
        required_percent: required,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::CampbellPoint;
    use std::f64::consts::PI;

    fn mode(f_hz: f64, zeta: f64, whirl: Whirl) -> Mode {
        let wd = 2.0 * PI * f_hz;
        let wn = wd / (1.0 - zeta * zeta).sqrt();
        Mode {
            natural_frequency_hz: wn / (2.0 * PI),
            damped_frequency_hz: f_hz,
            damping_ratio: zeta,
            whirl,
            eigenvalue: [-zeta * wn, wd],
            mechanical_fraction: 1.0,
            shape: None,
        }
    }

    /// A forward mode rising and a backward mode falling through it, and a second forward mode
    /// just above the first: three tracks, each keeping its own mode.
    fn diagram() -> CampbellResult {
        let points = (0..=30)
            .map(|i| {
                let n = 100.0 * i as f64;
                let mut modes = vec![
                    mode(20.0 + 0.002 * n, 0.05, Whirl::Forward),
                    mode(26.0 - 0.002 * n, 0.05, Whirl::Backward),
                    mode(40.0 + 0.001 * n, 0.2, Whirl::Forward),
                ];
                modes.sort_by(|a, b| a.damped_frequency_hz.total_cmp(&b.damped_frequency_hz));
                CampbellPoint {
                    speed_rpm: n,
                    stable: true,
                    max_real_part: -1.0,
                    modes,
                }
            })
            .collect();
        CampbellResult { points }
    }

    #[test]
    fn tracks_follow_each_mode_through_a_crossing() {
        let t = track_modes(&diagram(), &|_| true);
        assert_eq!(t.len(), 3);
        assert!(t.iter().all(|t| t.points.len() == 31));
        assert_eq!(t[0].whirl, Whirl::Forward);
        assert!((t[0].points[30].frequency_hz - 26.0).abs() < 1e-9);
        assert_eq!(t[1].whirl, Whirl::Backward);
        assert!((t[1].points[30].frequency_hz - 20.0).abs() < 1e-9);
        let only_forward = track_modes(&diagram(), &|m| m.whirl == Whirl::Forward);
        assert_eq!(only_forward.len(), 2);
    }

    #[test]
    fn crossings_with_1x_and_2x_are_where_the_lines_meet() {
        let t = track_modes(&diagram(), &|_| true);
        let c = crossings(&t, &[1.0, 2.0]);
        // 20 + 0.002 N = N / 60 at N = 20 / (1/60 - 0.002).
        let forward_1x = 20.0 / (1.0 / 60.0 - 0.002);
        let hit = c
            .iter()
            .find(|c| c.track == 0 && c.order == 1.0)
            .expect("the forward mode crosses 1x");
        assert!((hit.speed_rpm - forward_1x).abs() < 1e-6, "{hit:?}");
        assert!((hit.frequency_hz - forward_1x / 60.0).abs() < 1e-6);
        // 2x meets the backward mode at 26 - 0.002 N = N / 30.
        let backward_2x = 26.0 / (1.0 / 30.0 + 0.002);
        assert!(
            c.iter().any(|c| c.track == 1
                && c.order == 2.0
                && (c.speed_rpm - backward_2x).abs() < 1e-6)
        );
        assert!(c.windows(2).all(|w| w[0].speed_rpm <= w[1].speed_rpm));
    }

    #[test]
    fn separation_margins_follow_api_617() {
        let c = Crossing {
            track: 0,
            order: 1.0,
            speed_rpm: 2000.0,
            frequency_hz: 2000.0 / 60.0,
            damping_ratio: 0.05,
            whirl: Whirl::Forward,
        };
        let m = separation_margin(&c, [2700.0, 3300.0]);
        assert!((m.amplification_factor - 10.0).abs() < 1e-12);
        assert!((m.margin_percent - 100.0 * 700.0 / 2700.0).abs() < 1e-9);
        // Below the band: 17 (1 - 1/8.5) = 15 %.
        assert!((m.required_percent.unwrap() - 15.0).abs() < 1e-9);
        assert!(m.meets_requirement());
        let above = separation_margin(
            &Crossing {
                speed_rpm: 3600.0,
                ..c
            },
            [2700.0, 3300.0],
        );
        assert!((above.required_percent.unwrap() - 25.0).abs() < 1e-9);
        assert!(!above.meets_requirement());
        let damped = separation_margin(
            &Crossing {
                damping_ratio: 0.5,
                speed_rpm: 3000.0,
                ..c
            },
            [2700.0, 3300.0],
        );
        assert!(damped.inside_band && damped.required_percent.is_none());
        assert!(damped.meets_requirement());
    }
}
