//! Trajectories to track: in joint space (quintic, a Fourier series for excitation, hold) and in Cartesian space (a line at
//! constant speed, minimum jerk, hold). Sampling allocates nothing.
mod cartesian;
mod joint;
mod reference;

pub use cartesian::{
    CartesianHold, CartesianLine, CartesianSample, CartesianTrajectory, MinimumJerk,
};
pub use joint::{JointFourier, JointHold, JointQuintic, JointTrajectory};
pub use reference::Reference;

/// The rest-to-rest quintic (minimum-jerk) profile s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ on τ ∈ [0, 1],
/// with its first two derivatives with respect to τ; constant outside.
pub(crate) fn min_jerk_profile(tau: f64) -> (f64, f64, f64) {
    if tau <= 0.0 {
        return (0.0, 0.0, 0.0);
    }
    if tau >= 1.0 {
        return (1.0, 0.0, 0.0);
    }
    let (t2, t3) = (tau * tau, tau * tau * tau);
    (
        10.0 * t3 - 15.0 * t3 * tau + 6.0 * t3 * t2,
        30.0 * t2 - 60.0 * t3 + 30.0 * t3 * tau,
        60.0 * tau - 180.0 * t2 + 120.0 * t3,
    )
}
