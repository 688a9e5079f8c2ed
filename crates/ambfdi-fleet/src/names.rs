//! The subjects, streams and buckets of a fleet, all derived from one prefix.

use crate::FleetError;

/// The names a fleet with prefix `P` uses on the server.
///
/// | what | name |
/// |---|---|
/// | samples of machine `M` | subject `P.M.samples`, stream `P_SAMPLES` (`P.*.samples`) |
/// | per-window results | subject `P.M.windows`, stream `P_WINDOWS` (`P.*.windows`) |
/// | alarms and clears | subject `P.M.alarms`, stream `P_ALARMS` (`P.*.alarms`) |
/// | leases (one key per machine) | KV bucket `P_LEASES` |
/// | live instances | KV bucket `P_INSTANCES` |
/// | checkpoints (one key per machine) | KV bucket `P_CHECKPOINTS` |
///
/// Stream and bucket names use the prefix upper-cased with `.` and `-` as `_`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Names {
    prefix: String,
    upper: String,
}

impl Names {
    /// The names of prefix `prefix` (letters, digits, `_`, `-`, and `.` between tokens).
    ///
    /// # Errors
    /// [`FleetError::Name`] for an empty prefix or one with other characters.
    pub fn new(prefix: &str) -> Result<Names, FleetError> {
        let ok = !prefix.is_empty()
            && prefix
                .split('.')
                .all(|t| !t.is_empty() && t.chars().all(token_char));
        if !ok {
            return Err(FleetError::Name {
                what: "prefix",
                value: prefix.to_string(),
                rule: "letters, digits, `_`, `-`, and `.` between non-empty tokens",
            });
        }
        let upper = prefix
            .chars()
            .map(|c| match c {
                '.' | '-' => '_',
                c => c.to_ascii_uppercase(),
            })
            .collect();
        Ok(Names {
            prefix: prefix.to_string(),
            upper,
        })
    }

    /// The prefix.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// The samples subject of `machine`.
    pub fn samples(&self, machine: &str) -> String {
        format!("{}.{machine}.samples", self.prefix)
    }

    /// The per-window results subject of `machine`.
    pub fn windows(&self, machine: &str) -> String {
        format!("{}.{machine}.windows", self.prefix)
    }

    /// The alarms subject of `machine`.
    pub fn alarms(&self, machine: &str) -> String {
        format!("{}.{machine}.alarms", self.prefix)
    }

    /// The machine of a samples subject, if it is one of this fleet's.
    pub fn machine_of<'s>(&self, subject: &'s str) -> Option<&'s str> {
        let rest = subject.strip_prefix(&self.prefix)?.strip_prefix('.')?;
        let m = rest.strip_suffix(".samples")?;
        check_machine(m).ok().map(|()| m)
    }

    /// The samples stream.
    pub fn samples_stream(&self) -> String {
        format!("{}_SAMPLES", self.upper)
    }

    /// The windows stream.
    pub fn windows_stream(&self) -> String {
        format!("{}_WINDOWS", self.upper)
    }

    /// The alarms stream.
    pub fn alarms_stream(&self) -> String {
        format!("{}_ALARMS", self.upper)
    }

    /// The subjects of a stream of `kind` (`samples`, `windows`, `alarms`) of every machine.
    pub fn all(&self, kind: &str) -> String {
        format!("{}.*.{kind}", self.prefix)
    }

    /// The leases bucket.
    pub fn leases_bucket(&self) -> String {
        format!("{}_LEASES", self.upper)
    }

    /// The live instances bucket.
    pub fn instances_bucket(&self) -> String {
        format!("{}_INSTANCES", self.upper)
    }

    /// The checkpoints bucket.
    pub fn checkpoints_bucket(&self) -> String {
        format!("{}_CHECKPOINTS", self.upper)
    }
}

fn token_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_' || c == '-'
}

/// Check a machine name: one subject token and one KV key (letters, digits, `_`, `-`).
///
/// # Errors
/// [`FleetError::Name`].
pub fn check_machine(machine: &str) -> Result<(), FleetError> {
    if machine.is_empty() || machine.len() > 128 || !machine.chars().all(token_char) {
        return Err(FleetError::Name {
            what: "machine",
            value: machine.to_string(),
            rule: "1 to 128 letters, digits, `_` or `-`",
        });
    }
    Ok(())
}
