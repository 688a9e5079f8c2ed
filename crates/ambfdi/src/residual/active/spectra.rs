//! The signals of every AMB axis at the lines: from a record's line spectra, or predicted by a
//! (possibly faulty) model.

use nalgebra::{Complex, DVector};

use super::c;
use super::line_model::LineModel;
use crate::bearing::AxisId;
use crate::closed_loop::ClosedLoop;
use crate::correlation::LineSpectra;
use crate::residual::ResidualError;
use crate::simulation::ChannelKind;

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
