//! Active evidence over a record: the test-signal fits of consecutive blocks of whole periods,
//! each block fitted alone, so that the estimates' trend shows a steady fault, a drift or a step.

use serde::{Deserialize, Serialize};

use super::decide::estimate_of;
use super::{ActiveDetector, diagnose_active};
use crate::bearing::AxisId;
use crate::correlation::LineSpectra;
use crate::diagnosis::DiagnosisError;
use crate::fault::FaultKind;
use crate::simulation::View;

/// One parameter's estimate at one axis in one block.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BlockEstimate {
    /// The axis.
    pub axis: AxisId,
    /// The parameter, named by the fault kind that changes it.
    pub kind: FaultKind,
    /// The estimate (SI).
    pub value: f64,
    /// Its 95 % interval (1.96 standard deviations).
    pub interval: [f64; 2],
    /// The nominal value (SI).
    pub nominal: f64,
    /// Deviation from nominal (%).
    pub deviation_percent: f64,
    /// The tolerance that counts as a fault (%).
    pub tolerance_percent: f64,
}

/// The fits of one block of periods.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActiveBlock {
    /// First period of the block (0-based; periods start at the record's first sample).
    pub first_period: usize,
    /// Periods in the block.
    pub periods: usize,
    /// Start of the block (s from the record's first sample).
    pub start_s: f64,
    /// End of the block (s).
    pub end_s: f64,
    /// Sensor gain, bias current and amplifier gain at every injected axis (those the view and
    /// the measured channels give).
    pub estimates: Vec<BlockEstimate>,
}

/// The active fits of consecutive blocks of `periods_per_block` whole periods (at least 3; a last
/// partial block is dropped), each block diagnosed alone in `view`.
///
/// # Errors
/// The failures of [`diagnose_active`] on a block.
pub fn active_trend(
    ad: &ActiveDetector,
    spectra: &LineSpectra,
    view: View,
    periods_per_block: usize,
) -> Result<Vec<ActiveBlock>, DiagnosisError> {
    let per = periods_per_block.max(3);
    let period_s = ad.design.period as f64 / ad.design.rate_hz;
    let s = &ad.settings;
    let mut out = Vec::new();
    let mut first = 0;
    while first + per <= spectra.periods.len() {
        let block = LineSpectra {
            periods: spectra.periods[first..first + per].to_vec(),
            ..spectra.clone()
        };
        let d = diagnose_active(ad, &block, view)?;
        let mut estimates = Vec::new();
        for a in &d.axes {
            let Some(i) = ad.model.axes.iter().position(|x| *x == a.axis) else {
                continue;
            };
            for (kind, nominal, tol) in [
                (
                    FaultKind::SensorGain,
                    ad.model.ks[i],
                    s.tolerance_sensor_gain,
                ),
                (
                    FaultKind::BiasCurrent,
                    ad.model.ib[i],
                    s.tolerance_bias_current,
                ),
                (
                    FaultKind::AmplifierGain,
                    ad.model.kp[i],
                    s.tolerance_amplifier_gain,
                ),
            ] {
                let Some(e) = estimate_of(&a.fit, kind, view) else {
                    continue;
                };
                estimates.push(BlockEstimate {
                    axis: a.axis,
                    kind,
                    value: e.value,
                    interval: [e.value - 1.96 * e.sd, e.value + 1.96 * e.sd],
                    nominal,
                    deviation_percent: 100.0 * (e.value - nominal) / nominal,
                    tolerance_percent: 100.0 * tol,
                });
            }
        }
        out.push(ActiveBlock {
            first_period: first,
            periods: per,
            start_s: first as f64 * period_s,
            end_s: (first + per) as f64 * period_s,
            estimates,
        });
        first += per;
    }
    Ok(out)
}
