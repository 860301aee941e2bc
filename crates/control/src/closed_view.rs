//! The closed-loop view: the control laws on a mechanism with kinematic loops (the full MTM,
//! PSM, ECM), in actuated coordinates q_a (Featherstone 2008, §8.3).
//!
//! At the measured (q_a, q̇_a) the loops are closed (Newton on the passive coordinates,
//! warm-started from the last solution), and with the velocity map `q̇ = G q̇_a` and
//! `q̈ = G q̈_a + c` (ambf-algorithms' closed dynamics):
//!
//! - `M_a = Gᵀ M G`, `h_a = Gᵀ RNEA(q, G q̇_a, c)` (gravity included), `g_a = Gᵀ g`;
//! - inverse dynamics `τ_a = Gᵀ RNEA(q, q̇, G q̈_a + c) = M_a q̈_a + h_a`;
//! - the tool Jacobian `J_a = J G` (J the tree Jacobian of the tool frame) and its bias
//!   `J̇_a q̇_a = J̇ q̇ + J c`, the tool acceleration at q̈_a = 0 (J̇ q̇ is the acceleration at
//!   q̈ = 0, and q̈_a = 0 means q̈ = c);
//! - `Λ_a⁻¹ = J_a M_a⁻¹ J_aᵀ`, inverted (damped) by the law as on a tree (Khatib 1987).
//!
//! Virtual work makes the actuated efforts τ_a act on the real arm as they are (the
//! passive joints get none). Nothing allocates after [`ClosedView::new`].
use crate::error::ControlError;
use crate::safety::Safety;
use crate::status::{ControlStatus, SafeReason};
use crate::view::{DynamicsView, TaskTerms};
use crate::ToolFrame;
use ambf_algorithms::linalg::{cholesky_in_place, forward_substitute};
use ambf_algorithms::{
    actuated_gravity, closed_inverse_dynamics, closed_motion, crba, frame_acceleration_bias,
    frame_jacobian_from_kinematics, rnea, solve_closure, velocity_map, ActuationMap, Data,
    DynamicsError, LoopData, LoopError, ReferenceFrame,
};
use ambf_model::Model;
use ambf_spatial::{Mat6, Se3, Vec6};
use nalgebra::{DMatrix, DVector, Matrix6xX};
use std::sync::Arc;

/// Newton tolerance (m) and iteration limit of the closure.
const CLOSURE_TOL: f64 = 1e-12;
const CLOSURE_ITER: usize = 50;
/// How far (rad or m) a state's passive entries may be from the last solution's to seed the
/// closure in its place (the same assembly branch).
const SAME_BRANCH: f64 = 0.05;

/// The dynamics of a closed-loop model in its actuated coordinates (see the module docs): the
/// [`DynamicsView`] the control laws use on the full MTM, PSM and ECM.
pub struct ClosedView {
    model: Arc<Model>,
    data: Data,
    loops: LoopData,
    actuation: ActuationMap,
    u_a: Vec<f64>,
    g_a: Vec<f64>,
    /// Tree-length scratch: the actuated commands, and their generalized forces.
    commands_tree: Vec<f64>,
    forces_tree: Vec<f64>,
    /// The closed tree configuration of the last state (the warm start of the next).
    q_tree: Vec<f64>,
    solved: bool,
    guess: Vec<f64>,
    neutral: Vec<f64>,
    qa: Vec<f64>,
    qda: Vec<f64>,
    h_a: DVector<f64>,
    chol_a: DMatrix<f64>,
    mg: DMatrix<f64>,
    j_a: Matrix6xX<f64>,
    y: Matrix6xX<f64>,
    col: DVector<f64>,
}

impl ClosedView {
    /// The view with the ADF's non-passive tree joints as the actuated coordinates. Fails
    /// when the loops cannot be closed from the neutral configuration.
    pub fn new(model: Arc<Model>) -> Result<Self, ControlError> {
        let loops = LoopData::new(&model);
        Self::build(model, loops)
    }

    /// The view with an explicit actuated set (coordinate indices in model order); every
    /// passive coordinate must be constrained by a loop closure.
    pub fn with_actuated(model: Arc<Model>, actuated: &[usize]) -> Result<Self, ControlError> {
        let loops = LoopData::with_constrained_actuation(&model, actuated)
            .map_err(ControlError::Actuation)?;
        Self::build(model, loops)
    }

    fn build(model: Arc<Model>, loops: LoopData) -> Result<Self, ControlError> {
        let mut v = Self::workspace(model, loops);
        let (model, data, loops) = (&*v.model, &mut v.data, &mut v.loops);
        solve_closure(model, data, loops, &mut v.q_tree, CLOSURE_TOL, CLOSURE_ITER)
            .map_err(ControlError::NotClosed)?;
        Ok(v)
    }

    /// The view without the closure check of [`ClosedView::new`]: the loops are closed from
    /// the first measured state.
    pub(crate) fn unclosed(model: Arc<Model>) -> Self {
        let loops = LoopData::new(&model);
        Self::workspace(model, loops)
    }

    fn workspace(model: Arc<Model>, loops: LoopData) -> Self {
        let na = loops.actuated.len();
        let data = Data::new(&model);
        let q = model.neutral();
        Self {
            actuation: ActuationMap::new(&model),
            u_a: vec![0.0; na],
            g_a: vec![0.0; na],
            commands_tree: vec![0.0; model.nv],
            forces_tree: vec![0.0; model.nv],
            guess: q.clone(),
            neutral: model.neutral(),
            q_tree: q,
            solved: false,
            qa: vec![0.0; na],
            qda: vec![0.0; na],
            h_a: DVector::zeros(na),
            chol_a: DMatrix::zeros(na, na),
            mg: DMatrix::zeros(model.nv, na),
            j_a: Matrix6xX::zeros(na),
            y: Matrix6xX::zeros(na),
            col: DVector::zeros(na),
            data,
            loops,
            model,
        }
    }

    /// The actuated coordinates (model indices).
    pub fn actuated(&self) -> &[usize] {
        &self.loops.actuated
    }
    /// The passive coordinates (solved by the closure).
    pub fn passive(&self) -> &[usize] {
        &self.loops.passive
    }
    /// The closed tree configuration of the last state.
    pub fn closed_q(&self) -> &[f64] {
        &self.q_tree
    }
    /// The velocity map G (n × n_a) at the last configuration it was evaluated at.
    pub fn velocity_map(&self) -> &DMatrix<f64> {
        &self.loops.g_map
    }

    /// Closes the loops with the actuated entries of `self.q_tree` held: from the last solution
    /// (its passive entries replaced by the state's where these are near them: a measured
    /// state that is already closed then takes one Newton check), then from the state's
    /// passive guess `q`, then from the neutral configuration.
    fn close(&mut self, q: &[f64]) -> Result<(), LoopError> {
        let (model, data, loops) = (&*self.model, &mut self.data, &mut self.loops);
        let attempt = |data: &mut Data, loops: &mut LoopData, x: &mut [f64]| {
            solve_closure(model, data, loops, x, CLOSURE_TOL, CLOSURE_ITER)
        };
        self.guess.copy_from_slice(&self.q_tree);
        let mut last = Err(LoopError::NotClosed {
            iterations: 0,
            pivot_residual: f64::NAN,
        });
        if self.solved {
            let near = loops
                .passive
                .iter()
                .all(|&k| (q[k] - self.q_tree[k]).abs() <= SAME_BRANCH);
            if near {
                for &k in &loops.passive {
                    self.q_tree[k] = q[k];
                }
            }
            last = attempt(data, loops, &mut self.q_tree).map(|_| ());
            if last.is_ok() {
                return last;
            }
        }
        for from_state in [true, false] {
            self.q_tree.copy_from_slice(&self.guess);
            for &k in &loops.passive {
                self.q_tree[k] = if from_state { q[k] } else { self.neutral[k] };
            }
            if self.q_tree.iter().any(|x| !x.is_finite()) {
                continue;
            }
            last = attempt(data, loops, &mut self.q_tree).map(|_| ());
            if last.is_ok() {
                self.solved = true;
                return last;
            }
        }
        self.q_tree.copy_from_slice(&self.guess);
        last
    }
}

impl DynamicsView for ClosedView {
    fn model(&self) -> &Model {
        &self.model
    }
    fn coordinates(&self) -> &[usize] {
        &self.loops.actuated
    }
    /// Only the actuated entries are measured; the passive ones are not checked.
    fn check_state(&self, safety: &Safety, q: &[f64], qd: &[f64]) -> Option<SafeReason> {
        safety.check_coordinates(&self.model, q, qd, &self.loops.actuated)
    }
    fn set_state(&mut self, q: &[f64], qd: &[f64]) -> Result<(), LoopError> {
        for (c, &k) in self.loops.actuated.iter().enumerate() {
            self.qa[c] = q[k];
            self.qda[c] = qd[k];
            self.q_tree[k] = q[k];
        }
        self.close(q)
    }
    fn q(&self) -> &[f64] {
        &self.qa
    }
    fn qd(&self) -> &[f64] {
        &self.qda
    }
    fn gravity(&mut self) -> Result<&DVector<f64>, LoopError> {
        Ok(actuated_gravity(
            &self.model,
            &mut self.data,
            &mut self.loops,
            &self.q_tree,
        )?)
    }
    fn inverse_dynamics(&mut self, qdd: &[f64]) -> Result<&DVector<f64>, LoopError> {
        Ok(closed_inverse_dynamics(
            &self.model,
            &mut self.data,
            &mut self.loops,
            &self.q_tree,
            &self.qda,
            qdd,
        )?)
    }
    fn task(&mut self, tool: &ToolFrame, coriolis: bool) -> Result<TaskTerms<'_>, LoopError> {
        let (model, d, ld) = (&*self.model, &mut self.data, &mut self.loops);
        let q = &self.q_tree;
        let rf = ReferenceFrame::LocalWorldAligned;
        closed_motion(model, d, ld, q, &self.qda)?;
        if coriolis {
            // h_a = Gᵀ RNEA(q, q̇, c): the actuated efforts at q̈_a = 0.
            let h = rnea(model, d, q, ld.qd.as_slice(), ld.c.as_slice())?;
            self.h_a.gemv_tr(1.0, &ld.g_map, h, 0.0);
        } else {
            self.h_a.copy_from(actuated_gravity(model, d, ld, q)?);
        }
        // M_a = Gᵀ M G by plain loops (nalgebra's dynamic gemm allocates packing buffers).
        let mass = crba(model, d, q)?;
        let (n, na) = (model.nv, ld.actuated.len());
        for c in 0..na {
            for r in 0..n {
                let mut s = 0.0;
                for k in 0..n {
                    s += mass[(r, k)] * ld.g_map[(k, c)];
                }
                self.mg[(r, c)] = s;
            }
        }
        for c in 0..na {
            for r in 0..na {
                let mut s = 0.0;
                for k in 0..n {
                    s += ld.g_map[(k, r)] * self.mg[(k, c)];
                }
                self.chol_a[(r, c)] = s;
            }
        }
        if !cholesky_in_place(&mut self.chol_a) {
            return Err(DynamicsError::NotPositiveDefinite.into());
        }
        // Tool: J̇ q̇ at q̈ = 0 (this pass leaves the world placements at q), then J.
        let jdqd = frame_acceleration_bias(
            model,
            d,
            q,
            ld.qd.as_slice(),
            tool.link,
            &tool.placement,
            rf,
        )?
        .to_vec6();
        let j = frame_jacobian_from_kinematics(model, d, tool.link, &tool.placement, rf)?;
        for c in 0..na {
            let mut col = Vec6::zeros();
            for k in 0..n {
                col += j.column(k) * ld.g_map[(k, c)];
            }
            self.j_a.column_mut(c).copy_from(&col);
        }
        let mut jc = Vec6::zeros();
        for k in 0..n {
            jc += j.column(k) * ld.c[k];
        }
        // Λ_a⁻¹ = Yᵀ Y with L Y = J_aᵀ (M_a = L Lᵀ); Y's columns stored as the rows of `y`.
        for r in 0..6 {
            for c in 0..self.col.len() {
                self.col[c] = self.j_a[(r, c)];
            }
            forward_substitute(&self.chol_a, self.col.column_mut(0));
            for c in 0..self.col.len() {
                self.y[(r, c)] = self.col[c];
            }
        }
        let lambda_inv = Mat6::from_fn(|r, s| self.y.row(r).dot(&self.y.row(s)));
        Ok(TaskTerms {
            pose: d.o_m_i[tool.link] * tool.placement,
            jacobian: &self.j_a,
            bias: jdqd + jc,
            lambda_inv,
            chol: &self.chol_a,
            h: &self.h_a,
            coordinates: &ld.actuated,
            q: &self.qa,
            qd: &self.qda,
        })
    }
    fn tool_jacobian(
        &mut self,
        tool: &ToolFrame,
    ) -> Result<(Se3, &Matrix6xX<f64>, &[f64]), LoopError> {
        let (model, d, ld) = (&*self.model, &mut self.data, &mut self.loops);
        // G at the closed configuration, then the tree's J there: J_a = J G.
        velocity_map(model, d, ld, &self.q_tree)?;
        let (pose, j) = crate::view::tool_pose_jacobian(model, d, &self.q_tree, tool)?;
        let (n, na) = (model.nv, ld.actuated.len());
        for c in 0..na {
            let mut col = Vec6::zeros();
            for k in 0..n {
                col += j.column(k) * ld.g_map[(k, c)];
            }
            self.j_a.column_mut(c).copy_from(&col);
        }
        Ok((pose, &self.j_a, &self.qda))
    }
    /// The actuated commands `u_a` with `Gᵀ B(q) S_a u_a = u` (B = I: `u` itself).
    fn commands(&mut self, u: &[f64], tau: &mut [f64]) -> Result<(), LoopError> {
        tau.fill(0.0);
        if self.actuation.is_identity() {
            self.u_a.copy_from_slice(u);
        } else {
            let (model, data, loops) = (&*self.model, &mut self.data, &mut self.loops);
            self.actuation.update(model, data, &self.q_tree)?;
            velocity_map(model, data, loops, &self.q_tree)?;
            self.actuation
                .solve_closed(&loops.g_map, &loops.actuated, u, &mut self.u_a)?;
        }
        for (c, &k) in self.loops.actuated.iter().enumerate() {
            tau[k] = self.u_a[c];
        }
        Ok(())
    }
    fn generalized_forces(&mut self, tau: &[f64], u: &mut [f64]) -> Result<(), LoopError> {
        let (model, data, loops) = (&*self.model, &mut self.data, &mut self.loops);
        // Only the actuated joints have motors: S_a τ_a.
        self.commands_tree.fill(0.0);
        for &k in &loops.actuated {
            self.commands_tree[k] = tau[k];
        }
        if self.actuation.is_identity() {
            self.forces_tree.copy_from_slice(&self.commands_tree);
        } else {
            self.actuation.update(model, data, &self.q_tree)?;
            self.actuation
                .apply(&self.commands_tree, &mut self.forces_tree);
        }
        let g = velocity_map(model, data, loops, &self.q_tree)?;
        for (c, uc) in u.iter_mut().enumerate() {
            *uc = g
                .column(c)
                .iter()
                .zip(&self.forces_tree)
                .map(|(a, b)| a * b)
                .sum();
        }
        Ok(())
    }
    /// Closed-loop gravity compensation `Gᵀ g` on the actuated joints when the actuated
    /// state is finite and the loops close, zero otherwise; clamped.
    fn safe_output(
        &mut self,
        safety: &Safety,
        q: &[f64],
        tau: &mut [f64],
        reason: SafeReason,
    ) -> ControlStatus {
        tau.fill(0.0);
        let finite = self.loops.actuated.iter().all(|&k| q[k].is_finite());
        if finite {
            for &k in &self.loops.actuated {
                self.q_tree[k] = q[k];
            }
            let ok = self.close(q).is_ok()
                && self
                    .gravity()
                    .is_ok_and(|g| g.iter().all(|x| x.is_finite()));
            if ok {
                // Through a scratch taken out of self (no allocation), as `commands` needs &mut self.
                let mut g_a = std::mem::take(&mut self.g_a);
                g_a.copy_from_slice(self.loops.gravity_actuated.as_slice());
                if self.commands(&g_a, tau).is_err() {
                    for (c, &k) in self.loops.actuated.iter().enumerate() {
                        tau[k] = g_a[c];
                    }
                }
                self.g_a = g_a;
            }
        }
        ControlStatus {
            safe: Some(reason),
            saturated: safety.clamp(tau),
        }
    }
}
