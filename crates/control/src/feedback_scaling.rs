//! A law with its feedback scaled about gravity compensation:
//!
//!   τ = g(q) + s (τ_law − g(q)),   0 < s ≤ 1,
//!
//! which multiplies every stiffness and damping of the law (task, posture, joint gains) by s
//! and keeps the gravity load carried. Lowering s is the classical way to buy delay margin
//! (a loop's phase lag at its crossover grows with the delay; lower gains move the crossover
//! down); the price is a softer robot: an impedance law's deflection under a load grows as
//! 1/s. The scale that keeps a given latency stable is chosen by the latency analysis of
//! the simulation layer (`feedback_scale_for_latency`).
use crate::controller::{Controller, RobotState};
use crate::error::ControlError;
use crate::safety::Safety;
use crate::status::{ControlStatus, SafeReason};
use ambf_spatial::Vec6;

/// `law` with its feedback about `gravity` scaled by `scale` (see the module).
pub struct FeedbackScaled {
    law: Box<dyn Controller>,
    gravity: Box<dyn Controller>,
    scale: f64,
    g: Vec<f64>,
}

impl FeedbackScaled {
    /// Wraps `law`; `gravity` is the gravity compensation on the same model and coordinates
    /// (its output is the point the feedback is scaled about). Refuses a scale outside
    /// (0, 1] or laws on different coordinates.
    pub fn new(
        law: Box<dyn Controller>,
        gravity: Box<dyn Controller>,
        scale: f64,
        nv: usize,
    ) -> Result<Self, ControlError> {
        if !(scale.is_finite() && scale > 0.0 && scale <= 1.0) {
            return Err(ControlError::Config(format!(
                "the feedback scale {scale} must be in (0, 1]"
            )));
        }
        if law.coordinates() != gravity.coordinates() {
            return Err(ControlError::Config(
                "the feedback scaling's gravity compensation drives other joints than the law"
                    .into(),
            ));
        }
        Ok(Self {
            law,
            gravity,
            scale,
            g: vec![0.0; nv],
        })
    }

    /// The scale s.
    pub fn scale(&self) -> f64 {
        self.scale
    }
}

impl Controller for FeedbackScaled {
    fn update(
        &mut self,
        state: &RobotState,
        tau: &mut [f64],
    ) -> Result<ControlStatus, ControlError> {
        let status = self.law.update(state, tau)?;
        if status.safe.is_some() {
            return Ok(status);
        }
        let gs = self.gravity.update(state, &mut self.g)?;
        if gs.safe.is_some() {
            return Ok(gs);
        }
        for (t, g) in tau.iter_mut().zip(&self.g) {
            *t = g + self.scale * (*t - g);
        }
        Ok(ControlStatus {
            safe: None,
            saturated: status.saturated || gs.saturated,
        })
    }

    fn name(&self) -> &str {
        self.law.name()
    }
    fn safety(&self) -> &Safety {
        self.law.safety()
    }
    fn safety_mut(&mut self) -> &mut Safety {
        self.law.safety_mut()
    }
    fn coordinates(&self) -> &[usize] {
        self.law.coordinates()
    }
    fn safe_output(&mut self, q: &[f64], tau: &mut [f64], reason: SafeReason) -> ControlStatus {
        self.law.safe_output(q, tau, reason)
    }
    fn task_wrench(&self) -> Option<Vec6> {
        // The law's wrench scaled as its feedback is (the gravity part is not a task wrench).
        self.law.task_wrench().map(|w| w * self.scale)
    }
    fn task_error(&self) -> Option<Vec6> {
        self.law.task_error()
    }
}
