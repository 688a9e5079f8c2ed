//! What each column of a record is: the native layout (`t`, then signal labels in SI units) or a
//! channel map applied to the file's columns.

use serde::{Deserialize, Serialize};

use super::map::{ChannelMap, MapError, SpeedSpec, TimeSpec};
use super::source::TimeBase;
use crate::simulation::View;

/// One column read as an input of the derivation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Input {
    /// The column's index in the file.
    pub column: usize,
    /// The input's label: a native label (`z3`, `i_z1`) or `sensor:<axis>`.
    pub label: String,
    /// Factor from the file's numbers to SI.
    pub to_si: f64,
}

/// Where the speed comes from, resolved to columns.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum SpeedSource {
    /// A keyphasor column.
    Keyphasor(usize),
    /// A speed column (rpm).
    Column(usize),
    /// A fixed speed (rpm).
    Rpm(f64),
}

/// A record's columns resolved.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Layout {
    /// The time base.
    pub time: TimeBase,
    /// The inputs.
    pub inputs: Vec<Input>,
    /// Where the speed comes from, if the layout says.
    pub speed: Option<SpeedSource>,
    /// The view the layout implies (the map's), if any.
    pub view: Option<View>,
    /// Whether a channel map was applied.
    pub mapped: bool,
}

impl Layout {
    /// The native layout: `t` first, every other column an input of the same label.
    ///
    /// # Errors
    /// A message when the first column is not `t` or there is no other column.
    pub fn native(columns: &[String]) -> Result<Layout, String> {
        if columns.first().map(String::as_str) != Some("t") {
            return Err(format!(
                "the header must start with the time column `t`, found `{}` (a record with other column names needs a channel map, --map)",
                columns.first().cloned().unwrap_or_default()
            ));
        }
        if columns.len() < 2 {
            return Err("the header names no channel after `t`".into());
        }
        Ok(Layout {
            time: TimeBase::Column(0),
            inputs: columns
                .iter()
                .enumerate()
                .skip(1)
                .map(|(i, c)| Input {
                    column: i,
                    label: c.clone(),
                    to_si: 1.0,
                })
                .collect(),
            speed: None,
            view: None,
            mapped: false,
        })
    }

    /// A channel map applied to a file's columns.
    ///
    /// # Errors
    /// [`MapError::Invalid`] naming the map, the entry and the column the file lacks (with the
    /// columns it has).
    pub fn mapped(map: &ChannelMap, columns: &[String]) -> Result<Layout, MapError> {
        let find = |place: String, name: &str| {
            columns.iter().position(|c| c == name).ok_or_else(|| {
                let shown: Vec<&str> = columns.iter().take(12).map(String::as_str).collect();
                MapError::Invalid {
                    map: map.source.clone(),
                    place,
                    message: format!(
                        "the file has no column `{name}` (it has: {}{})",
                        shown.join(", "),
                        if columns.len() > shown.len() {
                            format!(", ... {} in all", columns.len())
                        } else {
                            String::new()
                        }
                    ),
                }
            })
        };
        let time = match &map.time {
            TimeSpec::Column(c) => TimeBase::Column(find(format!("time = \"{c}\""), c)?),
            TimeSpec::Rate(r) => TimeBase::Rate(*r),
        };
        let speed = match &map.speed {
            None => None,
            Some(SpeedSpec::Keyphasor(k)) => Some(SpeedSource::Keyphasor(find(
                format!("[speed] keyphasor = \"{k}\""),
                k,
            )?)),
            Some(SpeedSpec::Column(c)) => Some(SpeedSource::Column(find(
                format!("[speed] column = \"{c}\""),
                c,
            )?)),
            Some(SpeedSpec::Rpm(r)) => Some(SpeedSource::Rpm(*r)),
        };
        let mut inputs = Vec::new();
        for (i, c) in map.channels.iter().enumerate() {
            let column = find(
                format!("[[channel]] {}, column = \"{}\"", i + 1, c.column),
                &c.column,
            )?;
            inputs.push(Input {
                column,
                label: c.signal.clone(),
                to_si: c.to_si,
            });
        }
        Ok(Layout {
            time,
            inputs,
            speed,
            view: Some(map.view),
            mapped: true,
        })
    }

    /// The inputs' labels.
    pub fn labels(&self) -> Vec<String> {
        self.inputs.iter().map(|i| i.label.clone()).collect()
    }
}
