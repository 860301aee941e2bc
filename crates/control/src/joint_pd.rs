//! Joint-space PD with gravity compensation, and joint impedance with an inverse-dynamics
//! feed-forward.
use crate::controller::{check_io, check_len, ControlError, ControlStatus, Controller, RobotState};
use crate::safety::Safety;
use crate::trajectory::JointTrajectory;
use ambf_algorithms::{gravity, rnea, Data};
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

/// `τ = K_p (q_d − q) + K_d (q̇_d − q̇) + g(q)`.
pub struct JointPd {
    model: Arc<Model>,
    data: Data,
    target: JointTarget,
    pub kp: Vec<f64>,
    pub kd: Vec<f64>,
    pub safety: Safety,
}

impl JointPd {
    pub fn new(
        model: Arc<Model>,
        traj: Box<dyn JointTrajectory>,
        kp: Vec<f64>,
        kd: Vec<f64>,
    ) -> Result<Self, ControlError> {
        check_gains(&model, "kp", &kp)?;
        check_gains(&model, "kd", &kd)?;
        Ok(Self {
            data: Data::new(&model),
            target: JointTarget::new(&model, traj)?,
            safety: Safety::new(&model),
            kp,
            kd,
            model,
        })
    }
}

impl Controller for JointPd {
    fn update(&mut self, s: &RobotState, tau: &mut [f64]) -> Result<ControlStatus, ControlError> {
        let n = self.model.nv;
        check_io(s, tau, n)?;
        self.target.sample(s.t);
        let (model, target, kp, kd) = (&self.model, &self.target, &self.kp, &self.kd);
        Ok(self
            .safety
            .guard(model, &mut self.data, s.q, s.qd, tau, |data, tau| {
                match gravity(model, data, s.q) {
                    Ok(g) => tau.copy_from_slice(g.as_slice()),
                    Err(_) => tau.fill(f64::NAN),
                }
                for k in 0..n {
                    tau[k] += kp[k] * (target.q[k] - s.q[k]) + kd[k] * (target.qd[k] - s.qd[k]);
                }
            }))
    }
    fn name(&self) -> &str {
        "joint PD + gravity"
    }
}

/// Joint impedance: `τ = K (q_d − q) + D (q̇_d − q̇) + M(q) q̈_d + C(q, q̇) q̇ + g(q)` — a
/// spring–damper about the desired motion on top of the inverse-dynamics feed-forward
/// `RNEA(q, q̇, q̈_d)`.
pub struct JointImpedance {
    model: Arc<Model>,
    data: Data,
    target: JointTarget,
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
        check_gains(&model, "stiffness", &stiffness)?;
        check_gains(&model, "damping", &damping)?;
        Ok(Self {
            data: Data::new(&model),
            target: JointTarget::new(&model, traj)?,
            safety: Safety::new(&model),
            stiffness,
            damping,
            model,
        })
    }
}

impl Controller for JointImpedance {
    fn update(&mut self, s: &RobotState, tau: &mut [f64]) -> Result<ControlStatus, ControlError> {
        let n = self.model.nv;
        check_io(s, tau, n)?;
        self.target.sample(s.t);
        let (model, target, k_, d_) = (&self.model, &self.target, &self.stiffness, &self.damping);
        Ok(self
            .safety
            .guard(model, &mut self.data, s.q, s.qd, tau, |data, tau| {
                match rnea(model, data, s.q, s.qd, &target.qdd) {
                    Ok(ff) => tau.copy_from_slice(ff.as_slice()),
                    Err(_) => tau.fill(f64::NAN),
                }
                for k in 0..n {
                    tau[k] += k_[k] * (target.q[k] - s.q[k]) + d_[k] * (target.qd[k] - s.qd[k]);
                }
            }))
    }
    fn name(&self) -> &str {
        "joint impedance"
    }
}
