//! rospy peers built from the same .msg files (tests/ambf_peer.py), through a real
//! `rosmaster` on loopback:
//! - one plays AMBF's Python client against `serve`: the rates AMBF publishes at (50 Hz
//!   idle, every step while commanded, idle again after the 0.5 s watchdog), joint positions
//!   only once a command asks for them, and lock-step (one toggle = n_skip_steps steps);
//! - one plays AMBF against the AMBF plant: joint names in another order than the model's
//!   (commands must travel by name), names missing from the first messages, NaN positions
//!   (the loop must give the safe output, report the fault, and recover).

mod common;

use ambf_force_ros::{serve, AmbfOptions, AmbfPlant, Ros, ServeOptions};
use ambf_scenario::{Columns, Prepared, RunOptions, Scenario};
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

fn peer(
    master: &str,
    home: &std::path::Path,
    args: &[String],
) -> (
    common::Killed,
    std::process::ChildStdin,
    mpsc::Receiver<String>,
) {
    let script = common::crate_dir().join("tests/ambf_peer.py");
    let mut cmd = Command::new(common::DEBIAN_PYTHON);
    cmd.arg(script)
        .arg(common::msg_dir())
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit());
    common::ros_env(&mut cmd, master, home);
    let mut child = cmd.spawn().expect("start tests/ambf_peer.py");
    let stdin = child.stdin.take().unwrap();
    let stdout = child.stdout.take().unwrap();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let killed = common::Killed {
        child,
        name: "ambf_peer.py",
        scratch: None,
    };
    (killed, stdin, rx)
}

fn line_starting(rx: &mpsc::Receiver<String>, prefix: &str, within: Duration) -> String {
    let until = std::time::Instant::now() + within;
    loop {
        let left = until.saturating_duration_since(std::time::Instant::now());
        match rx.recv_timeout(left) {
            Ok(l) if l.starts_with(prefix) => return l[prefix.len()..].trim().to_string(),
            Ok(_) => {}
            Err(e) => panic!("no {prefix} line from the rospy peer: {e}"),
        }
    }
}

fn scenario(name: &str, duration: f64) -> Scenario {
    let path = common::crate_dir().join("../../../scenarios").join(name);
    Scenario::load_with(&path, &[("duration".into(), duration.to_string())]).unwrap()
}

#[test]
fn ambf_python_client_semantics_against_serve() {
    let test = "ambf_python_client_semantics_against_serve";
    if !common::require_python_modules(test, &["rospy", "genpy", "genmsg"]) {
        return;
    }
    let Some((_master, uri, home)) = common::master_for(test) else {
        return;
    };
    let s = scenario("kuka_gravity_hold.yaml", 1.0);
    let map = ambf_model::JointMap::ambf(&s.model).unwrap();
    let (tx, rx) = mpsc::channel();
    let (model, master) = ((*s.model).clone(), uri.clone());
    let opts = ServeOptions {
        sim: s.sim,
        q0: Some(s.q0.clone()),
        ..ServeOptions::default()
    };
    let served = std::thread::spawn(move || {
        let ros = Ros::connect(&master, "served_robot").unwrap();
        let stop = ros.interrupt_flag();
        serve(&ros, model, &opts, |_| tx.send(stop).unwrap()).unwrap()
    });
    let stop = rx.recv_timeout(common::DEADLINE).unwrap();
    let efforts = "[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]".to_string();
    let (_peer, _stdin, lines) = peer(
        &uri,
        &home,
        &["client".into(), "/ambf/env/".into(), "base".into(), efforts],
    );
    let result: serde_json::Value =
        serde_json::from_str(&line_starting(&lines, "RESULT", Duration::from_secs(60))).unwrap();
    stop.store(true, std::sync::atomic::Ordering::SeqCst);
    let report = served.join().unwrap();
    println!("rospy client: {result}");
    println!("serve: {report}");
    let hz = |k: &str| result[k].as_f64().unwrap();
    assert!(
        (35.0..=65.0).contains(&hz("idle_hz")),
        "idle rate {}",
        hz("idle_hz")
    );
    // Every step while commanded (1 kHz; a debug build on a loaded machine steps slower).
    assert!(
        hz("commanded_hz") > 300.0,
        "commanded rate {}",
        hz("commanded_hz")
    );
    assert!(
        (35.0..=65.0).contains(&hz("after_watchdog_hz")),
        "rate after the watchdog {}",
        hz("after_watchdog_hz")
    );
    let names: Vec<String> = serde_json::from_value(result["names"].clone()).unwrap();
    assert_eq!(names, map.names());
    assert_eq!(result["positions_before"], 0, "no positions before asked");
    assert_eq!(result["positions_after"], 7);
    let inc: Vec<i64> = serde_json::from_value(result["increments"].clone()).unwrap();
    assert_eq!(inc, vec![5; 10], "one toggle = n_skip_steps steps");
    assert!(report.watchdog_trips >= 1);
    assert!(report.toggles >= 10);
    assert!(report.commands >= 50);
}

#[test]
fn fake_ambf_joint_order_nan_and_recovery() {
    let test = "fake_ambf_joint_order_nan_and_recovery";
    if !common::require_python_modules(test, &["rospy", "genpy", "genmsg"]) {
        return;
    }
    let Some((_master, uri, home)) = common::master_for(test) else {
        return;
    };
    let s = scenario("kuka_gravity_hold.yaml", 1.5);
    // AMBF's list in the reverse of the model's order, at the scenario's pose.
    let mut names: Vec<String> = s.model.joint_names().map(str::to_string).collect();
    names.reverse();
    let q_peer: Vec<f64> = s.q0.iter().rev().map(|&x| x as f32 as f64).collect();
    // NaN on messages 700..900 of the peer's 1 kHz stream.
    let (_peer, stdin, lines) = peer(
        &uri,
        &home,
        &[
            "ambf".into(),
            "/ambf/env/".into(),
            "base".into(),
            serde_json::to_string(&names).unwrap(),
            serde_json::to_string(&q_peer).unwrap(),
            "700".into(),
            "900".into(),
        ],
    );
    line_starting(&lines, "READY", common::DEADLINE);
    let ros = Ros::connect(&uri, "controller_under_test").unwrap();
    let opts = AmbfOptions {
        period: s.sim.dt,
        ..AmbfOptions::default()
    };
    let plant =
        AmbfPlant::connect(ros, (*s.model).clone(), opts).expect("connect to the fake AMBF");
    assert_eq!(plant.ambf_joints(), names.as_slice());
    let result = Prepared::with_plant(s.clone(), plant, &RunOptions::default())
        .unwrap()
        .run(&RunOptions::default())
        .unwrap();
    drop(stdin);
    println!("{}", result.summary);

    // The commands rospy decoded, by AMBF's names, are g(q) of the model at the published
    // pose (computed here from the model-order q).
    let q_model: Vec<f64> = q_peer.iter().rev().copied().collect();
    let mut data = ambf_algorithms::Data::new(&s.model);
    let g = ambf_algorithms::gravity(&s.model, &mut data, &q_model)
        .unwrap()
        .clone();
    let mut checked = 0;
    while let Ok(l) = lines.try_recv() {
        let Some(json) = l.strip_prefix("CMD ") else {
            continue;
        };
        let c: serde_json::Value = serde_json::from_str(json).unwrap();
        let efforts: Vec<f64> = serde_json::from_value(c["efforts"].clone()).unwrap();
        if efforts.iter().all(|e| *e == 0.0) {
            continue; // the start-up request for names, and the final zero command
        }
        for (name, e) in names.iter().zip(&efforts) {
            let k = s.model.joint_index(name).unwrap();
            assert!(
                (e - g[k]).abs() <= 1e-6 * (1.0 + g[k].abs()),
                "effort for {name}: rospy decoded {e}, g = {}",
                g[k]
            );
        }
        checked += 1;
    }
    assert!(checked > 100, "{checked} commands checked by name");

    let log = &result.log;
    let c: &Columns = &log.cols;
    let safe: Vec<bool> = (0..log.rows())
        .map(|r| log.get(r, c.safe()) > 0.5)
        .collect();
    let first = safe
        .iter()
        .position(|&x| x)
        .expect("NaN states gave the safe output");
    let last = safe.iter().rposition(|&x| x).unwrap();
    println!("safe output on rows {first}..={last} of {}", log.rows());
    assert!(
        last + 1 < log.rows(),
        "the loop recovered once the states were finite again"
    );
    assert!(!safe[log.rows() - 1]);
    let report = result.summary.plant_report.unwrap();
    assert!(report.contains("non-finite state"), "{report}");
    assert!(
        report.contains("base-link1") || report.contains(&names[0]),
        "{report}"
    );
}
