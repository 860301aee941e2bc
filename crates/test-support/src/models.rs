//! The robot files shipped in `models/`, loaded as the tests need them.
use ambf_description::LoadOptions;
use ambf_model::Model;
use ambf_spatial::Vec3;
use std::path::PathBuf;
use std::sync::Arc;

/// The repository's `models/` folder.
pub fn models_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models")
}

/// The path of a shipped AMBF robot: `blender-{name}.yaml` (`kuka`, `kuka-lbr-med`, `mtm`,
/// `psm`, `ecm`).
pub fn shipped_path(name: &str) -> PathBuf {
    models_dir().join(format!("blender-{name}.yaml"))
}

/// A shipped AMBF robot under gravity (0, 0, −9.81) (the files themselves set zero), with
/// AMBF's inertia estimate.
pub fn shipped(name: &str) -> Model {
    let p = shipped_path(name);
    Model::from_adf(
        &p,
        &LoadOptions {
            gravity: Some(Vec3::new(0.0, 0.0, -9.81)),
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// [`shipped`], shared.
pub fn shipped_arc(name: &str) -> Arc<Model> {
    Arc::new(shipped(name))
}
