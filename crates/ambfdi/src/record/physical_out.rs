//! Records as a real machine's logger writes them (method.md section 12): sensor outputs in V,
//! coil control currents in mA, test signals in V, probes in um, a keyphasor in V and a time
//! column in s, with the channel map that reads them back.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::IoError;
use super::csv_out::CsvWriter;
use super::map::{ChannelMap, MappedChannel, SpeedSpec, TimeSpec};
use crate::bearing::AxisId;
use crate::closed_loop::ClosedLoop;
use crate::simulation::{SampleSink, SimulationError, View};

/// The keyphasor's level while the mark passes (V); 0 V otherwise.
pub const KEYPHASOR_HIGH_V: f64 = 5.0;
/// The angle the keyphasor mark covers (rad), from angle 0 (the middle of its rising edge) on.
pub const KEYPHASOR_WIDTH_RAD: f64 = 0.3;
/// The angle over which the keyphasor's edge rises (rad), centred on angle 0, as a real probe's
/// edge takes a few samples: its crossing of the middle level, interpolated between samples, is
/// then exact.
pub const KEYPHASOR_RISE_RAD: f64 = 0.1;

/// One column of a physical record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhysicalColumn {
    /// The column's name.
    pub column: String,
    /// The signal simulated for it (`sensor:z1`, `current:z1`, `test:z1`, `displacement:y3`).
    pub signal: String,
    /// The unit written.
    pub unit: String,
    /// Factor from SI to the unit.
    pub from_si: f64,
}

/// The columns of a physical record of a rig.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhysicalLayout {
    /// The time column's name.
    pub time: String,
    /// The signal columns.
    pub columns: Vec<PhysicalColumn>,
    /// The keyphasor column's name.
    pub keyphasor: String,
}

impl PhysicalLayout {
    /// Sensor outputs and coil currents of every AMB axis, test signals of the `injected` axes,
    /// and probes at `probes` (DOF labels such as `y3`).
    pub fn of(cl: &ClosedLoop, injected: &[AxisId], probes: &[String]) -> PhysicalLayout {
        let mut columns = Vec::new();
        let up = |a: &str| a.to_ascii_uppercase();
        for ax in cl.axes() {
            let a = ax.id.label();
            columns.push(PhysicalColumn {
                column: format!("SENSOR_{}_V", up(&a)),
                signal: format!("sensor:{a}"),
                unit: "V".into(),
                from_si: 1.0,
            });
            columns.push(PhysicalColumn {
                column: format!("COIL_{}_mA", up(&a)),
                signal: format!("current:{a}"),
                unit: "mA".into(),
                from_si: 1e3,
            });
        }
        for a in injected {
            columns.push(PhysicalColumn {
                column: format!("TEST_{}_V", up(&a.label())),
                signal: format!("test:{a}"),
                unit: "V".into(),
                from_si: 1.0,
            });
        }
        for p in probes {
            columns.push(PhysicalColumn {
                column: format!("PROBE_{}_um", up(p)),
                signal: format!("displacement:{p}"),
                unit: "um".into(),
                from_si: 1e6,
            });
        }
        PhysicalLayout {
            time: "TIME_s".into(),
            columns,
            keyphasor: "KEYPHASOR_V".into(),
        }
    }

    /// The signals to simulate, in column order.
    pub fn signals(&self) -> Vec<String> {
        self.columns.iter().map(|c| c.signal.clone()).collect()
    }

    /// The channel map that reads the record back (sensor view, speed from the keyphasor).
    ///
    /// # Errors
    /// None in practice; the map is checked by parsing it back.
    pub fn map(&self, source: &str) -> Result<ChannelMap, super::MapError> {
        let text = self.map_text();
        ChannelMap::parse(&text, source)
    }

    /// The channel map as TOML text.
    pub fn map_text(&self) -> String {
        let map = ChannelMap {
            source: String::new(),
            time: TimeSpec::Column(self.time.clone()),
            speed: Some(SpeedSpec::Keyphasor(self.keyphasor.clone())),
            view: View::Sensor,
            channels: self
                .columns
                .iter()
                .map(|c| MappedChannel {
                    column: c.column.clone(),
                    signal: c.signal.clone(),
                    to_si: 1.0 / c.from_si,
                })
                .collect(),
        };
        let units: Vec<(&str, &str)> = self
            .columns
            .iter()
            .map(|c| (c.column.as_str(), c.unit.as_str()))
            .collect();
        format!(
            "# Channel map of a record written by `ambfdi simulate --physical`.\n{}",
            map.to_toml(&units)
        )
    }

    /// A writer of the record at `path` for a rotor turning at `speed` (rad/s).
    ///
    /// # Errors
    /// [`IoError::Os`].
    pub fn writer(&self, path: &Path, speed: f64) -> Result<PhysicalWriter, IoError> {
        let mut names: Vec<String> = self.columns.iter().map(|c| c.column.clone()).collect();
        names.push(self.keyphasor.clone());
        let mut factors: Vec<f64> = self.columns.iter().map(|c| c.from_si).collect();
        factors.push(1.0);
        Ok(PhysicalWriter {
            csv: CsvWriter::with_columns(path, &self.time, &names, factors)?,
            speed,
            row: Vec::new(),
        })
    }
}

/// The keyphasor's level at time `t` for a rotor at `speed` (rad/s), angle 0 at `t = 0`: a
/// linear rise over [`KEYPHASOR_RISE_RAD`] centred on angle 0, high until
/// [`KEYPHASOR_WIDTH_RAD`], then low.
pub fn keyphasor_level(speed: f64, t: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    // The angle in [-pi, pi).
    let a = (speed * t + std::f64::consts::PI).rem_euclid(tau) - std::f64::consts::PI;
    let r = KEYPHASOR_RISE_RAD;
    if a >= KEYPHASOR_WIDTH_RAD || a < -0.5 * r {
        0.0
    } else {
        KEYPHASOR_HIGH_V * ((a + 0.5 * r) / r).min(1.0)
    }
}

/// Writes simulated physical signals as a logger would, with the keyphasor added.
pub struct PhysicalWriter {
    csv: CsvWriter,
    speed: f64,
    row: Vec<f64>,
}

impl PhysicalWriter {
    /// Move the file into place.
    ///
    /// # Errors
    /// [`IoError::Os`].
    pub fn finish(self) -> Result<(), IoError> {
        self.csv.finish()
    }
}

impl SampleSink for PhysicalWriter {
    fn accept(&mut self, k: u64, t: f64, y: &[f64]) -> Result<(), SimulationError> {
        self.row.clear();
        self.row.extend_from_slice(y);
        self.row.push(keyphasor_level(self.speed, t));
        self.csv.accept(k, t, &self.row)
    }
}
