//! The safety layer shared by every controller: a safe output when the state is not usable,
//! and per-joint effort limits.
use crate::error::{check_len, ControlError};
use crate::status::{ControlStatus, SafeReason};
use ambf_algorithms::{gravity, Data};
use ambf_model::Model;

/// Effort limits and the joint-limit margin. The fields are checked by the setters (and by the
/// constructors of the laws); every interface sets them through these.
#[derive(Clone, Debug)]
pub struct Safety {
    /// |τ_i| ≤ effort_limit[i] (∞ = none).
    pub effort_limit: Vec<f64>,
    /// How far (rad or m) beyond a joint limit the state may be before the safe output is used.
    pub limit_margin: f64,
}

impl Safety {
    /// No effort limits; a margin of 0.05 rad (or m) beyond the joint limits.
    pub fn new(model: &Model) -> Self {
        Self {
            effort_limit: vec![f64::INFINITY; model.nv],
            limit_margin: 0.05,
        }
    }

    /// Sets the per-joint effort limits (length nv, model order); each must be positive
    /// (`∞`: no limit).
    pub fn set_effort_limits(&mut self, limits: &[f64]) -> Result<(), ControlError> {
        check_len("effort_limit", limits, self.effort_limit.len())?;
        if let Some(k) = limits.iter().position(|x| x.is_nan() || *x <= 0.0) {
            return Err(ControlError::Config(format!(
                "effort_limit[{k}] = {} must be positive (inf: no limit)",
                limits[k]
            )));
        }
        self.effort_limit.copy_from_slice(limits);
        Ok(())
    }

    /// Sets the joint-limit margin (rad or m); non-negative (`∞`: never leave the law).
    pub fn set_limit_margin(&mut self, margin: f64) -> Result<(), ControlError> {
        if margin.is_nan() || margin < 0.0 {
            return Err(ControlError::Config(format!(
                "limit_margin = {margin} must be non-negative (inf: never)"
            )));
        }
        self.limit_margin = margin;
        Ok(())
    }

    /// The reason the state must not be used, if any.
    pub fn check_state(&self, model: &Model, q: &[f64], qd: &[f64]) -> Option<SafeReason> {
        if q.iter().chain(qd).any(|x| !x.is_finite()) {
            return Some(SafeReason::NonFiniteState);
        }
        (0..model.nv)
            .find(|&k| {
                q[k] < model.lower[k] - self.limit_margin
                    || q[k] > model.upper[k] + self.limit_margin
            })
            .map(|joint| SafeReason::OutsideJointLimits { joint })
    }

    /// As [`Safety::check_state`] on the coordinates `coords` only (model indices): the
    /// actuated joints of a closed-loop mechanism, whose passive joints are not measured.
    pub fn check_coordinates(
        &self,
        model: &Model,
        q: &[f64],
        qd: &[f64],
        coords: &[usize],
    ) -> Option<SafeReason> {
        if coords
            .iter()
            .any(|&k| !q[k].is_finite() || !qd[k].is_finite())
        {
            return Some(SafeReason::NonFiniteState);
        }
        coords
            .iter()
            .copied()
            .find(|&k| {
                q[k] < model.lower[k] - self.limit_margin
                    || q[k] > model.upper[k] + self.limit_margin
            })
            .map(|joint| SafeReason::OutsideJointLimits { joint })
    }

    /// The safe output: g(q) when q is finite, zero otherwise; clamped.
    pub fn safe_output(
        &self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        tau: &mut [f64],
        reason: SafeReason,
    ) -> ControlStatus {
        let finite_q = q.iter().all(|x| x.is_finite());
        match (finite_q, gravity(model, data, q)) {
            (true, Ok(g)) if g.iter().all(|x| x.is_finite()) => tau.copy_from_slice(g.as_slice()),
            _ => tau.fill(0.0),
        }
        let saturated = self.clamp(tau);
        ControlStatus {
            safe: Some(reason),
            saturated,
        }
    }

    /// Clamps efforts to their limits; true if any was clamped.
    pub fn clamp(&self, tau: &mut [f64]) -> bool {
        let mut saturated = false;
        for (t, &lim) in tau.iter_mut().zip(&self.effort_limit) {
            if t.abs() > lim {
                *t = t.clamp(-lim, lim);
                saturated = true;
            }
        }
        saturated
    }
}
