//! `ambf-force check SCENARIO`: the latency margin of the scenario's law along its run
//! (docs/latency.md); `--strict` fails when the configured latency is beyond it and
//! compensation is off.
use ambf_scenario::{LatencyCheck, Scenario};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The scenario file (YAML; see scenarios/README.md).
    pub scenario: PathBuf,
    /// States of the zero-latency run at which the loop is linearised (evenly spaced, first
    /// and last included).
    #[arg(long, default_value_t = 9)]
    pub samples: usize,
    /// The largest latency (steps) the search looks at.
    #[arg(long, default_value_t = ambf_simulation::DEFAULT_MAX_LATENCY)]
    pub max_latency: usize,
    /// Exit with an error when the configured latency is beyond the margin and compensation
    /// is off.
    #[arg(long)]
    pub strict: bool,
}

pub fn run(a: &Args, out: &mut String) -> Result<(), String> {
    if a.samples == 0 || a.samples > 1000 {
        return Err(format!("--samples must be 1 to 1000, got {}", a.samples));
    }
    if a.max_latency > 200 {
        return Err(format!(
            "--max-latency must be at most 200 steps, got {}",
            a.max_latency
        ));
    }
    let s = Scenario::load(&a.scenario).map_err(|e| e.to_string())?;
    let check = LatencyCheck::run(&s, a.samples, a.max_latency).map_err(|e| e.to_string())?;
    out!(out, "{check}");
    if a.strict && check.fails() {
        return Err(format!(
            "{}: latency_steps {} is beyond the law's latency margin without compensation \
             (--strict)",
            a.scenario.display(),
            check.latency_steps
        ));
    }
    Ok(())
}
