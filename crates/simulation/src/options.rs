//! Simulation options.

/// How one step advances (q, q̇).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Integrator {
    /// Bullet's order within a step: body damping on q̇ₖ, then
    /// `q̇ₖ₊₁ = q̇_d + dt·q̈(qₖ, q̇_d, τ)`, then `qₖ₊₁ = qₖ + dt·q̇ₖ₊₁`.
    #[default]
    SemiImplicitEuler,
    /// Classical 4th-order Runge–Kutta on `(q̇, q̈)` with τ held over the step; body damping
    /// (when on) is applied first as a discrete operator (operator splitting, as Bullet does).
    Rk4,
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

/// Options of a [`crate::Simulator`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimOptions {
    /// Fixed step in seconds (AMBF: 1 ms).
    pub dt: f64,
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
