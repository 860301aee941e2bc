//! `model` and `gravity`: the robot file (ADF or URDF, relative to the scenario file) and
//! the gravity override.
use crate::error::ScenarioError;
use crate::tree::{Ctx, Node};
use ambf_description::{InertiaMode, LoadOptions};
use ambf_model::Model;
use std::path::{Path, PathBuf};

/// The model file's path and the model built from it.
pub(crate) fn read_model(
    top: &Ctx,
    root: &Node,
    path: &Path,
) -> Result<(PathBuf, Model), ScenarioError> {
    let model_node = top.require(root, "model", "scenario")?;
    let rel = top.str(model_node, "model")?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let model_path = dir.join(rel);
    let gravity = root
        .get("gravity")
        .map(|g| top.vec3(g, "gravity"))
        .transpose()?;
    if !model_path.exists() {
        return Err(top.err(
            model_node,
            format!("the model file {} does not exist", model_path.display()),
        ));
    }
    let opts = LoadOptions {
        inertia: InertiaMode::Ambf,
        gravity,
    };
    let model = Model::from_file(&model_path, &opts).map_err(|e| {
        top.err(model_node, format!("cannot load the model: {e}"))
            .with_source(e)
    })?;
    Ok((model_path, model))
}
