// Shared helpers for the integration tests (not a test target of its own).
#![allow(dead_code)]
use std::path::PathBuf;

pub const MODELS: [&str; 5] = [
    "blender-ecm.yaml",
    "blender-kuka-lbr-med.yaml",
    "blender-kuka.yaml",
    "blender-mtm.yaml",
    "blender-psm.yaml",
];

/// The project's own copy of the models (`models/`).
pub fn models_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models")
}

pub fn model_path(name: &str) -> PathBuf {
    models_dir().join(name)
}
