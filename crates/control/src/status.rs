//! What a control step reports: whether the safe output replaced the law, and why; whether an
//! effort was clamped.

/// Why the safe output (gravity compensation, or zero) replaced the control law.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SafeReason {
    /// q or q̇ holds NaN or ±∞.
    NonFiniteState,
    /// A joint is outside its limits by more than the margin.
    OutsideJointLimits {
        /// The joint's coordinate index (model order).
        joint: usize,
    },
    /// The control law produced a non-finite effort (e.g. a singular task).
    NonFiniteOutput,
    /// The plant's measurement is older than the controller may act on, or missing.
    StaleState,
}

impl SafeReason {
    /// A short snake-case name for logs and bindings (`non_finite_state`, …).
    pub fn name(self) -> &'static str {
        match self {
            Self::NonFiniteState => "non_finite_state",
            Self::OutsideJointLimits { .. } => "outside_joint_limits",
            Self::NonFiniteOutput => "non_finite_output",
            Self::StaleState => "stale_state",
        }
    }
}

/// What happened in a control step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControlStatus {
    /// Set when the safe output (gravity compensation or zero) replaced the control law.
    pub safe: Option<SafeReason>,
    /// At least one effort was clamped to its limit.
    pub saturated: bool,
}
