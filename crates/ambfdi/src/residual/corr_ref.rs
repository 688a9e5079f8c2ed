//! A zero-lag correlation `R(a, b)` named by signal labels: what networks read and records supply.

use serde::{Deserialize, Serialize};

use super::ResidualError;
use crate::closed_loop::ClosedLoop;

/// A zero-lag correlation named by state (channel) labels.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct CorrRef {
    /// First signal.
    pub a: String,
    /// Second signal.
    pub b: String,
}

impl CorrRef {
    /// `R(a, b)`.
    pub fn new(a: &str, b: &str) -> Self {
        CorrRef {
            a: a.to_string(),
            b: b.to_string(),
        }
    }

    /// Parse `R(a,b)` (spaces allowed).
    ///
    /// # Errors
    /// [`ResidualError::Spec`] quoting the text.
    pub fn parse(s: &str) -> Result<Self, ResidualError> {
        let t = s.trim();
        let inner = t
            .strip_prefix("R(")
            .and_then(|r| r.strip_suffix(')'))
            .ok_or_else(|| ResidualError::Spec(format!("`{s}` is not of the form R(a,b)")))?;
        let (a, b) = inner
            .split_once(',')
            .ok_or_else(|| ResidualError::Spec(format!("`{s}` needs two signals, R(a,b)")))?;
        let (a, b) = (a.trim(), b.trim());
        if a.is_empty() || b.is_empty() {
            return Err(ResidualError::Spec(format!(
                "`{s}` has an empty signal name"
            )));
        }
        Ok(CorrRef::new(a, b))
    }

    /// State indices in a closed loop.
    ///
    /// # Errors
    /// [`ResidualError::UnknownSignal`] naming a signal that is not a state.
    pub fn indices(&self, cl: &ClosedLoop) -> Result<(usize, usize), ResidualError> {
        let f = |l: &str| {
            cl.state_index(l)
                .ok_or_else(|| ResidualError::UnknownSignal {
                    correlation: self.clone(),
                    signal: l.to_string(),
                })
        };
        Ok((f(&self.a)?, f(&self.b)?))
    }
}

impl std::fmt::Display for CorrRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "R({},{})", self.a, self.b)
    }
}
