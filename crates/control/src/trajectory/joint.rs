//! Joint-space trajectories.
use super::min_jerk_profile;

/// A desired joint motion: position, velocity and acceleration at time t.
pub trait JointTrajectory: Send {
    /// Writes the desired q (rad or m), q̇ and q̈ at time `t` (s); each slice has
    /// [`dim`](JointTrajectory::dim) entries.
    fn sample(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]);
    /// Time (s) after which the trajectory holds still.
    fn end_time(&self) -> f64;
    /// The number of joints it drives.
    fn dim(&self) -> usize;
}

/// Hold a posture.
#[derive(Clone, Debug)]
pub struct JointHold {
    /// The posture held (rad or m, model order).
    pub q: Vec<f64>,
}

impl JointTrajectory for JointHold {
    fn sample(&self, _t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        q.copy_from_slice(&self.q);
        qd.fill(0.0);
        qdd.fill(0.0);
    }
    fn end_time(&self) -> f64 {
        0.0
    }
    fn dim(&self) -> usize {
        self.q.len()
    }
}

/// Rest-to-rest quintic from `q0` (at `t0`) to `q1` (at `t0 + duration`): zero velocity and
/// acceleration at both ends; holds `q0` before and `q1` after.
#[derive(Clone, Debug)]
pub struct JointQuintic {
    /// The start posture (rad or m, model order).
    pub q0: Vec<f64>,
    /// The end posture, as long as `q0`.
    pub q1: Vec<f64>,
    /// The start time (s).
    pub t0: f64,
    /// The motion's duration (s).
    pub duration: f64,
}

impl JointTrajectory for JointQuintic {
    fn sample(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let d = self.duration.max(1e-12);
        let (s, sd, sdd) = min_jerk_profile((t - self.t0) / d);
        for k in 0..q.len() {
            let dq = self.q1[k] - self.q0[k];
            q[k] = self.q0[k] + dq * s;
            qd[k] = dq * sd / d;
            qdd[k] = dq * sdd / (d * d);
        }
    }
    fn end_time(&self) -> f64 {
        self.t0 + self.duration
    }
    fn dim(&self) -> usize {
        self.q0.len()
    }
}
