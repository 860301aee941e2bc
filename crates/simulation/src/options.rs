//! Simulation options.

/// How one step advances (q, q̇).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Integrator {
    /// AMBF's step as its recordings show it: `q̇ₖ₊₁ = D(q̇ₖ) + dt·q̈(qₖ, q̇ₖ, τ)` (the body
    /// damping D of the old velocity, the acceleration at the velocity before it), then
    /// `qₖ₊₁ = qₖ + dt·q̇ₖ₊₁` (docs/stepping.md §8).
    #[default]
    SemiImplicitEuler,
    /// Classical 4th-order Runge–Kutta on `(q̇, q̈)` with τ held over the step; body damping
    /// (when on) is applied first as a discrete operator (operator splitting, not AMBF's
    /// order: RK4 is there for accuracy and energy checks).
    Rk4,
}

impl Integrator {
    /// Every spelling [`Integrator::from_str`](std::str::FromStr) accepts (`euler` is short for
    /// `semi_implicit_euler`).
    pub const NAMES: [&'static str; 3] = ["semi_implicit_euler", "euler", "rk4"];

    /// The keyword (`semi_implicit_euler`, `rk4`).
    pub fn name(self) -> &'static str {
        match self {
            Self::SemiImplicitEuler => "semi_implicit_euler",
            Self::Rk4 => "rk4",
        }
    }
}

impl std::str::FromStr for Integrator {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "semi_implicit_euler" | "euler" => Ok(Self::SemiImplicitEuler),
            "rk4" => Ok(Self::Rk4),
            _ => Err(format!(
                "integrator must be 'semi_implicit_euler' (or 'euler') or 'rk4', got {s:?}"
            )),
        }
    }
}

/// How the loop closures of a model with loops (the MTM, PSM, ECM) are simulated.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum LoopMode {
    /// Loops cut: the spanning tree alone, the "serial" mechanism the earlier code simulated.
    #[default]
    Cut,
    /// Rigid loops by coordinate partitioning: the actuated coordinates are integrated with
    /// the constrained dynamics `q̈_a = M_a⁻¹ (Gᵀ(τ + τ_ext) − h_a)`, the passive ones are solved
    /// from the closure at every stage; the closure residual stays at the solver's tolerance.
    Exact,
    /// AMBF's soft closure: every tree coordinate is integrated and each step ends with a
    /// Baumgarte/CFM constraint impulse, as Bullet closes AMBF's loop joints.
    Soft(ambf_algorithms::SoftClosure),
}

impl LoopMode {
    /// Every spelling [`LoopMode::from_str`](std::str::FromStr) accepts.
    pub const NAMES: [&'static str; 3] = ["cut", "exact", "soft"];

    /// The keyword (`cut`, `exact`, `soft`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Cut => "cut",
            Self::Exact => "exact",
            Self::Soft(_) => "soft",
        }
    }

    /// Whether the loops are closed (exactly or softly).
    pub fn is_closed(self) -> bool {
        self != Self::Cut
    }
}

impl std::fmt::Display for LoopMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for LoopMode {
    type Err = String;
    /// `cut`, `exact` or `soft` (AMBF's closure with its default parameters).
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "cut" => Ok(Self::Cut),
            "exact" => Ok(Self::Exact),
            "soft" => Ok(Self::Soft(ambf_algorithms::SoftClosure::default())),
            _ => Err(format!("loops must be 'cut', 'exact' or 'soft', got {s:?}")),
        }
    }
}

/// Options of a [`crate::Simulator`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimOptions {
    /// Fixed step in seconds (AMBF: 1 ms).
    pub dt: f64,
    /// The integration scheme.
    pub integrator: Integrator,
    /// AMBF/Bullet body damping `v ← v·(1 − d)^dt` of every body's COM twist.
    pub body_damping: bool,
    /// Steps between `step(τ)` receiving τ and τ acting: 1 as in AMBF over ROS (a command
    /// applied after step k acts during step k + 1), 0 for an ideal actuator.
    pub latency_steps: usize,
    /// Bullet hinge/slider limits: clamp q and stop the outward velocity (inelastic). With
    /// [`LoopMode::Exact`] they act on the actuated coordinates.
    pub joint_limits: bool,
    /// The loop closures (no effect on models without loops).
    pub loops: LoopMode,
}

/// The longest command latency a [`crate::Simulator`] accepts, in steps (10 s at AMBF's 1 ms):
/// the command queue holds this many effort vectors.
pub const MAX_LATENCY_STEPS: usize = 10_000;
/// The largest step accepted, in seconds.
pub const MAX_DT: f64 = 0.1;

impl SimOptions {
    /// Refuses options no simulation can run with: `dt` not in (0, [`MAX_DT`]], or
    /// `latency_steps` above [`MAX_LATENCY_STEPS`] (the scenario loader and Python both call
    /// this, so the same values are refused everywhere).
    pub fn check(&self) -> Result<(), crate::SimError> {
        if !(self.dt > 0.0 && self.dt <= MAX_DT) {
            return Err(crate::SimError::InvalidValue(format!(
                "dt = {} s must be positive and at most {MAX_DT} s",
                self.dt
            )));
        }
        if self.latency_steps > MAX_LATENCY_STEPS {
            return Err(crate::SimError::InvalidValue(format!(
                "latency_steps = {} is more than {MAX_LATENCY_STEPS} steps",
                self.latency_steps
            )));
        }
        Ok(())
    }
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            dt: 0.001,
            integrator: Integrator::SemiImplicitEuler,
            body_damping: true,
            latency_steps: 1,
            joint_limits: true,
            loops: LoopMode::Cut,
        }
    }
}

impl SimOptions {
    /// The ideal variant: no damping, no latency, no limits (for energy and analytic checks).
    pub fn ideal(integrator: Integrator) -> Self {
        Self {
            integrator,
            body_damping: false,
            latency_steps: 0,
            joint_limits: false,
            ..Self::default()
        }
    }
}
