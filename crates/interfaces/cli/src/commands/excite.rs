//! `ambf-force excite`: an excitation trajectory for identification (a Fourier series
//! optimised for the base regressor's condition number; `ambf_identification::excitation`),
//! written as a scenario that `run` executes in the built-in simulator or, with
//! `--plant ambf`, in AMBF, and whose log `identify` reads.
use crate::args::ModelArgs;
use ambf_identification::{design_excitation, ExcitationOptions};
use std::path::PathBuf;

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

pub fn run(a: &Args, out: &mut String) -> Result<(), String> {
    let model = a.model.load()?;
    let closed = a.loops.parse::<ambf_control::Loops>()? == ambf_control::Loops::Closed;
    if !(a.periods > 0.0 && a.periods.is_finite()) {
        return Err(format!("--periods {} must be positive", a.periods));
    }
    let terms = a.friction.parse()?;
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
    let s = ex.scenario(
        &model,
        closed,
        a.periods,
        a.out.as_deref().and_then(|p| p.parent()),
    );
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
