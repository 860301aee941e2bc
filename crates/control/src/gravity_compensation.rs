//! Gravity compensation τ = g(q), with q̇ = 0 in the model (not RNEA(q, q̇, 0), which would
//! also cancel Coriolis forces), plus an optional friction feed-forward.
use crate::controller::{check_io, check_len, ControlError, ControlStatus, Controller, RobotState};
use crate::safety::Safety;
use ambf_algorithms::{gravity, Data};
use ambf_model::Model;
use std::sync::Arc;

/// Friction feed-forward `τ_f = b q̇ + f_c tanh(q̇ / ε)` per joint (viscous and smoothed Coulomb).
#[derive(Clone, Debug)]
pub struct Friction {
    pub viscous: Vec<f64>,
    pub coulomb: Vec<f64>,
    /// Velocity (rad/s or m/s) over which the Coulomb term ramps up.
    pub epsilon: f64,
}

impl Friction {
    fn add(&self, qd: &[f64], tau: &mut [f64]) {
        for k in 0..tau.len() {
            tau[k] += self.viscous[k] * qd[k] + self.coulomb[k] * (qd[k] / self.epsilon).tanh();
        }
    }
}

pub struct GravityCompensation {
    model: Arc<Model>,
    data: Data,
    pub friction: Option<Friction>,
    pub safety: Safety,
}

impl GravityCompensation {
    pub fn new(model: Arc<Model>) -> Self {
        Self {
            data: Data::new(&model),
            safety: Safety::new(&model),
            friction: None,
            model,
        }
    }
    pub fn with_friction(mut self, friction: Friction) -> Result<Self, ControlError> {
        check_len("friction.viscous", &friction.viscous, self.model.nv)?;
        check_len("friction.coulomb", &friction.coulomb, self.model.nv)?;
        if friction.epsilon.is_nan() || friction.epsilon <= 0.0 {
            return Err(ControlError::Config(
                "friction.epsilon must be positive".into(),
            ));
        }
        self.friction = Some(friction);
        Ok(self)
    }
}

impl Controller for GravityCompensation {
    fn update(&mut self, s: &RobotState, tau: &mut [f64]) -> Result<ControlStatus, ControlError> {
        let n = self.model.nv;
        check_io(s, tau, n)?;
        let (model, friction) = (&self.model, &self.friction);
        Ok(self
            .safety
            .guard(model, &mut self.data, s.q, s.qd, tau, |data, tau| {
                match gravity(model, data, s.q) {
                    Ok(g) => tau.copy_from_slice(g.as_slice()),
                    Err(_) => tau.fill(f64::NAN),
                }
                if let Some(f) = friction {
                    f.add(s.qd, tau);
                }
            }))
    }
    fn name(&self) -> &str {
        "gravity compensation"
    }
}
