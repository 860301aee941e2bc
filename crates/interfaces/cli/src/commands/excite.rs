//! `ambf-force excite`: an excitation trajectory for identification (a Fourier series
//! optimised for the base regressor's condition number; `ambf_identification::excitation`),
//! written as a scenario that `run` executes in the built-in simulator or, with
//! `--plant ambf`, in AMBF, and whose log `identify` reads.
use crate::args::ModelArgs;
use ambf_identification::{design_excitation, ExcitationOptions};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// `closed`: a model with loops moves its actuated joints (loops closed); `cut`: its tree.
    #[arg(long, default_value = "closed")]
    pub loops: String,
    /// The fundamental frequency (Hz); one period lasts its inverse.
    #[arg(long, default_value_t = 0.2)]
    pub base_hz: f64,
    /// Harmonics per joint (at least 2).
    #[arg(long, default_value_t = 5)]
    pub harmonics: usize,
    /// Periods the scenario runs.
    #[arg(long, default_value_t = 2.0)]
    pub periods: f64,
    /// The share of each joint's half-range left unused.
    #[arg(long, default_value_t = 0.1)]
    pub margin: f64,
    /// Joint speed bound (rad/s; joints with a half-range under 1 get it times that).
    #[arg(long, default_value_t = 1.5)]
    pub max_velocity: f64,
    /// Evaluations of the search.
    #[arg(long, default_value_t = 300)]
    pub iterations: usize,
    /// The search's seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Per-joint terms the design accounts for (as `identify --friction`).
    #[arg(long, default_value = "none")]
    pub friction: String,
    /// Write the scenario here (default: print it).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `path` as the scenario at `out` should name it: relative to the scenario's folder when
/// both are relative, else absolute.
fn model_path(path: &Path, out: Option<&Path>) -> String {
    let abs = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    let dir = out
        .and_then(|o| o.parent())
        .map(|d| {
            if d.as_os_str().is_empty() {
                Path::new(".")
            } else {
                d
            }
        })
        .and_then(|d| std::fs::canonicalize(d).ok());
    if let Some(dir) = dir {
        // Up from the scenario's folder to a common ancestor, then down to the model.
        let (a, b): (Vec<_>, Vec<_>) = (dir.components().collect(), abs.components().collect());
        let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
        if common > 1 {
            let mut rel = PathBuf::new();
            for _ in common..a.len() {
                rel.push("..");
            }
            for c in &b[common..] {
                rel.push(c);
            }
            return rel.display().to_string();
        }
    }
    abs.display().to_string()
}

pub fn run(a: &Args, out: &mut String) -> Result<(), String> {
    let model = a.model.load()?;
    let closed = match a.loops.as_str() {
        "closed" => true,
        "cut" => false,
        other => return Err(format!("--loops must be 'closed' or 'cut', got '{other}'")),
    };
    if !(a.periods > 0.0 && a.periods.is_finite()) {
        return Err(format!("--periods {} must be positive", a.periods));
    }
    let terms = super::identify::terms(&a.friction)?;
    let opts = ExcitationOptions {
        base_hz: a.base_hz,
        harmonics: a.harmonics,
        margin: a.margin,
        max_velocity: a.max_velocity,
        iterations: a.iterations.max(1),
        seed: a.seed,
        ..ExcitationOptions::default()
    };
    let ex = design_excitation(&model, terms, closed, &opts)?;
    let f = &ex.trajectory;
    let start = 0.5;
    let duration = start + a.periods / a.base_hz + 0.5;
    let name = model
        .source
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let g = model.gravity;
    let mut s = String::new();
    outln!(
        s,
        "# Excitation for identification, designed by `ambf-force excite` for {}:",
        model.source.display()
    );
    outln!(
        s,
        "# a {}-harmonic Fourier series at {} Hz on {} joints, starting and ending at rest; the",
        a.harmonics,
        a.base_hz,
        ex.driven.len()
    );
    outln!(
        s,
        "# condition number of its {} base parameters' regressor over a period is {:.4e} (seeded start: {:.4e}).",
        ex.base,
        ex.condition,
        ex.initial_condition
    );
    outln!(
        s,
        "# Run it (`ambf-force run`), then `ambf-force identify MODEL LOG`."
    );
    outln!(s, "name: excite_{name}");
    outln!(
        s,
        "description: identification excitation, {} periods of {} s, computed torque",
        a.periods,
        1.0 / a.base_hz
    );
    outln!(
        s,
        "model: {:?}",
        model_path(&model.source, a.out.as_deref())
    );
    outln!(s, "gravity: [{:?}, {:?}, {:?}]", g.x, g.y, g.z);
    if closed && !model.loops.is_empty() {
        outln!(s, "loops: closed");
    }
    outln!(s, "duration: {duration:?}");
    outln!(s, "dt: 0.001");
    outln!(s, "initial:");
    outln!(s, "  q:");
    for &k in &ex.driven {
        outln!(s, "    {:?}: {:?}", model.joints[k + 1].name, f.q0[k]);
    }
    outln!(s, "controller:");
    outln!(s, "  type: computed_torque");
    outln!(s, "  kp: 400");
    outln!(s, "  kd: 40");
    outln!(s, "trajectory:");
    outln!(s, "  type: fourier");
    outln!(s, "  base_hz: {:?}", a.base_hz);
    outln!(s, "  periods: {:?}", a.periods);
    outln!(s, "  start: {start:?}");
    outln!(s, "  joints:");
    for &k in &ex.driven {
        let list = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:e}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        outln!(
            s,
            "    {:?}: {{a: [{}], b: [{}]}}",
            model.joints[k + 1].name,
            list(&f.a[k]),
            list(&f.b[k])
        );
    }
    outln!(s, "plots: [position, velocity, efforts]");
    match &a.out {
        Some(p) => {
            ambf_scenario::output_file::write_whole(p, s.as_bytes())?;
            outln!(
                out,
                "wrote {} ({} base parameters, condition number {:.3e}; the seeded start had {:.3e})",
                p.display(),
                ex.base,
                ex.condition,
                ex.initial_condition
            );
        }
        None => out.push_str(&s),
    }
    Ok(())
}
