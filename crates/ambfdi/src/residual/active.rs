//! Residuals and estimates that use a known test input (beyond the paper; method.md section 11),
//! at the test-signal lines, from the parts of the signals correlated with the input:
//! - plant rows: the rotor's dynamic stiffness reduced to the AMB axes,
//!   `D_bb(w) X_b = Kz X_b + Ki kp C_b`, C the total command `u + Z(w) d` (Z the zero-order hold);
//!   row a holds only kz_a and ki_a kp_a;
//! - controller rows: `U_a(w) = C_a(jw) ks_a X_a(w)`, which hold the sensor gain only;
//! - amplifier rows (coil current measured): `I_a = kp_a (U_a + D_a)`.
//!
//! Residuals are whitened by the scatter of the per-period estimates.

use nalgebra::{Complex, DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::ResidualError;
use crate::bearing::AxisId;
use crate::closed_loop::ClosedLoop;
use crate::correlation::LineSpectra;
use crate::simulation::ChannelKind;

/// The nominal model at the lines.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LineModel {
    /// AMB axes (rows), in closed-loop order.
    pub axes: Vec<AxisId>,
    /// Line frequencies (rad/s).
    pub omega: Vec<f64>,
    /// `D_bb` per line: the dynamic stiffness of the rotor without AMB forces, reduced to the axes
    /// (row-major n_ax x n_ax, `[re, im]`).
    pub d_bb: Vec<Vec<[f64; 2]>>,
    /// Controller response `C(jw)` per line per axis (`[re, im]`).
    pub controller: Vec<Vec<[f64; 2]>>,
    /// Zero-order-hold factor per line.
    pub zoh: Vec<[f64; 2]>,
    /// Nominal kz per axis (N/m).
    pub kz: Vec<f64>,
    /// Nominal ki kp per axis (N/V).
    pub g: Vec<f64>,
    /// Nominal ki per axis (N/A).
    pub ki: Vec<f64>,
    /// Nominal ks per axis (V/m).
    pub ks: Vec<f64>,
    /// Nominal bias current per axis (A).
    pub ib: Vec<f64>,
    /// Nominal amplifier gain per axis (A/V).
    pub kp: Vec<f64>,
}

fn c(v: [f64; 2]) -> Complex<f64> {
    Complex::new(v[0], v[1])
}

fn pair(z: Complex<f64>) -> [f64; 2] {
    [z.re, z.im]
}

impl LineModel {
    /// Build the model of a nominal closed loop at line frequencies `omega` (rad/s) and sample step h.
    ///
    /// # Errors
    /// [`ResidualError::Singular`] when the dynamic stiffness is singular at a line.
    pub fn new(cl: &ClosedLoop, omega: &[f64], h: f64) -> Result<Self, ResidualError> {
        let n = cl.n_dof();
        let mut k0 = cl.k().clone();
        for ax in cl.axes() {
            k0[(ax.dof, ax.dof)] += ax.params.kz();
        }
        let na = cl.axes().len();
        let mut d_bb = Vec::new();
        let mut ctrl = Vec::new();
        let mut zoh = Vec::new();
        for &w in omega {
            let dyn_st = DMatrix::from_fn(n, n, |i, j| {
                Complex::new(
                    k0[(i, j)] - w * w * cl.m()[(i, j)],
                    w * (cl.c()[(i, j)] + cl.g()[(i, j)]),
                )
            });
            let rhs = DMatrix::from_fn(n, na, |i, j| {
                if i == cl.axes()[j].dof {
                    Complex::new(1.0, 0.0)
                } else {
                    Complex::new(0.0, 0.0)
                }
            });
            let x = dyn_st.lu().solve(&rhs).ok_or(ResidualError::Singular {
                what: "rotor's dynamic stiffness",
                omega: w,
            })?;
            let hbb = DMatrix::from_fn(na, na, |i, j| x[(cl.axes()[i].dof, j)]);
            let dbb = hbb.try_inverse().ok_or(ResidualError::Singular {
                what: "reduced compliance",
                omega: w,
            })?;
            d_bb.push((0..na * na).map(|k| pair(dbb[(k / na, k % na)])).collect());
            ctrl.push(
                cl.axes()
                    .iter()
                    .map(|ax| pair(ax.controller.eval(Complex::new(0.0, w)).unwrap_or_default()))
                    .collect(),
            );
            zoh.push(pair(crate::analysis::zoh_factor(w, h)));
        }
        Ok(LineModel {
            axes: cl.axes().iter().map(|a| a.id).collect(),
            omega: omega.to_vec(),
            d_bb,
            controller: ctrl,
            zoh,
            kz: cl.axes().iter().map(|a| a.params.kz()).collect(),
            g: cl.axes().iter().map(|a| a.force_per_command()).collect(),
            ki: cl.axes().iter().map(|a| a.params.ki()).collect(),
            ks: cl.axes().iter().map(|a| a.params.sensor_gain).collect(),
            ib: cl.axes().iter().map(|a| a.params.bias_current).collect(),
            kp: cl.axes().iter().map(|a| a.params.amplifier_gain).collect(),
        })
    }

    fn dbb(&self, l: usize, a: usize, b: usize) -> Complex<f64> {
        c(self.d_bb[l][a * self.axes.len() + b])
    }
}

/// The signals of every AMB axis at the lines, one row per period.
#[derive(Debug, Clone)]
pub struct AxisSpectra {
    /// `x[p][axis][line]`: measured displacement.
    pub x: Vec<Vec<Vec<Complex<f64>>>>,
    /// `c[p][axis][line]`: total command `u + Z d`.
    pub cmd: Vec<Vec<Vec<Complex<f64>>>>,
    /// `u[p][axis][line]`: controller output.
    pub u: Vec<Vec<Vec<Complex<f64>>>>,
    /// `i[p][axis][line]`: measured coil-current perturbation, when every axis has an `i_` channel.
    pub current: Option<Vec<Vec<Vec<Complex<f64>>>>>,
    /// `d[p][axis][line]`: the injected signal as sampled (zero where nothing is injected).
    pub d: Vec<Vec<Vec<Complex<f64>>>>,
}

/// Channels the active residuals read: `<axis>`, `u_<axis>` and `i_<axis>` (coil current; optional)
/// of every AMB axis, `d_<axis>` of the injected ones.
pub fn active_channels(model: &LineModel, injected: &[AxisId]) -> Vec<String> {
    let mut v: Vec<String> = model.axes.iter().map(|a| a.label()).collect();
    v.extend(model.axes.iter().map(|&a| ChannelKind::Command.label(a)));
    v.extend(
        model
            .axes
            .iter()
            .map(|&a| ChannelKind::CoilCurrent.label(a)),
    );
    v.extend(injected.iter().map(|&a| ChannelKind::TestSignal.label(a)));
    v
}

impl AxisSpectra {
    /// Arrange line spectra by axis.
    ///
    /// # Errors
    /// [`ResidualError::MissingChannel`] naming a missing channel.
    pub fn new(s: &LineSpectra, model: &LineModel) -> Result<Self, ResidualError> {
        let ch = |l: &str| {
            s.channel(l)
                .ok_or_else(|| ResidualError::MissingChannel(l.to_string()))
        };
        let xi: Vec<usize> = model
            .axes
            .iter()
            .map(|a| ch(&a.label()))
            .collect::<Result<_, _>>()?;
        let ui: Vec<usize> = model
            .axes
            .iter()
            .map(|&a| ch(&ChannelKind::Command.label(a)))
            .collect::<Result<_, _>>()?;
        let di: Vec<Option<usize>> = model
            .axes
            .iter()
            .map(|&a| s.channel(&ChannelKind::TestSignal.label(a)))
            .collect();
        let ii: Option<Vec<usize>> = model
            .axes
            .iter()
            .map(|&a| s.channel(&ChannelKind::CoilCurrent.label(a)))
            .collect();
        let nl = model.omega.len();
        let (mut x, mut cmd, mut u, mut dd) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut cur = Vec::new();
        for p in &s.periods {
            if let Some(ii) = &ii {
                cur.push(ii.iter().map(|&i| p[i][..nl].to_vec()).collect());
            }
            x.push(xi.iter().map(|&i| p[i][..nl].to_vec()).collect());
            u.push(
                ui.iter()
                    .map(|&i| p[i][..nl].to_vec())
                    .collect::<Vec<Vec<Complex<f64>>>>(),
            );
            let d: Vec<Vec<Complex<f64>>> = (0..model.axes.len())
                .map(|a| {
                    (0..nl)
                        .map(|l| di[a].map(|i| p[i][l]).unwrap_or_default())
                        .collect()
                })
                .collect();
            cmd.push(
                (0..model.axes.len())
                    .map(|a| {
                        (0..nl)
                            .map(|l| p[ui[a]][l] + c(model.zoh[l]) * d[a][l])
                            .collect()
                    })
                    .collect(),
            );
            dd.push(d);
        }
        Ok(AxisSpectra {
            x,
            cmd,
            u,
            current: ii.map(|_| cur),
            d: dd,
        })
    }

    /// Number of periods.
    pub fn periods(&self) -> usize {
        self.x.len()
    }
}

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
#[allow(clippy::needless_range_loop)] // row indices address several tables at once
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
    let na = model.axes.len();
    let nl = model.omega.len();
    let mean = |v: &Vec<Vec<Vec<Complex<f64>>>>, a: usize, l: usize| -> Complex<f64> {
        v.iter().map(|p| p[a][l]).sum::<Complex<f64>>() / v.len().max(1) as f64
    };
    let mx = |a: usize, l: usize| mean(&s.x, a, l);
    let mc = |a: usize, l: usize| mean(&s.cmd, a, l);
    let mu = |a: usize, l: usize| mean(&s.u, a, l);
    let current = s.current.is_some();
    let minp = |a: usize, l: usize| mc(a, l);
    // Amplifier rows first: with the coil current measured, kp is known and the plant rows hold ki.
    let mut kp_fit: Vec<Option<(Estimate, f64)>> = Vec::new();
    for a in 0..na {
        kp_fit.push(match &s.current {
            Some(i) => {
                let wa: Vec<f64> = noise.amplifier[a].iter().map(|v| 1.0 / v).collect();
                let cc: Vec<Complex<f64>> = (0..nl).map(|l| mu(a, l) + mean(&s.d, a, l)).collect();
                let ii: Vec<Complex<f64>> = (0..nl).map(|l| mean(i, a, l)).collect();
                let (th, sd) = wls(&ii, std::slice::from_ref(&cc), &wa);
                let chi = (0..nl)
                    .map(|l| (ii[l] - cc[l] * model.kp[a]).norm_sqr() * wa[l])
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
            None => None,
        });
    }
    let gain0: Vec<f64> = (0..na)
        .map(|b| match &kp_fit[b] {
            Some((kp, _)) => model.ki[b] * kp.value,
            None => model.g[b],
        })
        .collect();
    let y = |b: usize, l: usize| -> Complex<f64> {
        (0..na).map(|k| model.dbb(l, b, k) * mx(k, l)).sum()
    };
    let wp = |b: usize| -> Vec<f64> { noise.plant[b].iter().map(|v| 1.0 / v).collect() };
    let row_chi2 = |b: usize, kz: f64, g: f64| -> f64 {
        (0..nl)
            .map(|l| (y(b, l) - mx(b, l) * kz - minp(b, l) * g).norm_sqr() / noise.plant[b][l])
            .sum::<f64>()
    };
    let nominal_rows: Vec<f64> = (0..na)
        .map(|b| row_chi2(b, model.kz[b], gain0[b]))
        .collect();
    let total0: f64 = nominal_rows.iter().sum();
    let mut out = Vec::new();
    for a in 0..na {
        // Controller row: U = ks C(jw) X.
        let wc: Vec<f64> = noise.controller[a].iter().map(|v| 1.0 / v).collect();
        let hx: Vec<Complex<f64>> = (0..nl)
            .map(|l| c(model.controller[l][a]) * mx(a, l))
            .collect();
        let uu: Vec<Complex<f64>> = (0..nl).map(|l| mu(a, l)).collect();
        let (th, sd) = wls(&uu, std::slice::from_ref(&hx), &wc);
        let ks = Estimate {
            value: th[0],
            sd: sd[0],
        };
        let controller_chi2 = (0..nl)
            .map(|l| (uu[l] - hx[l] * model.ks[a]).norm_sqr() * wc[l])
            .sum::<f64>()
            / nl as f64;
        let (kp, amplifier_chi2) = match kp_fit[a] {
            Some((e, chi)) => (Some(e), Some(chi)),
            None => (None, None),
        };
        // Free fit of the plant row a: y = kz X + gain input.
        let w = wp(a);
        let yy: Vec<Complex<f64>> = (0..nl).map(|l| y(a, l)).collect();
        let xx: Vec<Complex<f64>> = (0..nl).map(|l| mx(a, l)).collect();
        let ii: Vec<Complex<f64>> = (0..nl).map(|l| minp(a, l)).collect();
        let (th, sd) = wls(&yy, &[xx.clone(), ii.clone()], &w);
        let kz = Estimate {
            value: th[0],
            sd: sd[0],
        };
        let kp_scale = kp.map(|k| k.value).unwrap_or(1.0);
        let gain = Estimate {
            value: th[1] / kp_scale,
            sd: sd[1] / kp_scale.abs(),
        };
        // Bias hypothesis: kz0 r^2, gain0 r; Newton on the exact cost.
        let f = |r: f64| row_chi2(a, model.kz[a] * r * r, gain0[a] * r);
        let mut r = (th[1] / gain0[a]).clamp(0.2, 5.0);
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
        let chi_b = total0 - nominal_rows[a] + f(r);
        let bias_current = Estimate {
            value: model.ib[a] * r,
            // The negative log-likelihood of complex Gaussian residuals is the chi-square itself.
            sd: model.ib[a] * (1.0 / curv).sqrt(),
        };
        // Amplifier hypothesis of the plant row (command form only): kz0, gain0 s.
        let (amplifier_gain_plant, chi_a) = if current {
            (None, total0)
        } else {
            let target: Vec<Complex<f64>> = (0..nl).map(|l| yy[l] - xx[l] * model.kz[a]).collect();
            let reg: Vec<Complex<f64>> = ii.iter().map(|v| v * gain0[a]).collect();
            let (th, sd) = wls(&target, &[reg], &w);
            let chi = total0 - nominal_rows[a] + row_chi2(a, model.kz[a], gain0[a] * th[0]);
            (
                Some(Estimate {
                    value: model.kp[a] * th[0],
                    sd: model.kp[a].abs() * sd[0],
                }),
                chi,
            )
        };
        // Sensor hypothesis: X_a(true) = q X_a(measured) in every row; linear in q.
        let mut targets = Vec::new();
        let mut slopes = Vec::new();
        let mut weights = Vec::new();
        for b in 0..na {
            for l in 0..nl {
                let kzb = if b == a { model.kz[b] } else { 0.0 };
                let slope = model.dbb(l, b, a) * mx(a, l) - mx(a, l) * kzb;
                let rest: Complex<f64> = (0..na)
                    .filter(|&k| k != a)
                    .map(|k| model.dbb(l, b, k) * mx(k, l))
                    .sum::<Complex<f64>>()
                    - if b == a {
                        Complex::new(0.0, 0.0)
                    } else {
                        mx(b, l) * model.kz[b]
                    }
                    - minp(b, l) * gain0[b];
                targets.push(-rest);
                slopes.push(slope);
                weights.push(1.0 / noise.plant[b][l]);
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
        out.push(AxisFit {
            axis: model.axes[a],
            current_measured: current,
            plant_chi2: nominal_rows[a] / nl as f64,
            controller_chi2,
            amplifier_chi2,
            ks,
            kp,
            kz,
            gain,
            bias_current,
            amplifier_gain_plant,
            sensor_gain_plant,
            chi2_hypotheses: [total0, chi_b, chi_a, chi_s],
        });
    }
    Ok(out)
}

/// Noise-free line spectra of a (possibly faulty) loop's response to test signals: one "period"
/// holding the exact periodic steady state (for model-computed signatures and predictions).
pub fn predicted_spectra(
    cl: &ClosedLoop,
    model: &LineModel,
    inputs: &[(AxisId, Vec<Complex<f64>>)],
    sensor_view: bool,
) -> Result<AxisSpectra, ResidualError> {
    let (ab, bal) = crate::linalg::balance(cl.a())?;
    let na = model.axes.len();
    let nl = model.omega.len();
    let mut x = vec![vec![Complex::new(0.0, 0.0); nl]; na];
    let mut u = vec![vec![Complex::new(0.0, 0.0); nl]; na];
    let mut cmd = vec![vec![Complex::new(0.0, 0.0); nl]; na];
    for l in 0..nl {
        let w = model.omega[l];
        let mut state = DVector::from_element(cl.n_states(), Complex::new(0.0, 0.0));
        for (axis, d) in inputs {
            if d[l].norm() == 0.0 {
                continue;
            }
            let ax = cl.axis(*axis).ok_or(ResidualError::NotAnAmbAxis(*axis))?;
            let mut f = DVector::from_element(cl.n_dof(), Complex::new(0.0, 0.0));
            f[ax.dof] = c(model.zoh[l]) * d[l] * ax.force_per_command();
            state += crate::analysis::harmonic_state_balanced(&ab, &bal, cl, &f, w)?;
        }
        for (a, id) in model.axes.iter().enumerate() {
            let ax = cl.axis(*id).ok_or(ResidualError::NotAnAmbAxis(*id))?;
            let gain = if sensor_view {
                ax.params.sensor_gain / ax.nominal.sensor_gain
            } else {
                1.0
            };
            x[a][l] = state[ax.dof] * gain;
            let uu: Complex<f64> = (0..ax.controller.order())
                .map(|k| state[ax.state_offset + k] * ax.controller.c[k])
                .sum::<Complex<f64>>()
                + state[ax.dof] * (ax.controller.d * ax.params.sensor_gain);
            u[a][l] = uu;
            let d = inputs
                .iter()
                .find(|(i, _)| i == id)
                .map(|(_, d)| d[l])
                .unwrap_or_default();
            cmd[a][l] = uu + c(model.zoh[l]) * d;
        }
    }
    let dsamp: Vec<Vec<Complex<f64>>> = model
        .axes
        .iter()
        .map(|id| {
            let d = inputs.iter().find(|(i, _)| i == id);
            (0..nl)
                .map(|l| d.map(|(_, d)| d[l]).unwrap_or_default())
                .collect()
        })
        .collect();
    let current = (0..na)
        .map(|a| {
            let kp = cl
                .axis(model.axes[a])
                .map(|x| x.params.amplifier_gain)
                .unwrap_or(0.0);
            (0..nl).map(|l| (u[a][l] + dsamp[a][l]) * kp).collect()
        })
        .collect();
    Ok(AxisSpectra {
        x: vec![x],
        cmd: vec![cmd],
        u: vec![u],
        current: Some(vec![current]),
        d: vec![dsamp],
    })
}
