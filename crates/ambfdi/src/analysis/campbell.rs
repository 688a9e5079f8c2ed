//! Campbell diagram: the closed loop's modes over a range of spin speeds.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{AnalysisError, ModalSettings, Mode, modal_analysis};
use crate::rig::{Rig, rpm_to_rad_s};

/// The modes at one speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampbellPoint {
    /// Speed (rpm).
    pub speed_rpm: f64,
    /// Stable at this speed.
    pub stable: bool,
    /// Largest real part (1/s).
    pub max_real_part: f64,
    /// Oscillatory modes sorted by damped frequency.
    pub modes: Vec<Mode>,
}

/// A Campbell diagram.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampbellResult {
    /// One entry per speed, in the order requested.
    pub points: Vec<CampbellPoint>,
}

/// Speeds `from, from+step, ..., <= to` (rpm).
///
/// # Errors
/// [`AnalysisError::Settings`] for a non-positive step, `to < from`, or more than 100000 speeds.
pub fn speed_range(from: f64, to: f64, step: f64) -> Result<Vec<f64>, AnalysisError> {
    if !(from.is_finite() && to.is_finite() && step.is_finite()) || from < 0.0 {
        return Err(AnalysisError::Settings(format!(
            "speeds {from}:{to}:{step} must be finite with FROM >= 0"
        )));
    }
    if step <= 0.0 || to < from {
        return Err(AnalysisError::Settings(format!(
            "speeds {from}:{to}:{step}: need STEP > 0 and TO >= FROM"
        )));
    }
    let n = ((to - from) / step + 1e-9).floor() as usize + 1;
    if n > 100_000 {
        return Err(AnalysisError::Settings(format!(
            "{n} speeds is too many (max 100000)"
        )));
    }
    Ok((0..n).map(|i| from + i as f64 * step).collect())
}

/// Modal analysis at each speed (rpm), in parallel.
///
/// ```
/// let rig = ambfdi::config::load(None)?.rig;
/// let c = ambfdi::analysis::campbell(&rig, &[0.0, 1500.0, 3000.0], false)?;
/// assert_eq!(c.points.len(), 3);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// The first [`AnalysisError`] of any speed.
pub fn campbell(
    rig: &Rig,
    speeds_rpm: &[f64],
    shapes: bool,
) -> Result<CampbellResult, AnalysisError> {
    let points: Result<Vec<CampbellPoint>, AnalysisError> = speeds_rpm
        .par_iter()
        .map(|&rpm| {
            let cl = rig.closed_loop_at(rpm_to_rad_s(rpm))?;
            let m = modal_analysis(&cl, &ModalSettings { shapes })?;
            Ok(CampbellPoint {
                speed_rpm: rpm,
                stable: m.stable,
                max_real_part: m.max_real_part,
                modes: m.modes,
            })
        })
        .collect();
    Ok(CampbellResult { points: points? })
}
