//! Rigid-body dynamics algorithms on an immutable [`Model`] and a reusable [`Data`] workspace,
//! after Featherstone's `spatial_v2` (one short function per algorithm) with Pinocchio's
//! Model/Data split. Nothing here allocates after [`Data::new`].
//!
//! Conventions: motion vectors are `[v; ω]`, force vectors `[f; n]` (Pinocchio's order);
//! Jacobian rows are (linear xyz, angular xyz); joint i moves about / along the z axis of
//! link i, coordinate `q[i − 1]`. ABA and [`forward_kinematics_velocity`] update the link
//! placements in their parents (`data.li_m_i`) and the link-frame velocities (`data.v`);
//! RNEA, nonlinear effects, gravity, CRBA and the Coriolis matrix work on their own scratch
//! (padded link-frame or world-frame quantities) and leave `data.li_m_i`, `data.o_m_i`,
//! `data.v`, `data.a` and `data.f` as they were; the kinematics, Jacobian and task-space
//! functions update the world placements (`data.o_m_i`).
//!
//! Hot loops use the padded 4-lane types of `ambf_spatial` ([`ambf_spatial::PaddedSe3`] …)
//! and compute the sines and cosines of all joint angles in one SIMD pass.

mod aba;
mod closed_dynamics;
mod coriolis;
mod crba;
mod data;
mod energy;
mod error;
mod gravity;
mod jacobian;
mod kinematics;
mod least_squares;
pub mod linalg;
mod loop_impulse;
mod loops;
mod rnea;
mod summary;
mod task_space;
mod trig;

pub use aba::{aba, aba_world, solve_mass_matrix};
pub use closed_dynamics::{
    closed_forward_dynamics, closed_inverse_dynamics, closed_mass_matrix, closed_motion, loop_bias,
};
pub use coriolis::coriolis_matrix;
pub use crba::crba;
pub use data::Data;
pub use energy::{kinetic_energy, potential_energy};
pub use error::DynamicsError;
pub use gravity::gravity;
pub use jacobian::{
    frame_acceleration_bias, frame_jacobian, frame_jacobian_from_kinematics, ReferenceFrame,
};
pub use kinematics::{forward_kinematics, forward_kinematics_velocity, frame_placement};
pub use loop_impulse::{loop_impulse, LoopImpulse, SoftClosure};
pub use loops::{
    actuated_gravity, constraint_rank, loop_constraints, solve_closure, velocity_map,
    ClosureReport, LoopData, LoopError,
};
pub use rnea::{link_wrench_torques, nonlinear_effects, rnea, rnea_with_external_forces};
pub use summary::model_summary;
pub use task_space::{
    task_space_inertia, task_space_inverse_inertia, task_space_inverse_inertia_from_kinematics,
};

pub use ambf_model::Model;
