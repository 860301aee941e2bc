//! `ambf-force`: inspect AMBF robots, evaluate their dynamics, benchmark, export URDF.

/// Appends a line to a command's standard output (a `String`; see [`output`]).
macro_rules! outln {
    ($out:expr, $($arg:tt)*) => {{
        use std::fmt::Write as _;
        // Writing into a String cannot fail.
        let _ = writeln!($out, $($arg)*);
    }};
}

/// Appends text to a command's standard output (a `String`; see [`output`]).
macro_rules! out {
    ($out:expr, $($arg:tt)*) => {{
        use std::fmt::Write as _;
        let _ = write!($out, $($arg)*);
    }};
}

/// A line on standard error; a closed or full stderr is ignored.
macro_rules! errln {
    ($($arg:tt)*) => {
        $crate::output::to_stderr(&format!("{}\n", format_args!($($arg)*)))
    };
}

mod args;
mod commands;
mod output;
mod values;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "ambf-force",
    version,
    about = "Dynamics and force control for AMBF robots (dVRK MTM/PSM/ECM, KUKA LBR)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Bodies (mass, inertia and its source, COM), joints (type, axis, limits, actuated or
    /// passive, tree or loop closure), loops and warnings of a model.
    Inspect(commands::inspect::Args),
    /// Tree dynamics (loops cut) at one state: RNEA τ, g(q), M(q), and ABA(q, q̇, τ).
    Dynamics(commands::dynamics::Args),
    /// Batch evaluation for cross-checks: placements, Jacobians and dynamics at many states.
    Eval(commands::eval::Args),
    /// The spanning tree (loops cut) as URDF.
    ExportUrdf(commands::export::Args),
    /// Nanoseconds per call of each algorithm (median of several runs).
    Bench(commands::bench::Args),
    /// Closed-loop simulation of a scenario file (controller + built-in simulator): log.csv,
    /// summary and plots; `--sweep KEY=V1,V2` overlays several runs.
    Run(commands::run::Args),
    /// The latency margin of a scenario's law along its run: the largest command latency it
    /// tolerates without compensation, and the mode that fails first.
    Check(commands::check::Args),
    /// The built-in simulator under AMBF 2.0's ROS 1 topics (State/Command of the root body,
    /// World lock-step, watchdogs), for AMBF clients and `run --plant ambf`.
    Serve(commands::serve::Args),
    /// Inverse kinematics of a body frame: q as JSON by AMBF joint name, converged, residual.
    Ik(commands::ik::Args),
    /// Dynamic parameters from motion logs: the base parameters by least squares with their
    /// standard deviations, the fit per joint, and a parameter file (`--out`).
    Identify(commands::identify::Args),
    /// An excitation for identification: a Fourier-series joint trajectory optimised for the
    /// regressor's condition number, written as a scenario to `run`.
    Excite(commands::excite::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let mut out = String::new();
    let result = match cli.command {
        Command::Inspect(a) => commands::inspect::run(&a, &mut out),
        Command::Dynamics(a) => commands::dynamics::run(&a, &mut out),
        Command::Eval(a) => commands::eval::run(&a, &mut out),
        Command::ExportUrdf(a) => commands::export::run(&a, &mut out),
        Command::Bench(a) => commands::bench::run(&a, &mut out),
        Command::Run(a) => commands::run::run(&a, &mut out),
        Command::Check(a) => commands::check::run(&a, &mut out),
        Command::Ik(a) => commands::ik::run(&a, &mut out),
        Command::Serve(a) => commands::serve::run(&a, &mut out),
        Command::Identify(a) => commands::identify::run(&a, &mut out),
        Command::Excite(a) => commands::excite::run(&a, &mut out),
    };
    output::finish(&out, result)
}

// Refuses to start, with a message instead of an illegal-instruction crash, on a CPU that
// lacks an extension this build was compiled for (see ambf_spatial::cpu_features).
ambf_spatial::refuse_unsupported_cpu!("the ambf-force CLI");
