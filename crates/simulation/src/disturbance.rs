//! External wrenches applied at a point of a link over a time window.
use ambf_spatial::{Force, Vec3};

/// A wrench `[f; n]` in world axes applied at `point` (link-frame coordinates) of `link`,
/// active for `t_start ≤ t < t_end`. Its generalised force is `τ_ext = J_pᵀ [f; n]`, with `J_p`
/// the local-world-aligned Jacobian of the point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disturbance {
    /// The link it acts on (1..=nv).
    pub link: usize,
    /// The point of application (m, link-frame coordinates).
    pub point: Vec3,
    /// The wrench `[f; n]` (N, N·m; world axes) at the point.
    pub wrench: Force,
    /// Start of the window (s, inclusive).
    pub t_start: f64,
    /// End of the window (s, exclusive).
    pub t_end: f64,
}

impl Disturbance {
    /// A pure force at a point, active for `t_start ≤ t < t_end`.
    pub fn force(link: usize, point: Vec3, force: Vec3, t_start: f64, t_end: f64) -> Self {
        Self {
            link,
            point,
            wrench: Force::new(force, Vec3::zeros()),
            t_start,
            t_end,
        }
    }
    /// The time window's check, shared by every interface: neither end NaN, the end after the
    /// start (a window of zero length would never act).
    pub fn check_window(t_start: f64, t_end: f64) -> Result<(), String> {
        if t_start.is_nan() || t_end.is_nan() {
            return Err("`start` and `end` must not be NaN".to_string());
        }
        if t_end <= t_start {
            return Err(format!("`end` ({t_end}) must be after `start` ({t_start})"));
        }
        Ok(())
    }
    /// Whether the wrench acts at time t.
    pub fn is_active(&self, t: f64) -> bool {
        t >= self.t_start && t < self.t_end
    }
}
