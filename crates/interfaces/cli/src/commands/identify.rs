//! `ambf-force identify`: the base parameters of a model from motion logs (see
//! `ambf_identification`), a report, and the parameter file.
use crate::args::ModelArgs;
use ambf_identification::{
    adf_with_parameters, identify_files, inconsistent_links, parameter_file, IdentifySettings,
    MotionLog,
};
use ambf_scenario::plot::{color, figure, Panel, Series};
use serde_json::json;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Motion logs (CSV with `t`, `q_JOINT` or `q[JOINT]`, `tau_JOINT` or `tau[JOINT]`): the
    /// logs of `ambf-force run`, AMBF recordings, or any such file at a fixed step.
    #[arg(required = true)]
    pub logs: Vec<PathBuf>,
    /// A log kept out of the fit: its efforts are predicted and compared (per joint RMS).
    #[arg(long)]
    pub holdout: Option<PathBuf>,
    /// `closed`: a model with loops in its actuated coordinates (Gᵀ Y: the loop links are
    /// identified through the actuated joints); `cut`: its spanning tree.
    #[arg(long, default_value = "closed")]
    pub loops: String,
    /// Per-joint terms beside the rigid bodies: `none`, `all`, or a comma list of `viscous`,
    /// `coulomb`, `offset`, `spring`.
    #[arg(long, default_value = "none")]
    pub friction: String,
    /// `ols`, `wls` (each joint weighted by its own noise level) or `consistent` (least squares
    /// with every link a rigid body: log-Cholesky; σ are the unconstrained OLS's).
    #[arg(long, default_value = "ols")]
    pub method: String,
    /// Zero-phase low-pass cutoff (Hz) on the logged positions before differentiating
    /// (AMBF publishes float32 positions); none by default.
    #[arg(long)]
    pub cutoff: Option<f64>,
    /// Rows between a logged command and the step it acts in: 1 for `ambf-force run` logs
    /// (the default latency), 0 for AMBF recordings whose `tau` is the effort applied.
    #[arg(long, default_value_t = 1)]
    pub effort_delay: usize,
    /// Rows dropped at each end after filtering.
    #[arg(long, default_value_t = 0)]
    pub trim: usize,
    /// Ignore the model's body damping (by default the plant is taken to damp every body's
    /// twist by the file's uniform factor each step, as AMBF does).
    #[arg(long)]
    pub no_body_damping: bool,
    /// Write the parameter file here (YAML).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the robot's ADF file with the estimate in its bodies (`mass`, `inertia`,
    /// `inertial offset` position; AMBF takes the inertia diagonal in the file's inertial
    /// frames, so products of inertia are dropped and reported).
    #[arg(long)]
    pub adf: Option<PathBuf>,
    /// Plot measured against predicted efforts per joint (the held-out log if given, else the
    /// first log) into this folder: `identify_efforts.png` and `.svg`.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Print one JSON object instead of the report.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &Args, out: &mut String) -> Result<(), String> {
    let model = a.model.load()?;
    let closed = a.loops.parse::<ambf_control::Loops>()? == ambf_control::Loops::Closed;
    let settings = IdentifySettings {
        terms: a.friction.parse()?,
        closed,
        method: a.method.parse()?,
        cutoff_hz: a.cutoff,
        effort_delay: a.effort_delay,
        trim: a.trim,
        body_damping: !a.no_body_damping,
    };
    let (mut ident, opts, logs) = identify_files(model, &a.logs, &settings)?;
    let e = ident.estimate.clone();
    // The held-out log's prediction (its fits for the report, its series for the plot).
    let holdout_log = match &a.holdout {
        Some(p) => Some(MotionLog::read(p).map_err(|e| e.to_string())?),
        None => None,
    };
    let predicted = match &holdout_log {
        Some(log) => Some(ident.predict(log, &opts.preprocessing)?),
        None => None,
    };
    let holdout = predicted.as_ref().map(|(fits, _)| fits.clone());
    let mut plots = Vec::new();
    if let Some(dir) = &a.plot {
        let (log, which, series) = match (&holdout_log, predicted) {
            (Some(l), Some((_, series))) => (l, "held-out log", series),
            _ => (
                &logs[0],
                "fitted log",
                ident.predict(&logs[0], &opts.preprocessing)?.1,
            ),
        };
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let m = ident.model.model();
        let t: Vec<f64> = (0..series.len()).map(|k| k as f64 * log.dt).collect();
        let panels: Vec<Panel> = ident
            .model
            .driven()
            .iter()
            .enumerate()
            .map(|(j, &k)| {
                // Per sample: (measured, predicted); index 0 or 1.
                let column = |which: usize| -> Vec<f64> {
                    series
                        .iter()
                        .map(|(m, p)| if which == 0 { m[j] } else { p[j] })
                        .collect()
                };
                Panel {
                    title: m.joints[k + 1].name.clone(),
                    y_label: "effort (N·m or N)".into(),
                    series: vec![
                        Series {
                            label: "measured".into(),
                            xs: t.clone(),
                            ys: column(0),
                            color: color(0),
                            dashed: false,
                        },
                        Series {
                            label: "predicted".into(),
                            xs: t.clone(),
                            ys: column(1),
                            color: color(1),
                            dashed: true,
                        },
                    ],
                }
            })
            .collect();
        plots = figure(
            &dir.join("identify_efforts"),
            &format!(
                "{}: measured and predicted efforts, {which} ({})",
                m.source.display(),
                log.source.display()
            ),
            &panels,
        )?;
    }
    let inconsistent = inconsistent_links(&ident);
    let names: Vec<String> = a.logs.iter().map(|p| p.display().to_string()).collect();
    if let Some(path) = &a.out {
        ambf_scenario::output_file::write_whole(
            path,
            parameter_file(&ident, &opts, &names).as_bytes(),
        )?;
    }
    let mut adf_notes = Vec::new();
    if let Some(path) = &a.adf {
        let m = ident.model.model();
        let text = std::fs::read_to_string(&m.source)
            .map_err(|e| format!("{}: {e}", m.source.display()))?;
        let written = adf_with_parameters(m, &ident.theta, &text)?;
        ambf_scenario::output_file::write_whole(path, written.text.as_bytes())?;
        for (link, why) in &written.unchanged {
            adf_notes.push(format!("ADF: link '{link}' left as it was: {why}"));
        }
        for (link, p) in &written.products_dropped {
            adf_notes.push(format!(
                "ADF: link '{link}': products of inertia up to {p:.3e} kg·m² dropped (AMBF's inertia is diagonal in the inertial frame)"
            ));
        }
        adf_notes.push(format!("wrote {}", path.display()));
    }
    let m = ident.model.model();
    let joints: Vec<String> = ident
        .model
        .driven()
        .iter()
        .map(|&k| m.joints[k + 1].name.clone())
        .collect();
    let file_values = ident.base.of(&ident.prior);
    let base: Vec<String> = (0..ident.base.len())
        .map(|i| {
            ident
                .base
                .describe_with(i, |p| ident.model.parameter_name(p))
        })
        .collect();
    if a.json {
        let fits = |f: &Option<Vec<ambf_identification::JointFit>>| {
            f.as_ref().map(|v| {
                v.iter()
                    .map(|x| json!({"effort_rms": x.effort_rms, "error_rms": x.error_rms}))
                    .collect::<Vec<_>>()
            })
        };
        let doc = json!({
            "samples": ident.samples,
            "joints": joints,
            "condition": e.condition,
            "residual_rms": e.residual_rms,
            "joint_residual_rms": e.joint_residual_rms,
            "joint_effort_rms": e.joint_effort_rms,
            "file_joint_residual_rms": ident.prior_residual_rms,
            "joint_sigma": e.joint_sigma,
            "base_parameters": base.iter().enumerate().map(|(i, c)| json!({
                "combination": c, "value": e.beta[i], "std": e.std[i], "file": file_values[i]
            })).collect::<Vec<_>>(),
            "theta": ident.theta,
            "holdout": fits(&holdout),
            "inconsistent_links": inconsistent.iter().map(|(l, why)| json!({"link": l, "why": why})).collect::<Vec<_>>(),
        });
        outln!(out, "{doc}");
        return Ok(());
    }
    outln!(
        out,
        "identified {} base parameters of {} from {} samples ({} joints, {}): condition number {:.3e}",
        ident.base.len(),
        ident.model.parameters(),
        ident.samples,
        joints.len(),
        a.method,
        e.condition
    );
    outln!(
        out,
        "  {:<36} {:>12} {:>12} {:>8} {:>14} {:>8}",
        "joint",
        "effort RMS",
        "residual",
        "rel.",
        "file's resid.",
        "rel."
    );
    for (j, name) in joints.iter().enumerate() {
        let (t, r, p) = (
            e.joint_effort_rms[j],
            e.joint_residual_rms[j],
            ident.prior_residual_rms[j],
        );
        let pct = |x: f64| 100.0 * x / t.max(1e-300);
        outln!(
            out,
            "  {name:<36} {t:>12.4e} {r:>12.4e} {:>7.2}% {p:>14.4e} {:>7.2}%",
            pct(r),
            pct(p)
        );
    }
    if let Some(h) = &holdout {
        outln!(out, "held-out log (predicted with the estimate):");
        for (name, f) in joints.iter().zip(h) {
            outln!(
                out,
                "  {name:<36} {:>12.4e} {:>12.4e} {:>7.2}%",
                f.effort_rms,
                f.error_rms,
                100.0 * f.error_rms / f.effort_rms.max(1e-300)
            );
        }
    }
    outln!(
        out,
        "base parameters: estimate ± 1σ, relative σ, the model file's value, (estimate − file)/σ"
    );
    for (i, c) in base.iter().enumerate() {
        let rel = e.std[i] / e.beta[i].abs().max(1e-300);
        let z = (e.beta[i] - file_values[i]) / e.std[i].max(1e-300);
        outln!(
            out,
            "  {:>14.6e} ± {:<11.3e} {:>8.1e} {:>14.6e} {:>8.1}  {c}",
            e.beta[i],
            e.std[i],
            rel,
            file_values[i],
            z
        );
    }
    let hidden = ident.model.parameters() - ident.base.len();
    outln!(
        out,
        "{hidden} parameters are not identifiable on their own (folded into the combinations above)"
    );
    for (link, why) in &inconsistent {
        outln!(
            out,
            "warning: link '{link}': {why} (least squares does not keep the estimate physical)"
        );
    }
    if let Some(p) = &a.out {
        outln!(out, "wrote {}", p.display());
    }
    for p in &plots {
        outln!(out, "wrote {}", p.display());
    }
    for n in &adf_notes {
        outln!(out, "{n}");
    }
    Ok(())
}
