//! The continuous dynamics the integrators sample:
//! `q̈ = ABA(q, q̇, B(q) u + τ_ext(t, q, q̇)) = M⁻¹ (B u + τ_ext − C q̇ − g)`, with u the
//! joint effort commands and B(q) how the robot applies them (`ambf_algorithms::ActuationMap`:
//! the identity, except on AMBF's sliders, which push at the two bodies' COMs).
use crate::contact::{ContactReport, Obstacle};
use crate::disturbance::Disturbance;
use crate::error::SimError;
use crate::external::ExternalForces;
use ambf_algorithms::{aba, forward_kinematics_velocity, ActuationMap, Data};
use ambf_model::Model;

#[derive(Clone, Debug)]
pub(crate) struct Dynamics {
    pub model: Model,
    pub data: Data,
    pub ext: ExternalForces,
    pub disturbances: Vec<Disturbance>,
    pub obstacles: Vec<Obstacle>,
    pub reports: Vec<ContactReport>,
    actuation: ActuationMap,
    tau_total: Vec<f64>,
}

impl Dynamics {
    pub fn new(model: Model) -> Self {
        let nv = model.nv;
        Self {
            data: Data::new(&model),
            ext: ExternalForces::new(nv),
            disturbances: Vec::new(),
            obstacles: Vec::new(),
            reports: Vec::new(),
            actuation: ActuationMap::new(&model),
            tau_total: vec![0.0; nv],
            model,
        }
    }

    fn has_external(&self) -> bool {
        !self.disturbances.is_empty() || !self.obstacles.is_empty()
    }

    /// The total generalized force `B(q) u + τ_ext(t, q, q̇)` of the commands `tau` (contacts
    /// and disturbances mapped by Jᵀ); `record` keeps the contact reports and per-link
    /// wrenches of this evaluation.
    pub fn total_effort(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        record: bool,
    ) -> Result<&[f64], SimError> {
        if self.actuation.is_identity() {
            self.tau_total.copy_from_slice(tau);
        } else {
            self.actuation.update(&self.model, &mut self.data, q)?;
            self.actuation.apply(tau, &mut self.tau_total);
        }
        if self.has_external() {
            forward_kinematics_velocity(&self.model, &mut self.data, q, qd)?;
            let Dynamics {
                model,
                data,
                ext,
                disturbances,
                obstacles,
                reports,
                ..
            } = self;
            ext.compute(model, data, q, t, disturbances, obstacles, reports, record)?;
            for (o, b) in self.tau_total.iter_mut().zip(&self.ext.tau) {
                *o += b;
            }
        }
        Ok(&self.tau_total)
    }

    /// q̈ at (t, q, q̇) under the joint effort τ into `qdd`; `record` keeps the contact
    /// reports and the per-link wrenches of this evaluation.
    pub fn accel(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        qdd: &mut [f64],
        record: bool,
    ) -> Result<(), SimError> {
        self.total_effort(t, q, qd, tau, record)?;
        let a = aba(&self.model, &mut self.data, q, qd, &self.tau_total)?;
        qdd.copy_from_slice(a.as_slice());
        Ok(())
    }
}
