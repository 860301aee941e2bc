//! Errors of the simulator: bad inputs and a state that stopped being finite.
use ambf_algorithms::{DynamicsError, LoopError};

/// Why the simulator refused an input or an option, or stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// An input vector has the wrong length.
    #[error("{what} has {got} entries, the model has {expected} joint coordinates")]
    Dimension {
        /// The argument's name (`q`, `qd`, `tau`, …).
        what: &'static str,
        /// The length the model needs.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// An input contains NaN or ±∞.
    #[error("{what} is not finite (entry {index})")]
    NotFinite {
        /// The argument's name.
        what: &'static str,
        /// The first non-finite entry.
        index: usize,
    },
    /// A link index outside the moving links `1..=nv`.
    #[error("link index {0} is not a moving link of the model")]
    UnknownLink(usize),
    /// An option or parameter out of its domain.
    #[error("invalid {what}: {why}")]
    Invalid {
        /// The option or parameter.
        what: &'static str,
        /// The domain it must be in.
        why: &'static str,
    },
    /// A value out of its domain, with the reason (names the value).
    #[error("{0}")]
    InvalidValue(String),
    /// A start outside a joint's limits.
    #[error("the initial position of joint `{joint}` = {value} is outside its limits [{lower}, {upper}]")]
    OutsideLimits {
        /// The joint's name.
        joint: String,
        /// Its initial position (rad or m).
        value: f64,
        /// Its lower limit.
        lower: f64,
        /// Its upper limit.
        upper: f64,
    },
    /// The step produced a non-finite state; the simulator kept the last finite one.
    #[error(
        "the state became non-finite at t = {} s, first at joint '{joint}' ({context}); the \
         last finite state was kept",
        crate::report::Seconds(*t)
    )]
    Diverged {
        /// The time (s) at the start of the step that diverged (that of the kept state).
        t: f64,
        /// The first joint whose position or velocity became non-finite.
        joint: String,
        /// What went into the step: the largest applied effort and the largest velocity
        /// before it, with their joints.
        context: String,
    },
    /// A dynamics algorithm refused its inputs; the source is that error.
    #[error("{0}")]
    Dynamics(#[from] DynamicsError),
    /// The loops of a closed-loop mechanism could not be closed; the source is the
    /// closure's error.
    #[error("loop closure: {0}")]
    Closure(#[source] LoopError),
}

pub(crate) fn check_len(what: &'static str, v: &[f64], n: usize) -> Result<(), SimError> {
    if v.len() != n {
        return Err(SimError::Dimension {
            what,
            expected: n,
            got: v.len(),
        });
    }
    check_finite(what, v)
}

pub(crate) fn check_finite(what: &'static str, v: &[f64]) -> Result<(), SimError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(SimError::NotFinite { what, index }),
        None => Ok(()),
    }
}
