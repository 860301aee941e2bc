//! Joint limits as Bullet's hinge/slider limits: an inelastic stop.
//!
//! After integration: `q ← clamp(q, lower, upper)` and, at a bound, the velocity component
//! pointing out of the range is zeroed (`q̇ ← max(q̇, 0)` at the lower bound, `min(q̇, 0)` at
//! the upper one). Infinite bounds are no limits.

/// Applies the limits in place and marks in `hit` the joints that reached one this step.
pub(crate) fn enforce(
    q: &mut [f64],
    qd: &mut [f64],
    lower: &[f64],
    upper: &[f64],
    hit: &mut [bool],
) {
    for j in 0..q.len() {
        hit[j] = false;
        if lower[j].is_finite() && q[j] < lower[j] {
            q[j] = lower[j];
            qd[j] = qd[j].max(0.0);
            hit[j] = true;
        } else if upper[j].is_finite() && q[j] > upper[j] {
            q[j] = upper[j];
            qd[j] = qd[j].min(0.0);
            hit[j] = true;
        }
    }
}
