//! Rigid-body dynamics algorithms on an immutable [`Model`] and a reusable [`Data`] workspace,
//! after Featherstone's `spatial_v2` (one short function per algorithm) with Pinocchio's
//! Model/Data split. Nothing here allocates after [`Data::new`].
//!
//! Conventions: motion vectors are `[v; ω]`, force vectors `[f; n]` (Pinocchio's order);
//! Jacobian rows are (linear xyz, angular xyz); joint i's coordinates are
//! `q[model.idx_q[i]]` and `v[model.idx_v[i]]` (see [`Model`]), and what a joint type means
//! (its transform, motion subspace, projections) is `ambf_model::JointKind`'s.
//!
//! What each pass leaves in [`Data`] — of its public fields, a pass writes exactly these
//! (checked by `tests/data_contract.rs`) and leaves the others as they were; every other
//! quantity it needs lives in private scratch:
//!
//! | pass | writes |
//! |---|---|
//! | [`forward_kinematics`], [`potential_energy`], [`ActuationMap::update`] | `o_m_i` |
//! | [`forward_kinematics_velocity`], [`kinetic_energy`] | `li_m_i`, `o_m_i`, `v` |
//! | [`frame_jacobian`] | `o_m_i`, `j` |
//! | [`frame_jacobian_from_kinematics`] (reads `o_m_i`) | `j` |
//! | [`frame_acceleration_bias`] | `li_m_i`, `o_m_i`, `v`, `a` (J̇ q̇ of each link, `a[0] = 0`) |
//! | [`rnea`], [`rnea_with_external_forces`], [`nonlinear_effects`], [`link_wrench_torques`] | `tau` |
//! | [`gravity`] | `g` |
//! | [`crba`] | `m` |
//! | [`coriolis_matrix`] | `c` |
//! | [`joint_torque_regressor`] | `li_m_i`, `o_m_i`, `v`, `a` (with `a[0] = (−g, 0)`), `regressor` |
//! | [`aba`] | `li_m_i`, `v`, `a` (with `a[0] = (−g, 0)`), `qdd` |
//! | [`aba_world`], [`solve_mass_matrix`] | `o_m_i`, `qdd` |
//! | [`task_space_inverse_inertia`] | `o_m_i`, `m`, `j`, `chol`, `lambda_inv` |
//! | [`task_space_inverse_inertia_from_kinematics`] (reads `o_m_i`, `m`) | `j`, `chol`, `lambda_inv` |
//! | [`task_space_inertia`] | as `task_space_inverse_inertia`, and `lambda` |
//! | [`loop_constraints`], [`velocity_map`], [`constraint_rank`] | `o_m_i` |
//! | [`solve_closure`] | `o_m_i` of the links the closures depend on |
//! | [`actuated_gravity`] | `o_m_i`, `g` |
//! | [`closed_mass_matrix`], [`loop_impulse`] | `o_m_i`, `m` |
//! | [`loop_bias`], [`closed_motion`] | `li_m_i`, `o_m_i`, `v`, `a` |
//! | [`closed_inverse_dynamics`] | `li_m_i`, `o_m_i`, `v`, `a`, `tau` |
//! | [`closed_torque_regressor`] | `li_m_i`, `o_m_i`, `v`, `a`, `regressor` |
//! | [`closed_forward_dynamics`] | `li_m_i`, `o_m_i`, `v`, `a`, `tau`, `m` |
//!
//! (The loop functions reuse their rows, factorisation and G at an unchanged q; then they
//! do not run forward kinematics and leave `o_m_i` as it was.) Entry 0 of the per-link
//! arrays is the world: identity placement and zero velocity, the root of every chain.
//!
//! Hot loops use the padded 4-lane types of `ambf_spatial` ([`ambf_spatial::PaddedSe3`] …)
//! and compute the sines and cosines of all joint angles in one SIMD pass.
#![warn(missing_docs)]

mod aba;
mod actuation;
mod base_parameters;
pub mod bullet;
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
mod loop_consistency;
mod loop_impulse;
mod loops;
mod regressor;
mod rnea;
mod summary;
mod task_space;
mod trig;

pub use aba::{aba, aba_world, solve_mass_matrix};
pub use actuation::ActuationMap;
pub use base_parameters::{base_parameters, base_parameters_of, BaseParameters, PARAMETER_NAMES};
pub use closed_dynamics::{
    close_state, closed_forward_dynamics, closed_inverse_dynamics, closed_mass_matrix,
    closed_motion, closed_torque_regressor, loop_bias,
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
pub use kinematics::{
    forward_kinematics, forward_kinematics_velocity, frame_placement, frame_velocity,
};
pub use loop_consistency::{
    loop_consistency, ClosureStrain, FittedClosure, LoopConsistency, MAX_POSES, MAX_SAMPLED,
    MAX_STEP, POSE_BUDGET, PRISMATIC_RANGE, REVOLUTE_RANGE,
};
pub use loop_impulse::{loop_impulse, LoopImpulse, SoftClosure};
pub use loops::{
    actuated_gravity, constraint_rank, loop_constraints, solve_closure, velocity_map,
    ClosureReport, LoopData, LoopError,
};
pub use regressor::{
    inertia_from_parameters, inertia_parameters, joint_torque_regressor, model_parameters,
    LINK_PARAMETERS,
};
pub use rnea::{link_wrench_torques, nonlinear_effects, rnea, rnea_with_external_forces};
pub use summary::model_summary;
pub use task_space::{
    task_space_inertia, task_space_inverse_inertia, task_space_inverse_inertia_from_kinematics,
};

pub use ambf_model::Model;
