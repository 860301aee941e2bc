//! `ambf-force run SCENARIO`: closed-loop simulation of a scenario file; log.csv, summary and
//! plots into a folder; optional parameter sweep.
use ambf_scenario::{execute, execute_sweep, parse_sweep, RunOptions};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The scenario file (YAML; see scenarios/README.md).
    pub scenario: PathBuf,
    /// Output folder (default: out/SCENARIO_NAME).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Parameter sweep KEY=V1,V2,... (a dotted key of the scenario file, e.g.
    /// controller.stiffness_scale=0.3,0.5,0.7): one run per value in OUT/KEY=V, overlay plots
    /// in OUT.
    #[arg(long)]
    pub sweep: Option<String>,
    /// Pace the loop to wall-clock time (default: as fast as possible).
    #[arg(long)]
    pub realtime: bool,
    /// Override the scenario's duration (s).
    #[arg(long)]
    pub duration: Option<f64>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(a: &Args, out: &mut String) -> Result<(), String> {
    if let Some(d) = a.duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(format!(
                "--duration must be a positive number of seconds, got {d}"
            ));
        }
    }
    let overrides: Vec<(String, String)> = a
        .duration
        .map(|d| ("duration".to_string(), d.to_string()))
        .into_iter()
        .collect();
    let opts = RunOptions {
        realtime: a.realtime,
        progress: !a.quiet,
        ..RunOptions::default()
    };
    let stem = a
        .scenario
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    let out_dir = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(stem));
    match &a.sweep {
        None => {
            let o = execute(&a.scenario, &overrides, &out_dir, &opts).map_err(|e| e.to_string())?;
            out!(out, "{}", o.result.summary);
            outln!(
                out,
                "  wall-clock                 {:.3} s ({:.2} µs/step)",
                o.result.elapsed.as_secs_f64(),
                o.result.elapsed.as_secs_f64() * 1e6 / o.result.summary.steps.max(1) as f64
            );
            outln!(out, "wrote {}", files(&o.files));
            replaced(out, &o);
        }
        Some(s) => {
            let sweep = parse_sweep(s)?;
            let (outcomes, overlay) =
                execute_sweep(&a.scenario, &overrides, &sweep, &out_dir, &opts)
                    .map_err(|e| e.to_string())?;
            for o in &outcomes {
                outln!(out, "[{}]", o.label);
                out!(out, "{}", o.result.summary);
                outln!(out, "  wrote {}", o.dir.display());
                replaced(out, o);
            }
            outln!(out, "overlays: {}", files(&overlay));
        }
    }
    Ok(())
}

fn files(f: &[PathBuf]) -> String {
    f.iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Says what an earlier run in the same folder lost: the files overwritten, the plots removed.
fn replaced(out: &mut String, o: &ambf_scenario::Outcome) {
    if !o.replaced.is_empty() {
        outln!(out, "replaced the earlier run's {}", files(&o.replaced));
    }
    if !o.removed.is_empty() {
        outln!(out, "removed the earlier run's {}", files(&o.removed));
    }
}
