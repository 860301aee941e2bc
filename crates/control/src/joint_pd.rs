//! Joint-space PD with gravity compensation, and joint impedance with an inverse-dynamics
//! feed-forward, over a [`DynamicsView`]: on a tree every joint, on a closed-loop mechanism
//! ([`JointPd::closed`], [`JointImpedance::closed`]) the actuated joints, with the
//! constrained dynamics in actuated coordinates (g_a = Gᵀg, `M_a q̈_a + h_a`).
//!
//! Gains and trajectories are per joint in model order (length nv) on both; a closed-loop
//! law reads the entries of the actuated joints and ignores the passive ones (their motion
//! follows from the closure).
use crate::closed_view::ClosedView;
use crate::controller::{check_io, check_len, ControlError, ControlStatus, Controller, RobotState};
use crate::safety::Safety;
use crate::trajectory::JointTrajectory;
use crate::view::{guarded, DynamicsView, TreeView};
use ambf_model::Model;
use std::sync::Arc;

/// Desired joint state buffers filled from a trajectory.
pub(crate) struct JointTarget {
    pub traj: Box<dyn JointTrajectory>,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
}

impl JointTarget {
    pub fn new(model: &Model, traj: Box<dyn JointTrajectory>) -> Result<Self, ControlError> {
        if traj.dim() != model.nv {
            return Err(ControlError::Dimension {
                what: "joint trajectory",
                expected: model.nv,
                got: traj.dim(),
            });
        }
        let n = model.nv;
        Ok(Self {
            traj,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
        })
    }
    pub fn sample(&mut self, t: f64) {
        self.traj
            .sample(t, &mut self.q, &mut self.qd, &mut self.qdd);
    }
}

pub(crate) fn check_gains(
    model: &Model,
    what: &'static str,
    g: &[f64],
) -> Result<(), ControlError> {
    check_len(what, g, model.nv)?;
    if let Some(k) = g.iter().position(|x| !x.is_finite() || *x < 0.0) {
        return Err(ControlError::Config(format!(
            "{what}[{k}] = {} must be finite and non-negative",
            g[k]
        )));
    }
    Ok(())
}

/// `τ = K_p (q_d − q) + K_d (q̇_d − q̇) + g(q)`, on a closed-loop mechanism
/// `τ_a = K_p (q_d,a − q_a) + K_d (q̇_d,a − q̇_a) + Gᵀ g(q)`.
pub struct JointPd<V: DynamicsView = TreeView> {
    view: V,
    target: JointTarget,
    u: Vec<f64>,
    pub kp: Vec<f64>,
    pub kd: Vec<f64>,
    pub safety: Safety,
}

impl JointPd {
    /// On every joint of the tree; `kp`, `kd` per joint (length nv), `traj` of dimension nv.
    pub fn new(
        model: Arc<Model>,
        traj: Box<dyn JointTrajectory>,
        kp: Vec<f64>,
        kd: Vec<f64>,
    ) -> Result<Self, ControlError> {
        Self::with_view(TreeView::new(model), traj, kp, kd)
    }
}

impl JointPd<ClosedView> {
    /// On the actuated joints of a closed-loop model; the same arguments as
    /// [`JointPd::new`] (the passive entries are ignored).
    pub fn closed(
        model: Arc<Model>,
        traj: Box<dyn JointTrajectory>,
        kp: Vec<f64>,
        kd: Vec<f64>,
    ) -> Result<Self, ControlError> {
        Self::with_view(ClosedView::new(model)?, traj, kp, kd)
    }
}

impl<V: DynamicsView> JointPd<V> {
    pub fn with_view(
        view: V,
        traj: Box<dyn JointTrajectory>,
        kp: Vec<f64>,
        kd: Vec<f64>,
    ) -> Result<Self, ControlError> {
        let model = view.model();
        check_gains(model, "kp", &kp)?;
        check_gains(model, "kd", &kd)?;
        Ok(Self {
            target: JointTarget::new(model, traj)?,
            safety: Safety::new(model),
            u: vec![0.0; view.coordinates().len()],
            kp,
            kd,
            view,
        })
    }
    pub fn view(&self) -> &V {
        &self.view
    }
}

impl<V: DynamicsView> Controller for JointPd<V> {
    fn update(&mut self, s: &RobotState, tau: &mut [f64]) -> Result<ControlStatus, ControlError> {
        check_io(s, tau, self.view.model().nv)?;
        self.target.sample(s.t);
        let (target, kp, kd) = (&self.target, &self.kp, &self.kd);
        Ok(guarded(
            &mut self.view,
            &self.safety,
            s,
            &mut self.u,
            tau,
            |v, u| {
                u.copy_from_slice(v.gravity()?.as_slice());
                let (q, qd) = (v.q(), v.qd());
                for (c, &k) in v.coordinates().iter().enumerate() {
                    u[c] += kp[k] * (target.q[k] - q[c]) + kd[k] * (target.qd[k] - qd[c]);
                }
                Ok(())
            },
        ))
    }
    fn name(&self) -> &str {
        "joint PD + gravity"
    }
}

/// Joint impedance: `τ = K (q_d − q) + D (q̇_d − q̇) + M(q) q̈_d + C(q, q̇) q̇ + g(q)` — a
/// spring–damper about the desired motion on top of the inverse-dynamics feed-forward
/// `RNEA(q, q̇, q̈_d)`; on a closed-loop mechanism the feed-forward is the closed inverse
/// dynamics `M_a q̈_d,a + h_a`.
pub struct JointImpedance<V: DynamicsView = TreeView> {
    view: V,
    target: JointTarget,
    u: Vec<f64>,
    acc: Vec<f64>,
    pub stiffness: Vec<f64>,
    pub damping: Vec<f64>,
    pub safety: Safety,
}

impl JointImpedance {
    pub fn new(
        model: Arc<Model>,
        traj: Box<dyn JointTrajectory>,
        stiffness: Vec<f64>,
        damping: Vec<f64>,
    ) -> Result<Self, ControlError> {
        Self::with_view(TreeView::new(model), traj, stiffness, damping)
    }
}

impl JointImpedance<ClosedView> {
    /// On the actuated joints of a closed-loop model (arguments as [`JointImpedance::new`]).
    pub fn closed(
        model: Arc<Model>,
        traj: Box<dyn JointTrajectory>,
        stiffness: Vec<f64>,
        damping: Vec<f64>,
    ) -> Result<Self, ControlError> {
        Self::with_view(ClosedView::new(model)?, traj, stiffness, damping)
    }
}

impl<V: DynamicsView> JointImpedance<V> {
    pub fn with_view(
        view: V,
        traj: Box<dyn JointTrajectory>,
        stiffness: Vec<f64>,
        damping: Vec<f64>,
    ) -> Result<Self, ControlError> {
        let model = view.model();
        check_gains(model, "stiffness", &stiffness)?;
        check_gains(model, "damping", &damping)?;
        let m = view.coordinates().len();
        Ok(Self {
            target: JointTarget::new(model, traj)?,
            safety: Safety::new(model),
            u: vec![0.0; m],
            acc: vec![0.0; m],
            stiffness,
            damping,
            view,
        })
    }
}

impl<V: DynamicsView> Controller for JointImpedance<V> {
    fn update(&mut self, s: &RobotState, tau: &mut [f64]) -> Result<ControlStatus, ControlError> {
        check_io(s, tau, self.view.model().nv)?;
        self.target.sample(s.t);
        let (target, k_, d_, acc) = (&self.target, &self.stiffness, &self.damping, &mut self.acc);
        Ok(guarded(
            &mut self.view,
            &self.safety,
            s,
            &mut self.u,
            tau,
            |v, u| {
                for (c, &k) in v.coordinates().iter().enumerate() {
                    acc[c] = target.qdd[k];
                }
                u.copy_from_slice(v.inverse_dynamics(acc)?.as_slice());
                let (q, qd) = (v.q(), v.qd());
                for (c, &k) in v.coordinates().iter().enumerate() {
                    u[c] += k_[k] * (target.q[k] - q[c]) + d_[k] * (target.qd[k] - qd[c]);
                }
                Ok(())
            },
        ))
    }
    fn name(&self) -> &str {
        "joint impedance"
    }
}
