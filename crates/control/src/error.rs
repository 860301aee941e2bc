//! Errors of the control layer: sizes that do not fit the model, and configurations that cannot
//! be built.

use ambf_algorithms::LoopError;

/// Errors a controller returns instead of writing efforts.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// An input or parameter has the wrong length.
    #[error("{what} has {got} entries, expected {expected}")]
    Dimension {
        /// What has the wrong length.
        what: &'static str,
        /// The length the model needs.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A configuration error found when the controller was built (bad gains, frames...).
    #[error("{0}")]
    Config(String),
    /// The actuated set given for a closed-loop view is out of range, repeated, or leaves a
    /// passive coordinate unconstrained; the source is the loop error.
    #[error("{0}")]
    Actuation(#[source] LoopError),
    /// A closed-loop view's loops do not close from the neutral configuration; the source is
    /// the loop error.
    #[error("the model's loops do not close at q = 0: {0}")]
    NotClosed(#[source] LoopError),
}

pub(crate) fn check_len(what: &'static str, v: &[f64], n: usize) -> Result<(), ControlError> {
    if v.len() == n {
        Ok(())
    } else {
        Err(ControlError::Dimension {
            what,
            expected: n,
            got: v.len(),
        })
    }
}
