//! Teleoperation scenarios: two robots in one simulation, a master and a slave coupled by
//! `ambf_control::teleoperation`, the operator's hand on the master ([`spec`] reads the file,
//! [`run`] steps it, [`output`] writes its logs, summary and plots).
pub mod output;
pub mod run;
pub mod spec;

pub use output::{
    execute_teleoperation, execute_teleoperation_variants, execute_teleoperation_with,
    TeleopOutcome,
};
pub use run::{
    run_teleoperation, run_teleoperation_on, PairLog, TeleopResult, TeleopSummary, PAIR_COLUMNS,
};
pub use spec::{
    is_teleoperation, EnvironmentWrench, HandSpec, TeleopScenario, TELEOP_PLOTS, TELEOP_TOP_KEYS,
};
