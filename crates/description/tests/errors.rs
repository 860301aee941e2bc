//! Bad input: every error names the file, the right line and the object.
mod common;
use ambf_description::{load_adf_str, AdfError, AdfModel, LoadOptions};
use std::path::{Path, PathBuf};

const BASE: &str = "\
bodies: [BODY a, BODY b]
joints: [JOINT a-b]
BODY a:
  name: a
  mass: 0
  inertial offset: {}
  mesh: nowhere.STL
BODY b:
  name: b
  mass: 1.5
  inertia: {ix: 1, iy: 2, iz: 3}
  inertial offset: {position: {x: 0, y: 0, z: 0}}
  mesh: b.STL
JOINT a-b:
  name: a-b
  parent: BODY a
  child: BODY b
  parent pivot: {x: 0, y: 0, z: 0}
  child pivot: {x: 0, y: 0, z: 0}
  parent axis: {x: 0, y: 0, z: 1}
  child axis: {x: 0, y: 0, z: 1}
  type: revolute
";

fn file() -> PathBuf {
    common::models_dir().join("synthetic.yaml")
}

fn load(src: &str) -> Result<AdfModel, AdfError> {
    load_adf_str(src, &file(), &LoadOptions::default())
}

/// 1-based line of the first line of `src` that starts with `needle`.
fn line_of(src: &str, needle: &str) -> usize {
    src.lines()
        .position(|l| l.starts_with(needle))
        .unwrap_or_else(|| panic!("no line starts with {needle:?}"))
        + 1
}

fn replace(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "{from}");
    BASE.replacen(from, to, 1)
}

#[track_caller]
fn expect_err(src: &str, line: usize, object: &str, msg: &str) -> AdfError {
    let e = load(src).expect_err("the file should not load");
    assert_eq!(e.loc.file, file(), "{e}");
    assert_eq!(e.loc.line, line, "{e}");
    assert!(e.loc.column >= 1, "{e}");
    assert_eq!(e.object, object, "{e}");
    assert!(
        e.message.contains(msg),
        "message {:?} lacks {msg:?}",
        e.message
    );
    let shown = e.to_string();
    assert!(
        shown.contains(&format!("synthetic.yaml:{line}:")),
        "{shown}"
    );
    if !object.is_empty() {
        assert!(shown.contains(object), "{shown}");
    }
    e
}

#[test]
fn base_file_loads() {
    let m = load(BASE).unwrap();
    assert_eq!(m.bodies.len(), 2);
    assert_eq!(m.joints.len(), 1);
    // BODY b's mesh is never needed (inertia and offset are given): only the path is recorded.
    assert_eq!(
        m.bodies[1].collision_mesh,
        Some(common::models_dir().join("b.STL"))
    );
}

#[test]
fn not_yaml() {
    let src = "bodies: [BODY a]\njoints: []\nBODY a: {name: a\nfoo: 1\n";
    let e = load(src).unwrap_err();
    assert_eq!(e.loc.file, file());
    assert!((3..=5).contains(&e.loc.line), "{e}");
    assert!(e.message.contains("not a valid YAML file"), "{e}");
    // A tab in indentation is a scan error on its own line.
    let e = load("bodies: []\njoints: []\nBODY a:\n\tname: a\n").unwrap_err();
    assert_eq!(e.loc.line, 4, "{e}");
}

#[test]
fn top_level_not_a_mapping() {
    expect_err("- a\n- b\n", 1, "", "must be a mapping");
    expect_err("", 1, "", "must be a mapping");
    expect_err("just a string\n", 1, "", "must be a mapping");
}

#[test]
fn missing_bodies_or_joints() {
    expect_err(
        &replace("bodies: [BODY a, BODY b]\n", ""),
        1,
        "",
        "`bodies`",
    );
    expect_err(&replace("joints: [JOINT a-b]\n", ""), 1, "", "`joints`");
    expect_err(
        &replace("bodies: [BODY a, BODY b]", "bodies: 3"),
        1,
        "",
        "must be a list",
    );
}

#[test]
fn listed_id_without_mapping() {
    let src = replace(
        "bodies: [BODY a, BODY b]",
        "bodies:\n- BODY a\n- BODY b\n- BODY c",
    );
    expect_err(&src, line_of(&src, "- BODY c"), "BODY c", "has no mapping");
    let src = replace("joints: [JOINT a-b]", "joints:\n- JOINT a-b\n- JOINT nope");
    expect_err(
        &src,
        line_of(&src, "- JOINT nope"),
        "JOINT nope",
        "has no mapping",
    );
    let src = format!("{BASE}BODY c: 7\n").replace("[BODY a, BODY b]", "[BODY a, BODY b, BODY c]");
    expect_err(&src, line_of(&src, "BODY c:"), "BODY c", "not a mapping");
}

#[test]
fn unknown_body_with_suggestion() {
    let src = replace("  child: BODY b", "  child: BODY bb");
    let e = expect_err(&src, line_of(&src, "  child:"), "JOINT a-b", "not found");
    assert!(e.message.contains("did you mean 'BODY b'"), "{e}");
    let src = replace("  parent: BODY a", "  parent: BODY");
    expect_err(&src, line_of(&src, "  parent:"), "JOINT a-b", "ambiguous");
}

#[test]
fn unique_substring_resolves_like_ambf() {
    let m = load(&replace("  child: BODY b", "  child: b")).unwrap();
    assert_eq!(m.joints[0].child, 1);
}

#[test]
fn missing_required_joint_keys() {
    for key in [
        "parent pivot",
        "child pivot",
        "parent axis",
        "child axis",
        "type",
        "parent",
        "child",
    ] {
        let line = BASE
            .lines()
            .find(|l| l.starts_with(&format!("  {key}:")))
            .unwrap();
        let src = BASE.replacen(&format!("{line}\n"), "", 1);
        expect_err(
            &src,
            line_of(&src, "JOINT a-b:"),
            "JOINT a-b",
            &format!("`{key}`"),
        );
    }
}

#[test]
fn zero_axis() {
    let src = replace(
        "  parent axis: {x: 0, y: 0, z: 1}",
        "  parent axis: {x: 0, y: 0, z: 0}",
    );
    expect_err(
        &src,
        line_of(&src, "  parent axis"),
        "JOINT a-b",
        "non-zero",
    );
}

#[test]
fn unknown_and_unsupported_joint_types() {
    let src = replace("  type: revolute", "  type: wobbly");
    let e = expect_err(
        &src,
        line_of(&src, "  type:"),
        "JOINT a-b",
        "unknown joint type 'wobbly'",
    );
    assert!(e.message.contains("prismatic"), "{e}");
    for t in [
        "spring",
        "linear spring",
        "torsion spring",
        "torsional spring",
        "angular spring",
        "cone twist",
        "six dof",
        "six dof spring",
    ] {
        let src = replace("  type: revolute", &format!("  type: {t}"));
        expect_err(
            &src,
            line_of(&src, "  type:"),
            "JOINT a-b",
            &format!("joint type '{t}' is not supported yet"),
        );
    }
}

#[test]
fn bad_mass_and_numbers() {
    for bad in ["-1", ".nan", ".inf", "-.inf"] {
        let src = replace("  mass: 1.5", &format!("  mass: {bad}"));
        expect_err(
            &src,
            line_of(&src, &format!("  mass: {bad}")),
            "BODY b",
            "mass",
        );
    }
    let src = replace("  mass: 1.5", "  mass: heavy");
    expect_err(
        &src,
        line_of(&src, "  mass: heavy"),
        "BODY b",
        "must be a number",
    );
    let src = replace(
        "  child pivot: {x: 0, y: 0, z: 0}",
        "  child pivot: {x: .nan, y: 0, z: 0}",
    );
    expect_err(&src, line_of(&src, "  child pivot"), "JOINT a-b", "finite");
    let src = replace(
        "  inertia: {ix: 1, iy: 2, iz: 3}",
        "  inertia: {ix: 1, iy: two, iz: 3}",
    );
    expect_err(
        &src,
        line_of(&src, "  inertia:"),
        "BODY b",
        "must be a number",
    );
    let src = replace(
        "  inertia: {ix: 1, iy: 2, iz: 3}",
        "  inertia: {ix: 1, iz: 3}",
    );
    expect_err(&src, line_of(&src, "  inertia:"), "BODY b", "`iy`");
    let src = format!("{BASE}  joint limits: {{low: -1, high: [1]}}\n");
    expect_err(
        &src,
        line_of(&src, "  joint limits"),
        "JOINT a-b",
        "must be a number",
    );
}

#[test]
fn missing_mesh_when_needed() {
    // Without `inertia`, BODY b needs its mesh for AMBF's estimate.
    let src = replace("  inertia: {ix: 1, iy: 2, iz: 3}\n", "");
    let e = expect_err(
        &src,
        line_of(&src, "  mesh: b.STL"),
        "BODY b",
        "does not exist",
    );
    assert!(e.message.contains("b.STL"), "{e}");
    // Without `inertial offset`, even the static BODY a needs its mesh (vertex mean).
    let src = replace("  inertial offset: {}\n", "");
    expect_err(
        &src,
        line_of(&src, "  mesh: nowhere.STL"),
        "BODY a",
        "does not exist",
    );
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ambf-desc-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn file_that_is_not_a_mesh() {
    let d = temp_dir("notmesh");
    std::fs::write(
        d.join("b.STL"),
        "this is a text file, not a mesh; it is long enough to not be empty\n",
    )
    .unwrap();
    let src = replace("  inertia: {ix: 1, iy: 2, iz: 3}\n", "");
    let path = d.join("m.yaml");
    let e = load_adf_str(&src, &path, &LoadOptions::default()).unwrap_err();
    assert_eq!(e.loc.file, path);
    assert_eq!(e.loc.line, line_of(&src, "  mesh: b.STL"));
    assert_eq!(e.object, "BODY b");
    assert!(e.message.contains("not a mesh"), "{e}");
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn unreadable_file() {
    let e = ambf_description::load_adf(Path::new("/no/such/dir/x.yaml"), &LoadOptions::default())
        .unwrap_err();
    assert!(e.message.contains("cannot read"), "{e}");
}
