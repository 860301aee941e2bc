//! What the ROS tests share: where things are, and the skip-or-fail rule for a machine
//! without Debian's ROS packages.
//!
//! A test that needs Debian's python3 ROS modules calls [`require_python_modules`]. When
//! `/usr/bin/python3` cannot import them, the test prints why and returns early — unless
//! `AMBF_REQUIRE_ROS` is set (to anything but `0` or empty), where it fails instead, so that
//! CI, which installs them (`scripts/setup_ros.sh`), cannot pass by skipping.

#![allow(dead_code)] // each test file uses part of it

use std::net::{Ipv4Addr, SocketAddr, TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Debian's ROS master.
pub const ROSMASTER: &str = "/usr/bin/rosmaster";
/// How long a test waits for a process to come up.
pub const DEADLINE: Duration = Duration::from_secs(30);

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

/// A child process killed (by its PID) and reaped when dropped.
pub struct Killed {
    pub child: Child,
    pub name: &'static str,
    /// A scratch folder (the test's ROS home and logs) removed with the process, unless the
    /// test failed (its logs are then kept for a look).
    pub scratch: Option<PathBuf>,
}

impl Drop for Killed {
    fn drop(&mut self) {
        if let Err(err) = self.child.kill() {
            eprintln!("killing {} (pid {}): {err}", self.name, self.child.id());
        }
        let _ = self.child.wait();
        if let Some(dir) = &self.scratch {
            if std::thread::panicking() {
                eprintln!("the logs of the failed test are in {}", dir.display());
            } else {
                let _ = std::fs::remove_dir_all(dir);
            }
        }
    }
}

pub fn free_port() -> u16 {
    TcpListener::bind((Ipv4Addr::LOCALHOST, 0))
        .and_then(|l| l.local_addr())
        .expect("a free port on 127.0.0.1")
        .port()
}

/// Environment for the ROS children: loopback only, logs in our scratch folder.
pub fn ros_env(cmd: &mut Command, master: &str, home: &Path) {
    cmd.env("ROS_MASTER_URI", master)
        .env("ROS_IP", "127.0.0.1")
        .env_remove("ROS_HOSTNAME")
        .env("ROS_HOME", home)
        .env("ROS_LOG_DIR", home.join("log"));
}

pub fn start_master(port: u16, home: &Path) -> Killed {
    let mut cmd = Command::new(ROSMASTER);
    cmd.args(["--core", "-p", &port.to_string()])
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    ros_env(&mut cmd, &format!("http://127.0.0.1:{port}/"), home);
    let mut master = Killed {
        child: cmd.spawn().expect("start rosmaster"),
        name: "rosmaster",
        scratch: None,
    };
    let addr = SocketAddr::from((Ipv4Addr::LOCALHOST, port));
    let start = Instant::now();
    while TcpStream::connect_timeout(&addr, Duration::from_millis(200)).is_err() {
        if let Ok(Some(status)) = master.child.try_wait() {
            panic!("rosmaster exited before listening on port {port}: {status}");
        }
        assert!(
            start.elapsed() < DEADLINE,
            "rosmaster did not listen on {addr}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    master
}

/// A running master for one test: its URI, and the scratch folder of its logs. Returns
/// `None` (the test is skipped, or fails under `AMBF_REQUIRE_ROS`) without Debian's rosmaster.
pub fn master_for(test: &str) -> Option<(Killed, String, PathBuf)> {
    if !require_python_modules(test, &["rosmaster"]) {
        return None;
    }
    if !Path::new(ROSMASTER).is_file() {
        let reason = format!("{ROSMASTER} is not installed (Debian's python3-rosmaster)");
        assert!(!ros_required(), "AMBF_REQUIRE_ROS is set but {reason}");
        println!("SKIPPED {test}: {reason}");
        return None;
    }
    // Our nodes advertise the loopback address (roslibrust reads ROS_IP); every test sets
    // the same value.
    std::env::set_var("ROS_IP", "127.0.0.1");
    std::env::remove_var("ROS_HOSTNAME");
    let home = std::env::temp_dir().join(format!("ambf-force-ros-{test}-{}", std::process::id()));
    std::fs::create_dir_all(&home).expect("scratch folder");
    let port = free_port();
    let mut master = start_master(port, &home);
    // The master outlives the test's peers (it is the test's first binding, dropped last).
    master.scratch = Some(home.clone());
    Some((master, format!("http://127.0.0.1:{port}/"), home))
}
