//! The fleet's errors.

use ambfdi::monitor::MonitorError;

use crate::block::BlockError;
use crate::config::ConfigError;

/// Errors of the fleet: bad names and files, blocks that do not decode or fit, the server.
#[derive(Debug, thiserror::Error)]
pub enum FleetError {
    /// A prefix or machine name that cannot be a subject token or a key.
    #[error("{what} {value:?}: expected {rule}")]
    Name {
        /// `prefix` or `machine`.
        what: &'static str,
        /// The name.
        value: String,
        /// What a name may hold.
        rule: &'static str,
    },
    /// The fleet file.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A record to publish that cannot be read.
    #[error("{0}")]
    Record(String),
    /// A sample block that does not decode.
    #[error("machine {machine}: samples message {seq}: {source}")]
    Block {
        /// The machine.
        machine: String,
        /// The samples stream's sequence of the message.
        seq: u64,
        /// What is wrong with it.
        source: BlockError,
    },
    /// A machine's blocks that do not fit its detector or map, or change on the way.
    #[error("machine {machine}: {message}")]
    Machine {
        /// The machine.
        machine: String,
        /// What is wrong.
        message: String,
    },
    /// A machine's monitor failed.
    #[error("machine {machine}: {source}")]
    Monitor {
        /// The machine.
        machine: String,
        /// The monitor's error.
        source: Box<MonitorError>,
    },
    /// The NATS server: connecting, a stream, a bucket, a publish.
    #[error("NATS: {what}: {message}")]
    Nats {
        /// What was being done.
        what: String,
        /// The client's error.
        message: String,
    },
}

impl FleetError {
    /// A server error while doing `what`.
    pub fn nats(what: impl Into<String>, e: impl std::fmt::Display) -> FleetError {
        FleetError::Nats {
            what: what.into(),
            message: e.to_string(),
        }
    }
}
