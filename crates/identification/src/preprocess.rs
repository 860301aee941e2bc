//! From a motion log to identification samples (q, q̇, q̈, u) at the log's rows.
//!
//! The positions are low-passed without phase lag (a second-order Butterworth filter run
//! forward and backward, Gustafsson's filtfilt with odd-reflected ends), then differentiated
//! in the way a 1 ms semi-implicit Euler step (Bullet's, the built-in simulator's) relates
//! them: `v_k = (q_k − q_{k−1})/dt` is the velocity the step from t_k starts with, and
//! `a_k = (q_{k+1} − 2q_k + q_{k−1})/dt²` the acceleration of that step. Body damping that
//! scales every body's twist by the same factor s per step (`q̇ ← s·q̇` first, AMBF's
//! `btRigidBody::applyDamping` with equal linear and angular damping on every body, as in the
//! shipped robots) enters as the state `(q_k, v_k, a_k + (1 − s)·v_k/dt)`: the step
//! `q̇⁺ = s·v_k + dt·q̈(q_k, v_k)` then integrates exactly `M q̈ + C(q, v) v + g = B u`, the
//! velocity-product terms at the velocity before the damping (AMBF's order, and the built-in
//! simulator's: docs/stepping.md §8).
//!
//! The effort command acting over (t_k, t_{k+1}] is the log's row `k − delay`: 0 for AMBF's
//! own recordings (whose `tau` on a row is the effort applied after it), the plant's latency
//! for logs of `ambf-force run` (a row holds the command computed from its state, which acts
//! `latency_steps` later: 1 by default).
use crate::MotionLog;
use ambf_model::Model;

/// How a log is turned into samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Preprocessing {
    /// The cutoff (Hz) of the zero-phase low-pass on q; `None`: the positions as logged.
    pub cutoff_hz: Option<f64>,
    /// Rows between a command in the log and the step it acts in (see the module docs).
    pub effort_delay: usize,
    /// The body damping of the plant: the per-step factor s (1: none).
    pub damping_factor: f64,
    /// Rows dropped at each end after filtering (the filter's edges, a start transient).
    pub trim: usize,
}

impl Default for Preprocessing {
    fn default() -> Self {
        Self {
            cutoff_hz: None,
            effort_delay: 1,
            damping_factor: 1.0,
            trim: 0,
        }
    }
}

/// One identification sample in model order: the state the step starts from and the effort
/// commands acting over it (entries of joints the log does not have are 0).
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// Positions (the passive entries of a closed arm are a guess for the closure).
    pub q: Vec<f64>,
    /// Velocities.
    pub qd: Vec<f64>,
    /// Accelerations.
    pub qdd: Vec<f64>,
    /// Effort commands.
    pub u: Vec<f64>,
}

/// A second-order Butterworth low-pass at `cutoff` (Hz) for step `dt`, bilinear transform:
/// `(b0, b1, b2, a1, a2)` of `y_k = b0 x_k + b1 x_{k−1} + b2 x_{k−2} − a1 y_{k−1} − a2 y_{k−2}`.
fn butterworth(cutoff: f64, dt: f64) -> [f64; 5] {
    let k = (std::f64::consts::PI * cutoff * dt).tan();
    let s2 = std::f64::consts::SQRT_2;
    let norm = 1.0 / (1.0 + s2 * k + k * k);
    let b0 = k * k * norm;
    [
        b0,
        2.0 * b0,
        b0,
        2.0 * (k * k - 1.0) * norm,
        (1.0 - s2 * k + k * k) * norm,
    ]
}

/// One causal pass, started at rest at the first value (the filter's DC gain is 1).
fn pass(c: &[f64; 5], x: &mut [f64]) {
    let Some(&x0) = x.first() else { return };
    let (mut x1, mut x2, mut y1, mut y2) = (x0, x0, x0, x0);
    for v in x.iter_mut() {
        let y = c[0] * *v + c[1] * x1 + c[2] * x2 - c[3] * y1 - c[4] * y2;
        (x2, x1, y2, y1) = (x1, *v, y1, y);
        *v = y;
    }
}

/// Zero-phase low-pass of `x` in place: odd reflection of `pad` samples at each end, a
/// forward and a backward pass, the padding removed.
pub fn zero_phase_lowpass(x: &mut [f64], cutoff: f64, dt: f64) {
    let n = x.len();
    if n < 3 || !(cutoff > 0.0 && cutoff * dt < 0.5) {
        return;
    }
    let c = butterworth(cutoff, dt);
    // A few time constants of the filter, at most the signal's length.
    let pad = ((3.0 / (cutoff * dt)).ceil() as usize).clamp(3, n - 1);
    let mut ext = Vec::with_capacity(n + 2 * pad);
    ext.extend((1..=pad).rev().map(|i| 2.0 * x[0] - x[i]));
    ext.extend_from_slice(x);
    ext.extend((1..=pad).map(|i| 2.0 * x[n - 1] - x[n - 1 - i]));
    pass(&c, &mut ext);
    ext.reverse();
    pass(&c, &mut ext);
    ext.reverse();
    x.copy_from_slice(&ext[pad..pad + n]);
}

/// The samples of `log` for `model` (joints matched by name; a logged joint the model does not
/// have is an error, a model joint the log lacks keeps q = 0 and u = 0).
pub fn samples(log: &MotionLog, model: &Model, p: &Preprocessing) -> Result<Vec<Sample>, String> {
    let idx = log
        .joints
        .iter()
        .map(|j| {
            model.joint_index(j).ok_or_else(|| {
                format!(
                    "{}: joint '{j}' is not a joint of the model ({})",
                    log.source.display(),
                    model.source.display()
                )
            })
        })
        .collect::<Result<Vec<usize>, String>>()?;
    if !(p.damping_factor > 0.0 && p.damping_factor <= 1.0) {
        return Err(format!(
            "the damping factor {} must be in (0, 1]",
            p.damping_factor
        ));
    }
    let rows = log.t.len();
    let mut q: Vec<Vec<f64>> = (0..idx.len())
        .map(|c| log.q.iter().map(|r| r[c]).collect())
        .collect();
    if let Some(fc) = p.cutoff_hz {
        if !(fc > 0.0 && fc * log.dt < 0.5) {
            return Err(format!(
                "the cutoff {fc} Hz must be positive and below the log's Nyquist frequency {} Hz",
                0.5 / log.dt
            ));
        }
        for col in &mut q {
            zero_phase_lowpass(col, fc, log.dt);
        }
    }
    let first = 1usize.max(p.effort_delay).max(p.trim);
    let last = rows.saturating_sub(1 + p.trim);
    if first >= last {
        return Err(format!(
            "{}: {rows} rows leave no sample after the delay ({}) and the trim ({})",
            log.source.display(),
            p.effort_delay,
            p.trim
        ));
    }
    let (dt, s) = (log.dt, p.damping_factor);
    let n = model.nv;
    let mut out = Vec::with_capacity(last - first);
    for k in first..last {
        let mut sample = Sample {
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
            u: vec![0.0; n],
        };
        for (c, &j) in idx.iter().enumerate() {
            let v = (q[c][k] - q[c][k - 1]) / dt;
            let a = (q[c][k + 1] - 2.0 * q[c][k] + q[c][k - 1]) / (dt * dt);
            sample.q[j] = q[c][k];
            sample.qd[j] = v;
            sample.qdd[j] = a + (1.0 - s) * v / dt;
            sample.u[j] = log.tau[k - p.effort_delay][c];
        }
        out.push(sample);
    }
    Ok(out)
}
