//! A teleoperation run into a folder: `teleop.csv` (the pair's log), `summary.txt` and the
//! pair's plots (`position`, `force`, `energy`), and each robot's `log.csv` with its joint
//! and effort plots in a folder of its name.
use super::run::{run_teleoperation, PairLog, TeleopResult};
use super::spec::{EnvironmentWrench, TeleopScenario};
use crate::error::ScenarioError;
use crate::plot::{color, figure, Panel, Series};
use crate::runner::RunOptions;
use std::path::{Path, PathBuf};

/// What a teleoperation run wrote.
pub struct TeleopOutcome {
    /// The folder it wrote into.
    pub dir: PathBuf,
    /// The run.
    pub result: TeleopResult,
    /// The files written.
    pub files: Vec<PathBuf>,
    /// Files of an earlier run that this one overwrote.
    pub replaced: Vec<PathBuf>,
}

fn series(pair: &PairLog, t: &[f64], name: &str, label: &str, k: usize, dashed: bool) -> Series {
    Series {
        label: label.into(),
        xs: t.to_vec(),
        ys: pair.column(name),
        color: color(k),
        dashed,
    }
}

/// The pair's plots into `dir` (the slave's contact force where its plant measures it, the
/// estimate where the scenario makes one).
fn plot_pair(
    s: &TeleopScenario,
    pair: &PairLog,
    contact_measured: bool,
    dir: &Path,
) -> Result<Vec<PathBuf>, String> {
    let t = pair.column("t");
    let mut files = Vec::new();
    for kind in &s.plots {
        let panels = match kind.as_str() {
            "position" => ["x", "y", "z"]
                .iter()
                .flat_map(|a| {
                    [
                        Panel {
                            title: format!("tool motion {a} from the start (camera frame)"),
                            y_label: "m".into(),
                            series: vec![
                                series(
                                    pair,
                                    &t,
                                    &format!("master_scaled_d{a}"),
                                    "motion scale × master",
                                    0,
                                    true,
                                ),
                                series(pair, &t, &format!("slave_d{a}"), "slave", 1, false),
                            ],
                        },
                        Panel {
                            title: format!("tracking error {a}: slave − scale × master"),
                            y_label: "m".into(),
                            series: vec![series(pair, &t, &format!("track_{a}"), a, 2, false)],
                        },
                    ]
                })
                .collect::<Vec<_>>(),
            "force" => ["x", "y", "z"]
                .iter()
                .map(|a| {
                    let scaled = |column: &str, label: &str, k: usize| Series {
                        label: label.into(),
                        xs: t.clone(),
                        ys: pair
                            .column(&format!("{column}_{a}"))
                            .iter()
                            .map(|f| f * s.force_scale)
                            .collect(),
                        color: color(k),
                        dashed: true,
                    };
                    let mut series_ = Vec::new();
                    if contact_measured {
                        series_.push(scaled("contact", "force scale × contact on the slave", 0));
                    }
                    if s.environment == EnvironmentWrench::Estimated {
                        series_.push(scaled(
                            "estimate",
                            "force scale × estimate from the slave's efforts",
                            2,
                        ));
                    }
                    series_.push(series(
                        pair,
                        &t,
                        &format!("felt_{a}"),
                        "felt at the handle",
                        1,
                        false,
                    ));
                    Panel {
                        title: format!("force {a} (camera frame)"),
                        y_label: "N".into(),
                        series: series_,
                    }
                })
                .collect(),
            "energy" => {
                let mut p = vec![
                    Panel {
                        title: "two-port net energy output (≤ 0: passive)".into(),
                        y_label: "J".into(),
                        series: vec![series(pair, &t, "net_output", "net output", 0, false)],
                    },
                    Panel {
                        title: "energy at the ports (slave units)".into(),
                        y_label: "J".into(),
                        series: vec![
                            series(pair, &t, "master_in", "master in", 0, false),
                            series(pair, &t, "master_out", "master out", 0, true),
                            series(pair, &t, "slave_in", "slave in", 1, false),
                            series(pair, &t, "slave_out", "slave out", 1, true),
                        ],
                    },
                ];
                if s.passivity.is_some() {
                    p.push(Panel {
                        title: "passivity tanks".into(),
                        y_label: "J".into(),
                        series: vec![
                            series(pair, &t, "tank_master", "master", 0, false),
                            series(pair, &t, "tank_slave", "slave", 1, false),
                        ],
                    });
                }
                p
            }
            _ => continue,
        };
        files.extend(figure(
            &dir.join(kind),
            &format!("{}: {kind}", s.name),
            &panels,
        )?);
    }
    Ok(files)
}

/// Loads `path` with `overrides`, runs it in the built-in simulator and writes its outputs
/// into `out`.
pub fn execute_teleoperation(
    path: &Path,
    overrides: &[(String, String)],
    out: &Path,
    opts: &RunOptions,
) -> Result<TeleopOutcome, ScenarioError> {
    execute_teleoperation_with(path, overrides, out, |s| run_teleoperation(s, opts))
}

/// Loads `path` with `overrides`, runs it with `run` (e.g. the slave on AMBF through
/// [`crate::run_teleoperation_on`]) and writes its outputs into `out`.
pub fn execute_teleoperation_with(
    path: &Path,
    overrides: &[(String, String)],
    out: &Path,
    run: impl FnOnce(&TeleopScenario) -> Result<TeleopResult, ScenarioError>,
) -> Result<TeleopOutcome, ScenarioError> {
    let s = TeleopScenario::load_with(path, overrides)?;
    // Everything runs before the output folder is touched.
    let result = run(&s)?;
    let io = |e: String| ScenarioError::file(path, e);
    let mk = |d: &Path| std::fs::create_dir_all(d).map_err(|e| io(format!("{}: {e}", d.display())));
    // What an earlier run left in the folders this one writes (to report what is replaced).
    let before: Vec<PathBuf> = [
        out.to_path_buf(),
        out.join(&s.master_name),
        out.join(&s.slave_name),
    ]
    .iter()
    .filter_map(|d| std::fs::read_dir(d).ok())
    .flat_map(|entries| entries.filter_map(|e| e.ok().map(|e| e.path())))
    .filter(|p| p.is_file())
    .collect();
    mk(out)?;
    let mut files = Vec::new();
    let csv = out.join("teleop.csv");
    result.pair.write_csv(&csv).map_err(io)?;
    let summary = out.join("summary.txt");
    crate::output_file::write_whole(&summary, result.summary.to_string().as_bytes()).map_err(io)?;
    files.extend([csv, summary]);
    files.extend(plot_pair(&s, &result.pair, result.summary.contact_measured, out).map_err(io)?);
    let robot_plots = ["joints".to_string(), "efforts".to_string()];
    for (name, log) in [
        (&s.master_name, &result.master_log),
        (&s.slave_name, &result.slave_log),
    ] {
        let dir = out.join(name);
        mk(&dir)?;
        let csv = dir.join("log.csv");
        log.write_csv(&csv).map_err(io)?;
        files.push(csv);
        files.extend(crate::plot::plot_run(log, &dir, name, &robot_plots).map_err(io)?);
    }
    let replaced = files
        .iter()
        .filter(|f| before.contains(f))
        .cloned()
        .collect();
    Ok(TeleopOutcome {
        dir: out.to_path_buf(),
        result,
        files,
        replaced,
    })
}

/// Runs the teleoperation scenario once per variant (its overrides after `base`) into
/// `out/LABEL/`, on all cores, then overlays the pairs' logs in `out/compare.png|svg`: the
/// tracking error, the force felt at the handle, the slave's contact force and the two-port's
/// net energy output, one curve per variant. Every variant is loaded (checked) before the
/// first one runs; an error names the variant that failed.
pub fn execute_teleoperation_variants(
    path: &Path,
    base: &[(String, String)],
    variants: &[crate::Variant],
    out: &Path,
    opts: &RunOptions,
) -> Result<(Vec<TeleopOutcome>, Vec<PathBuf>), ScenarioError> {
    use rayon::prelude::*;
    let all: Vec<Vec<(String, String)>> = variants
        .iter()
        .map(|v| base.iter().chain(&v.overrides).cloned().collect())
        .collect();
    for (o, v) in all.iter().zip(variants) {
        TeleopScenario::load_with(path, o).map_err(|e| crate::sweep::for_variant(e, v))?;
    }
    let outcomes: Vec<TeleopOutcome> = all
        .par_iter()
        .zip(variants)
        .map(|(o, v)| {
            let dir = out.join(crate::sweep::folder_name(&v.label));
            execute_teleoperation(path, o, &dir, opts).map_err(|e| crate::sweep::for_variant(e, v))
        })
        .collect::<Result<_, _>>()?;
    let name = outcomes
        .first()
        .map(|o| o.result.summary.name.clone())
        .unwrap_or_default();
    let curves = |column: &dyn Fn(&PairLog) -> Vec<f64>| -> Vec<Series> {
        outcomes
            .iter()
            .zip(variants)
            .enumerate()
            .map(|(k, (o, v))| Series {
                label: v.label.clone(),
                xs: o.result.pair.column("t"),
                ys: column(&o.result.pair),
                color: color(k),
                dashed: false,
            })
            .collect()
    };
    let norm = |pair: &PairLog, prefix: &str| -> Vec<f64> {
        let (x, y, z) = (
            pair.column(&format!("{prefix}_x")),
            pair.column(&format!("{prefix}_y")),
            pair.column(&format!("{prefix}_z")),
        );
        x.iter()
            .zip(&y)
            .zip(&z)
            .map(|((a, b), c)| (a * a + b * b + c * c).sqrt())
            .collect()
    };
    let panels = [
        Panel {
            title: "tracking error |slave − scale × master| (camera frame)".into(),
            y_label: "m".into(),
            series: curves(&|p| p.column("track")),
        },
        Panel {
            title: "force felt at the handle".into(),
            y_label: "N".into(),
            series: curves(&|p| norm(p, "felt")),
        },
        Panel {
            title: "contact force on the slave".into(),
            y_label: "N".into(),
            series: curves(&|p| norm(p, "contact")),
        },
        Panel {
            title: "two-port net energy output (≤ 0: passive)".into(),
            y_label: "J".into(),
            series: curves(&|p| p.column("net_output")),
        },
    ];
    let files = figure(&out.join("compare"), &format!("{name}: compared"), &panels)
        .map_err(|e| ScenarioError::file(path, e))?;
    Ok((outcomes, files))
}
