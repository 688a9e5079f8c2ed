//! A record's passive evidence window by window: the MSD of every network in each window alone
//! (the record's MSD pools the windows), so that a trend over the record shows whether a fault
//! is there from the start, grows, or comes and goes.

use std::collections::BTreeMap;

use super::DiagnosisError;
use super::detector::Detector;
use super::msd::{WindowValues, network_msd};

/// The MSD (%) of every network of `detector` in each window of `values` alone, by network name
/// (one value per window, in the windows' order): `100 |R_meas,w - R_pred,w| / |R_meas,w|`, the
/// MSD of method.md section 8 over one window. Pooled over the windows with weights
/// `R_meas,w^2` they give the record's MSD.
///
/// # Errors
/// [`DiagnosisError::Data`] when the windows lack a correlation of a network.
pub fn window_msd(
    detector: &Detector,
    values: &WindowValues,
) -> Result<BTreeMap<String, Vec<f64>>, DiagnosisError> {
    let mut out = BTreeMap::new();
    for n in &detector.networks {
        let level = detector
            .calibration
            .healthy_level
            .get(&n.spec.name)
            .copied()
            .unwrap_or(f64::NAN);
        let mut v = Vec::with_capacity(values.rows.len());
        for row in &values.rows {
            let one = WindowValues {
                correlations: values.correlations.clone(),
                rows: vec![row.clone()],
            };
            v.push(
                network_msd(n, &one, level)
                    .map_err(DiagnosisError::Data)?
                    .msd_percent,
            );
        }
        out.insert(n.spec.name.clone(), v);
    }
    Ok(out)
}
