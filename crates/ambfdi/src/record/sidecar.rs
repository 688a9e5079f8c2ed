//! The metadata sidecar of a simulated record (`F.meta.json`, written by `ambfdi simulate`): its
//! view, the rig it was simulated on, its speed.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::csv_out::metadata_path;
use crate::simulation::View;

/// What a record's metadata sidecar (`F.meta.json`, written by `ambfdi simulate`) says.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Sidecar {
    /// The view of its displacements.
    pub view: Option<View>,
    /// Fingerprint of the rig it was simulated on.
    pub rig_hash: Option<String>,
    /// Name of that rig.
    pub rig: Option<String>,
    /// Its running speed (rpm).
    pub speed_rpm: Option<f64>,
}

impl Sidecar {
    /// Read the sidecar of a record, if there is one that parses.
    pub fn of(record: &Path) -> Option<Sidecar> {
        let text = std::fs::read_to_string(metadata_path(record)).ok()?;
        let v: serde_json::Value = serde_json::from_str(&text).ok()?;
        let rig = v.get("rig");
        Some(Sidecar {
            view: v.get("view").and_then(|x| x.as_str()).and_then(View::parse),
            rig_hash: rig
                .and_then(|r| r.get("hash"))
                .and_then(|x| x.as_str())
                .map(String::from),
            rig: rig
                .and_then(|r| r.get("name"))
                .and_then(|x| x.as_str())
                .map(String::from),
            speed_rpm: rig
                .and_then(|r| r.get("speed_rpm"))
                .and_then(|x| x.as_f64()),
        })
    }
}
