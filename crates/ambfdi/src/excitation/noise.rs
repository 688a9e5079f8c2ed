//! White-noise forces on the translational DOF: "p % noise" is a continuous white noise of
//! two-sided intensity `W = (p F_ref)^2 dt_ref` per DOF (method.md section 5).

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::ExcitationError;
use crate::rotor::{DofKind, DofMap};

/// How the white-noise level is given.
///
/// | name | default | unit | range |
/// |---|---|---|---|
/// | `level_percent` | 30 (in the study) | % | >= 0 |
/// | `reference_force_rms` | RMS unbalance force per axis at the configured speed (0.17447 N) | N | > 0 |
/// | `correlation_time` | 1e-4 | s | > 0 |
/// | `intensity` | - (overrides the level) | N^2 s | >= 0 |
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Noise {
    /// Level in percent of the reference force.
    pub level_percent: f64,
    /// Reference RMS force F_ref (N).
    pub reference_force_rms: f64,
    /// Hold time dt_ref of the equivalent discrete noise (s).
    pub correlation_time: f64,
    /// An explicit two-sided intensity W (N^2 s) that overrides the level when set.
    pub intensity: Option<f64>,
}

impl Noise {
    /// Check the values.
    ///
    /// # Errors
    /// [`ExcitationError::Invalid`] naming the field.
    pub fn validate(&self) -> Result<(), ExcitationError> {
        let bad = |f: &str, v: f64, why: &str| {
            Err(ExcitationError::Invalid(format!("noise: {f} = {v} {why}")))
        };
        if !(self.level_percent.is_finite() && self.level_percent >= 0.0) {
            return bad(
                "level_percent",
                self.level_percent,
                "must be finite and >= 0",
            );
        }
        if !(self.reference_force_rms.is_finite() && self.reference_force_rms > 0.0) {
            return bad(
                "reference_force_rms",
                self.reference_force_rms,
                "must be finite and > 0",
            );
        }
        if !(self.correlation_time.is_finite() && self.correlation_time > 0.0) {
            return bad(
                "correlation_time",
                self.correlation_time,
                "must be finite and > 0",
            );
        }
        if let Some(w) = self.intensity.filter(|w| !(w.is_finite() && *w >= 0.0)) {
            return bad("intensity", w, "must be finite and >= 0");
        }
        Ok(())
    }

    /// Two-sided intensity W (N^2 s) per translational DOF.
    pub fn intensity(&self) -> f64 {
        match self.intensity {
            Some(w) => w,
            None => Self::intensity_for(
                self.level_percent,
                self.reference_force_rms,
                self.correlation_time,
            ),
        }
    }

    /// `W = (p/100 F_ref)^2 dt_ref` (method.md section 5).
    pub fn intensity_for(
        level_percent: f64,
        reference_force_rms: f64,
        correlation_time: f64,
    ) -> f64 {
        (level_percent / 100.0 * reference_force_rms).powi(2) * correlation_time
    }

    /// The same noise at another level (an explicit intensity is dropped).
    pub fn at_level(&self, level_percent: f64) -> Noise {
        Noise {
            level_percent,
            intensity: None,
            ..self.clone()
        }
    }
}

/// The noise intensity matrix over the generalised forces: W on every y and z DOF, 0 elsewhere.
pub fn force_intensity(map: DofMap, w: f64) -> DMatrix<f64> {
    let n = map.n_dof();
    let mut m = DMatrix::zeros(n, n);
    for node in 0..map.n_nodes {
        for kind in [DofKind::Y, DofKind::Z] {
            let i = map.index(kind, node);
            m[(i, i)] = w;
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thirty_percent_intensity() {
        let w = Noise::intensity_for(30.0, 0.17447, 1e-4);
        assert!((w - (0.3f64 * 0.17447).powi(2) * 1e-4).abs() < 1e-20);
    }
}
