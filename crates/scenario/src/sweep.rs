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

/// One run of a comparison: a label and the keys it replaces.
#[derive(Clone, Debug, PartialEq)]
pub struct Variant {
    /// How the overlays and the output folder name it (`key=value`, space-separated).
    pub label: String,
    /// The keys it replaces (dotted keys, values parsed as YAML when applied).
    pub overrides: Vec<(String, String)>,
}

impl Sweep {
    /// One variant per value.
    pub fn variants(&self) -> Vec<Variant> {
        self.values
            .iter()
            .map(|v| Variant {
                label: format!("{}={v}", self.key),
                overrides: vec![(self.key.clone(), v.clone())],
            })
            .collect()
    }
}

/// Parses a variant of `--compare` (or a `--set`): `KEY=VALUE` pairs separated by spaces
/// (`latency_compensation=off velocity_filter=lowpass:50`).
pub fn parse_variant(s: &str) -> Result<Variant, String> {
    let mut overrides = Vec::new();
    for pair in s.split_whitespace() {
        let (k, v) = pair
            .split_once('=')
            .ok_or_else(|| format!("expected KEY=VALUE pairs separated by spaces, got '{pair}'"))?;
        if k.is_empty() || k.split('.').any(str::is_empty) || v.is_empty() {
            return Err(format!(
                "'{pair}' is not KEY=VALUE with a dotted key such as \
                 controller.stiffness_scale"
            ));
        }
        overrides.push((k.to_string(), v.to_string()));
    }
    if overrides.is_empty() {
        return Err("an empty KEY=VALUE list".into());
    }
    Ok(Variant {
        label: s.split_whitespace().collect::<Vec<_>>().join(" "),
        overrides,
    })
}

/// Runs the scenario once per sweep value into `out/KEY=VALUE/`, on all cores, then overlays
/// the runs in `out/sweep_*.png|svg` (see [`execute_variants`]).
pub fn execute_sweep(
    path: &Path,
    base: &[(String, String)],
    sweep: &Sweep,
    out: &Path,
    opts: &RunOptions,
) -> Result<(Vec<Outcome>, Vec<PathBuf>), ScenarioError> {
    execute_variants(path, base, &sweep.variants(), out, opts)
}

/// Runs the scenario once per variant (its overrides after `base`) into `out/LABEL/`, on all
/// cores, then overlays the runs in `out/sweep_*.png|svg`. Every variant is loaded (checked)
/// before the first one runs; the outcomes come back in the order of the variants, with one
/// progress display for all of them. An error names the variant that failed.
pub fn execute_variants(
    path: &Path,
    base: &[(String, String)],
    variants: &[Variant],
    out: &Path,
    opts: &RunOptions,
) -> Result<(Vec<Outcome>, Vec<PathBuf>), ScenarioError> {
    let all: Vec<Vec<(String, String)>> = variants
        .iter()
        .map(|v| base.iter().chain(&v.overrides).cloned().collect())
        .collect();
    let mut total_steps = 0u64;
    for (o, v) in all.iter().zip(variants) {
        let s = Scenario::load_with(path, o).map_err(|e| for_variant(e, v))?;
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
    let outcomes: Vec<Outcome> = all
        .par_iter()
        .zip(variants)
        .map(|(o, v)| {
            execute(path, o, &out.join(folder_name(&v.label)), &opts).map_err(|e| for_variant(e, v))
        })
        .collect::<Result<_, _>>()?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let runs: Vec<(String, &crate::Log)> = outcomes
        .iter()
        .zip(variants)
        .map(|(o, v)| (v.label.clone(), &o.result.log))
        .collect();
    let name = outcomes
        .first()
        .map(|o| o.result.summary.name.clone())
        .unwrap_or_default();
    let files = crate::plot::plot_sweep(&runs, out, &format!("{name} sweep"))
        .map_err(|e| ScenarioError::file(path, e))?;
    Ok((outcomes, files))
}

/// The folder of one variant: its label with unsafe characters replaced.
pub(crate) fn folder_name(label: &str) -> String {
    label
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

/// An error of one variant, saying which.
pub(crate) fn for_variant(mut e: ScenarioError, v: &Variant) -> ScenarioError {
    e.message = format!("{} (sweep value {})", e.message, v.label);
    e
}
