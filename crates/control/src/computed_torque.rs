//! Computed torque (inverse-dynamics control): `τ = M(q)(q̈_d + K_d ė + K_p e) + C(q, q̇) q̇ + g(q)`
//! with e = q_d − q, evaluated as one RNEA pass at the commanded acceleration.
use crate::controller::{check_io, ControlError, ControlStatus, Controller, RobotState};
use crate::joint_pd::{check_gains, JointTarget};
use crate::safety::Safety;
use crate::trajectory::JointTrajectory;
use ambf_algorithms::{rnea, Data};
use ambf_model::Model;
use std::sync::Arc;

pub struct ComputedTorque {
    model: Arc<Model>,
    data: Data,
    target: JointTarget,
    acc: Vec<f64>,
    pub kp: Vec<f64>,
    pub kd: Vec<f64>,
    pub safety: Safety,
}

impl ComputedTorque {
    /// Gains are the outer-loop stiffness and damping (1/s², 1/s): for a critically damped
    /// error response at natural frequency ω, kp = ω², kd = 2ω.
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
            acc: vec![0.0; model.nv],
            safety: Safety::new(&model),
            kp,
            kd,
            model,
        })
    }
}

impl Controller for ComputedTorque {
    fn update(&mut self, s: &RobotState, tau: &mut [f64]) -> Result<ControlStatus, ControlError> {
        let n = self.model.nv;
        check_io(s, tau, n)?;
        self.target.sample(s.t);
        for k in 0..n {
            self.acc[k] = self.target.qdd[k]
                + self.kd[k] * (self.target.qd[k] - s.qd[k])
                + self.kp[k] * (self.target.q[k] - s.q[k]);
        }
        let (model, acc) = (&self.model, &self.acc);
        Ok(self.safety.guard(
            model,
            &mut self.data,
            s.q,
            s.qd,
            tau,
            |data, tau| match rnea(model, data, s.q, s.qd, acc) {
                Ok(t) => tau.copy_from_slice(t.as_slice()),
                Err(_) => tau.fill(f64::NAN),
            },
        ))
    }
    fn name(&self) -> &str {
        "computed torque"
    }
}
