//! Gravity compensation τ = g(q), with q̇ = 0 in the model (not RNEA(q, q̇, 0), which would
//! also cancel Coriolis forces), plus an optional friction feed-forward. On a closed-loop
//! mechanism ([`GravityCompensation::closed`]) the actuated efforts are `u = Gᵀ g(q)` at the
//! closed configuration — the virtual-work projection that holds every link, the loop links
//! included, with the actuated joints alone (Featherstone 2008, §8.3).
use crate::closed_view::ClosedView;
use crate::controller::{check_io, Controller, RobotState};
use crate::error::{check_len, ControlError};
use crate::safety::Safety;
use crate::status::ControlStatus;
use crate::view::{guarded, guarded_accessors, DynamicsView, TreeView};
use ambf_model::Model;
use std::sync::Arc;

/// Friction feed-forward `τ_f = b q̇ + f_c tanh(q̇ / ε)` per joint (viscous and smoothed Coulomb).
#[derive(Clone, Debug)]
pub struct Friction {
    /// b per joint in model order (N·m·s/rad or N·s/m), length nv.
    pub viscous: Vec<f64>,
    /// f_c per joint in model order (N·m or N), length nv.
    pub coulomb: Vec<f64>,
    /// Velocity (rad/s or m/s) over which the Coulomb term ramps up.
    pub epsilon: f64,
}

impl Friction {
    /// Adds the friction of the coordinates `coords` (model indices) with velocities `qd`.
    fn add(&self, coords: &[usize], qd: &[f64], u: &mut [f64]) {
        for (c, &k) in coords.iter().enumerate() {
            u[c] += self.viscous[k] * qd[c] + self.coulomb[k] * (qd[c] / self.epsilon).tanh();
        }
    }
}

/// Gravity compensation over a [`DynamicsView`]: the tree (all joints, [`GravityCompensation::new`])
/// or a closed-loop mechanism's actuated joints ([`GravityCompensation::closed`]).
pub struct GravityCompensation<V: DynamicsView = TreeView> {
    view: V,
    u: Vec<f64>,
    /// Friction per joint in model order (on a closed-loop model only the actuated entries
    /// are used).
    pub friction: Option<Friction>,
    /// The safety layer every output goes through.
    pub safety: Safety,
}

impl GravityCompensation {
    /// τ = g(q) on every joint of the tree.
    pub fn new(model: Arc<Model>) -> Self {
        Self::with_view(TreeView::new(model))
    }
}

impl GravityCompensation<ClosedView> {
    /// `τ_a = Gᵀ g(q)` on the actuated joints of a closed-loop model (the ADF's non-passive
    /// tree joints), zero on the passive ones. Fails when the loops do not close.
    pub fn closed(model: Arc<Model>) -> Result<Self, ControlError> {
        Ok(Self::with_view(ClosedView::new(model)?))
    }
}

impl<V: DynamicsView> GravityCompensation<V> {
    /// The law over any view.
    pub fn with_view(view: V) -> Self {
        Self {
            u: vec![0.0; view.coordinates().len()],
            safety: Safety::new(view.model()),
            friction: None,
            view,
        }
    }
    /// The law with the friction feed-forward added; fails on friction vectors that are not
    /// of length nv or a non-positive ε.
    pub fn with_friction(mut self, friction: Friction) -> Result<Self, ControlError> {
        let n = self.view.model().nv;
        check_len("friction.viscous", &friction.viscous, n)?;
        check_len("friction.coulomb", &friction.coulomb, n)?;
        if friction.epsilon.is_nan() || friction.epsilon <= 0.0 {
            return Err(ControlError::Config(
                "friction.epsilon must be positive".into(),
            ));
        }
        self.friction = Some(friction);
        Ok(self)
    }
    /// The dynamics view the law runs on.
    pub fn view(&self) -> &V {
        &self.view
    }
}

impl<V: DynamicsView> Controller for GravityCompensation<V> {
    fn update(&mut self, s: &RobotState, tau: &mut [f64]) -> Result<ControlStatus, ControlError> {
        check_io(s, tau, self.view.model().nv)?;
        let friction = &self.friction;
        Ok(guarded(
            &mut self.view,
            &self.safety,
            s,
            &mut self.u,
            tau,
            |v, u| {
                u.copy_from_slice(v.gravity()?.as_slice());
                if let Some(f) = friction {
                    f.add(v.coordinates(), v.qd(), u);
                }
                Ok(())
            },
        ))
    }
    fn name(&self) -> &str {
        "gravity compensation"
    }
    guarded_accessors!();
}
