//! Structural errors found while building the tree, each naming the file, line and object.
use ambf_description::{load_adf_str, LoadOptions};
use ambf_model::{build_model, BuildOptions, ModelError};
use std::path::Path;

fn body(id: &str, mass: f64) -> String {
    format!(
        "{id}:\n  name: {}\n  mass: {mass}\n  inertia: {{ix: 0.01, iy: 0.01, iz: 0.01}}\n  inertial offset: {{position: {{x: 0, y: 0, z: 0}}}}\n  location: {{position: {{x: 0, y: 0, z: 0}}, orientation: {{r: 0, p: 0, y: 0}}}}\n",
        id.trim_start_matches("BODY ")
    )
}

fn joint(id: &str, parent: &str, child: &str, ty: &str) -> String {
    format!(
        "{id}:\n  name: {}\n  parent: {parent}\n  child: {child}\n  parent pivot: {{x: 0, y: 0, z: 0.1}}\n  parent axis: {{x: 0, y: 0, z: 1}}\n  child pivot: {{x: 0, y: 0, z: 0}}\n  child axis: {{x: 0, y: 0, z: 1}}\n  type: {ty}\n",
        id.trim_start_matches("JOINT ")
    )
}

fn file(bodies: &[(&str, f64)], joints: &[(&str, &str, &str, &str)]) -> String {
    let mut s = String::from("bodies:\n");
    for (b, _) in bodies {
        s += &format!("- {b}\n");
    }
    s += "joints:\n";
    for j in joints {
        s += &format!("- {}\n", j.0);
    }
    for (b, m) in bodies {
        s += &body(b, *m);
    }
    for (id, p, c, t) in joints {
        s += &joint(id, p, c, t);
    }
    s
}

fn build(src: &str) -> Result<ambf_model::Model, ModelError> {
    let adf = load_adf_str(src, Path::new("test.yaml"), &LoadOptions::default())?;
    build_model(&adf, &BuildOptions::default())
}

fn line_of(src: &str, needle: &str) -> usize {
    src.lines().position(|l| l.starts_with(needle)).unwrap() + 1
}

#[test]
fn a_valid_chain_builds() {
    let src = file(
        &[("BODY base", 0.0), ("BODY a", 1.0), ("BODY b", 1.0)],
        &[
            ("JOINT base-a", "BODY base", "BODY a", "revolute"),
            ("JOINT a-b", "BODY a", "BODY b", "prismatic"),
        ],
    );
    let m = build(&src).unwrap();
    assert_eq!(m.nv, 2);
}

#[test]
fn two_static_roots_with_no_path_between() {
    let src = file(
        &[
            ("BODY base1", 0.0),
            ("BODY a", 1.0),
            ("BODY base2", 0.0),
            ("BODY b", 1.0),
        ],
        &[
            ("JOINT base1-a", "BODY base1", "BODY a", "revolute"),
            ("JOINT base2-b", "BODY base2", "BODY b", "revolute"),
        ],
    );
    let e = build(&src).unwrap_err();
    assert_eq!(e.loc.line, line_of(&src, "BODY base2:"), "{e}");
    assert!(
        e.to_string().contains("test.yaml")
            && e.message.contains("two static roots")
            && e.message.contains("BODY base1"),
        "{e}"
    );
}

#[test]
fn bodies_not_connected_to_a_static_body() {
    let src = file(
        &[
            ("BODY base", 0.0),
            ("BODY a", 1.0),
            ("BODY f1", 1.0),
            ("BODY f2", 1.0),
        ],
        &[
            ("JOINT base-a", "BODY base", "BODY a", "revolute"),
            ("JOINT f1-f2", "BODY f1", "BODY f2", "revolute"),
        ],
    );
    let e = build(&src).unwrap_err();
    assert_eq!(e.object, "BODY f1", "{e}");
    assert!(
        e.message.contains("not connected to any static body"),
        "{e}"
    );
}

#[test]
fn a_body_reached_only_through_p2p() {
    let src = file(
        &[("BODY base", 0.0), ("BODY a", 1.0), ("BODY b", 1.0)],
        &[
            ("JOINT base-a", "BODY base", "BODY a", "revolute"),
            ("JOINT a-b", "BODY a", "BODY b", "p2p"),
        ],
    );
    let e = build(&src).unwrap_err();
    assert_eq!(e.object, "BODY b", "{e}");
    assert!(e.message.contains("p2p"), "{e}");
}

#[test]
fn a_body_reached_only_against_the_joint_direction() {
    let src = file(
        &[("BODY base", 0.0), ("BODY a", 1.0), ("BODY b", 1.0)],
        &[
            ("JOINT base-a", "BODY base", "BODY a", "revolute"),
            ("JOINT b-a", "BODY b", "BODY a", "revolute"),
        ],
    );
    let e = build(&src).unwrap_err();
    assert_eq!(e.object, "BODY b", "{e}");
    assert!(e.message.contains("against the direction"), "{e}");
}

#[test]
fn no_static_body_at_all() {
    let src = file(
        &[("BODY a", 1.0), ("BODY b", 1.0)],
        &[("JOINT a-b", "BODY a", "BODY b", "revolute")],
    );
    let e = build(&src).unwrap_err();
    assert!(e.message.contains("no static body"), "{e}");
}

#[test]
fn fixed_joints_merge_into_the_parent_link() {
    let src = file(
        &[("BODY base", 0.0), ("BODY a", 1.0), ("BODY tool", 0.5)],
        &[
            ("JOINT base-a", "BODY base", "BODY a", "revolute"),
            ("JOINT a-tool", "BODY a", "BODY tool", "fixed"),
        ],
    );
    let m = build(&src).unwrap();
    assert_eq!(m.nv, 1);
    assert!((m.inertias[1].mass - 1.5).abs() < 1e-15);
    let tool = &m.bodies[m.body_index("tool").unwrap()];
    assert_eq!(tool.link, 1);
    // The tool's COM frame sits at the joint pivot, 0.1 m along the parent's z.
    assert!(
        (tool.com_placement.trans.z
            - m.bodies[m.body_index("a").unwrap()].com_placement.trans.z
            - 0.1)
            .abs()
            < 1e-12
    );
}

/// A description error becomes a model error by copying its position, object and message (the
/// same positioned message, not a wrapper): same fields, same text, no `source()`.
#[test]
fn a_description_error_becomes_the_same_model_error() {
    use std::error::Error;
    let src = file(
        &[("BODY a", 0.0), ("BODY b", 1.0)],
        &[("JOINT j", "BODY a", "BODY b", "revolute")],
    )
    .replace("mass: 1\n", "mass: heavy\n");
    let adf_err = load_adf_str(&src, Path::new("test.yaml"), &LoadOptions::default()).unwrap_err();
    assert!(
        adf_err.loc.line > 0 && !adf_err.object.is_empty(),
        "{adf_err}"
    );
    let e = build(&src).unwrap_err();
    assert_eq!(
        (&e.loc, &e.object, &e.message),
        (&adf_err.loc, &adf_err.object, &adf_err.message)
    );
    assert_eq!(e.to_string(), adf_err.to_string());
    assert_eq!(e, ModelError::from(adf_err));
    assert!(e.source().is_none());
}
