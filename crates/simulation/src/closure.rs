//! Loop closures in the simulator ([`LoopMode::Exact`] and [`LoopMode::Soft`]): the
//! independent coordinates the integrators advance, the constrained accelerations, the
//! damping projection and the soft-closure impulse. Allocation-free after construction.
use crate::damping::BodyDamping;
use crate::dynamics::Dynamics;
use crate::error::SimError;
use crate::options::LoopMode;
use ambf_algorithms::linalg::{cholesky_in_place, cholesky_solve};
use ambf_algorithms::{
    closed_forward_dynamics, closed_mass_matrix, loop_impulse, solve_closure, velocity_map, Data,
    LoopData, LoopImpulse,
};
use ambf_model::Model;
use nalgebra::{DMatrix, DVector};

/// Tolerance (m) and iteration cap of the position closure in the simulator.
pub(crate) const CLOSURE_TOL: f64 = 1e-12;
const CLOSURE_ITER: usize = 50;

#[derive(Clone, Debug)]
pub(crate) struct Closure {
    exact: bool,
    pub loops: LoopData,
    impulse: Option<LoopImpulse>,
    tau_a: Vec<f64>,
    chol: DMatrix<f64>,
    rhs: DVector<f64>,
    /// A tree-coordinate buffer: the damped momentum, or the total effort τ + τ_ext.
    momentum: Vec<f64>,
}

impl Closure {
    /// `None` when the loops are cut or the model has none.
    pub fn new(model: &Model, mode: LoopMode) -> Option<Self> {
        if model.loops.is_empty() {
            return None;
        }
        let impulse = match mode {
            LoopMode::Cut => return None,
            LoopMode::Exact => None,
            LoopMode::Soft(p) => Some(LoopImpulse::new(model, p)),
        };
        let loops = LoopData::new(model);
        let na = loops.actuated.len();
        Some(Self {
            exact: impulse.is_none(),
            loops,
            impulse,
            tau_a: vec![0.0; na],
            chol: DMatrix::zeros(na, na),
            rhs: DVector::zeros(na),
            momentum: vec![0.0; model.nv],
        })
    }

    /// Whether the integrators advance only the actuated coordinates.
    pub fn exact(&self) -> bool {
        self.exact
    }

    /// Solves the passive coordinates of `q` (warm start: `q` itself).
    pub fn close(&mut self, model: &Model, data: &mut Data, q: &mut [f64]) -> Result<(), SimError> {
        solve_closure(model, data, &mut self.loops, q, CLOSURE_TOL, CLOSURE_ITER)
            .map(|_| ())
            .map_err(SimError::Closure)
    }

    /// Tree velocities `q̇ = G q̇_a` at the closed `q` into `qd`.
    pub fn tree_velocity(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        qd_a: &[f64],
        qd: &mut [f64],
    ) -> Result<(), SimError> {
        let g = velocity_map(model, data, &mut self.loops, q)?;
        for (r, v) in qd.iter_mut().enumerate() {
            *v = (0..qd_a.len()).map(|c| g[(r, c)] * qd_a[c]).sum();
        }
        Ok(())
    }

    /// `q̈_a = M_a⁻¹ (Gᵀ(τ + τ_ext) − h_a)` at the closed `q` with tree velocities `qd`
    /// (= G q̇_a) into `qdd_a`.
    #[allow(clippy::too_many_arguments)]
    pub fn accel(
        &mut self,
        dynamics: &mut Dynamics,
        t: f64,
        q: &[f64],
        qd: &[f64],
        qd_a: &[f64],
        tau: &[f64],
        qdd_a: &mut [f64],
        record: bool,
    ) -> Result<(), SimError> {
        let total = dynamics.total_effort(t, q, qd, tau, record)?;
        self.momentum.copy_from_slice(total);
        let g = velocity_map(&dynamics.model, &mut dynamics.data, &mut self.loops, q)?;
        let total = &self.momentum;
        for (c, ta) in self.tau_a.iter_mut().enumerate() {
            *ta = (0..total.len()).map(|r| g[(r, c)] * total[r]).sum();
        }
        let a = closed_forward_dynamics(
            &dynamics.model,
            &mut dynamics.data,
            &mut self.loops,
            q,
            qd_a,
            &self.tau_a,
        )?;
        qdd_a.copy_from_slice(a.as_slice());
        Ok(())
    }

    /// Body damping of a rigidly closed mechanism: the damped momentum projected with the
    /// closed inertia, `q̇_a⁺ = M_a⁻¹ Gᵀ Σ_i J_iᵀ I_i D_i J_i q̇` (the scalar fast path when
    /// every factor is equal), into `qd_a`.
    pub fn damp(
        &mut self,
        model: &Model,
        data: &mut Data,
        damping: &mut BodyDamping,
        q: &[f64],
        qd: &[f64],
        qd_a: &mut [f64],
    ) -> Result<(), SimError> {
        if let Some(s) = damping.uniform_factor() {
            for (c, &k) in self.loops.actuated.iter().enumerate() {
                qd_a[c] = s * qd[k];
            }
            return Ok(());
        }
        damping.momentum(model, data, q, qd, &mut self.momentum)?;
        let ma = closed_mass_matrix(model, data, &mut self.loops, q)?;
        self.chol.copy_from(ma);
        if !cholesky_in_place(&mut self.chol) {
            return Err(SimError::Dynamics(
                ambf_algorithms::DynamicsError::NotPositiveDefinite,
            ));
        }
        let g = &self.loops.g_map;
        for c in 0..self.rhs.len() {
            self.rhs[c] = (0..qd.len()).map(|r| g[(r, c)] * self.momentum[r]).sum();
        }
        cholesky_solve(&self.chol, &mut self.rhs);
        qd_a.copy_from_slice(self.rhs.as_slice());
        Ok(())
    }

    /// The soft-closure impulse on `qd` at `q` (no-op for the exact closure).
    pub fn impulse(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        qd: &mut [f64],
        dt: f64,
    ) -> Result<(), SimError> {
        match &mut self.impulse {
            Some(imp) => Ok(loop_impulse(model, data, &mut self.loops, imp, q, qd, dt)?),
            None => Ok(()),
        }
    }

    /// Largest pivot residual of the loops at `q` (m).
    pub fn residual(&mut self, model: &Model, data: &mut Data, q: &[f64]) -> f64 {
        match ambf_algorithms::loop_constraints(model, data, &mut self.loops, q) {
            Ok(()) => self
                .loops
                .phi_pos
                .iter()
                .fold(0.0_f64, |m, x| m.max(x.abs())),
            Err(_) => f64::NAN,
        }
    }
}
