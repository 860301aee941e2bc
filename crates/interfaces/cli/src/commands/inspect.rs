//! `ambf-force inspect`: what the model is made of, and where the file contradicts itself.
use crate::args::ModelArgs;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
}

pub fn run(a: &Args, out: &mut String) -> Result<(), String> {
    let model = a.model.load()?;
    out!(out, "{}", ambf_algorithms::model_summary(&model));
    Ok(())
}
