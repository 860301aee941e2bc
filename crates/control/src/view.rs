//! The joint space a control law works in: the coordinates it reads and drives, and the
//! dynamics in those coordinates. Every law of this crate is written once over a
//! [`DynamicsView`]: on a tree ([`TreeView`]) the coordinates are all the joints and the
//! quantities are the tree's (M, h, g, J, J̇q̇); on a closed-loop mechanism
//! ([`crate::ClosedView`]) they are the actuated joints and the constrained quantities
//! (M_a = GᵀMG, h_a, g_a = Gᵀg, J_a = JG, J̇_a q̇_a) of Featherstone 2008 §8. A law computes
//! the generalised efforts u (one per coordinate); [`guarded`] writes them into the tree
//! efforts τ (zero on the joints that are not coordinates) behind the safety layer.
use crate::controller::RobotState;
use crate::safety::Safety;
use crate::status::{ControlStatus, SafeReason};
use crate::ToolFrame;
use ambf_algorithms::{
    crba, forward_kinematics, frame_acceleration_bias, frame_jacobian_from_kinematics, gravity,
    nonlinear_effects, rnea, task_space_inverse_inertia_from_kinematics, ActuationMap, Data,
    LoopError, ReferenceFrame,
};
use ambf_model::Model;
use ambf_spatial::{Mat6, Se3, Vec6};
use nalgebra::{DMatrix, DVector, Matrix6xX};
use std::sync::Arc;

/// What the task-space laws need at the current state, in the view's m coordinates. Tool
/// quantities are `LocalWorldAligned`: the tool origin's linear and the angular velocity in
/// world axes.
pub struct TaskTerms<'a> {
    /// World pose of the tool frame.
    pub pose: Se3,
    /// Tool Jacobian J (6 × m): `[v; ω] = J q̇`.
    pub jacobian: &'a Matrix6xX<f64>,
    /// J̇ q̇: the tool's classical acceleration at zero coordinate acceleration.
    pub bias: Vec6,
    /// Λ⁻¹ = J M⁻¹ Jᵀ (Khatib 1987).
    pub lambda_inv: Mat6,
    /// The Cholesky factor L of M (M = L Lᵀ, lower triangle), m × m.
    pub chol: &'a DMatrix<f64>,
    /// The joint-space bias h = C q̇ + g (or g alone when Coriolis terms are not compensated).
    pub h: &'a DVector<f64>,
    /// The model indices of the coordinates (length m).
    pub coordinates: &'a [usize],
    /// The coordinates at which everything was evaluated (rad or m, length m).
    pub q: &'a [f64],
    /// The coordinate velocities at which everything was evaluated (length m).
    pub qd: &'a [f64],
}

/// The coordinates and dynamics a law is evaluated in. `set_state` is called once per
/// control step with the measured tree state (model order, length nv); the other methods
/// then refer to that state. Errors (a loop that does not close, a singular inertia) make
/// the controller use its safe output.
pub trait DynamicsView: Send {
    /// The model the view evaluates.
    fn model(&self) -> &Model;
    /// The model indices of the coordinates, in order (length m).
    fn coordinates(&self) -> &[usize];
    /// The reason the measured state must not be used, if any.
    fn check_state(&self, safety: &Safety, q: &[f64], qd: &[f64]) -> Option<SafeReason>;
    /// Evaluates the view at the measured tree state.
    fn set_state(&mut self, q: &[f64], qd: &[f64]) -> Result<(), LoopError>;
    /// The coordinates of the last `set_state` (length m).
    fn q(&self) -> &[f64];
    /// The coordinate velocities of the last `set_state` (length m).
    fn qd(&self) -> &[f64];
    /// Generalised gravity (length m).
    fn gravity(&mut self) -> Result<&DVector<f64>, LoopError>;
    /// Inverse dynamics `M q̈ + h` at the coordinate accelerations `qdd` (length m).
    fn inverse_dynamics(&mut self, qdd: &[f64]) -> Result<&DVector<f64>, LoopError>;
    /// The task-space terms of a tool frame; `coriolis`: h = C q̇ + g, else h = g.
    fn task(&mut self, tool: &ToolFrame, coriolis: bool) -> Result<TaskTerms<'_>, LoopError>;
    /// The kinematic part of [`DynamicsView::task`] alone, at the last `set_state`: the tool's
    /// world pose, its Jacobian J (6 × m, `[v; ω] = J q̇` in the view's coordinates) and the
    /// coordinate velocities q̇, without the dynamics.
    #[allow(clippy::type_complexity)]
    fn tool_jacobian(
        &mut self,
        tool: &ToolFrame,
    ) -> Result<(Se3, &Matrix6xX<f64>, &[f64]), LoopError>;
    /// The joint commands whose generalized forces are the coordinate efforts `u` (length m),
    /// into the tree efforts `tau` (zero on the joints that are not coordinates), at the last
    /// `set_state`: `u` itself where every effort is its joint's generalized force, else
    /// `B(q)⁻¹` of AMBF's actuation (`ambf_algorithms::ActuationMap`: a slider pushes at its
    /// two bodies' COMs, so its effort also turns the joints that carry both).
    fn commands(&mut self, u: &[f64], tau: &mut [f64]) -> Result<(), LoopError>;
    /// The inverse of [`DynamicsView::commands`]: the coordinate efforts `u` (length m) that
    /// the tree's joint commands `tau` (length nv, model order; entries on joints that are
    /// not coordinates, such as a closed arm's passive joints, are ignored) produce at the
    /// last `set_state` — `B(q) τ` on a tree, `Gᵀ B(q) S_a τ_a` on a closed arm.
    fn generalized_forces(&mut self, tau: &[f64], u: &mut [f64]) -> Result<(), LoopError>;
    /// The safe output (gravity compensation where possible, else zero), clamped.
    fn safe_output(
        &mut self,
        safety: &Safety,
        q: &[f64],
        tau: &mut [f64],
        reason: SafeReason,
    ) -> ControlStatus;
}

/// The tool's world pose and tree Jacobian (local-world-aligned) at the tree configuration
/// `q`: forward kinematics, then J from them (both views' [`DynamicsView::tool_jacobian`]).
pub(crate) fn tool_pose_jacobian<'d>(
    model: &Model,
    d: &'d mut Data,
    q: &[f64],
    tool: &ToolFrame,
) -> Result<(Se3, &'d Matrix6xX<f64>), ambf_algorithms::DynamicsError> {
    forward_kinematics(model, d, q)?;
    let pose = d.o_m_i[tool.link] * tool.placement;
    let j = frame_jacobian_from_kinematics(
        model,
        d,
        tool.link,
        &tool.placement,
        ReferenceFrame::LocalWorldAligned,
    )?;
    Ok((pose, j))
}

/// Runs a law over a view behind the safety layer: the state is checked, the view evaluated,
/// the law writes the generalised efforts into `u` (length m), and these go to their joints
/// in `tau` (zero elsewhere), clamped. A failing view, a failing law or a non-finite effort
/// gives the safe output instead.
pub(crate) fn guarded<V: DynamicsView>(
    view: &mut V,
    safety: &Safety,
    s: &RobotState,
    u: &mut [f64],
    tau: &mut [f64],
    law: impl FnOnce(&mut V, &mut [f64]) -> Result<(), LoopError>,
) -> ControlStatus {
    if let Some(reason) = view.check_state(safety, s.q, s.qd) {
        return view.safe_output(safety, s.q, tau, reason);
    }
    let ok = view.set_state(s.q, s.qd).is_ok()
        && law(view, u).is_ok()
        && u.iter().all(|x| x.is_finite())
        && view.commands(u, tau).is_ok()
        && tau.iter().all(|x| x.is_finite());
    if !ok {
        return view.safe_output(safety, s.q, tau, SafeReason::NonFiniteOutput);
    }
    ControlStatus {
        safe: None,
        saturated: safety.clamp(tau),
    }
}

/// The [`crate::Controller`] methods of a law over a view, for a type with the fields
/// `view: V` (a [`DynamicsView`]) and `safety: Safety`: its safety layer, its coordinates
/// (the view's) and its safe output (the view's, behind the safety layer).
macro_rules! guarded_accessors {
    () => {
        fn safety(&self) -> &$crate::Safety {
            &self.safety
        }
        fn safety_mut(&mut self) -> &mut $crate::Safety {
            &mut self.safety
        }
        fn coordinates(&self) -> &[usize] {
            self.view.coordinates()
        }
        fn safe_output(
            &mut self,
            q: &[f64],
            tau: &mut [f64],
            reason: $crate::SafeReason,
        ) -> $crate::ControlStatus {
            self.view.safe_output(&self.safety, q, tau, reason)
        }
    };
}
pub(crate) use guarded_accessors;

/// The tree view: every joint is a coordinate, the dynamics are the tree's (loops, if the
/// model has any, are cut).
pub struct TreeView {
    model: Arc<Model>,
    data: Data,
    actuation: ActuationMap,
    generalized: Vec<f64>,
    coords: Vec<usize>,
    q: Vec<f64>,
    qd: Vec<f64>,
    h: DVector<f64>,
}

impl TreeView {
    /// The view of `model`'s tree (all nv joints).
    pub fn new(model: Arc<Model>) -> Self {
        let n = model.nv;
        Self {
            data: Data::new(&model),
            actuation: ActuationMap::new(&model),
            generalized: vec![0.0; n],
            coords: (0..n).collect(),
            q: vec![0.0; n],
            qd: vec![0.0; n],
            h: DVector::zeros(n),
            model,
        }
    }
}

impl DynamicsView for TreeView {
    fn model(&self) -> &Model {
        &self.model
    }
    fn coordinates(&self) -> &[usize] {
        &self.coords
    }
    fn check_state(&self, safety: &Safety, q: &[f64], qd: &[f64]) -> Option<SafeReason> {
        safety.check_state(&self.model, q, qd)
    }
    fn set_state(&mut self, q: &[f64], qd: &[f64]) -> Result<(), LoopError> {
        self.q.copy_from_slice(q);
        self.qd.copy_from_slice(qd);
        Ok(())
    }
    fn q(&self) -> &[f64] {
        &self.q
    }
    fn qd(&self) -> &[f64] {
        &self.qd
    }
    fn gravity(&mut self) -> Result<&DVector<f64>, LoopError> {
        Ok(gravity(&self.model, &mut self.data, &self.q)?)
    }
    fn inverse_dynamics(&mut self, qdd: &[f64]) -> Result<&DVector<f64>, LoopError> {
        Ok(rnea(&self.model, &mut self.data, &self.q, &self.qd, qdd)?)
    }
    fn task(&mut self, tool: &ToolFrame, coriolis: bool) -> Result<TaskTerms<'_>, LoopError> {
        let (model, d) = (&*self.model, &mut self.data);
        let rf = ReferenceFrame::LocalWorldAligned;
        let bias =
            frame_acceleration_bias(model, d, &self.q, &self.qd, tool.link, &tool.placement, rf)?
                .to_vec6();
        if coriolis {
            self.h
                .copy_from(nonlinear_effects(model, d, &self.q, &self.qd)?);
        } else {
            self.h.copy_from(gravity(model, d, &self.q)?);
        }
        // frame_acceleration_bias left the world placements at q; CRBA adds M.
        crba(model, d, &self.q)?;
        let lambda_inv =
            *task_space_inverse_inertia_from_kinematics(model, d, tool.link, &tool.placement, rf)?;
        Ok(TaskTerms {
            pose: d.o_m_i[tool.link] * tool.placement,
            jacobian: &d.j,
            bias,
            lambda_inv,
            chol: &d.chol,
            h: &self.h,
            coordinates: &self.coords,
            q: &self.q,
            qd: &self.qd,
        })
    }
    fn tool_jacobian(
        &mut self,
        tool: &ToolFrame,
    ) -> Result<(Se3, &Matrix6xX<f64>, &[f64]), LoopError> {
        let (pose, j) = tool_pose_jacobian(&self.model, &mut self.data, &self.q, tool)?;
        Ok((pose, j, &self.qd))
    }
    fn safe_output(
        &mut self,
        safety: &Safety,
        q: &[f64],
        tau: &mut [f64],
        reason: SafeReason,
    ) -> ControlStatus {
        let mut status = safety.safe_output(&self.model, &mut self.data, q, tau, reason);
        if !self.actuation.is_identity() && q.iter().all(|x| x.is_finite()) {
            self.generalized.copy_from_slice(tau);
            let converted = self
                .actuation
                .update(&self.model, &mut self.data, q)
                .is_ok()
                && self.actuation.solve(&self.generalized, tau).is_ok();
            if !converted {
                tau.copy_from_slice(&self.generalized);
            }
            status.saturated |= safety.clamp(tau);
        }
        status
    }
    fn commands(&mut self, u: &[f64], tau: &mut [f64]) -> Result<(), LoopError> {
        if self.actuation.is_identity() {
            tau.copy_from_slice(u);
            return Ok(());
        }
        self.actuation
            .update(&self.model, &mut self.data, &self.q)?;
        Ok(self.actuation.solve(u, tau)?)
    }
    fn generalized_forces(&mut self, tau: &[f64], u: &mut [f64]) -> Result<(), LoopError> {
        if self.actuation.is_identity() {
            u.copy_from_slice(tau);
            return Ok(());
        }
        self.actuation
            .update(&self.model, &mut self.data, &self.q)?;
        self.actuation.apply(tau, u);
        Ok(())
    }
}
