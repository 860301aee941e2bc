//! Closed-loop force-control experiments in the built-in simulator, described by scenario
//! files (YAML): the model, the simulation options, the initial state (joint values and/or a
//! tool pose solved by IK), the controller and its gains, the reference trajectory,
//! disturbances, obstacles and plots. [`Scenario::load`] resolves and checks everything
//! (errors name file, line, column and object); [`Prepared`] builds the controller (through
//! `ambf_control::ControllerSpec::build`) for a plant — the built-in simulator
//! ([`simulated_plant`]) or any other `ambf_simulation::Plant`; [`Prepared::run`] steps the
//! loop into a preallocated [`Log`] and summarises it ([`Summary`]); [`plot`] draws PNG and
//! SVG figures; [`execute`] does all of it into a folder, and [`execute_sweep`] runs the
//! values of a parameter sweep in parallel and overlays them.
#![warn(missing_docs)]
// Per-joint arrays are indexed by the same joint index k.
#![allow(clippy::needless_range_loop)]

mod error;
mod latency_check;
pub mod log;
pub mod log_storage;
mod measurement;
mod origin;
pub mod output_file;
mod parameters;
pub mod plot;
mod runner;
mod spec;
mod summary;
mod sweep;
pub mod teleop;
pub mod tree;

pub use error::{LibraryError, ScenarioError};
pub use latency_check::LatencyCheck;
pub use log::{Columns, Log};
pub use log_storage::{IN_MEMORY_LOG_BYTES, MAX_LOG_BYTES};
pub use measurement::StateReader;
pub use parameters::apply_parameter_file;
pub use runner::{
    approach, build_controller, run_scenario, simulated_plant, Approach, Prepared, RunOptions,
    RunResult, APPROACH_BANDWIDTH_HZ, SUMMARY_MAX_LATENCY,
};
pub use spec::{Scenario, PLOTS, STIFFNESS_REFERENCE, TOP_KEYS};
pub use summary::{SteadyState, Summary};
pub use sweep::{
    execute, execute_sweep, execute_variants, execute_with, parse_sweep, parse_variant, Outcome,
    Sweep, Variant,
};
pub use teleop::{
    execute_teleoperation, execute_teleoperation_variants, execute_teleoperation_with,
    is_teleoperation, run_teleoperation, run_teleoperation_on, TeleopOutcome, TeleopResult,
    TeleopScenario, TeleopSummary,
};
