//! Our roslibrust publisher and subscriber against a real ROS 1 master and a real rospy
//! peer, for AMBF's `ambf_msgs/RigidBodyCmd` and `ambf_msgs/RigidBodyState`.
//!
//! `rosmaster --core` runs on a free port of 127.0.0.1; `tests/rospy_echo.py`, under
//! Debian's python3, builds its message classes from our `.msg` files with genmsg/genpy,
//! subscribes to `…/in` and echoes every message on `…/out`, printing what it decoded. We
//! publish on `…/in` and subscribe to `…/out`. rospy accepts a connection only when the two
//! sides' MD5 sums agree, so a message coming back proves the handshake; the values rospy
//! decoded and the echo we decode prove the field layout. Both processes are killed by PID
//! at the end. Skipped (with the reason printed) when Debian's ROS packages are missing,
//! unless AMBF_REQUIRE_ROS is set.

mod common;

use common::{free_port, ros_env, start_master, Killed, DEADLINE, ROSMASTER};

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{ChildStdin, Command, Stdio};
use std::sync::mpsc::{self, Receiver};
use std::time::{Duration, Instant};

use ambf_force_ros::roslibrust::codegen::Time;
use ambf_force_ros::roslibrust::ros1::NodeHandle;
use ambf_force_ros::roslibrust::RosMessageType;
use ambf_force_ros::{ambf_msgs, geometry_msgs, std_msgs};

const CMD_IN: &str = "/ambf_force_test/cmd/in";
const CMD_OUT: &str = "/ambf_force_test/cmd/out";
const STATE_IN: &str = "/ambf_force_test/state/in";
const STATE_OUT: &str = "/ambf_force_test/state/out";

/// The rospy peer, its stdin (closing it stops the peer) and its stdout lines.
fn start_peer(master: &str, home: &Path) -> (Killed, ChildStdin, Receiver<String>) {
    let script = common::crate_dir().join("tests/rospy_echo.py");
    let mut cmd = Command::new(common::DEBIAN_PYTHON);
    cmd.arg(script)
        .arg(common::msg_dir())
        .args(["ambf_msgs/RigidBodyCmd", CMD_IN, CMD_OUT])
        .args(["ambf_msgs/RigidBodyState", STATE_IN, STATE_OUT])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit());
    ros_env(&mut cmd, master, home);
    let mut child = cmd.spawn().expect("start tests/rospy_echo.py");
    let stdin = child.stdin.take().expect("peer stdin");
    let stdout = child.stdout.take().expect("peer stdout");
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            println!("peer: {line}");
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let peer = Killed {
        child,
        name: "rospy_echo.py",
        scratch: None,
    };
    (peer, stdin, rx)
}

/// The next peer line that starts with `prefix`, or a panic at the deadline.
fn peer_line(lines: &Receiver<String>, prefix: &str, until: Instant) -> String {
    loop {
        let left = until.saturating_duration_since(Instant::now());
        match lines.recv_timeout(left) {
            Ok(line) if line.starts_with(prefix) => return line,
            Ok(_) => {}
            Err(err) => panic!("no {prefix:?} line from the rospy peer: {err}"),
        }
    }
}

fn sample_cmd() -> ambf_msgs::RigidBodyCmd {
    ambf_msgs::RigidBodyCmd {
        header: std_msgs::Header {
            seq: 42,
            stamp: Time {
                secs: 1_765_000_000,
                nsecs: 123_456_789,
            },
            frame_id: "world".into(),
        },
        cartesian_cmd_type: ambf_msgs::RigidBodyCmd::TYPE_VELOCITY,
        pose: geometry_msgs::Pose {
            position: geometry_msgs::Point {
                x: 0.1,
                y: -0.2,
                z: 0.3,
            },
            orientation: geometry_msgs::Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.6,
                w: 0.8,
            },
        },
        wrench: geometry_msgs::Wrench {
            force: geometry_msgs::Vector3 {
                x: 1.5,
                y: -2.5,
                z: 9.81,
            },
            torque: geometry_msgs::Vector3 {
                x: 0.01,
                y: 0.02,
                z: -0.03,
            },
        },
        twist: geometry_msgs::Twist {
            linear: geometry_msgs::Vector3 {
                x: 0.5,
                y: 0.0,
                z: -0.5,
            },
            angular: geometry_msgs::Vector3 {
                x: 1e-9,
                y: -1e9,
                z: std::f64::consts::PI,
            },
        },
        joint_cmds_types: vec![
            ambf_msgs::RigidBodyCmd::TYPE_FORCE,
            ambf_msgs::RigidBodyCmd::TYPE_POSITION,
            ambf_msgs::RigidBodyCmd::TYPE_VELOCITY,
            -1,
        ],
        joint_cmds: vec![0.1, -1.25, 3.0e-3, f32::MAX],
        publish_children_names: true,
        publish_joint_names: false,
        publish_joint_positions: true,
    }
}

fn sample_state() -> ambf_msgs::RigidBodyState {
    ambf_msgs::RigidBodyState {
        header: std_msgs::Header {
            seq: 7,
            stamp: Time {
                secs: 12,
                nsecs: 999_999_999,
            },
            frame_id: String::new(),
        },
        sim_step: 4_000_000_000,
        identifier: std_msgs::String {
            data: "BODY psm/baselink".into(),
        },
        name: std_msgs::String {
            data: "baselink Größe".into(),
        },
        wall_time: 12.5,
        sim_time: 0.001,
        mass: 3.25,
        pInertia: geometry_msgs::Point {
            x: 0.01,
            y: 0.02,
            z: 0.03,
        },
        pose: geometry_msgs::Pose {
            position: geometry_msgs::Point {
                x: -0.4,
                y: 0.35,
                z: -1.0,
            },
            orientation: geometry_msgs::Quaternion {
                x: 0.5,
                y: 0.5,
                z: 0.5,
                w: 0.5,
            },
        },
        twist: Default::default(),
        wrench: geometry_msgs::Wrench {
            force: geometry_msgs::Vector3 {
                x: 0.0,
                y: 0.0,
                z: -9.81,
            },
            torque: Default::default(),
        },
        children_names: vec!["yawlink".into(), "pitchbacklink".into()],
        joint_names: vec!["baselink-yawlink".into(), "yawlink-pitchbacklink".into()],
        joint_positions: vec![0.25, -0.5],
        joint_velocities: vec![1e-3, -2e-3],
        joint_efforts: vec![],
    }
}

/// Publishes `sent` on `in_topic` every 100 ms until the echo comes back on `out_topic`.
async fn round_trip<T>(nh: &NodeHandle, sent: &T, in_topic: &str, out_topic: &str) -> T
where
    T: RosMessageType + PartialEq,
{
    let name = T::DESCRIPTION.ros_type_name;
    let publisher = nh
        .advertise::<T>(in_topic, 10, false)
        .await
        .unwrap_or_else(|e| panic!("advertise {in_topic} ({name}): {e}"));
    let mut subscriber = nh
        .subscribe::<T>(out_topic, 10)
        .await
        .unwrap_or_else(|e| panic!("subscribe {out_topic} ({name}): {e}"));
    let until = tokio::time::Instant::now() + DEADLINE;
    loop {
        publisher
            .publish(sent)
            .await
            .unwrap_or_else(|e| panic!("publish {name}: {e}"));
        match tokio::time::timeout(Duration::from_millis(100), subscriber.next()).await {
            Ok(Some(Ok(echo))) => return echo,
            Ok(Some(Err(e))) => panic!("decoding the echoed {name}: {e}"),
            Ok(None) => panic!("the subscription to {out_topic} closed"),
            Err(_) => assert!(
                tokio::time::Instant::now() < until,
                "no {name} echoed by rospy within {DEADLINE:?} (connected to our publisher: {}); \
                 a connection rospy refuses (MD5 mismatch) looks like this",
                publisher.has_connected_clients()
            ),
        }
    }
}

#[test]
fn rigid_body_messages_round_trip_through_rospy() {
    if !common::require_python_modules(
        "rigid_body_messages_round_trip_through_rospy",
        &["rospy", "genpy", "genmsg", "rosmaster"],
    ) {
        return;
    }
    if !Path::new(ROSMASTER).is_file() {
        let reason = format!("{ROSMASTER} is not installed (Debian's python3-rosmaster)");
        assert!(
            !common::ros_required(),
            "AMBF_REQUIRE_ROS is set but {reason}"
        );
        println!("SKIPPED rigid_body_messages_round_trip_through_rospy: {reason}");
        return;
    }

    let home: PathBuf =
        std::env::temp_dir().join(format!("ambf-force-ros-roundtrip-{}", std::process::id()));
    std::fs::create_dir_all(&home).expect("scratch folder");
    let port = free_port();
    let master_uri = format!("http://127.0.0.1:{port}/");
    // Our node advertises 127.0.0.1 to the master too (roslibrust reads ROS_IP). This test
    // file holds one test, and nothing else runs yet, so setting it here races with nobody.
    std::env::remove_var("ROS_HOSTNAME");
    std::env::set_var("ROS_IP", "127.0.0.1");

    let master = start_master(port, &home);
    let (peer, peer_stdin, lines) = start_peer(&master_uri, &home);
    let until = Instant::now() + DEADLINE;
    for route in [
        ambf_msgs::RigidBodyCmd::DESCRIPTION,
        ambf_msgs::RigidBodyState::DESCRIPTION,
    ] {
        // rospy's own MD5 of the class it built from the .msg files equals ours.
        let line = peer_line(&lines, &format!("ROUTE {}", route.ros_type_name), until);
        assert_eq!(line.split(' ').nth(2), Some(route.md5sum), "{line}");
    }
    peer_line(&lines, "READY", until);

    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("tokio runtime");
    let (cmd, cmd_echo, state, state_echo) = runtime.block_on(async {
        let nh = NodeHandle::new(&master_uri, "/ambf_force_roundtrip")
            .await
            .expect("our node registers with the master");
        let cmd = sample_cmd();
        let cmd_echo = round_trip(&nh, &cmd, CMD_IN, CMD_OUT).await;
        let state = sample_state();
        let state_echo = round_trip(&nh, &state, STATE_IN, STATE_OUT).await;
        (cmd, cmd_echo, state, state_echo)
    });

    // What rospy decoded from our bytes (its GOT line, as JSON) is what we sent: header.seq
    // included, since our publisher sends it as given.
    let got: ambf_msgs::RigidBodyCmd = serde_json_line(&lines, "GOT ambf_msgs/RigidBodyCmd", until);
    assert_eq!(got, cmd, "rospy decoded a different RigidBodyCmd");
    let got: ambf_msgs::RigidBodyState =
        serde_json_line(&lines, "GOT ambf_msgs/RigidBodyState", until);
    assert_eq!(got, state, "rospy decoded a different RigidBodyState");

    // What came back is what we sent, except header.seq, which a rospy publisher numbers
    // itself.
    let mut expected = cmd.clone();
    expected.header.seq = cmd_echo.header.seq;
    assert_eq!(cmd_echo, expected, "the echoed RigidBodyCmd differs");
    let mut expected = state.clone();
    expected.header.seq = state_echo.header.seq;
    assert_eq!(state_echo, expected, "the echoed RigidBodyState differs");

    drop(runtime); // our node first, then the peer (stdin closed) and the master
    drop(peer_stdin);
    drop(peer);
    drop(master);
    let _ = std::fs::remove_dir_all(&home);
}

/// Parses the JSON of the first peer line starting with `prefix` into our message type:
/// field names and values as rospy decoded them.
fn serde_json_line<T: RosMessageType>(lines: &Receiver<String>, prefix: &str, until: Instant) -> T {
    let line = peer_line(lines, prefix, until);
    let json = line[prefix.len()..].trim();
    serde_json::from_str(json).unwrap_or_else(|e| panic!("{prefix}: {e}: {json}"))
}
