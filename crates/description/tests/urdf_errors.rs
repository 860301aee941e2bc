//! Bad URDF input: every error names the file, the right line and the object; what loads
//! keeps the file's values.
use ambf_description::{load_urdf_str, UrdfError, UrdfJointType, UrdfRobot};
use std::path::{Path, PathBuf};

const BASE: &str = r#"<?xml version="1.0"?>
<robot name="pendulum">
  <link name="base"/>
  <link name="arm">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0.25"/>
      <mass value="2.0"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.3"/>
    </inertial>
  </link>
  <link name="tip"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="arm"/>
    <origin xyz="0 0 1" rpy="0 0 0"/>
    <axis xyz="0 2 0"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="2"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>
  <joint name="tip_fix" type="fixed">
    <parent link="arm"/>
    <child link="tip"/>
    <origin xyz="1 0 0"/>
    <axis xyz="0 0 0"/>
  </joint>
</robot>
"#;

fn file() -> PathBuf {
    PathBuf::from("synthetic.urdf")
}

fn load(src: &str) -> Result<UrdfRobot, UrdfError> {
    load_urdf_str(src, &file())
}

/// 1-based line of the first line of `src` containing `needle`.
fn line_of(src: &str, needle: &str) -> usize {
    src.lines()
        .position(|l| l.contains(needle))
        .unwrap_or_else(|| panic!("no line contains {needle:?}"))
        + 1
}

fn replaced(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "BASE has no {from:?}");
    BASE.replacen(from, to, 1)
}

/// Loads `src`, expects an error on the line containing `line_needle` about `object`, whose
/// message contains `message`.
fn expect_err(src: &str, line_needle: &str, object: &str, message: &str) -> UrdfError {
    let e = load(src).expect_err("the file should not load");
    assert_eq!(e.loc.file, file(), "{e}");
    assert_eq!(e.loc.line, line_of(src, line_needle), "{e}");
    assert!(e.loc.column >= 1, "{e}");
    assert_eq!(e.object, object, "{e}");
    assert!(e.message.contains(message), "{e}");
    let shown = e.to_string();
    assert!(shown.starts_with("synthetic.urdf:"), "{shown}");
    e
}

#[test]
fn base_file_loads_with_its_values() {
    let r = load(BASE).unwrap();
    assert_eq!(r.name, "pendulum");
    assert_eq!(r.links.len(), 3);
    assert_eq!(r.links[r.root].name, "base");
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    let j = &r.joints[0];
    assert_eq!(j.joint_type, UrdfJointType::Revolute);
    assert_eq!((j.parent, j.child), (0, 1));
    assert_eq!(j.axis, ambf_spatial::Vec3::new(0.0, 1.0, 0.0)); // normalised
    assert_eq!(j.origin.xyz.z, 1.0);
    let lim = j.limit.unwrap();
    assert_eq!(
        (lim.lower, lim.upper, lim.effort, lim.velocity),
        (-1.5, 1.5, 10.0, 2.0)
    );
    let d = j.dynamics.unwrap();
    assert_eq!((d.damping, d.friction), (0.1, 0.2));
    let i = r.links[1].inertial.unwrap();
    assert_eq!(i.mass, 2.0);
    assert_eq!((i.ixx, i.iyy, i.izz), (0.1, 0.2, 0.3));
    assert_eq!(i.origin.rpy.z, 0.25);
    // A fixed joint's zero axis is fine (it has no motion).
    assert_eq!(r.joints[1].joint_type, UrdfJointType::Fixed);
    assert_eq!(r.links[2].loc.line, line_of(BASE, "<link name=\"tip\""));
}

#[test]
fn not_xml() {
    let src = "<robot name=\"r\">\n  <link name=\"a\">\n</robot>\n";
    let e = load(src).unwrap_err();
    assert_eq!(e.loc.file, file());
    assert_eq!(e.loc.line, 3, "{e}");
    assert!(e.message.contains("not a valid XML file"), "{e}");
    let e = load("bodies: [a]\n").unwrap_err();
    assert!(e.message.contains("not a valid XML file"), "{e}");
}

#[test]
fn no_robot_element() {
    let src = "<?xml version=\"1.0\"?>\n<mujoco model=\"x\">\n</mujoco>\n";
    expect_err(src, "<mujoco", "", "expected <robot>");
}

#[test]
fn robot_without_links() {
    expect_err("<robot name=\"r\">\n</robot>\n", "<robot", "", "no <link>");
}

#[test]
fn unknown_link_suggests_the_nearest() {
    let src = replaced("<child link=\"arm\"/>", "<child link=\"arn\"/>");
    let e = expect_err(
        &src,
        "<child link=\"arn\"",
        "joint shoulder",
        "child link 'arn' not found",
    );
    assert!(e.message.contains("did you mean 'arm'?"), "{e}");
    let src = replaced("<parent link=\"base\"/>", "<parent link=\"bas\"/>");
    let e = expect_err(
        &src,
        "<parent link=\"bas\"",
        "joint shoulder",
        "parent link 'bas'",
    );
    assert!(e.message.contains("did you mean 'base'?"), "{e}");
}

#[test]
fn missing_parent_or_child() {
    let src = replaced("    <parent link=\"base\"/>\n", "");
    expect_err(
        &src,
        "<joint name=\"shoulder\"",
        "joint shoulder",
        "has no <parent>",
    );
    let src = replaced("    <child link=\"tip\"/>\n", "");
    expect_err(
        &src,
        "<joint name=\"tip_fix\"",
        "joint tip_fix",
        "has no <child>",
    );
    let src = replaced("<child link=\"arm\"/>", "<child/>");
    expect_err(
        &src,
        "<child/>",
        "joint shoulder",
        "missing its `link` attribute",
    );
}

#[test]
fn unknown_joint_type() {
    let src = replaced("type=\"revolute\"", "type=\"hinge\"");
    expect_err(
        &src,
        "type=\"hinge\"",
        "joint shoulder",
        "unknown joint type 'hinge'",
    );
    let src = replaced(" type=\"revolute\"", "");
    expect_err(&src, "<joint name=\"shoulder\"", "joint shoulder", "`type`");
}

#[test]
fn floating_and_planar_are_not_supported_yet() {
    for t in ["floating", "planar"] {
        let src = replaced("type=\"revolute\"", &format!("type=\"{t}\""));
        let e = expect_err(
            &src,
            "<joint name=\"shoulder\"",
            "joint shoulder",
            "not supported yet",
        );
        assert!(e.message.contains(t), "{e}");
    }
}

#[test]
fn bad_masses_and_numbers() {
    let src = replaced("<mass value=\"2.0\"/>", "<mass value=\"-2.0\"/>");
    expect_err(&src, "<mass", "link arm", "negative mass");
    for bad in ["NaN", "inf", "-infinity", "1e999"] {
        let src = replaced("<mass value=\"2.0\"/>", &format!("<mass value=\"{bad}\"/>"));
        expect_err(&src, "<mass", "link arm", "finite");
    }
    let src = replaced("<mass value=\"2.0\"/>", "<mass value=\"two\"/>");
    expect_err(&src, "<mass", "link arm", "must be a number, got 'two'");
    let src = replaced("<mass value=\"2.0\"/>", "<mass/>");
    expect_err(&src, "<mass", "link arm", "`value`");
    let src = replaced("      <mass value=\"2.0\"/>\n", "");
    expect_err(&src, "<inertial>", "link arm", "no <mass>");
    let src = replaced("iyy=\"0.2\"", "iyy=\"nan\"");
    expect_err(&src, "<inertia ", "link arm", "finite");
    let src = replaced(" izz=\"0.3\"", "");
    expect_err(&src, "<inertia ", "link arm", "`izz`");
    let src = replaced("<origin xyz=\"0 0 1\"", "<origin xyz=\"0 inf 1\"");
    expect_err(&src, "0 inf 1", "joint shoulder", "finite");
    let src = replaced("<origin xyz=\"0 0 1\"", "<origin xyz=\"0 1\"");
    expect_err(
        &src,
        "<origin xyz=\"0 1\"",
        "joint shoulder",
        "three numbers",
    );
    let src = replaced("rpy=\"0 0 0.25\"", "rpy=\"0 0 x\"");
    expect_err(&src, "0 0 x", "link arm", "three numbers");
    let src = replaced("upper=\"1.5\"", "upper=\"NaN\"");
    expect_err(&src, "<limit", "joint shoulder", "finite");
}

#[test]
fn inverted_limits() {
    let src = replaced("lower=\"-1.5\"", "lower=\"2.5\"");
    expect_err(
        &src,
        "<limit",
        "joint shoulder",
        "lower limit 2.5 is above upper limit 1.5",
    );
}

#[test]
fn zero_axis_of_a_moving_joint() {
    let src = replaced("<axis xyz=\"0 2 0\"/>", "<axis xyz=\"0 0 0\"/>");
    expect_err(&src, "<axis", "joint shoulder", "non-zero");
    let src = replaced("<axis xyz=\"0 2 0\"/>", "<axis xyz=\"0 1e-300 0\"/>");
    expect_err(&src, "<axis", "joint shoulder", "non-zero");
}

#[test]
fn default_axis_is_x() {
    let src = replaced("    <axis xyz=\"0 2 0\"/>\n", "");
    let r = load(&src).unwrap();
    assert_eq!(r.joints[0].axis, ambf_spatial::Vec3::x());
}

#[test]
fn two_roots() {
    let src = replaced(
        "  <link name=\"tip\"/>\n",
        "  <link name=\"tip\"/>\n  <link name=\"orphan\"/>\n",
    );
    let e = expect_err(
        &src,
        "<link name=\"orphan\"",
        "link orphan",
        "two root links",
    );
    assert!(e.message.contains("'base'"), "{e}");
}

#[test]
fn a_link_with_two_parents() {
    let extra = "  <joint name=\"second\" type=\"fixed\">\n    <parent link=\"base\"/>\n    <child link=\"tip\"/>\n  </joint>\n</robot>";
    let src = replaced("</robot>", extra);
    let e = expect_err(
        &src,
        "<joint name=\"second\"",
        "joint second",
        "two parents",
    );
    assert!(e.message.contains("tip_fix"), "{e}");
}

#[test]
fn cycles() {
    // Every link is a child: no root.
    let extra = "  <joint name=\"back\" type=\"fixed\">\n    <parent link=\"tip\"/>\n    <child link=\"base\"/>\n  </joint>\n</robot>";
    let src = replaced("</robot>", extra);
    expect_err(&src, "<joint name=\"shoulder\"", "joint shoulder", "cycle");
    // A cycle beside the tree.
    let extra = "  <link name=\"x\"/>\n  <link name=\"y\"/>\n  <joint name=\"xy\" type=\"fixed\">\n    <parent link=\"x\"/>\n    <child link=\"y\"/>\n  </joint>\n  <joint name=\"yx\" type=\"fixed\">\n    <parent link=\"y\"/>\n    <child link=\"x\"/>\n  </joint>\n</robot>";
    let src = replaced("</robot>", extra);
    let e = expect_err(
        &src,
        "<joint name=\"yx\"",
        "joint yx",
        "cycle through link 'x'",
    );
    assert!(e.message.contains("root link 'base'"), "{e}");
    // A joint from a link to itself.
    let src = replaced("<child link=\"arm\"/>", "<child link=\"base\"/>");
    expect_err(&src, "<child link=\"base\"", "joint shoulder", "to itself");
}

#[test]
fn duplicate_names() {
    let src = replaced("<link name=\"tip\"/>", "<link name=\"arm\"/>");
    expect_err(
        &src,
        "<link name=\"arm\"/>",
        "link arm",
        "a second link named 'arm'",
    );
    let src = replaced("<joint name=\"tip_fix\"", "<joint name=\"shoulder\"");
    let e = load(&src).unwrap_err();
    assert!(e.message.contains("a second joint named 'shoulder'"), "{e}");
    assert_eq!(e.loc.line, line_of(BASE, "<joint name=\"tip_fix\""), "{e}");
}

#[test]
fn mimic_and_missing_limit_are_warnings() {
    let src = replaced(
        "<dynamics damping=\"0.1\" friction=\"0.2\"/>",
        "<mimic joint=\"other\" multiplier=\"2\" offset=\"0.5\"/>",
    );
    let r = load(&src).unwrap();
    let m = r.joints[0].mimic.clone().unwrap();
    assert_eq!(
        (m.joint.as_str(), m.multiplier, m.offset),
        ("other", 2.0, 0.5)
    );
    assert_eq!(r.warnings.len(), 1, "{:?}", r.warnings);
    let w = &r.warnings[0];
    assert_eq!(w.object, "joint shoulder");
    assert_eq!(w.loc.line, line_of(&src, "<mimic"));
    assert!(w.message.contains("not enforced"), "{w}");

    let src = replaced(
        "    <limit lower=\"-1.5\" upper=\"1.5\" effort=\"10\" velocity=\"2\"/>\n",
        "",
    );
    let r = load(&src).unwrap();
    assert!(r.joints[0].limit.is_none());
    assert!(
        r.warnings[0].message.contains("without <limit>"),
        "{}",
        r.warnings[0]
    );
}

#[test]
fn unreadable_file_names_the_file() {
    let e = ambf_description::load_urdf(Path::new("/nonexistent/robot.urdf")).unwrap_err();
    assert_eq!(e.loc.file, Path::new("/nonexistent/robot.urdf"));
    assert!(e.message.contains("cannot read"), "{e}");
}

#[test]
fn shipped_urdfs_load() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/rbd-benchmarks");
    // (file, links, moving joints, root): counted by hand from the files.
    for (f, links, moving, root) in [
        ("iiwa.urdf", 8, 7, "world"),
        ("hyq.urdf", 13, 12, "base_link_0"),
        ("atlas.urdf", 31, 30, "pelvis"),
    ] {
        let r = ambf_description::load_urdf(&dir.join(f)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(r.links.len(), links, "{f}");
        let n = r
            .joints
            .iter()
            .filter(|j| j.joint_type != UrdfJointType::Fixed)
            .count();
        assert_eq!(n, moving, "{f}");
        assert_eq!(r.links[r.root].name, root, "{f}");
        assert!(r.warnings.is_empty(), "{f}: {:?}", r.warnings);
    }
}
