//! Cartesian trajectories of a tool frame, in world axes.
use super::min_jerk_profile;
use crate::pose_error::log_so3;
use ambf_spatial::{axis_angle, Motion, Se3, Vec3};

/// Desired pose, twist and acceleration of the tool frame: `vel.lin` is the velocity of the
/// frame origin and `vel.ang` the angular velocity, both in world axes (the
/// local-world-aligned convention); `acc` their time derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartesianSample {
    /// The desired pose of the tool frame in the world frame.
    pub pose: Se3,
    /// The desired twist `[v; ω]` (m/s, rad/s; world axes, at the frame origin).
    pub vel: Motion,
    /// The desired acceleration `[v̇; ω̇]` (m/s², rad/s²; world axes).
    pub acc: Motion,
}

/// A desired tool motion over time.
pub trait CartesianTrajectory: Send {
    /// The desired motion at time `t` (s).
    fn sample(&self, t: f64) -> CartesianSample;
    /// The time (s) after which the motion stays at rest.
    fn end_time(&self) -> f64;
}

/// Hold a pose.
#[derive(Clone, Copy, Debug)]
pub struct CartesianHold {
    /// The pose held (world frame).
    pub pose: Se3,
}

impl CartesianTrajectory for CartesianHold {
    fn sample(&self, _t: f64) -> CartesianSample {
        CartesianSample {
            pose: self.pose,
            vel: Motion::zero(),
            acc: Motion::zero(),
        }
    }
    fn end_time(&self) -> f64 {
        0.0
    }
}

/// A straight line at constant speed from the start pose's origin to `end` (orientation
/// held), starting at `t0` — the poster's experiment (X from −0.4 m to +0.35 m at 0.5 m/s).
#[derive(Clone, Copy, Debug)]
pub struct CartesianLine {
    /// The start pose (world frame); its orientation is held throughout.
    pub start: Se3,
    /// The end position of the frame origin (m, world frame).
    pub end: Vec3,
    /// The speed along the line (m/s; 0: no motion).
    pub speed: f64,
    /// The start time (s).
    pub t0: f64,
}

impl CartesianTrajectory for CartesianLine {
    fn sample(&self, t: f64) -> CartesianSample {
        let d = self.end - self.start.trans;
        let len = d.norm();
        let travel = if self.speed > 0.0 {
            len / self.speed
        } else {
            0.0
        };
        let dir = if len > 0.0 { d / len } else { Vec3::zeros() };
        // max/min, not clamp: a non-finite travel must not panic.
        let tau = (t - self.t0).max(0.0).min(travel);
        let moving = t > self.t0 && t < self.t0 + travel;
        let mut pose = self.start;
        pose.trans += dir * (self.speed * tau);
        let vel = if moving {
            Motion::new(dir * self.speed, Vec3::zeros())
        } else {
            Motion::zero()
        };
        CartesianSample {
            pose,
            vel,
            acc: Motion::zero(),
        }
    }
    fn end_time(&self) -> f64 {
        let len = (self.end - self.start.trans).norm();
        self.t0
            + if self.speed > 0.0 {
                len / self.speed
            } else {
                0.0
            }
    }
}

/// Minimum-jerk motion between two poses: the origin along the straight line and the
/// orientation about the fixed axis of `R₀ᵀR₁`, both with the quintic profile s(τ).
#[derive(Clone, Copy, Debug)]
pub struct MinimumJerk {
    /// The pose at `t0` (world frame).
    pub start: Se3,
    /// The pose at `t0 + duration` (world frame).
    pub end: Se3,
    /// The start time (s).
    pub t0: f64,
    /// The motion's duration (s).
    pub duration: f64,
}

impl CartesianTrajectory for MinimumJerk {
    fn sample(&self, t: f64) -> CartesianSample {
        let d = self.duration.max(1e-12);
        let (s, sd, sdd) = min_jerk_profile((t - self.t0) / d);
        let dp = self.end.trans - self.start.trans;
        let w = log_so3(&(self.start.rot.transpose() * self.end.rot)); // in start-frame axes
        let rot = self.start.rot * axis_angle(&w, w.norm() * s);
        let w_world = self.start.rot * w; // the rotation axis stays fixed in the world
        CartesianSample {
            pose: Se3::new(rot, self.start.trans + dp * s),
            vel: Motion::new(dp * (sd / d), w_world * (sd / d)),
            acc: Motion::new(dp * (sdd / (d * d)), w_world * (sdd / (d * d))),
        }
    }
    fn end_time(&self) -> f64 {
        self.t0 + self.duration
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ambf_spatial::Mat3;
    use approx::assert_relative_eq;

    #[test]
    fn minimum_jerk_derivatives_match_finite_differences() {
        let start = Se3::new(
            axis_angle(&Vec3::new(0.2, 1.0, 0.1), 0.4),
            Vec3::new(0.1, 0.2, 0.3),
        );
        let end = Se3::new(
            axis_angle(&Vec3::new(-0.5, 0.2, 1.0), 1.3),
            Vec3::new(-0.3, 0.5, 0.1),
        );
        let traj = MinimumJerk {
            start,
            end,
            t0: 0.5,
            duration: 2.0,
        };
        let h = 1e-6;
        for t in [0.7, 1.2, 1.9, 2.3] {
            let (a, b, c) = (traj.sample(t - h), traj.sample(t), traj.sample(t + h));
            assert_relative_eq!(
                b.vel.lin,
                (c.pose.trans - a.pose.trans) / (2.0 * h),
                epsilon = 1e-7
            );
            let rdot: Mat3 = (c.pose.rot - a.pose.rot) / (2.0 * h);
            let w = rdot * b.pose.rot.transpose();
            assert_relative_eq!(
                b.vel.ang,
                Vec3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]),
                epsilon = 1e-6
            );
            assert_relative_eq!(
                b.acc.lin,
                (c.vel.lin - a.vel.lin) / (2.0 * h),
                epsilon = 1e-6
            );
            assert_relative_eq!(
                b.acc.ang,
                (c.vel.ang - a.vel.ang) / (2.0 * h),
                epsilon = 1e-6
            );
        }
        assert_relative_eq!(traj.sample(3.0).pose.rot, end.rot, epsilon = 1e-12);
        assert_relative_eq!(traj.sample(0.0).pose.trans, start.trans, epsilon = 1e-15);
    }

    #[test]
    fn line_moves_at_constant_speed_then_holds() {
        let start = Se3::from_translation(Vec3::new(-0.4, 0.0, 0.2));
        let line = CartesianLine {
            start,
            end: Vec3::new(0.35, 0.0, 0.2),
            speed: 0.5,
            t0: 0.0,
        };
        assert_relative_eq!(line.end_time(), 1.5, epsilon = 1e-12);
        assert_relative_eq!(line.sample(1.0).pose.trans.x, 0.1, epsilon = 1e-12);
        assert_relative_eq!(line.sample(1.0).vel.lin.x, 0.5, epsilon = 1e-12);
        assert_relative_eq!(line.sample(2.0).pose.trans.x, 0.35, epsilon = 1e-12);
        assert_eq!(line.sample(2.0).vel, Motion::zero());
    }
}
