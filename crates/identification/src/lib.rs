//! Dynamic parameter identification from logged motion: the joint efforts are linear in the
//! parameters, `τ = Φ(q, q̇, q̈) θ`, with θ the ten inertial parameters of every link
//! (`ambf_algorithms::joint_torque_regressor`) followed by, per driven joint, the terms of
//! [`JointTerms`] (viscous and Coulomb friction, an offset, a linear spring). On a closed arm
//! the rows are the actuated joints (`Gᵀ Y`), so the loop links' parameters are identified
//! through them.
//!
//! - [`IdentificationModel`]: Φ at a sample, and the stack of many samples;
//! - `ambf_algorithms::base_parameters_of`: the identifiable combinations of θ;
//! - [`ordinary_least_squares`], [`weighted_least_squares`]: the base parameters' estimate
//!   with standard deviations and the condition number of the base regressor.
#![warn(missing_docs)]

mod adf_output;
mod consistent;
mod estimate;
mod excitation;
mod identification_model;
mod identify;
mod joint_terms;
mod motion_log;
mod parameter_file;
mod preprocess;
mod rng;

pub use adf_output::{adf_with_parameters, AdfOutput};
pub use consistent::{
    consistent_estimate, link_parameters_from_log_cholesky, log_cholesky_of, ConsistentEstimate,
};
pub use estimate::{
    ordinary, ordinary_least_squares, weighted, weighted_least_squares, Estimate, LeastSquares,
    NormalEquations, Solution, StackedRows,
};
pub use excitation::{design_excitation, Excitation, ExcitationOptions};
pub use identification_model::IdentificationModel;
pub use identify::{
    identify, identify_files, structural_base_parameters, Identification, IdentifyOptions,
    IdentifySettings, JointFit, Method, PredictedSeries, STACKED_LIMIT_BYTES,
};
pub use joint_terms::{JointFriction, JointTerms};
pub use motion_log::{LogError, MotionLog, MAX_LOG_BYTES};
pub use parameter_file::{inconsistent_links, parameter_file};
pub use preprocess::{samples, zero_phase_lowpass, Preprocessing, Sample};
