//! Spatial algebra after Featherstone, *Rigid Body Dynamics Algorithms* (2008), ch. 2,
//! in the Pinocchio layout: a motion vector is (linear v at the frame origin, angular ω),
//! a force vector is (linear f, moment n about the frame origin).
//!
//! All types are small `Copy` values on the stack; nothing here allocates.
#![warn(missing_docs)]

pub mod cpu_features;
mod force;
mod inertia;
mod motion;
mod padded;
mod rotation;
mod se3;

pub use force::Force;
pub use inertia::{principal_moments, Inertia, PrincipalMoments};
pub use motion::Motion;
pub use padded::{Lanes, PaddedForce, PaddedInertia, PaddedMotion, PaddedSe3};
pub use rotation::{
    angle_between, axis_angle, matrix_to_rpy, rotation_angle, rpy_to_matrix, skew,
    vee_antisymmetric,
};
pub use se3::Se3;

/// A 3-vector of `f64` (a point, a direction, the linear or angular part of a spatial vector).
pub type Vec3 = nalgebra::Vector3<f64>;
/// A 3×3 matrix of `f64` (a rotation, a rotational inertia).
pub type Mat3 = nalgebra::Matrix3<f64>;
/// A 6-vector of `f64`, linear part first (a spatial vector in coordinates).
pub type Vec6 = nalgebra::Vector6<f64>;
/// A 6×6 matrix of `f64` (a spatial transform or inertia in coordinates).
pub type Mat6 = nalgebra::Matrix6<f64>;
