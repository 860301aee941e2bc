//! Gravity compensation of a closed-loop mechanism (the full MTM, PSM, ECM): the actuated
//! efforts `u = Gᵀ g_tree(q)` at the closed configuration — the virtual-work projection that
//! holds every link, the loop links included, with only the actuated joints.
use crate::controller::{check_io, ControlError, ControlStatus, Controller, RobotState};
use crate::safety::Safety;
use ambf_algorithms::{actuated_gravity, solve_closure, Data, LoopData};
use ambf_model::Model;
use std::sync::Arc;

pub struct ClosedGravityCompensation {
    model: Arc<Model>,
    data: Data,
    loops: LoopData,
    q: Vec<f64>,
    pub safety: Safety,
}

impl ClosedGravityCompensation {
    /// Actuated joints: the ADF's non-passive tree joints.
    pub fn new(model: Arc<Model>) -> Self {
        Self {
            data: Data::new(&model),
            loops: LoopData::new(&model),
            q: model.neutral(),
            safety: Safety::new(&model),
            model,
        }
    }
    /// The coordinates that receive efforts (indices in model order).
    pub fn actuated(&self) -> &[usize] {
        &self.loops.actuated
    }
}

impl Controller for ClosedGravityCompensation {
    /// `state.q` holds the tree coordinates: the actuated ones are measured, the passive ones
    /// are a guess (AMBF does not publish them); the passive joints get zero effort.
    fn update(&mut self, s: &RobotState, tau: &mut [f64]) -> Result<ControlStatus, ControlError> {
        let n = self.model.nv;
        check_io(s, tau, n)?;
        if let Some(reason) = self.safety.check_state(&self.model, s.q, s.qd) {
            return Ok(self
                .safety
                .safe_output(&self.model, &mut self.data, s.q, tau, reason));
        }
        self.q.copy_from_slice(s.q);
        tau.fill(0.0);
        let solved = solve_closure(
            &self.model,
            &mut self.data,
            &mut self.loops,
            &mut self.q,
            1e-12,
            50,
        )
        .is_ok();
        let ok = actuated_gravity(&self.model, &mut self.data, &mut self.loops, &self.q).is_ok();
        match ok && solved && self.loops.gravity_actuated.iter().all(|x| x.is_finite()) {
            true => {
                for (c, &k) in self.loops.actuated.iter().enumerate() {
                    tau[k] = self.loops.gravity_actuated[c];
                }
                Ok(ControlStatus {
                    safe: None,
                    saturated: self.safety.clamp(tau),
                })
            }
            false => Ok(self.safety.safe_output(
                &self.model,
                &mut self.data,
                s.q,
                tau,
                crate::SafeReason::NonFiniteOutput,
            )),
        }
    }
    fn name(&self) -> &str {
        "closed-loop gravity compensation"
    }
}
