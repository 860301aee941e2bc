//! Options shared by the subcommands: the model file (ADF or URDF), gravity and inertia source.
use ambf_description::{InertiaMode, LoadOptions};
use ambf_model::Model;
use ambf_spatial::Vec3;
use std::path::PathBuf;

#[derive(clap::Args, Clone, Debug)]
pub struct ModelArgs {
    /// The model file: an ADF file (YAML), or a URDF file (`.urdf`, fixed base).
    pub model: PathBuf,
    /// Gravity override GX,GY,GZ in m/s² (the shipped AMBF files set gravity to zero; URDF
    /// models default to 0,0,-9.81).
    #[arg(long, value_parser = parse_gravity, allow_hyphen_values = true)]
    pub gravity: Option<Vec3>,
    /// Inertia of bodies without an `inertia` key: AMBF's AABB-box estimate, or volume
    /// integration of the collision mesh (ADF only: URDF links carry their own inertia).
    #[arg(long, value_enum, default_value_t = InertiaArg::Ambf)]
    pub inertia: InertiaArg,
    /// A parameter file (`identify --out`): its link masses, COMs and inertias replace the
    /// model file's.
    #[arg(long)]
    pub params: Option<PathBuf>,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum InertiaArg {
    Ambf,
    Mesh,
}

pub fn parse_gravity(s: &str) -> Result<Vec3, String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 3 {
        return Err(format!("expected GX,GY,GZ (three numbers), got '{s}'"));
    }
    let mut v = [0.0; 3];
    for (k, p) in parts.iter().enumerate() {
        v[k] = p
            .trim()
            .parse::<f64>()
            .map_err(|_| format!("'{p}' is not a number"))?;
        if !v[k].is_finite() {
            return Err(format!("'{p}' is not a finite number"));
        }
    }
    Ok(Vec3::new(v[0], v[1], v[2]))
}

impl ModelArgs {
    pub fn load_options(&self) -> LoadOptions {
        LoadOptions {
            inertia: match self.inertia {
                InertiaArg::Ambf => InertiaMode::Ambf,
                InertiaArg::Mesh => InertiaMode::Mesh,
            },
            gravity: self.gravity,
        }
    }
    /// The model, by [`Model::from_file`] (the format told by the extension), with the
    /// parameter file's link inertias when `--params` is given.
    pub fn load(&self) -> Result<Model, String> {
        let model =
            Model::from_file(&self.model, &self.load_options()).map_err(|e| e.to_string())?;
        match &self.params {
            Some(p) => ambf_scenario::apply_parameter_file(&model, p).map_err(|e| e.to_string()),
            None => Ok(model),
        }
    }
}
