//! `ambf-force export-urdf` (and, with `--mjcf`, the MuJoCo model).
use crate::args::ModelArgs;
use crate::values::joint_values;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Output file (standard output if absent).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Write MJCF (MuJoCo; loop closures as equality constraints) instead of URDF.
    #[arg(long)]
    pub mjcf: bool,
    /// With `--mjcf` on a loop model: a start configuration (JSON by joint name, or an array in
    /// model order); the passive joints are solved by the closure and the MJCF is anchored at
    /// that closed configuration (equalities exact there, keyframe `closed`).
    #[arg(long, requires = "mjcf")]
    pub q: Option<String>,
}

pub fn run(a: &Args, out: &mut String) -> Result<(), String> {
    let model = a.model.load()?;
    let name = a
        .model
        .model
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("robot");
    let text = if !a.mjcf {
        ambf_model::to_urdf(&model, name)
    } else if a.q.is_some() {
        use ambf_algorithms::{solve_closure, Data, LoopData};
        let mut q = joint_values(&model, a.q.as_deref(), "q")?;
        if !model.loops.is_empty() {
            let (mut data, mut ld) = (Data::new(&model), LoopData::new(&model));
            solve_closure(&model, &mut data, &mut ld, &mut q, 1e-12, 50)
                .map_err(|e| format!("{}: --q: {e}", model.source.display()))?;
        }
        ambf_model::to_mjcf_closed(&model, name, &q)?
    } else {
        ambf_model::to_mjcf(&model, name)
    };
    match &a.output {
        Some(p) => std::fs::write(p, text).map_err(|e| format!("{}: {e}", p.display())),
        None => {
            out!(out, "{text}");
            Ok(())
        }
    }
}
