//! Running a scenario into a folder (CSV, summary, plots), and parameter sweeps (in parallel).
use crate::error::ScenarioError;
use crate::runner::{run_scenario, RunOptions, RunResult};
use crate::spec::Scenario;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// `key=v1,v2,...` of `--sweep`.
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// The dotted key (`controller.stiffness_scale`).
    pub key: String,
    /// The values, as written (each parsed as YAML when applied).
    pub values: Vec<String>,
}

/// Parses `KEY=V1,V2,...`, splitting on the commas outside brackets and braces; fails on an
/// empty key, key segment or value.
pub fn parse_sweep(s: &str) -> Result<Sweep, String> {
    let (key, values) = s
        .split_once('=')
        .ok_or_else(|| format!("--sweep expects KEY=V1,V2,..., got '{s}'"))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(format!(
            "--sweep: '{key}' is not a dotted key such as controller.stiffness_scale"
        ));
    }
    // Split on the commas outside brackets: `[0, 0.5, -0.8],[0, 0.6, -0.8]` is two values.
    let mut parts = Vec::new();
    let (mut depth, mut cur) = (0i32, String::new());
    for ch in values.chars() {
        match ch {
            '[' | '{' => depth += 1,
            ']' | '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(std::mem::take(&mut cur));
                continue;
            }
            _ => {}
        }
        cur.push(ch);
    }
    parts.push(cur);
    let values: Vec<String> = parts.iter().map(|v| v.trim().to_string()).collect();
    if values.iter().any(String::is_empty) {
        return Err(format!("--sweep: empty value in '{s}'"));
    }
    Ok(Sweep {
        key: key.into(),
        values,
    })
}

/// What one run wrote.
pub struct Outcome {
    /// The run's overrides as `key=value`, space-separated (empty for none).
    pub label: String,
    /// The folder it wrote into.
    pub dir: PathBuf,
    /// The run's log and summary.
    pub result: RunResult,
    /// The files written: `log.csv`, `summary.txt`, then the plots.
    pub files: Vec<PathBuf>,
    /// Files of an earlier run in the same folder that this one overwrote.
    pub replaced: Vec<PathBuf>,
    /// Plots of an earlier run in the same folder that this run does not make, removed so
    /// that the folder holds one run.
    pub removed: Vec<PathBuf>,
}

/// Loads `path` with `overrides`, runs it in the built-in simulator and writes `log.csv`,
/// `summary.txt` and the scenario's plots into `out`.
pub fn execute(
    path: &Path,
    overrides: &[(String, String)],
    out: &Path,
    opts: &RunOptions,
) -> Result<Outcome, ScenarioError> {
    execute_with(path, overrides, out, |s| run_scenario(s, opts))
}

/// [`execute`] on any plant: `run` builds the plant for the loaded scenario and runs it
/// (e.g. `Prepared::with_plant(s, plant, opts)?.run(opts)`); the outputs are the same.
pub fn execute_with(
    path: &Path,
    overrides: &[(String, String)],
    out: &Path,
    run: impl FnOnce(Scenario) -> Result<RunResult, ScenarioError>,
) -> Result<Outcome, ScenarioError> {
    let scenario = Scenario::load_with(path, overrides)?;
    let plots = scenario.plots.clone();
    let name = scenario.name.clone();
    // Everything is built (and checked) before the output folder is touched.
    let result = run(scenario)?;
    let io = |e: String| ScenarioError::file(path, e);
    std::fs::create_dir_all(out).map_err(|e| io(format!("{}: {e}", out.display())))?;
    let previous = run_outputs(out);
    let csv = out.join("log.csv");
    result.log.write_csv(&csv).map_err(io)?;
    let summary = out.join("summary.txt");
    crate::output_file::write_whole(&summary, result.summary.to_string().as_bytes()).map_err(io)?;
    let mut files = vec![csv, summary];
    files.extend(crate::plot::plot_run(&result.log, out, &name, &plots).map_err(io)?);
    // What an earlier run left here: replaced, or (its other plots) removed.
    let (replaced, stale): (Vec<PathBuf>, Vec<PathBuf>) =
        previous.into_iter().partition(|p| files.contains(p));
    for p in &stale {
        std::fs::remove_file(p).map_err(|e| io(format!("{}: {e}", p.display())))?;
    }
    Ok(Outcome {
        label: overrides
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(" "),
        dir: out.to_path_buf(),
        result,
        files,
        replaced,
        removed: stale,
    })
}

/// The files of a run already in `dir`: its log, summary and plots (by their fixed names).
fn run_outputs(dir: &Path) -> Vec<PathBuf> {
    let mut names = vec!["log.csv".to_string(), "summary.txt".to_string()];
    for p in crate::PLOTS {
        names.push(format!("{p}.png"));
        names.push(format!("{p}.svg"));
    }
    names
        .into_iter()
        .map(|n| dir.join(n))
        .filter(|p| p.is_file())
        .collect()
}

/// Runs the scenario once per sweep value into `out/KEY=VALUE/`, on all cores, then overlays
/// the runs in `out/sweep_*.png|svg`. Every variant is loaded (checked) before the first one
/// runs; the outcomes come back in the order of the values, with one progress display for all
/// of them. An error names the value that failed.
pub fn execute_sweep(
    path: &Path,
    base: &[(String, String)],
    sweep: &Sweep,
    out: &Path,
    opts: &RunOptions,
) -> Result<(Vec<Outcome>, Vec<PathBuf>), ScenarioError> {
    let variants: Vec<Vec<(String, String)>> = sweep
        .values
        .iter()
        .map(|v| {
            let mut o = base.to_vec();
            o.push((sweep.key.clone(), v.clone()));
            o
        })
        .collect();
    let mut total_steps = 0u64;
    for (v, value) in variants.iter().zip(&sweep.values) {
        let s = Scenario::load_with(path, v).map_err(|e| for_value(e, &sweep.key, value))?;
        let duration = opts.duration.unwrap_or(s.duration);
        total_steps += (duration / s.sim.dt).round().max(1.0) as u64;
    }
    let mut opts = opts.clone();
    let bar = (opts.progress && opts.shared_progress.is_none()).then(|| {
        let b = indicatif::ProgressBar::new(total_steps);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} steps of the sweep ({eta})",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    if let Some(b) = &bar {
        opts.shared_progress = Some(b.clone());
    }
    let outcomes: Vec<Outcome> = variants
        .par_iter()
        .zip(&sweep.values)
        .map(|(v, value)| {
            execute(path, v, &out.join(folder_name(&sweep.key, value)), &opts)
                .map_err(|e| for_value(e, &sweep.key, value))
        })
        .collect::<Result<_, _>>()?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let runs: Vec<(String, &crate::Log)> = outcomes
        .iter()
        .zip(&sweep.values)
        .map(|(o, v)| (format!("{}={v}", sweep.key), &o.result.log))
        .collect();
    let name = outcomes
        .first()
        .map(|o| o.result.summary.name.clone())
        .unwrap_or_default();
    let files = crate::plot::plot_sweep(&runs, out, &format!("{name} sweep"))
        .map_err(|e| ScenarioError::file(path, e))?;
    Ok((outcomes, files))
}

/// The folder of one sweep value: `KEY=VALUE` with unsafe characters replaced.
fn folder_name(key: &str, value: &str) -> String {
    format!("{key}={value}")
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._=-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// An error of one sweep value, saying which.
fn for_value(mut e: ScenarioError, key: &str, value: &str) -> ScenarioError {
    e.message = format!("{} (sweep value {key}={value})", e.message);
    e
}
