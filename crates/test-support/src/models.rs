//! The robot files shipped in `models/`, loaded as the tests need them.
use ambf_description::{load_adf_str, LoadOptions};
use ambf_model::{build_model, BuildOptions, Model};
use ambf_spatial::Vec3;
use std::path::{Path, PathBuf};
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

/// A planar four-bar (ground 0.3 m, crank 0.1 m actuated, coupler 0.3 m, hinges along z)
/// whose rocker (1 m) cannot reach the coupler: its one loop closure cannot close.
pub fn open_four_bar() -> Model {
    let body = |id: &str, x: f64, y: f64| {
        format!(
            "BODY {id}:\n  name: {id}\n  mass: {}\n  inertia: {{ix: 0.01, iy: 0.01, iz: 0.01}}\n  inertial offset: {{position: {{x: 0, y: 0, z: 0}}}}\n  location: {{position: {{x: {x}, y: {y}, z: 0}}, orientation: {{r: 0, p: 0, y: 0}}}}\n",
            if id == "base" { 0.0 } else { 0.5 }
        )
    };
    let joint = |parent: &str, child: &str, pp: (f64, f64), cp: (f64, f64)| {
        format!(
            "JOINT {parent}-{child}:\n  name: {parent}-{child}\n  parent: BODY {parent}\n  child: BODY {child}\n  parent pivot: {{x: {}, y: {}, z: 0}}\n  parent axis: {{x: 0, y: 0, z: 1}}\n  child pivot: {{x: {}, y: {}, z: 0}}\n  child axis: {{x: 0, y: 0, z: 1}}\n  type: revolute\n  passive: {}\n",
            pp.0, pp.1, cp.0, cp.1, child != "crank" || parent != "base"
        )
    };
    let mut s = String::from(
        "bodies: [BODY base, BODY crank, BODY coupler, BODY rocker]\njoints: [JOINT base-crank, JOINT crank-coupler, JOINT base-rocker, JOINT coupler-rocker]\n",
    );
    s += &body("base", 0.0, 0.0);
    s += &body("crank", 0.0, 0.0);
    s += &body("coupler", 0.0, 0.1);
    s += &body("rocker", 0.3, 0.0);
    s += &joint("base", "crank", (0.0, 0.0), (0.0, 0.0));
    s += &joint("crank", "coupler", (0.0, 0.1), (0.0, 0.0));
    s += &joint("base", "rocker", (0.3, 0.0), (0.0, 0.0));
    s += &joint("coupler", "rocker", (0.3, 0.0), (0.0, 1.0));
    let adf = load_adf_str(&s, Path::new("fourbar.yaml"), &LoadOptions::default()).unwrap();
    build_model(&adf, &BuildOptions::default()).unwrap()
}
