//! The control layer: force controllers for the models of `ambf-model`, trajectories to track,
//! and inverse kinematics.
//!
//! A [`Controller`] takes the measured state and writes joint efforts; it owns its workspace,
//! so `update` allocates nothing. Every controller runs behind the same safety layer
//! ([`Safety`]): a state with NaN or outside the joint limits gives gravity compensation (or
//! zero effort when even q is not finite), flagged in the returned [`ControlStatus`], and
//! efforts are clamped to per-joint limits.
//!
//! Every law is written once over a [`DynamicsView`], the coordinates it drives and the
//! dynamics in them: [`TreeView`] (all joints, the tree's M, h, J) or [`ClosedView`] (the
//! actuated joints of a closed-loop mechanism — the full MTM, PSM, ECM — with M_a = GᵀMG,
//! h_a, J_a = JG of Featherstone 2008, §8.3). `Law::new` builds the tree law, `Law::closed`
//! the closed-loop one; both take the same arguments (per-joint values in model order, the
//! passive entries ignored on loops) and write τ of length nv, zero on the passive joints.
//!
//! A [`ControllerSpec`] is a law as a value (what a scenario file or a binding reads); its
//! [`ControllerSpec::build`] is the one place a law is chosen and constructed, with
//! [`Loops`] selecting the tree or the closed mechanism.
#![warn(missing_docs)]
// Control laws index several per-joint arrays by the same joint index k.
#![allow(clippy::needless_range_loop)]

mod cartesian_impedance;
mod closed_gravity;
mod closed_view;
mod controller;
mod error;
mod feedback_scaling;
mod gravity_compensation;
mod ik;
mod joint_law;
mod loops;
mod pose_error;
mod safety;
mod servo;
mod servo_arm;
mod solver_view;
mod spec;
mod status;
pub mod teleoperation;
pub mod trajectory;
mod velocity_filter;
mod view;
mod wrench_estimate;

pub use cartesian_impedance::{CartesianImpedance, CartesianImpedanceGains, TaskMode};
pub use closed_gravity::ClosedGravityCompensation;
pub use closed_view::ClosedView;
pub use controller::{Controller, RobotState};
pub use error::ControlError;
pub use feedback_scaling::FeedbackScaled;
pub use gravity_compensation::{Friction, GravityCompensation};
pub use ik::{solve_ik, solve_ik_closed, IkMode, IkOptions, IkResult};
pub use joint_law::{
    ComputedTorque, Impedance, InverseDynamics, JointFeedback, JointImpedance, JointLaw, JointPd,
    JointSetpoint, Pd,
};
pub use loops::Loops;
pub use pose_error::{log_so3, pose_error};
pub use safety::Safety;
pub use servo::{servo_for, Servo, ServoCommands, ServoGains, ServoMode, WrenchFrame};
pub use servo_arm::{
    OperatingState, ServoArm, ServoRefused, StateCommand, HOME_TOLERANCE, HOME_VELOCITY_TOLERANCE,
    HOMING_SPEED, HOMING_TIMEOUT,
};
pub use solver_view::SolverView;
pub use spec::{ControllerSpec, JointLawKind};
pub use status::{ControlStatus, SafeReason};
pub use velocity_filter::{VelocityFilter, VelocityFilterState};
pub use view::{DynamicsView, TaskTerms, TreeView};
pub use wrench_estimate::{PlantStep, WrenchEstimator};

/// The laws on the actuated joints of a closed-loop model (see [`ClosedView`]).
pub type ClosedJointPd = JointPd<ClosedView>;
/// Joint impedance on the actuated joints of a closed-loop model.
pub type ClosedJointImpedance = JointImpedance<ClosedView>;
/// Computed torque on the actuated joints of a closed-loop model.
pub type ClosedComputedTorque = ComputedTorque<ClosedView>;
/// Cartesian impedance on the actuated joints of a closed-loop model.
pub type ClosedCartesianImpedance = CartesianImpedance<ClosedView>;
/// The servo commands on the actuated joints of a closed-loop model.
pub type ClosedServo = Servo<ClosedView>;

/// A frame fixed on a link of the model: the tool or any point of a body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ToolFrame {
    /// The link it is fixed on (1..=nv).
    pub link: usize,
    /// Its placement in the link frame.
    pub placement: ambf_spatial::Se3,
}
