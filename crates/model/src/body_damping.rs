//! AMBF/Bullet body damping as a model property: each body's `damping {linear, angular}`
//! scales its COM twist by `(1 − d)^dt` once per step (docs/stepping.md §3). When every moving
//! body has one d for both parts, the damped joint velocity is exactly `q̇⁺ = s q̇` with
//! `s = (1 − d)^dt`, on a tree and, in actuated coordinates, on a closed arm — the factor the
//! identification rows and the wrench estimate use; the simulator's general operator lives in
//! `ambf_simulation::BodyDamping`.
use crate::Model;

/// `(1 − d)^dt` with d clamped to [0, 1] (Bullet's `btClamped`).
pub fn damping_factor(d: f64, dt: f64) -> f64 {
    (1.0 - d.clamp(0.0, 1.0)).powf(dt)
}

impl Model {
    /// The per-step body-damping factor with step `dt`, `(1 − d)^dt`, when every moving body
    /// has the same linear and angular damping d (`Ok(1.0)` without moving bodies);
    /// otherwise the bodies that differ.
    pub fn uniform_body_damping_factor(&self, dt: f64) -> Result<f64, String> {
        let moving: Vec<_> = self.bodies.iter().filter(|b| b.link != 0).collect();
        let Some(first) = moving.first() else {
            return Ok(1.0);
        };
        let d = first.damping_linear;
        let odd: Vec<&str> = moving
            .iter()
            .filter(|b| b.damping_linear != d || b.damping_angular != d)
            .map(|b| b.name.as_str())
            .collect();
        if !odd.is_empty() {
            return Err(format!(
                "body damping differs between bodies ({} differ from {}'s {d}): only a uniform \
                 damping is modelled",
                odd.join(", "),
                first.name
            ));
        }
        Ok(damping_factor(d, dt))
    }
}
