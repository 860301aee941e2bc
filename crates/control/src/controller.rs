//! The controller interface: state in, joint efforts out.
use crate::safety::Safety;
use crate::status::{ControlStatus, SafeReason};
use ambf_algorithms::LoopError;
use ambf_spatial::{Force, Vec6};

/// What a controller sees at one control step.
#[derive(Clone, Copy, Debug)]
pub struct RobotState<'a> {
    /// Time (s).
    pub t: f64,
    /// Joint positions (rad or m) in model order.
    pub q: &'a [f64],
    /// Joint velocities (rad/s or m/s) in model order.
    pub qd: &'a [f64],
    /// The measured external wrench on the tool (world axes, at the tool origin), if a force
    /// sensor is present.
    pub wrench_ext: Option<Force>,
}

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

/// The sizes every `update` checks: q, q̇ and the effort buffer all of length n.
pub(crate) fn check_io(s: &RobotState, tau: &[f64], n: usize) -> Result<(), ControlError> {
    check_len("q", s.q, n)?;
    check_len("qd", s.qd, n)?;
    check_len("tau", tau, n)
}

/// A feedback law `τ = u(state, t)` behind the safety layer.
///
/// Every law of this crate implements it, on the tree and on the closed mechanism alike, so
/// the runner, the bindings and any plant loop hold a `Box<dyn Controller>` and need no
/// knowledge of the law inside.
pub trait Controller: Send {
    /// Writes the joint efforts for `state` into `tau` (length nv, model order; zero on the
    /// joints the law does not drive).
    fn update(
        &mut self,
        state: &RobotState,
        tau: &mut [f64],
    ) -> Result<ControlStatus, ControlError>;
    /// A short name for logs and plots.
    fn name(&self) -> &str;
    /// The safety layer (effort limits, joint-limit margin).
    fn safety(&self) -> &Safety;
    /// The safety layer, to change its limits.
    fn safety_mut(&mut self) -> &mut Safety;
    /// The model indices of the joints that receive efforts (every joint on a tree, the
    /// actuated ones on a closed mechanism).
    fn coordinates(&self) -> &[usize];
    /// The safe output at configuration `q` (gravity compensation where it can be computed,
    /// else zero; clamped), flagged with `reason`: what a loop sends when it has no usable
    /// state for the law (a stale or missing measurement).
    fn safe_output(&mut self, q: &[f64], tau: &mut [f64], reason: SafeReason) -> ControlStatus;
    /// The task wrench `[f; n]` (world axes, at the tool origin) commanded by the last update of
    /// a task-space law; `None` for joint-space laws.
    fn task_wrench(&self) -> Option<Vec6> {
        None
    }
    /// The 6-D pose error `[position; orientation]` of the last update of a task-space law.
    fn task_error(&self) -> Option<Vec6> {
        None
    }
}
