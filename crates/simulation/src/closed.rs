//! The rigidly closed plant of a loop mechanism (the MTM, PSM and ECM with their loops
//! closed): a [`Simulator`] with [`LoopMode::Exact`], seen through the actuated coordinates.
//! The actuated coordinates are integrated with the constrained dynamics
//! `q̈_a = M_a⁻¹ (τ_a − h_a)` (virtual work `τ_a = Gᵀ τ` of the tree efforts), and at every
//! stage the passive coordinates are solved from the closure, so the loops never drift apart.
use crate::error::SimError;
use crate::options::{Integrator, LoopMode, SimOptions};
use crate::simulator::Simulator;
use ambf_model::Model;

/// A loop mechanism simulated with its loops rigidly closed, in actuated coordinates (see the
/// module docs).
pub struct ClosedLoopSimulator {
    sim: Simulator,
    qd_a: Vec<f64>,
    qd_full: Vec<f64>,
}

impl ClosedLoopSimulator {
    /// The exact plant (no body damping, no latency, no limits), at the neutral
    /// configuration with its loops closed, at rest.
    pub fn new(model: Model, dt: f64, integrator: Integrator) -> Result<Self, SimError> {
        Self::with_options(
            model,
            SimOptions {
                dt,
                loops: LoopMode::Exact,
                ..SimOptions::ideal(integrator)
            },
        )
    }

    /// With any simulator options (damping, latency, limits...); `opts.loops` is set to
    /// [`LoopMode::Exact`].
    pub fn with_options(model: Model, mut opts: SimOptions) -> Result<Self, SimError> {
        if !(opts.dt > 0.0 && opts.dt.is_finite()) {
            return Err(SimError::Invalid {
                what: "time step",
                why: "must be positive and finite",
            });
        }
        opts.loops = LoopMode::Exact;
        let n = model.nv;
        let q0 = model.neutral();
        let mut s = Self {
            sim: Simulator::new(model, opts),
            qd_a: vec![],
            qd_full: vec![0.0; n],
        };
        s.qd_a = vec![0.0; s.sim.independent().len()];
        let zero = vec![0.0; s.qd_a.len()];
        s.reset(&q0, &zero)?;
        Ok(s)
    }

    /// Sets the state: the actuated entries of `q` (its passive entries are the closure's
    /// starting guess) and the actuated velocities.
    pub fn reset(&mut self, q: &[f64], qd_a: &[f64]) -> Result<(), SimError> {
        if qd_a.len() != self.qd_a.len() {
            return Err(SimError::Dimension {
                what: "qd_a",
                expected: self.qd_a.len(),
                got: qd_a.len(),
            });
        }
        self.qd_full.fill(0.0);
        for (c, &k) in self.sim.independent().iter().enumerate() {
            self.qd_full[k] = qd_a[c];
        }
        self.sim.reset(q, &self.qd_full)?;
        self.qd_a.copy_from_slice(qd_a);
        Ok(())
    }

    /// One step under the tree efforts `tau` (length nv; on the actuated joints in practice).
    pub fn step(&mut self, tau: &[f64]) -> Result<(), SimError> {
        self.sim.step(tau)?;
        let (sim, qd_a) = (&self.sim, &mut self.qd_a);
        for (c, &k) in sim.independent().iter().enumerate() {
            qd_a[c] = sim.qd()[k];
        }
        Ok(())
    }

    /// The command acting before t = 0 (see [`Simulator::hold_command`]).
    pub fn hold_command(&mut self, tau: &[f64]) -> Result<(), SimError> {
        self.sim.hold_command(tau)
    }

    /// Tree coordinates (closed) and tree velocities `G q̇_a`.
    pub fn q(&self) -> &[f64] {
        self.sim.q()
    }
    /// Tree velocities `G q̇_a` (rad/s or m/s, model order).
    pub fn qd(&self) -> &[f64] {
        self.sim.qd()
    }
    /// The actuated velocities q̇_a (in the order of [`ClosedLoopSimulator::actuated`]).
    pub fn qd_actuated(&self) -> &[f64] {
        &self.qd_a
    }
    /// The actuated coordinates (model indices): the ADF's non-passive tree joints.
    pub fn actuated(&self) -> &[usize] {
        self.sim.independent()
    }
    /// Simulated time (s).
    pub fn t(&self) -> f64 {
        self.sim.t()
    }
    /// The simulated model.
    pub fn model(&self) -> &Model {
        self.sim.model()
    }
    /// The underlying simulator (disturbances, obstacles, sensors, reports).
    pub fn simulator(&mut self) -> &mut Simulator {
        &mut self.sim
    }
    /// Largest pivot residual of the loops at the current configuration (m).
    pub fn closure_residual(&mut self) -> f64 {
        self.sim.closure_residual()
    }
    /// T + V.
    pub fn energy(&mut self) -> f64 {
        self.sim.energy()
    }
}
