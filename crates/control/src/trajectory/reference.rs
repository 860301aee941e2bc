//! A reference motion of any kind, as a value: what a scenario, a binding or a builder holds
//! and hands to a law ([`crate::ControllerSpec::build`]).
use super::{
    CartesianHold, CartesianLine, CartesianTrajectory, JointFourier, JointHold, JointQuintic,
    JointTrajectory, MinimumJerk,
};

/// A resolved reference: joint space for the joint-space laws, Cartesian (a tool frame's
/// pose) for the task-space ones.
#[derive(Clone, Debug)]
pub enum Reference {
    /// Hold a joint posture.
    JointHold(JointHold),
    /// A rest-to-rest quintic in joint space.
    JointQuintic(JointQuintic),
    /// A finite Fourier series in joint space (an identification excitation).
    JointFourier(JointFourier),
    /// Hold a tool pose.
    CartesianHold(CartesianHold),
    /// A straight tool line at constant speed.
    Line(CartesianLine),
    /// A minimum-jerk tool motion.
    MinimumJerk(MinimumJerk),
}

impl Reference {
    /// The joint-space trajectory, if this is one.
    pub fn joint(&self) -> Option<Box<dyn JointTrajectory>> {
        match self {
            Reference::JointHold(t) => Some(Box::new(t.clone())),
            Reference::JointQuintic(t) => Some(Box::new(t.clone())),
            Reference::JointFourier(t) => Some(Box::new(t.clone())),
            _ => None,
        }
    }
    /// The Cartesian trajectory, if this is one.
    pub fn cartesian(&self) -> Option<Box<dyn CartesianTrajectory>> {
        match self {
            Reference::CartesianHold(t) => Some(Box::new(*t)),
            Reference::Line(t) => Some(Box::new(*t)),
            Reference::MinimumJerk(t) => Some(Box::new(*t)),
            _ => None,
        }
    }
    /// Whether this is a joint-space reference.
    pub fn is_joint(&self) -> bool {
        matches!(
            self,
            Reference::JointHold(_) | Reference::JointQuintic(_) | Reference::JointFourier(_)
        )
    }
    /// Time after which the reference holds still.
    pub fn end_time(&self) -> f64 {
        match self {
            Reference::JointHold(t) => t.end_time(),
            Reference::JointQuintic(t) => t.end_time(),
            Reference::JointFourier(t) => t.end_time(),
            Reference::CartesianHold(t) => t.end_time(),
            Reference::Line(t) => t.end_time(),
            Reference::MinimumJerk(t) => t.end_time(),
        }
    }
    /// Whether the reference is a hold (the drift is the measure of a run).
    pub fn is_hold(&self) -> bool {
        matches!(self, Reference::JointHold(_) | Reference::CartesianHold(_))
    }
}
