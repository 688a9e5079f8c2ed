//! The fits of the plant, controller and amplifier rows of every axis, and the bias, amplifier
//! and sensor hypotheses of the plant rows.

use nalgebra::{Complex, DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::c;
use super::line_model::LineModel;
use super::noise::{LineNoise, line_noise};
use super::spectra::AxisSpectra;
use crate::bearing::AxisId;
use crate::residual::ResidualError;

/// A fitted parameter with its standard deviation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Value (SI).
    pub value: f64,
    /// Standard deviation from the whitened residuals.
    pub sd: f64,
}

/// Results of the active residuals for one axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AxisFit {
    /// The axis.
    pub axis: AxisId,
    /// Whether the plant row used the measured coil current (`D X - kz X = ki i`) rather than the
    /// command (`D X - kz X = ki kp (u + Z d)`).
    pub current_measured: bool,
    /// Whitened chi-square per complex line of the plant row at nominal parameters.
    pub plant_chi2: f64,
    /// The same for the controller row `U = C(jw) ks X`.
    pub controller_chi2: f64,
    /// The same for the amplifier row `I = kp (U + Z D)` (current measured only).
    pub amplifier_chi2: Option<f64>,
    /// Sensor gain from the controller row (V/m).
    pub ks: Estimate,
    /// Amplifier gain from the amplifier row (A/V; current measured only).
    pub kp: Option<Estimate>,
    /// Free two-parameter fit of the plant row: kz (N/m).
    pub kz: Estimate,
    /// Free two-parameter fit of the plant row: the input gain (ki in N/A with the current, ki kp in
    /// N/V with the command).
    pub gain: Estimate,
    /// Bias-current hypothesis (kz and ki scale as r^2 and r): the bias current (A).
    pub bias_current: Estimate,
    /// Amplifier-gain hypothesis of the plant row (command form only; kz nominal): kp (A/V).
    pub amplifier_gain_plant: Option<Estimate>,
    /// Sensor hypothesis in the plant rows (the measured displacement scaled by ks'/ks): ks (V/m).
    pub sensor_gain_plant: Estimate,
    /// Total whitened chi-square (every plant row) of the healthy, bias, amplifier and sensor
    /// hypotheses (the amplifier entry equals the healthy one when the current is measured).
    pub chi2_hypotheses: [f64; 4],
}

/// Weighted least squares of complex data `y ~ sum_j theta_j a_j` for real theta (2 or fewer
/// regressors): returns theta and its standard deviations.
fn wls(y: &[Complex<f64>], a: &[Vec<Complex<f64>>], w: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let k = a.len();
    let mut n: DMatrix<f64> = DMatrix::zeros(k, k);
    let mut r: DVector<f64> = DVector::zeros(k);
    for l in 0..y.len() {
        for i in 0..k {
            r[i] += w[l] * (a[i][l].conj() * y[l]).re;
            for j in 0..k {
                n[(i, j)] += w[l] * (a[i][l].conj() * a[j][l]).re;
            }
        }
    }
    match n.clone().try_inverse() {
        Some(inv) => {
            let th = &inv * r;
            // Fisher information of real parameters from complex data: 2 A^H W A.
            let sd: Vec<f64> = (0..k)
                .map(|i| (inv[(i, i)] / 2.0).max(0.0).sqrt())
                .collect();
            (th.iter().copied().collect(), sd)
        }
        None => (vec![f64::NAN; k], vec![f64::NAN; k]),
    }
}

/// Fit every axis's plant, controller and (with currents) amplifier rows to a record's spectra;
/// `noise` whitens with given variances (e.g. for model-computed spectra of one period).
///
/// # Errors
/// [`ResidualError::TooFewPeriods`] for fewer than 3 periods without given noise.
pub fn fit_axes(
    model: &LineModel,
    s: &AxisSpectra,
    noise: Option<&LineNoise>,
) -> Result<Vec<AxisFit>, ResidualError> {
    let np = s.periods();
    if np < 3 && noise.is_none() {
        return Err(ResidualError::TooFewPeriods { periods: np });
    }
    let own;
    let noise = match noise {
        Some(n) => n,
        None => {
            own = line_noise(model, s, np);
            &own
        }
    };
    let rows = MeanRows {
        model,
        s,
        noise,
        nl: model.omega.len(),
    };
    let na = model.axes.len();
    let current = s.current.is_some();
    // Amplifier rows first: with the coil current measured, kp is known and the plant rows hold ki.
    let kp_fit: Vec<Option<(Estimate, f64)>> = (0..na).map(|a| rows.amplifier_row(a)).collect();
    let nominal = NominalPlant::new(&rows, &kp_fit);
    let mut out = Vec::new();
    for (a, kp_fit) in kp_fit.iter().enumerate() {
        let (ks, controller_chi2) = rows.controller_row(a);
        let (kp, amplifier_chi2) = match *kp_fit {
            Some((e, chi)) => (Some(e), Some(chi)),
            None => (None, None),
        };
        // Free fit of the plant row a: y = kz X + gain input.
        let plant = PlantRow::new(&rows, a);
        let (th, sd) = wls(&plant.y, &[plant.x.clone(), plant.input.clone()], &plant.w);
        let kz = Estimate {
            value: th[0],
            sd: sd[0],
        };
        let kp_scale = kp.map(|k| k.value).unwrap_or(1.0);
        let gain = Estimate {
            value: th[1] / kp_scale,
            sd: sd[1] / kp_scale.abs(),
        };
        let (bias_current, chi_b) = bias_hypothesis(&rows, &nominal, a, th[1]);
        let (amplifier_gain_plant, chi_a) = if current {
            (None, nominal.total)
        } else {
            let (e, chi) = amplifier_hypothesis(&rows, &nominal, &plant, a);
            (Some(e), chi)
        };
        let (sensor_gain_plant, chi_s) = sensor_hypothesis(&rows, &nominal, a);
        out.push(AxisFit {
            axis: model.axes[a],
            current_measured: current,
            plant_chi2: nominal.rows[a] / rows.nl as f64,
            controller_chi2,
            amplifier_chi2,
            ks,
            kp,
            kz,
            gain,
            bias_current,
            amplifier_gain_plant,
            sensor_gain_plant,
            chi2_hypotheses: [nominal.total, chi_b, chi_a, chi_s],
        });
    }
    Ok(out)
}

/// The mean over periods of a per-period spectrum `v[p][axis][line]`.
fn period_mean(v: &[Vec<Vec<Complex<f64>>>], a: usize, l: usize) -> Complex<f64> {
    v.iter().map(|p| p[a][l]).sum::<Complex<f64>>() / v.len().max(1) as f64
}

/// The three rows on the period means of a record's spectra, whitened by `noise`.
struct MeanRows<'a> {
    model: &'a LineModel,
    s: &'a AxisSpectra,
    noise: &'a LineNoise,
    /// Number of lines.
    nl: usize,
}

impl MeanRows<'_> {
    /// Mean displacement.
    fn x(&self, a: usize, l: usize) -> Complex<f64> {
        period_mean(&self.s.x, a, l)
    }

    /// Mean total command `u + Z d`, the plant row's input.
    fn input(&self, a: usize, l: usize) -> Complex<f64> {
        period_mean(&self.s.cmd, a, l)
    }

    /// Mean controller output.
    fn u(&self, a: usize, l: usize) -> Complex<f64> {
        period_mean(&self.s.u, a, l)
    }

    /// The plant row's left-hand side `sum_k D_bk X_k`.
    fn y(&self, b: usize, l: usize) -> Complex<f64> {
        (0..self.model.axes.len())
            .map(|k| self.model.dbb(l, b, k) * self.x(k, l))
            .sum()
    }

    /// Whitened chi-square of plant row b at stiffness kz and input gain g.
    fn plant_chi2(&self, b: usize, kz: f64, g: f64) -> f64 {
        (0..self.nl)
            .map(|l| {
                (self.y(b, l) - self.x(b, l) * kz - self.input(b, l) * g).norm_sqr()
                    / self.noise.plant[b][l]
            })
            .sum::<f64>()
    }

    /// Amplifier row `I = kp (U + D)` of axis a (coil current measured): kp and the whitened
    /// chi-square per line at nominal kp.
    fn amplifier_row(&self, a: usize) -> Option<(Estimate, f64)> {
        let i = self.s.current.as_ref()?;
        let nl = self.nl;
        let wa: Vec<f64> = self.noise.amplifier[a].iter().map(|v| 1.0 / v).collect();
        let cc: Vec<Complex<f64>> = (0..nl)
            .map(|l| self.u(a, l) + period_mean(&self.s.d, a, l))
            .collect();
        let ii: Vec<Complex<f64>> = (0..nl).map(|l| period_mean(i, a, l)).collect();
        let (th, sd) = wls(&ii, std::slice::from_ref(&cc), &wa);
        let chi = (0..nl)
            .map(|l| (ii[l] - cc[l] * self.model.kp[a]).norm_sqr() * wa[l])
            .sum::<f64>()
            / nl as f64;
        Some((
            Estimate {
                value: th[0],
                sd: sd[0],
            },
            chi,
        ))
    }

    /// Controller row `U = ks C(jw) X` of axis a: ks and the whitened chi-square per line at
    /// nominal ks.
    fn controller_row(&self, a: usize) -> (Estimate, f64) {
        let (model, nl) = (self.model, self.nl);
        let wc: Vec<f64> = self.noise.controller[a].iter().map(|v| 1.0 / v).collect();
        let hx: Vec<Complex<f64>> = (0..nl)
            .map(|l| c(model.controller[l][a]) * self.x(a, l))
            .collect();
        let uu: Vec<Complex<f64>> = (0..nl).map(|l| self.u(a, l)).collect();
        let (th, sd) = wls(&uu, std::slice::from_ref(&hx), &wc);
        let ks = Estimate {
            value: th[0],
            sd: sd[0],
        };
        let chi = (0..nl)
            .map(|l| (uu[l] - hx[l] * model.ks[a]).norm_sqr() * wc[l])
            .sum::<f64>()
            / nl as f64;
        (ks, chi)
    }
}

/// The plant rows at nominal parameters: the input gains (ki kp with the command, ki times the
/// fitted kp with the current) and the chi-square of each row and of all.
struct NominalPlant {
    gain: Vec<f64>,
    rows: Vec<f64>,
    total: f64,
}

impl NominalPlant {
    fn new(rows: &MeanRows, kp_fit: &[Option<(Estimate, f64)>]) -> Self {
        let model = rows.model;
        let na = model.axes.len();
        let gain: Vec<f64> = (0..na)
            .map(|b| match &kp_fit[b] {
                Some((kp, _)) => model.ki[b] * kp.value,
                None => model.g[b],
            })
            .collect();
        let chi2: Vec<f64> = (0..na)
            .map(|b| rows.plant_chi2(b, model.kz[b], gain[b]))
            .collect();
        let total = chi2.iter().sum();
        NominalPlant {
            gain,
            rows: chi2,
            total,
        }
    }
}

/// Plant row a's data: left-hand side, displacement, input and whitening weights per line.
struct PlantRow {
    y: Vec<Complex<f64>>,
    x: Vec<Complex<f64>>,
    input: Vec<Complex<f64>>,
    w: Vec<f64>,
}

impl PlantRow {
    fn new(rows: &MeanRows, a: usize) -> Self {
        let nl = rows.nl;
        PlantRow {
            y: (0..nl).map(|l| rows.y(a, l)).collect(),
            x: (0..nl).map(|l| rows.x(a, l)).collect(),
            input: (0..nl).map(|l| rows.input(a, l)).collect(),
            w: rows.noise.plant[a].iter().map(|v| 1.0 / v).collect(),
        }
    }
}

/// Bias hypothesis of plant row a (kz0 r^2, gain0 r), by Newton on the exact cost from the free
/// fit's gain `free_gain`: the bias current and the total chi-square.
fn bias_hypothesis(
    rows: &MeanRows,
    nominal: &NominalPlant,
    a: usize,
    free_gain: f64,
) -> (Estimate, f64) {
    let model = rows.model;
    let f = |r: f64| rows.plant_chi2(a, model.kz[a] * r * r, nominal.gain[a] * r);
    let mut r = (free_gain / nominal.gain[a]).clamp(0.2, 5.0);
    if !r.is_finite() {
        r = 1.0;
    }
    for _ in 0..50 {
        let e = 1e-6 * r.abs().max(1e-3);
        let (f0, fp, fm) = (f(r), f(r + e), f(r - e));
        let d1 = (fp - fm) / (2.0 * e);
        let d2 = (fp - 2.0 * f0 + fm) / (e * e);
        if d2.is_nan() || d2 <= 0.0 {
            break;
        }
        let step = d1 / d2;
        r -= step;
        if step.abs() < 1e-12 * r.abs() {
            break;
        }
    }
    let e = 1e-5 * r.abs().max(1e-3);
    let curv = ((f(r + e) - 2.0 * f(r) + f(r - e)) / (e * e)).max(f64::MIN_POSITIVE);
    let chi_b = nominal.total - nominal.rows[a] + f(r);
    let bias_current = Estimate {
        value: model.ib[a] * r,
        // The negative log-likelihood of complex Gaussian residuals is the chi-square itself.
        sd: model.ib[a] * (1.0 / curv).sqrt(),
    };
    (bias_current, chi_b)
}

/// Amplifier hypothesis of plant row a (command form only; kz0, gain0 s): kp and the total
/// chi-square.
fn amplifier_hypothesis(
    rows: &MeanRows,
    nominal: &NominalPlant,
    plant: &PlantRow,
    a: usize,
) -> (Estimate, f64) {
    let model = rows.model;
    let target: Vec<Complex<f64>> = (0..rows.nl)
        .map(|l| plant.y[l] - plant.x[l] * model.kz[a])
        .collect();
    let reg: Vec<Complex<f64>> = plant.input.iter().map(|v| v * nominal.gain[a]).collect();
    let (th, sd) = wls(&target, &[reg], &plant.w);
    let chi =
        nominal.total - nominal.rows[a] + rows.plant_chi2(a, model.kz[a], nominal.gain[a] * th[0]);
    (
        Estimate {
            value: model.kp[a] * th[0],
            sd: model.kp[a].abs() * sd[0],
        },
        chi,
    )
}

/// Sensor hypothesis of axis a: `X_a(true) = q X_a(measured)` in every plant row, linear in q;
/// ks and the total chi-square.
fn sensor_hypothesis(rows: &MeanRows, nominal: &NominalPlant, a: usize) -> (Estimate, f64) {
    let model = rows.model;
    let na = model.axes.len();
    let mut targets = Vec::new();
    let mut slopes = Vec::new();
    let mut weights = Vec::new();
    for b in 0..na {
        for l in 0..rows.nl {
            let kzb = if b == a { model.kz[b] } else { 0.0 };
            let slope = model.dbb(l, b, a) * rows.x(a, l) - rows.x(a, l) * kzb;
            let rest: Complex<f64> = (0..na)
                .filter(|&k| k != a)
                .map(|k| model.dbb(l, b, k) * rows.x(k, l))
                .sum::<Complex<f64>>()
                - if b == a {
                    Complex::new(0.0, 0.0)
                } else {
                    rows.x(b, l) * model.kz[b]
                }
                - rows.input(b, l) * nominal.gain[b];
            targets.push(-rest);
            slopes.push(slope);
            weights.push(1.0 / rows.noise.plant[b][l]);
        }
    }
    let (th, sd) = wls(&targets, &[slopes.clone()], &weights);
    let q = th[0];
    let chi_s: f64 = (0..targets.len())
        .map(|i| (targets[i] - slopes[i] * q).norm_sqr() * weights[i])
        .sum();
    let sensor_gain_plant = Estimate {
        value: model.ks[a] / q,
        sd: model.ks[a] * sd[0] / (q * q),
    };
    (sensor_gain_plant, chi_s)
}

/// The whitened plant-row residuals `(D_bb X - kz X - g C) / sigma` at the model's parameters,
/// real and imaginary parts of every axis and line (the command form, `g = ki kp`): what model
/// updating minimises.
pub fn plant_residuals(model: &LineModel, s: &AxisSpectra, noise: &LineNoise) -> Vec<f64> {
    let rows = MeanRows {
        model,
        s,
        noise,
        nl: model.omega.len(),
    };
    let mut v = Vec::with_capacity(2 * model.axes.len() * rows.nl);
    for b in 0..model.axes.len() {
        for l in 0..rows.nl {
            let e = (rows.y(b, l) - rows.x(b, l) * model.kz[b] - rows.input(b, l) * model.g[b])
                / noise.plant[b][l].sqrt();
            v.push(e.re);
            v.push(e.im);
        }
    }
    v
}
