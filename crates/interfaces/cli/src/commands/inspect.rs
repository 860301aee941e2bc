//! `ambf-force inspect`: what the model is made of, and where the file contradicts itself.
use crate::args::ModelArgs;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
}

pub fn run(a: &Args) -> Result<(), String> {
    let model = a.model.load()?;
    print!("{}", ambf_algorithms::model_summary(&model));
    Ok(())
}
