//! The controller interface: state in, joint efforts out.
use crate::safety::SafeReason;
use ambf_spatial::Force;
use std::fmt;

/// What a controller sees at one control step.
#[derive(Clone, Copy, Debug)]
pub struct RobotState<'a> {
    /// Time (s).
    pub t: f64,
    /// Joint positions and velocities in model order.
    pub q: &'a [f64],
    pub qd: &'a [f64],
    /// The measured external wrench on the tool (world axes, at the tool origin), if a force
    /// sensor is present.
    pub wrench_ext: Option<Force>,
}

/// What happened in a control step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControlStatus {
    /// Set when the safe output (gravity compensation or zero) replaced the control law.
    pub safe: Option<SafeReason>,
    /// At least one effort was clamped to its limit.
    pub saturated: bool,
}

/// Errors a controller returns instead of writing efforts (sizes that do not match the model).
#[derive(Debug, Clone, PartialEq)]
pub enum ControlError {
    Dimension {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    /// A configuration error found when the controller was built (bad gains, frames...).
    Config(String),
}

impl fmt::Display for ControlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Dimension {
                what,
                expected,
                got,
            } => write!(f, "{what} has {got} entries, expected {expected}"),
            Self::Config(m) => write!(f, "{m}"),
        }
    }
}

impl std::error::Error for ControlError {}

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

/// The sizes every `update` checks: q, q̇ and the effort buffer all of length n.
pub(crate) fn check_io(s: &RobotState, tau: &[f64], n: usize) -> Result<(), ControlError> {
    check_len("q", s.q, n)?;
    check_len("qd", s.qd, n)?;
    check_len("tau", tau, n)
}

/// A feedback law `τ = u(state, t)`.
pub trait Controller {
    /// Writes the joint efforts for `state` into `tau` (length nv).
    fn update(
        &mut self,
        state: &RobotState,
        tau: &mut [f64],
    ) -> Result<ControlStatus, ControlError>;
    /// A short name for logs and plots.
    fn name(&self) -> &str;
}
