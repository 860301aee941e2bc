//! Cartesian impedance control with the target dynamics `M_d ë + D_d ė + K_d e = F_ext`
//! (Hogan 1985; the operational-space form of Khatib 1987), e = x − x_0 the 6-D pose error.
//!
//! With the task-space dynamics `Λ ẍ + Λ J̇ q̇ − Λ J M⁻¹ h = F + F_ext` under `τ = Jᵀ F + h`
//! (h = C q̇ + g), the command that yields the target dynamics exactly is
//!
//! `F = (Λ M_d⁻¹ − I) F_ext + Λ (ẍ_0 − J̇ q̇) − Λ M_d⁻¹ (D_d ė + K_d e)`,
//!
//! the poster's law plus the `Λ J̇ q̇` term. Without a force sensor the inertia is left as is
//! (M_d = Λ), and the law needs no F_ext: `F = Λ (ẍ_0 − J̇ q̇) − D_d ė − K_d e`.
//! Redundant arms add a posture torque through the dynamically consistent null-space
//! projector `Nᵀ = I − Jᵀ J̄ᵀ`, `J̄ = M⁻¹ Jᵀ Λ`, which leaves the task dynamics untouched.
//!
//! The law is written over a [`DynamicsView`]: on a closed-loop mechanism
//! ([`CartesianImpedance::closed`]) every symbol is its actuated-coordinate counterpart
//! (Featherstone 2008, §8.3): `J_a = J G`, `J̇_a q̇_a = J̇ q̇ + J c`, `M_a = Gᵀ M G`,
//! `h_a = Gᵀ RNEA(q, q̇, c)`, `Λ_a = (J_a M_a⁻¹ J_aᵀ)⁻¹`, and `τ_a = J_aᵀ F + h_a` plus the
//! posture torque projected by `N_aᵀ = 1 − J_aᵀ Λ_a J_a M_a⁻¹`.
use crate::closed_view::ClosedView;
use crate::controller::{check_io, Controller, RobotState};
use crate::error::{check_len, ControlError};
use crate::joint_law::check_gains;
use crate::pose_error::pose_error;
use crate::safety::Safety;
use crate::status::ControlStatus;
use crate::trajectory::CartesianTrajectory;
use crate::view::{guarded, guarded_accessors, DynamicsView, TreeView};
use crate::ToolFrame;
use ambf_algorithms::linalg::{cholesky_solve, damped_inverse};
use ambf_algorithms::LoopError;
use ambf_model::Model;
use ambf_spatial::{Mat6, Vec6};
use nalgebra::DVector;
use std::sync::Arc;

/// Which task-space directions are controlled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TaskMode {
    /// Position and orientation (6-D).
    Pose,
    /// Position only (3-D); the orientation is left free.
    Position,
}

impl TaskMode {
    /// Every spelling [`TaskMode::from_str`](std::str::FromStr) accepts.
    pub const NAMES: [&'static str; 2] = ["pose", "position"];
}

impl std::str::FromStr for TaskMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "pose" => Ok(Self::Pose),
            "position" => Ok(Self::Position),
            _ => Err(format!("mode must be 'pose' or 'position', got {s:?}")),
        }
    }
}

/// Gains of the target dynamics, per task axis (x, y, z, rx, ry, rz; world axes).
#[derive(Clone, Debug)]
pub struct CartesianImpedanceGains {
    /// K_d (N/m, N·m/rad).
    pub stiffness: Vec6,
    /// D_d (N·s/m, N·m·s/rad). `None`: from `damping_ratio` ζ as D_i = 2ζ√(K_i m_i), with m_i
    /// the desired inertia (or Λ_ii when M_d = Λ) at the current configuration.
    pub damping: Option<Vec6>,
    /// ζ, the damping ratio `damping: None` uses (1: critical damping).
    pub damping_ratio: f64,
    /// M_d (kg, kg·m²). `None`: M_d = Λ, no force sensor needed.
    pub inertia: Option<Vec6>,
    /// Compensate C(q, q̇) q̇ as well as g(q) in joint space.
    pub compensate_coriolis: bool,
    /// Damped-least-squares factor μ for Λ near singularities (0: truncated pseudo-inverse).
    pub singularity_damping: f64,
    /// Null-space posture: stiffness and damping (per joint, model order) about `posture`
    /// (on a closed-loop model only the actuated entries are used).
    pub posture: Option<Vec<f64>>,
    /// Posture stiffness per joint (N·m/rad or N/m), length nv.
    pub posture_stiffness: Vec<f64>,
    /// Posture damping per joint (N·m·s/rad or N·s/m), length nv.
    pub posture_damping: Vec<f64>,
}

impl CartesianImpedanceGains {
    /// Stiffness only, critically damped (ζ = 1), M_d = Λ, Coriolis compensated.
    pub fn new(model: &Model, stiffness: Vec6) -> Self {
        Self {
            stiffness,
            damping: None,
            damping_ratio: 1.0,
            inertia: None,
            compensate_coriolis: true,
            singularity_damping: 1e-3,
            posture: None,
            posture_stiffness: vec![0.0; model.nv],
            posture_damping: vec![0.0; model.nv],
        }
    }
}

/// Cartesian impedance over a [`DynamicsView`]: the tree ([`CartesianImpedance::new`]) or a
/// closed-loop mechanism's actuated joints ([`CartesianImpedance::closed`]).
pub struct CartesianImpedance<V: DynamicsView = TreeView> {
    view: V,
    tool: ToolFrame,
    mode: TaskMode,
    traj: Box<dyn CartesianTrajectory>,
    /// The gains (read at every update).
    pub gains: CartesianImpedanceGains,
    /// The safety layer every output goes through.
    pub safety: Safety,
    // buffers (one entry per coordinate of the view)
    u: Vec<f64>,
    tmp: DVector<f64>,
    tau0: DVector<f64>,
    /// The last commanded task wrench F (`[f; n]`, N and N·m, world axes; for logs).
    pub last_force: Vec6,
    /// The last pose error e = `[p − p_d; log(R R_dᵀ)]` (m and rad, world axes), zero in the
    /// uncontrolled directions (for logs).
    pub last_error: Vec6,
}

fn check_vec6(what: &str, v: &Vec6) -> Result<(), ControlError> {
    if let Some(k) = v.iter().position(|x| !x.is_finite() || *x < 0.0) {
        return Err(ControlError::Config(format!(
            "{what}[{k}] = {} must be finite and non-negative",
            v[k]
        )));
    }
    Ok(())
}

impl CartesianImpedance {
    /// On the tree: `tool` a frame on a moving link, `traj` the desired tool motion, gains per
    /// task axis (posture gains per joint, length nv).
    pub fn new(
        model: Arc<Model>,
        tool: ToolFrame,
        mode: TaskMode,
        traj: Box<dyn CartesianTrajectory>,
        gains: CartesianImpedanceGains,
    ) -> Result<Self, ControlError> {
        Self::with_view(TreeView::new(model), tool, mode, traj, gains)
    }
}

impl CartesianImpedance<ClosedView> {
    /// On the actuated joints of a closed-loop model; arguments as
    /// [`CartesianImpedance::new`] (the tool may be on any link, a loop link included).
    pub fn closed(
        model: Arc<Model>,
        tool: ToolFrame,
        mode: TaskMode,
        traj: Box<dyn CartesianTrajectory>,
        gains: CartesianImpedanceGains,
    ) -> Result<Self, ControlError> {
        Self::with_view(ClosedView::new(model)?, tool, mode, traj, gains)
    }
}

impl<V: DynamicsView> CartesianImpedance<V> {
    /// Over any dynamics view; arguments as [`CartesianImpedance::new`]. Fails on a tool
    /// that is not on a moving link, negative or non-finite gains, a zero desired inertia,
    /// or gains of the wrong length.
    pub fn with_view(
        view: V,
        tool: ToolFrame,
        mode: TaskMode,
        traj: Box<dyn CartesianTrajectory>,
        gains: CartesianImpedanceGains,
    ) -> Result<Self, ControlError> {
        let model = view.model();
        if tool.link == 0 || tool.link > model.nv {
            return Err(ControlError::Config(format!(
                "tool link {} is not a moving link of the model",
                tool.link
            )));
        }
        check_vec6("stiffness", &gains.stiffness)?;
        if let Some(d) = &gains.damping {
            check_vec6("damping", d)?;
        }
        if let Some(m) = &gains.inertia {
            check_vec6("inertia", m)?;
            if m.iter().any(|x| *x == 0.0) {
                return Err(ControlError::Config(
                    "desired inertia must be positive on every axis".into(),
                ));
            }
        }
        if !gains.damping_ratio.is_finite() || gains.damping_ratio < 0.0 {
            return Err(ControlError::Config(
                "damping ratio must be finite and non-negative".into(),
            ));
        }
        check_gains(model, "posture_stiffness", &gains.posture_stiffness)?;
        check_gains(model, "posture_damping", &gains.posture_damping)?;
        if let Some(p) = &gains.posture {
            check_len("posture", p, model.nv)?;
        }
        let m = view.coordinates().len();
        Ok(Self {
            safety: Safety::new(model),
            u: vec![0.0; m],
            tmp: DVector::zeros(m),
            tau0: DVector::zeros(m),
            last_force: Vec6::zeros(),
            last_error: Vec6::zeros(),
            view,
            tool,
            mode,
            traj,
            gains,
        })
    }

    /// The controlled tool frame.
    pub fn tool(&self) -> ToolFrame {
        self.tool
    }
    /// The dynamics view the law runs on.
    pub fn view(&self) -> &V {
        &self.view
    }
}

/// The control law at the terms `t` of the current state: generalised efforts into `u`.
/// Returns the task wrench F and the pose error e.
#[allow(clippy::too_many_arguments)]
pub(crate) fn impedance_law(
    t: crate::view::TaskTerms,
    coords: &[usize],
    g: &CartesianImpedanceGains,
    mode: TaskMode,
    target: &crate::trajectory::CartesianSample,
    wrench_ext: Option<ambf_spatial::Force>,
    u: &mut [f64],
    tmp: &mut DVector<f64>,
    tau0: &mut DVector<f64>,
) -> (Vec6, Vec6) {
    let m = coords.len();
    let j = t.jacobian;
    let (lambda, mask) = match mode {
        TaskMode::Pose => (
            damped_inverse(&t.lambda_inv, g.singularity_damping),
            Vec6::repeat(1.0),
        ),
        TaskMode::Position => {
            let mut a3 = Mat6::identity();
            a3.fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&t.lambda_inv.fixed_view::<3, 3>(0, 0));
            let mut l = damped_inverse(&a3, g.singularity_damping);
            l.fixed_view_mut::<3, 3>(0, 3).fill(0.0);
            l.fixed_view_mut::<3, 3>(3, 0).fill(0.0);
            l.fixed_view_mut::<3, 3>(3, 3).fill(0.0);
            (l, Vec6::new(1.0, 1.0, 1.0, 0.0, 0.0, 0.0))
        }
    };
    let e = pose_error(&t.pose, &target.pose).component_mul(&mask);
    let mut xd = Vec6::zeros();
    for c in 0..m {
        xd += j.column(c) * t.qd[c];
    }
    let ed = (xd - target.vel.to_vec6()).component_mul(&mask);
    let acc = target.acc.to_vec6().component_mul(&mask);
    let inertia_diag = g.inertia.unwrap_or_else(|| lambda.diagonal());
    let damping = g.damping.unwrap_or_else(|| {
        Vec6::from_fn(|i, _| {
            2.0 * g.damping_ratio * (g.stiffness[i] * inertia_diag[i].max(0.0)).sqrt()
        })
    });
    let spring_damper = damping.component_mul(&ed) + g.stiffness.component_mul(&e);
    let mut f = lambda * (acc - t.bias.component_mul(&mask));
    match (g.inertia, wrench_ext) {
        (Some(md), Some(w)) => {
            let md_inv = Mat6::from_diagonal(&md.map(|m| 1.0 / m));
            let w = w.to_vec6().component_mul(&mask);
            f += (lambda * md_inv - Mat6::identity()) * w - lambda * md_inv * spring_damper;
        }
        (Some(md), None) => {
            // No measurement: the F_ext terms are dropped (F_ext taken as 0).
            let md_inv = Mat6::from_diagonal(&md.map(|m| 1.0 / m));
            f -= lambda * md_inv * spring_damper;
        }
        (None, _) => f -= spring_damper,
    }
    // τ = Jᵀ F + h
    for c in 0..m {
        u[c] = j.column(c).dot(&f) + t.h[c];
    }
    // Null-space posture: τ₀ − Jᵀ Λ J M⁻¹ τ₀.
    if let Some(p) = &g.posture {
        for (c, &k) in coords.iter().enumerate() {
            tau0[c] = g.posture_stiffness[k] * (p[k] - t.q[c]) - g.posture_damping[k] * t.qd[c];
        }
        tmp.copy_from(tau0);
        cholesky_solve(t.chol, tmp);
        let mut jm = Vec6::zeros();
        for c in 0..m {
            jm += j.column(c) * tmp[c];
        }
        let w = lambda * jm;
        for c in 0..m {
            u[c] += tau0[c] - j.column(c).dot(&w);
        }
    }
    (f, e)
}

impl<V: DynamicsView> Controller for CartesianImpedance<V> {
    fn update(&mut self, s: &RobotState, tau: &mut [f64]) -> Result<ControlStatus, ControlError> {
        check_io(s, tau, self.view.model().nv)?;
        let target = self.traj.sample(s.t);
        let (tool, mode, g) = (self.tool, self.mode, &self.gains);
        let (tmp, tau0) = (&mut self.tmp, &mut self.tau0);
        let mut out = (self.last_force, self.last_error);
        let status = guarded(
            &mut self.view,
            &self.safety,
            s,
            &mut self.u,
            tau,
            |v, u| -> Result<(), LoopError> {
                // The view's coordinates are copied out of the borrow `task` holds.
                let t = v.task(&tool, g.compensate_coriolis)?;
                let coords = t.coordinates;
                out = impedance_law(t, coords, g, mode, &target, s.wrench_ext, u, tmp, tau0);
                Ok(())
            },
        );
        if status.safe.is_none() {
            (self.last_force, self.last_error) = out;
        }
        Ok(status)
    }
    fn name(&self) -> &str {
        "Cartesian impedance"
    }
    guarded_accessors!();
    fn task_wrench(&self) -> Option<Vec6> {
        Some(self.last_force)
    }
    fn task_error(&self) -> Option<Vec6> {
        Some(self.last_error)
    }
}
