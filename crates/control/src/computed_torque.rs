//! Computed torque (inverse-dynamics control): `τ = M(q)(q̈_d + K_d ė + K_p e) + C(q, q̇) q̇ + g(q)`
//! with e = q_d − q, evaluated as one RNEA pass at the commanded acceleration. On a
//! closed-loop mechanism ([`ComputedTorque::closed`]) the same law in actuated coordinates,
//! `τ_a = M_a (q̈_d,a + K_d ė_a + K_p e_a) + h_a`, by the closed inverse dynamics
//! `Gᵀ RNEA(q, G q̇_a, G q̈_a + c)` (Featherstone 2008, §8.3): with the exact model the
//! actuated error obeys `ë + K_d ė + K_p e = 0`.
use crate::closed_view::ClosedView;
use crate::controller::{check_io, ControlError, ControlStatus, Controller, RobotState};
use crate::joint_pd::{check_gains, JointTarget};
use crate::safety::Safety;
use crate::trajectory::JointTrajectory;
use crate::view::{guarded, DynamicsView, TreeView};
use ambf_model::Model;
use std::sync::Arc;

pub struct ComputedTorque<V: DynamicsView = TreeView> {
    view: V,
    target: JointTarget,
    acc: Vec<f64>,
    u: Vec<f64>,
    pub kp: Vec<f64>,
    pub kd: Vec<f64>,
    pub safety: Safety,
}

impl ComputedTorque {
    /// Gains are the outer-loop stiffness and damping (1/s², 1/s): for a critically damped
    /// error response at natural frequency ω, kp = ω², kd = 2ω. Per joint (length nv).
    pub fn new(
        model: Arc<Model>,
        traj: Box<dyn JointTrajectory>,
        kp: Vec<f64>,
        kd: Vec<f64>,
    ) -> Result<Self, ControlError> {
        Self::with_view(TreeView::new(model), traj, kp, kd)
    }
}

impl ComputedTorque<ClosedView> {
    /// On the actuated joints of a closed-loop model; arguments as [`ComputedTorque::new`]
    /// (length nv, the passive entries ignored).
    pub fn closed(
        model: Arc<Model>,
        traj: Box<dyn JointTrajectory>,
        kp: Vec<f64>,
        kd: Vec<f64>,
    ) -> Result<Self, ControlError> {
        Self::with_view(ClosedView::new(model)?, traj, kp, kd)
    }
}

impl<V: DynamicsView> ComputedTorque<V> {
    pub fn with_view(
        view: V,
        traj: Box<dyn JointTrajectory>,
        kp: Vec<f64>,
        kd: Vec<f64>,
    ) -> Result<Self, ControlError> {
        let model = view.model();
        check_gains(model, "kp", &kp)?;
        check_gains(model, "kd", &kd)?;
        let m = view.coordinates().len();
        Ok(Self {
            target: JointTarget::new(model, traj)?,
            safety: Safety::new(model),
            acc: vec![0.0; m],
            u: vec![0.0; m],
            kp,
            kd,
            view,
        })
    }
    pub fn view(&self) -> &V {
        &self.view
    }
}

impl<V: DynamicsView> Controller for ComputedTorque<V> {
    fn update(&mut self, s: &RobotState, tau: &mut [f64]) -> Result<ControlStatus, ControlError> {
        check_io(s, tau, self.view.model().nv)?;
        self.target.sample(s.t);
        let (t, kp, kd, acc) = (&self.target, &self.kp, &self.kd, &mut self.acc);
        Ok(guarded(
            &mut self.view,
            &self.safety,
            s,
            &mut self.u,
            tau,
            |v, u| {
                let (q, qd) = (v.q(), v.qd());
                for (c, &k) in v.coordinates().iter().enumerate() {
                    acc[c] = t.qdd[k] + kd[k] * (t.qd[k] - qd[c]) + kp[k] * (t.q[k] - q[c]);
                }
                u.copy_from_slice(v.inverse_dynamics(acc)?.as_slice());
                Ok(())
            },
        ))
    }
    fn name(&self) -> &str {
        "computed torque"
    }
}
