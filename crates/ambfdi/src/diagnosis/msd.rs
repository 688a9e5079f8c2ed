//! The MSD index (method.md section 8): `MSD% = 100 RMS_w(R_meas,w - R_pred,w) / RMS_w(R_meas,w)`,
//! inputs and target from the same window; and the literal reading of paper Eq. 15 ("level"),
//! `100 RMS_w(R_pred,w - R_healthy) / R_healthy`, labelled as such.

use serde::{Deserialize, Serialize};

use crate::residual::{CorrRef, TrainedNetwork};

/// MSD of one network over the windows of a record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NetworkMsd {
    /// MSD (%), method.md section 8.
    pub msd_percent: f64,
    /// The level variant (%), paper Eq. 15 read literally: the network output against the healthy
    /// model's output level. It measures a change of vibration level and fires for unbalance changes.
    pub level_percent: f64,
    /// Mean over windows of `R_pred / R_meas`.
    pub ratio_mean: f64,
    /// Standard deviation over windows of `R_pred / R_meas`.
    pub ratio_sd: f64,
    /// Windows used.
    pub windows: usize,
}

/// The values of a list of correlations, one row per window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WindowValues {
    /// The correlations (columns).
    pub correlations: Vec<CorrRef>,
    /// One row per window.
    pub rows: Vec<Vec<f64>>,
}

impl WindowValues {
    fn column(&self, c: &CorrRef) -> Option<usize> {
        self.correlations
            .iter()
            .position(|x| x == c || (x.a == c.b && x.b == c.a))
    }
}

/// MSD of a network over windows.
///
/// # Errors
/// A message naming a correlation the windows lack.
pub fn network_msd(
    net: &TrainedNetwork,
    values: &WindowValues,
    healthy_level: f64,
) -> Result<NetworkMsd, String> {
    let cols: Result<Vec<usize>, String> = net
        .spec
        .inputs
        .iter()
        .map(|c| {
            values
                .column(c)
                .ok_or_else(|| format!("{}: no values for {c}", net.spec.name))
        })
        .collect();
    let cols = cols?;
    let out = values
        .column(&net.spec.output)
        .ok_or_else(|| format!("{}: no values for {}", net.spec.name, net.spec.output))?;
    let mut num = 0.0;
    let mut den = 0.0;
    let mut lev = 0.0;
    let mut ratios = Vec::new();
    for row in &values.rows {
        let x: Vec<f64> = cols.iter().map(|&c| row[c]).collect();
        let pred = net.predict(&x);
        let meas = row[out];
        num += (meas - pred).powi(2);
        den += meas * meas;
        lev += (pred - healthy_level).powi(2);
        ratios.push(pred / meas);
    }
    let n = values.rows.len();
    let mean = ratios.iter().sum::<f64>() / n.max(1) as f64;
    let sd = if n > 1 {
        (ratios.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    } else {
        f64::NAN
    };
    Ok(NetworkMsd {
        msd_percent: 100.0 * (num / den).sqrt(),
        level_percent: 100.0 * (lev / n.max(1) as f64).sqrt() / healthy_level.abs(),
        ratio_mean: mean,
        ratio_sd: sd,
        windows: n,
    })
}
