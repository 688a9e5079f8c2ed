//! The diagnosis as typed values: a status, the faults (kind, location, estimate with its interval
//! and unit), the alternative explanations, the residuals over their thresholds, the fault kinds
//! the residuals in use cannot see, problems with the record's data, and notes. Prose comes only
//! from `Display`.

use std::fmt;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::bearing::AxisId;
use crate::fault::{FaultKind, Location, Unit};
use crate::simulation::View;

/// The verdict on a record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// No residual over its threshold, and the residuals in use see at least one fault kind.
    Healthy,
    /// One explanation.
    Fault,
    /// Several explanations, or residuals over their thresholds that no candidate explains.
    Ambiguous,
    /// The residuals in use see none of the fault kinds in this view: no verdict is possible.
    Inconclusive,
    /// The record was taken outside the detector's envelope (its speed band, its rate).
    OutOfEnvelope,
    /// The record's data cannot be diagnosed (a dead, saturated or implausible channel).
    Unusable,
}

impl Status {
    /// The status as written in JSON (`out-of-envelope`).
    pub fn name(self) -> &'static str {
        match self {
            Status::Healthy => "healthy",
            Status::Fault => "fault",
            Status::Ambiguous => "ambiguous",
            Status::Inconclusive => "inconclusive",
            Status::OutOfEnvelope => "out-of-envelope",
            Status::Unusable => "unusable",
        }
    }

    /// Anything but healthy.
    pub fn is_alarm(self) -> bool {
        matches!(self, Status::Fault | Status::Ambiguous)
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Which evidence an estimate comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Source {
    /// The passive networks (paper Table 1).
    Passive,
    /// The test-signal rows (method.md section 11).
    Active,
}

/// An estimate of a faulty parameter, absolute and in SI units, with a 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// The estimate.
    pub value: f64,
    /// 95 % interval `[low, high]`.
    pub interval: [f64; 2],
    /// Its unit.
    pub unit: Unit,
    /// Where it comes from.
    pub source: Source,
}

impl Estimate {
    /// Width of the interval.
    pub fn width(&self) -> f64 {
        self.interval[1] - self.interval[0]
    }
}

/// A diagnosed fault: kind, location and (where the residuals allow it) an estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct DiagnosedFault {
    /// Kind.
    pub kind: FaultKind,
    /// Location.
    pub location: Location,
    /// The estimated faulty parameter.
    pub estimate: Option<Estimate>,
}

impl DiagnosedFault {
    /// A fault without an estimate.
    pub fn new(kind: FaultKind, location: Location) -> Self {
        DiagnosedFault {
            kind,
            location,
            estimate: None,
        }
    }

    /// `kind:location`, e.g. `bias-current:z1`.
    pub fn key(&self) -> String {
        format!("{}:{}", self.kind.name(), self.location)
    }

    /// The same kind at the same location.
    pub fn same_as(&self, other: &DiagnosedFault) -> bool {
        self.kind == other.kind && self.location == other.location
    }
}

/// The wire form of a [`DiagnosedFault`]: `{kind, axis, estimate, interval, unit, source}`.
#[derive(Serialize, Deserialize)]
struct FaultWire {
    kind: FaultKind,
    axis: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    estimate: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    interval: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    unit: Option<Unit>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    source: Option<Source>,
}

impl Serialize for DiagnosedFault {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        FaultWire {
            kind: self.kind,
            axis: self.location.to_string(),
            estimate: self.estimate.map(|e| e.value),
            interval: self.estimate.map(|e| e.interval),
            unit: self.estimate.map(|e| e.unit),
            source: self.estimate.map(|e| e.source),
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for DiagnosedFault {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let w = FaultWire::deserialize(d)?;
        let location = Location::parse_for(w.kind, &w.axis).ok_or_else(|| {
            serde::de::Error::custom(format!("`{}` is not a location of {}", w.axis, w.kind))
        })?;
        let estimate = match (w.estimate, w.interval) {
            (Some(value), Some(interval)) => Some(Estimate {
                value,
                interval,
                unit: w.unit.unwrap_or(w.kind.unit()),
                source: w.source.unwrap_or(Source::Passive),
            }),
            _ => None,
        };
        Ok(DiagnosedFault {
            kind: w.kind,
            location,
            estimate,
        })
    }
}

impl fmt::Display for DiagnosedFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}", self.kind.words(), self.location)?;
        if let Some(e) = &self.estimate {
            let d = e.unit.decimals();
            write!(
                f,
                ": {:.d$} {} [{:.d$}, {:.d$}]",
                e.value, e.unit, e.interval[0], e.interval[1]
            )?;
        }
        Ok(())
    }
}

/// One explanation of a record: a set of simultaneous faults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hypothesis {
    /// The faults, each with its estimate where there is one.
    pub faults: Vec<DiagnosedFault>,
}

impl fmt::Display for Hypothesis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<String> = self.faults.iter().map(|x| x.to_string()).collect();
        f.write_str(&parts.join(" + "))
    }
}

/// A residual of the detector.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
pub enum ResidualId {
    /// A network's MSD (%).
    Network {
        /// Its name (`A1`, `A4c`, ...).
        name: String,
    },
    /// An active fit of a parameter at an axis: its relative deviation from nominal (%).
    ActiveFit {
        /// The axis.
        axis: AxisId,
        /// The parameter, named by the fault kind that changes it.
        parameter: FaultKind,
    },
}

impl fmt::Display for ResidualId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ResidualId::Network { name } => write!(f, "{name}"),
            ResidualId::ActiveFit { axis, parameter } => {
                write!(f, "active {} fit at {axis}", parameter.words())
            }
        }
    }
}

/// A residual over its threshold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Exceedance {
    /// Which residual.
    pub residual: ResidualId,
    /// Its value (%).
    pub value: f64,
    /// Its threshold (%).
    pub threshold: f64,
}

impl fmt::Display for Exceedance {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} {:.2} % (threshold {:.2} %)",
            self.residual, self.value, self.threshold
        )
    }
}

/// What would let a detector see a fault kind it is blind to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Remedy {
    /// Train with test signals (`train --inject AXES`) and record with them.
    InjectTestSignals,
    /// Record the coil currents as well.
    RecordCoilCurrents,
    /// No remedy this tool offers.
    None,
}

impl fmt::Display for Remedy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Remedy::InjectTestSignals => {
                "train with test signals (ambfdi train --inject AXES) and record with them on"
            }
            Remedy::RecordCoilCurrents => "record the coil currents",
            Remedy::None => "no residual of this tool sees it",
        })
    }
}

/// A fault kind the residuals in use cannot see at any location in this view.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct BlindSpot {
    /// The fault kind.
    pub kind: FaultKind,
    /// What would see it.
    pub remedy: Remedy,
}

/// A problem with the record's data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "problem", rename_all = "kebab-case")]
pub enum DataProblem {
    /// The channel is constant over the record.
    Dead {
        /// The channel.
        channel: String,
        /// Its constant value.
        value: f64,
    },
    /// The channel sits at its extreme values for a large part of the record.
    Saturated {
        /// The channel.
        channel: String,
        /// Fraction of samples at the minimum or maximum.
        fraction: f64,
    },
    /// The channel's RMS is far from what the model predicts (a units mistake?).
    Implausible {
        /// The channel.
        channel: String,
        /// RMS of the record.
        rms: f64,
        /// RMS the healthy model predicts.
        expected_rms: f64,
    },
    /// A bearing displacement whose RMS exceeds the bearing's air gap: not a rotor in its bearing.
    BeyondAirGap {
        /// The channel.
        channel: String,
        /// RMS of the record (m).
        rms: f64,
        /// The air gap (m).
        air_gap: f64,
    },
    /// A residual could not be computed from the record (zero or non-finite correlations).
    NotComputable {
        /// The residual (a network's name).
        residual: String,
    },
}

impl DataProblem {
    /// The channel (or residual) concerned.
    pub fn channel(&self) -> &str {
        match self {
            DataProblem::Dead { channel, .. }
            | DataProblem::Saturated { channel, .. }
            | DataProblem::Implausible { channel, .. }
            | DataProblem::BeyondAirGap { channel, .. } => channel,
            DataProblem::NotComputable { residual } => residual,
        }
    }
}

impl fmt::Display for DataProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DataProblem::Dead { channel, value } => {
                write!(
                    f,
                    "channel {channel} is dead (constant {value:e} over the record)"
                )
            }
            DataProblem::Saturated { channel, fraction } => write!(
                f,
                "channel {channel} is saturated ({:.1} % of its samples at its extremes)",
                100.0 * fraction
            ),
            DataProblem::Implausible {
                channel,
                rms,
                expected_rms,
            } => write!(
                f,
                "channel {channel} has an RMS of {rms:.3e}, {:.3e} times the {expected_rms:.3e} the model predicts (a units mistake?)",
                rms / expected_rms
            ),
            DataProblem::BeyondAirGap {
                channel,
                rms,
                air_gap,
            } => write!(
                f,
                "channel {channel} has an RMS displacement of {rms:.3e} m, beyond the bearing's air gap of {air_gap:.3e} m (a units mistake?)"
            ),
            DataProblem::NotComputable { residual } => write!(
                f,
                "residual {residual} cannot be computed from the record (its correlations are zero or not finite)"
            ),
        }
    }
}

/// A typed remark on the diagnosis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "note", rename_all = "kebab-case")]
pub enum Note {
    /// The passive networks point at an electrical fault at an axis with test signals, and the
    /// test signal does not confirm it.
    PassiveNotConfirmed {
        /// The fault the networks point at.
        fault: DiagnosedFault,
    },
    /// In this view the test signal cannot tell these kinds apart at this location.
    Indistinguishable {
        /// The location.
        location: String,
        /// The kinds.
        kinds: Vec<FaultKind>,
        /// The view.
        view: View,
    },
    /// Thresholds scaled from the calibration window to the record's.
    ThresholdsScaled {
        /// Calibration window (s).
        from_s: f64,
        /// Record window (s).
        to_s: f64,
    },
    /// The record's speed, and the detector's band.
    Speed {
        /// Speed of the record (rpm).
        rpm: f64,
        /// The detector's band (rpm).
        band: [f64; 2],
    },
    /// The test-signal rows decide relative to a commissioned healthy state.
    Commissioned {
        /// Healthy test-signal periods the baseline was learned from.
        periods: usize,
    },
    /// Test lines dropped for this record (a running-speed harmonic near them).
    LinesDropped {
        /// The dropped lines (Hz).
        lines_hz: Vec<f64>,
        /// Growth of the estimates' intervals.
        interval_growth: f64,
    },
}

impl fmt::Display for Note {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Note::PassiveNotConfirmed { fault } => write!(
                f,
                "the passive networks point at {} {} but the test signal does not confirm it",
                fault.kind.words(),
                fault.location
            ),
            Note::Indistinguishable {
                location,
                kinds,
                view,
            } => write!(
                f,
                "at {location} the test signal cannot tell apart {} in the {} view",
                kinds
                    .iter()
                    .map(|k| k.words())
                    .collect::<Vec<_>>()
                    .join(" and "),
                view.name()
            ),
            Note::ThresholdsScaled { from_s, to_s } => write!(
                f,
                "thresholds scaled by sqrt({from_s} s / {to_s} s) from the calibration window"
            ),
            Note::Speed { rpm, band } => write!(
                f,
                "record at {rpm:.0} rpm; the detector covers {:.0}-{:.0} rpm",
                band[0], band[1]
            ),
            Note::Commissioned { periods } => write!(
                f,
                "faults are changes from the commissioned healthy state ({periods} test-signal periods of the machine's own records), estimates as nominal x estimate / baseline"
            ),
            Note::LinesDropped {
                lines_hz,
                interval_growth,
            } => write!(
                f,
                "{} test line(s) near the running-speed harmonics dropped ({} Hz); intervals x{interval_growth:.3}",
                lines_hz.len(),
                lines_hz
                    .iter()
                    .map(|l| format!("{l:.0}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }
}
