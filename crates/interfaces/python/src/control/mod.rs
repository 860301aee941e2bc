//! Controllers and trajectories: `update(q, qd, t, wrench=None) -> tau` objects over the
//! controllers of `ambf-control`, each with its own workspace.
//!
//! Every controller class holds the law as a value (`ambf_control::ControllerSpec`) and its
//! reference, and builds the running controller with `ControllerSpec::build` — the same
//! builder the scenario files use; setting a gain or a target rebuilds it, which re-validates
//! everything (not a per-step operation). One file per kind: [`trajectories`], the shared
//! update path and accessors ([`law`]), [`gravity`], the joint-space laws ([`joint`]),
//! [`cartesian`], and [`ik`].
mod cartesian;
mod gravity;
mod ik;
mod joint;
mod law;
mod trajectories;

pub use cartesian::PyCartesianImpedance;
pub use gravity::{PyClosedGravityCompensation, PyGravityCompensation};
pub use ik::solve_ik;
pub use joint::{PyComputedTorque, PyJointImpedance, PyJointPd};
pub use trajectories::{
    PyCartesianHold, PyCartesianLine, PyJointHold, PyJointQuintic, PyMinimumJerk,
};
