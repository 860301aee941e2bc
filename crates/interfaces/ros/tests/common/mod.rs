//! What the ROS tests share: where things are, and the skip-or-fail rule for a machine
//! without Debian's ROS packages.
//!
//! A test that needs Debian's python3 ROS modules calls [`require_python_modules`]. When
//! `/usr/bin/python3` cannot import them, the test prints why and returns early — unless
//! `AMBF_REQUIRE_ROS` is set (to anything but `0` or empty), where it fails instead, so that
//! CI, which installs them (`scripts/setup_ros.sh`), cannot pass by skipping.

#![allow(dead_code)] // each test file uses part of it

use std::path::PathBuf;
use std::process::Command;

/// Debian's interpreter, the one python3-genmsg and python3-rospy install into.
pub const DEBIAN_PYTHON: &str = "/usr/bin/python3";

/// This crate's folder.
pub fn crate_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The message tree the build generates the Rust types from.
pub fn msg_dir() -> PathBuf {
    crate_dir().join("msg")
}

/// The repository's `scripts/` folder.
pub fn scripts_dir() -> PathBuf {
    crate_dir().join("../../../scripts")
}

/// Whether `AMBF_REQUIRE_ROS` asks for the ROS tests to run rather than skip.
pub fn ros_required() -> bool {
    std::env::var("AMBF_REQUIRE_ROS")
        .map(|v| !v.is_empty() && v != "0")
        .unwrap_or(false)
}

/// Returns true when `/usr/bin/python3` imports every module in `modules`. Otherwise prints
/// the reason and returns false, or panics when [`ros_required`].
pub fn require_python_modules(test: &str, modules: &[&str]) -> bool {
    let script = modules
        .iter()
        .map(|m| format!("import {m}"))
        .collect::<Vec<_>>()
        .join("; ");
    let outcome = Command::new(DEBIAN_PYTHON).args(["-c", &script]).output();
    let reason = match outcome {
        Ok(out) if out.status.success() => return true,
        Ok(out) => format!(
            "{DEBIAN_PYTHON} cannot import {}: {}",
            modules.join(", "),
            String::from_utf8_lossy(&out.stderr)
                .trim()
                .lines()
                .last()
                .unwrap_or("(no message)")
        ),
        Err(err) => format!("{DEBIAN_PYTHON} cannot be run: {err}"),
    };
    if ros_required() {
        panic!("{test}: AMBF_REQUIRE_ROS is set but {reason} (run scripts/setup_ros.sh)");
    }
    println!("SKIPPED {test}: {reason}; scripts/setup_ros.sh installs it (AMBF_REQUIRE_ROS=1 makes this a failure)");
    false
}
