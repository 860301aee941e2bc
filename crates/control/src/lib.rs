//! The control layer: force controllers for the models of `ambf-model`, trajectories to track,
//! and inverse kinematics.
//!
//! A [`Controller`] takes the measured state and writes joint efforts; it owns its workspace,
//! so `update` allocates nothing. Every controller runs behind the same safety layer
//! ([`Safety`]): a state with NaN or outside the joint limits gives gravity compensation (or
//! zero effort when even q is not finite), flagged in the returned [`ControlStatus`], and
//! efforts are clamped to per-joint limits.

// Control laws index several per-joint arrays by the same joint index k.
#![allow(clippy::needless_range_loop)]

mod cartesian_impedance;
mod closed_gravity;
mod computed_torque;
mod controller;
mod gravity_compensation;
mod ik;
mod joint_pd;
mod pose_error;
mod safety;
pub mod trajectory;

pub use cartesian_impedance::{CartesianImpedance, CartesianImpedanceGains, TaskMode};
pub use closed_gravity::ClosedGravityCompensation;
pub use computed_torque::ComputedTorque;
pub use controller::{ControlError, ControlStatus, Controller, RobotState};
pub use gravity_compensation::{Friction, GravityCompensation};
pub use ik::{solve_ik, IkMode, IkOptions, IkResult};
pub use joint_pd::{JointImpedance, JointPd};
pub use pose_error::{log_so3, pose_error};
pub use safety::{SafeReason, Safety};

/// A frame fixed on a link of the model: the tool or any point of a body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ToolFrame {
    pub link: usize,
    pub placement: ambf_spatial::Se3,
}
