//! The scatter of the per-period residuals of the three rows, the weights of the fits.

use nalgebra::Complex;
use serde::{Deserialize, Serialize};

use super::c;
use super::line_model::LineModel;
use super::spectra::AxisSpectra;

/// Variances of the mean plant, controller and amplifier residuals per row and line.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LineNoise {
    /// Plant rows: `[axis][line]`.
    pub plant: Vec<Vec<f64>>,
    /// Controller rows: `[axis][line]`.
    pub controller: Vec<Vec<f64>>,
    /// Amplifier rows: `[axis][line]` (empty without currents).
    pub amplifier: Vec<Vec<f64>>,
    /// Number of periods the variances are for.
    pub periods: usize,
}

/// The per-period residuals of the three rows at nominal parameters.
struct Rows<'a> {
    model: &'a LineModel,
    s: &'a AxisSpectra,
}

impl Rows<'_> {
    fn plant(&self, p: usize, b: usize, l: usize) -> Complex<f64> {
        let m = self.model;
        let na = m.axes.len();
        let y: Complex<f64> = (0..na).map(|k| m.dbb(l, b, k) * self.s.x[p][k][l]).sum();
        y - self.s.x[p][b][l] * m.kz[b] - self.s.cmd[p][b][l] * m.g[b]
    }

    fn controller(&self, p: usize, b: usize, l: usize) -> Complex<f64> {
        self.s.u[p][b][l] - c(self.model.controller[l][b]) * self.model.ks[b] * self.s.x[p][b][l]
    }

    /// The sampled current against the sampled command: `I = kp (U + D)`.
    fn amplifier(&self, p: usize, b: usize, l: usize) -> Complex<f64> {
        match &self.s.current {
            Some(i) => i[p][b][l] - (self.s.u[p][b][l] + self.s.d[p][b][l]) * self.model.kp[b],
            None => Complex::new(0.0, 0.0),
        }
    }

    /// Variance of the mean over `periods` of a per-period residual, from the record's scatter.
    fn variance(&self, f: &dyn Fn(usize) -> Complex<f64>, periods: usize, floor: f64) -> f64 {
        let np = self.s.periods();
        let e: Vec<Complex<f64>> = (0..np).map(f).collect();
        let mean = e.iter().sum::<Complex<f64>>() / np.max(1) as f64;
        let v = e.iter().map(|z| (z - mean).norm_sqr()).sum::<f64>() / (np.max(2) - 1) as f64;
        (v / periods.max(1) as f64).max(floor)
    }
}

/// The residual scatter of a record, scaled to the variance of a mean over `periods` periods.
pub fn line_noise(model: &LineModel, s: &AxisSpectra, periods: usize) -> LineNoise {
    let rows = Rows { model, s };
    let na = model.axes.len();
    let nl = model.omega.len();
    let grid = |f: &dyn Fn(usize, usize, usize) -> Complex<f64>,
                scale: &dyn Fn(usize, usize) -> f64|
     -> Vec<Vec<f64>> {
        (0..na)
            .map(|b| {
                (0..nl)
                    .map(|l| {
                        rows.variance(
                            &|p| f(p, b, l),
                            periods,
                            1e-24 * scale(b, l).max(f64::MIN_POSITIVE),
                        )
                    })
                    .collect()
            })
            .collect()
    };
    let mean_sq = |v: &[Vec<Vec<Complex<f64>>>], b: usize, l: usize| {
        v.iter().map(|p| p[b][l].norm_sqr()).sum::<f64>() / v.len().max(1) as f64
    };
    let plant = grid(&|p, b, l| rows.plant(p, b, l), &|b, l| {
        mean_sq(&s.cmd, b, l) * model.g[b].powi(2)
    });
    let controller = grid(&|p, b, l| rows.controller(p, b, l), &|b, l| {
        mean_sq(&s.u, b, l)
    });
    let amplifier = if s.current.is_some() {
        // The amplifier relation holds exactly in the model; the floor (1e-12 of the current's
        // power) keeps its weights finite.
        (0..na)
            .map(|b| {
                (0..nl)
                    .map(|l| {
                        let p = mean_sq(&s.cmd, b, l) * model.kp[b].powi(2);
                        rows.variance(
                            &|q| rows.amplifier(q, b, l),
                            periods,
                            1e-12 * p.max(f64::MIN_POSITIVE),
                        )
                    })
                    .collect()
            })
            .collect()
    } else {
        Vec::new()
    };
    LineNoise {
        plant,
        controller,
        amplifier,
        periods,
    }
}
