//! The ROS 1 MD5 sums of the generated message types: equal to what ROS's own generator,
//! genmsg (Debian's python3-genmsg, through `scripts/ros_msg_md5.py`), computes from the
//! same `.msg` files; equal to AMBF 2.0's recorded sums; and, for the standard packages,
//! equal to the sums of Debian's installed definitions (so our copies of std_msgs,
//! geometry_msgs and sensor_msgs are ROS's).
//!
//! A peer refuses a connection whose MD5 differs from its own, so a wrong sum here is a
//! topic that never connects to AMBF.

mod common;

use std::collections::BTreeMap;
use std::process::Command;

use ambf_force_ros::roslibrust::RosMessageType;
use ambf_force_ros::{ambf_msgs, crtk_msgs, MESSAGE_REGISTRY};

/// The sums AMBF 2.0 (`ambf_msgs` at commit 2d674b6e) reports, recorded in issue 10.
const AMBF_RIGID_BODY_CMD_MD5: &str = "c54fc48da5e84240a367eff7725e74b4";
const AMBF_RIGID_BODY_STATE_MD5: &str = "c0ba0eb38f2481828a038f3b17ce0623";

/// The sums of crtk_msgs' own definitions (collaborative-robotics/crtk_msgs at commit
/// 14b04fcf, `msg/OperatingState.msg` and `msg/StringStamped.msg`), computed by genmsg from
/// those files when ours were written: the dVRK's `operating_state` and `state_command`.
const CRTK_OPERATING_STATE_MD5: &str = "b1bd4021639d9d9c5fbfff78d6ff3158";
const CRTK_STRING_STAMPED_MD5: &str = "5e3e46086181199270f1ac3a28a5977f";

/// The packages of our message tree (one folder each under `msg/`).
fn our_packages() -> Vec<String> {
    let mut packages: Vec<String> = std::fs::read_dir(common::msg_dir())
        .expect("read msg/")
        .filter_map(|e| e.ok())
        .filter(|e| e.path().join("package.xml").is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    packages.sort();
    packages
}

/// `type -> md5` of every message roslibrust generated from our tree. (Its registry also
/// holds the ROS 2 builtins it always adds, `builtin_interfaces/Time` and the like, which
/// no ROS 1 message of ours uses.)
fn generated() -> BTreeMap<String, String> {
    let packages = our_packages();
    assert_eq!(
        packages,
        [
            "ambf_msgs",
            "crtk_msgs",
            "geometry_msgs",
            "sensor_msgs",
            "std_msgs"
        ],
        "the packages under msg/"
    );
    MESSAGE_REGISTRY
        .descriptors()
        .iter()
        .filter(|d| {
            packages
                .iter()
                .any(|p| d.ros_type_name.starts_with(&format!("{p}/")))
        })
        .map(|d| (d.ros_type_name.to_string(), d.md5sum.to_string()))
        .collect()
}

/// `type -> md5` as genmsg computes them for the tree at `root` (restricted to `only`).
fn genmsg(root: &std::path::Path, only: Option<&str>) -> BTreeMap<String, String> {
    let mut cmd = Command::new(common::DEBIAN_PYTHON);
    cmd.arg(common::scripts_dir().join("ros_msg_md5.py"))
        .arg(root);
    if let Some(only) = only {
        cmd.args(["--only", only]);
    }
    let out = cmd.output().expect("run scripts/ros_msg_md5.py");
    assert!(
        out.status.success(),
        "scripts/ros_msg_md5.py failed ({}): {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let sums: BTreeMap<String, String> = String::from_utf8(out.stdout)
        .expect("utf-8 output")
        .lines()
        .map(|line| {
            let (name, sum) = line
                .split_once(' ')
                .unwrap_or_else(|| panic!("bad line from ros_msg_md5.py: {line:?}"));
            assert_eq!(sum.len(), 32, "not an MD5 sum: {line:?}");
            (name.to_string(), sum.to_string())
        })
        .collect();
    assert!(!sums.is_empty(), "ros_msg_md5.py printed no sums");
    sums
}

#[test]
fn generated_sums_equal_genmsg() {
    if !common::require_python_modules("generated_sums_equal_genmsg", &["genmsg"]) {
        return;
    }
    let ours = generated();
    let reference = genmsg(&common::msg_dir(), None);
    // The same set of messages: every .msg file became a type, and nothing else did.
    assert_eq!(
        ours.keys().collect::<Vec<_>>(),
        reference.keys().collect::<Vec<_>>(),
        "the generated types and the .msg files differ"
    );
    let wrong: Vec<String> = ours
        .iter()
        .filter(|(name, sum)| reference[*name] != **sum)
        .map(|(name, sum)| format!("{name}: roslibrust {sum}, genmsg {}", reference[name]))
        .collect();
    assert!(wrong.is_empty(), "MD5 sums differ:\n{}", wrong.join("\n"));
    println!("{} message types, MD5 sums equal to genmsg's", ours.len());
}

#[test]
fn ambf_sums_are_ambf_2_0s() {
    // Needs no ROS: the generated constants themselves.
    assert_eq!(
        ambf_msgs::RigidBodyCmd::DESCRIPTION.md5sum,
        AMBF_RIGID_BODY_CMD_MD5
    );
    assert_eq!(
        ambf_msgs::RigidBodyState::DESCRIPTION.md5sum,
        AMBF_RIGID_BODY_STATE_MD5
    );
    assert_eq!(
        ambf_msgs::RigidBodyCmd::DESCRIPTION.ros_type_name,
        "ambf_msgs/RigidBodyCmd"
    );
    // The command-type constants, which AMBF reads from cartesian_cmd_type/joint_cmds_types.
    assert_eq!(
        (
            ambf_msgs::RigidBodyCmd::TYPE_FORCE,
            ambf_msgs::RigidBodyCmd::TYPE_POSITION,
            ambf_msgs::RigidBodyCmd::TYPE_VELOCITY
        ),
        (0, 1, 2)
    );
}

#[test]
fn crtk_sums_are_crtk_msgs() {
    assert_eq!(
        crtk_msgs::OperatingState::DESCRIPTION.md5sum,
        CRTK_OPERATING_STATE_MD5
    );
    assert_eq!(
        crtk_msgs::StringStamped::DESCRIPTION.md5sum,
        CRTK_STRING_STAMPED_MD5
    );
    assert_eq!(
        crtk_msgs::OperatingState::DESCRIPTION.ros_type_name,
        "crtk_msgs/OperatingState"
    );
}

#[test]
fn genmsg_gives_ambf_2_0s_sums() {
    if !common::require_python_modules("genmsg_gives_ambf_2_0s_sums", &["genmsg"]) {
        return;
    }
    let reference = genmsg(&common::msg_dir(), Some("ambf_msgs"));
    assert_eq!(reference["ambf_msgs/RigidBodyCmd"], AMBF_RIGID_BODY_CMD_MD5);
    assert_eq!(
        reference["ambf_msgs/RigidBodyState"],
        AMBF_RIGID_BODY_STATE_MD5
    );
}

#[test]
fn standard_messages_equal_debians() {
    if !common::require_python_modules("standard_messages_equal_debians", &["genmsg"]) {
        return;
    }
    let packages = ["std_msgs", "geometry_msgs", "sensor_msgs"];
    let installed = |p: &str| std::path::Path::new("/usr/share").join(p).join("msg");
    if let Some(p) = packages.iter().find(|p| !installed(p).is_dir()) {
        let reason = format!(
            "{} is not installed (Debian's ros-{})",
            installed(p).display(),
            p.replace('_', "-")
        );
        if common::ros_required() {
            panic!("standard_messages_equal_debians: AMBF_REQUIRE_ROS is set but {reason}");
        }
        println!("SKIPPED standard_messages_equal_debians: {reason}");
        return;
    }
    let debian = genmsg(
        std::path::Path::new("/usr/share"),
        Some(packages.join(",").as_str()),
    );
    let ours = generated();
    let mut compared = 0;
    // ambf_msgs and crtk_msgs are not Debian's (checked against their own sums above).
    let standard = |n: &str| packages.iter().any(|p| n.starts_with(&format!("{p}/")));
    for (name, sum) in ours.iter().filter(|(n, _)| standard(n)) {
        let theirs = debian
            .get(name)
            .unwrap_or_else(|| panic!("{name} is not among Debian's installed messages"));
        assert_eq!(sum, theirs, "{name}: ours {sum}, Debian's {theirs}");
        compared += 1;
    }
    assert!(compared >= 20, "only {compared} standard messages compared");
}
