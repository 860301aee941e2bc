//! Gravity compensation of a closed-loop mechanism (the full MTM, PSM, ECM): the actuated
//! efforts `u = Gᵀ g_tree(q)` at the closed configuration — the virtual-work projection that
//! holds every link, the loop links included, with only the actuated joints. The law is
//! [`GravityCompensation`] over a [`ClosedView`]; this type keeps the infallible
//! constructor.
use crate::closed_view::ClosedView;
use crate::controller::{Controller, RobotState};
use crate::error::ControlError;
use crate::gravity_compensation::GravityCompensation;
use crate::safety::Safety;
use crate::status::{ControlStatus, SafeReason};
use crate::view::DynamicsView;
use ambf_model::Model;
use std::ops::{Deref, DerefMut};
use std::sync::Arc;

/// Gravity compensation `u = Gᵀ g_tree(q)` on the actuated joints of a closed-loop model; it
/// dereferences to the [`GravityCompensation`] over a [`ClosedView`] it wraps.
pub struct ClosedGravityCompensation(Box<GravityCompensation<ClosedView>>);

impl ClosedGravityCompensation {
    /// Actuated joints: the ADF's non-passive tree joints. When the loops cannot be closed at
    /// q = 0 the controller is still built; its updates then close them from the measured
    /// state (and give zero effort if that fails too).
    pub fn new(model: Arc<Model>) -> Self {
        match GravityCompensation::closed(Arc::clone(&model)) {
            Ok(c) => Self(Box::new(c)),
            Err(_) => Self(Box::new(GravityCompensation::with_view(
                ClosedView::unclosed(model),
            ))),
        }
    }
    /// The coordinates that receive efforts (indices in model order).
    pub fn actuated(&self) -> &[usize] {
        self.0.view().coordinates()
    }
}

impl Deref for ClosedGravityCompensation {
    type Target = GravityCompensation<ClosedView>;
    fn deref(&self) -> &Self::Target {
        &self.0
    }
}
impl DerefMut for ClosedGravityCompensation {
    fn deref_mut(&mut self) -> &mut Self::Target {
        &mut self.0
    }
}

impl Controller for ClosedGravityCompensation {
    /// `state.q` holds the tree coordinates: the actuated ones are measured, the passive ones
    /// are a guess (AMBF does not publish them); the passive joints get zero effort.
    fn update(&mut self, s: &RobotState, tau: &mut [f64]) -> Result<ControlStatus, ControlError> {
        self.0.update(s, tau)
    }
    fn name(&self) -> &str {
        self.0.name()
    }
    fn safety(&self) -> &Safety {
        self.0.safety()
    }
    fn safety_mut(&mut self) -> &mut Safety {
        self.0.safety_mut()
    }
    fn coordinates(&self) -> &[usize] {
        self.0.coordinates()
    }
    fn safe_output(&mut self, q: &[f64], tau: &mut [f64], reason: SafeReason) -> ControlStatus {
        self.0.safe_output(q, tau, reason)
    }
}
