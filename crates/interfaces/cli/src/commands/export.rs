//! `ambf-force export-urdf`.
use crate::args::ModelArgs;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Output file (standard output if absent).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

pub fn run(a: &Args) -> Result<(), String> {
    let model = a.model.load()?;
    let name = a
        .model
        .model
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("robot");
    let urdf = ambf_model::to_urdf(&model, name);
    match &a.output {
        Some(p) => std::fs::write(p, urdf).map_err(|e| format!("{}: {e}", p.display())),
        None => {
            print!("{urdf}");
            Ok(())
        }
    }
}
