//! The commissioned healthy state of the test-signal rows: per axis the fitted bias current,
//! sensor gain, amplifier gain, kz and input gain of the machine's own healthy records. Faults are
//! then changes from it, reported in absolute units as `nominal x estimate / baseline`.

use serde::{Deserialize, Serialize};

use crate::bearing::AxisId;
use crate::residual::active::{AxisFit, Estimate, LineModel};
use crate::rig::Rig;
use crate::simulation::View;

/// The commissioned values of one axis (each with the standard deviation of its estimate).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AxisBaseline {
    /// The axis.
    pub axis: AxisId,
    /// Bias current of the plant-row hypothesis (A).
    pub bias_current: Estimate,
    /// Sensor gain of the controller row (V/m; the plant rows' in the sensor view).
    pub sensor_gain: Estimate,
    /// Amplifier gain of the amplifier row (A/V), when the coil current is recorded.
    pub amplifier_gain: Option<Estimate>,
    /// kz of the free plant-row fit (N/m).
    pub kz: Estimate,
    /// Input gain of the free plant-row fit (N/A with the current, N/V with the command).
    pub gain: Estimate,
    /// The model's bias current (A).
    pub nominal_bias_current: f64,
    /// The model's sensor gain (V/m).
    pub nominal_sensor_gain: f64,
    /// The model's amplifier gain (A/V).
    pub nominal_amplifier_gain: f64,
}

impl AxisBaseline {
    /// `baseline / nominal` of the bias current.
    pub fn r_bias(&self) -> f64 {
        self.bias_current.value / self.nominal_bias_current
    }

    /// `baseline / nominal` of the sensor gain.
    pub fn r_sensor(&self) -> f64 {
        self.sensor_gain.value / self.nominal_sensor_gain
    }

    /// `baseline / nominal` of the amplifier gain (1 without a recorded current).
    pub fn r_amplifier(&self) -> f64 {
        self.amplifier_gain
            .map(|e| e.value / self.nominal_amplifier_gain)
            .unwrap_or(1.0)
    }
}

/// The commissioned healthy state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActiveBaseline {
    /// Per injected axis.
    pub axes: Vec<AxisBaseline>,
    /// The view the healthy records were read in.
    pub view: View,
    /// Whole test-signal periods of all healthy records.
    pub periods: usize,
    /// Speeds of the healthy records (rpm).
    pub speeds_rpm: Vec<f64>,
    /// The updated rig (model updating), used for the line model instead of the detector's.
    #[serde(default)]
    pub rig: Option<Rig>,
}

impl ActiveBaseline {
    /// The baseline of an axis.
    pub fn axis(&self, a: AxisId) -> Option<&AxisBaseline> {
        self.axes.iter().find(|b| b.axis == a)
    }

    /// Move a nominal line model to the commissioned state: kz by `r^2`, ki by `r`, ks and kp by
    /// their ratios (the fits then measure changes from the baseline).
    pub fn apply(&self, model: &mut LineModel) {
        for (i, a) in model.axes.clone().iter().enumerate() {
            let Some(b) = self.axis(*a) else { continue };
            let (rb, rs, rp) = (b.r_bias(), b.r_sensor(), b.r_amplifier());
            model.kz[i] *= rb * rb;
            model.ki[i] *= rb;
            model.g[i] *= rb * rp;
            model.ks[i] *= rs;
            model.kp[i] *= rp;
            model.ib[i] *= rb;
        }
    }

    /// Undo [`ActiveBaseline::apply`] on the model's parameters and express the fits in absolute
    /// units relative to the baseline: `nominal x estimate / baseline`.
    pub fn to_nominal(&self, model: &mut LineModel, fits: &mut [AxisFit]) {
        for (i, a) in model.axes.clone().iter().enumerate() {
            let Some(b) = self.axis(*a) else { continue };
            let (rb, rs, rp) = (b.r_bias(), b.r_sensor(), b.r_amplifier());
            model.kz[i] /= rb * rb;
            model.ki[i] /= rb;
            model.g[i] /= rb * rp;
            model.ks[i] /= rs;
            model.kp[i] /= rp;
            model.ib[i] /= rb;
            let Some(f) = fits.iter_mut().find(|f| f.axis == *a) else {
                continue;
            };
            let scale = |e: &mut Estimate, r: f64| {
                e.value /= r;
                e.sd /= r.abs();
            };
            scale(&mut f.bias_current, rb);
            scale(&mut f.ks, rs);
            scale(&mut f.sensor_gain_plant, rs);
            scale(&mut f.kz, rb * rb);
            scale(&mut f.gain, rb);
            if let Some(k) = f.kp.as_mut() {
                scale(k, rp);
            }
            if let Some(k) = f.amplifier_gain_plant.as_mut() {
                scale(k, rp);
            }
        }
    }
}
